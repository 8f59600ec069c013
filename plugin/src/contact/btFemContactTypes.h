#ifndef BT_FEM_CONTACT_TYPES_H
#define BT_FEM_CONTACT_TYPES_H

// Flat data of the contact stage: the bodies a substep touches (FEM state copied into contiguous
// arrays, rigid poses) and the contact constraints between them.

#include "BulletFEM/btFemBody.h"
#include "btFemSurface.h"

#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

/// One body of the stage. FEM bodies carry a copy of their state (written back at the end);
/// rigid objects carry their start and current poses.
struct btFemContactBody
{
	btFemBody* m_fem = nullptr;              ///< FEM body, or null for a rigid object
	btCollisionObject* m_object = nullptr;   ///< the collision object (FEM or rigid)
	btRigidBody* m_rigid = nullptr;          ///< when the object is a btRigidBody
	btFemSurface* m_surface = nullptr;       ///< FEM only
	Eigen::VectorXd m_x0, m_x, m_v;          ///< FEM: start and current positions, velocities (3n)
	Eigen::VectorXd m_v0;                    ///< FEM: velocities at the start of the substep (3n)
	std::vector<double> m_invMass;           ///< FEM: 1 / m per node, 0 for fixed nodes
	/// FEM: how far a unit impulse moves each node within one implicit step, 1 / diag(A) with
	/// A = M (1 + h alpha) + (h^2 + h beta) K (the backward Euler matrix), 0 for fixed nodes.
	/// A stiff body's nodes are held by their neighbours, so contact moves them less than mass alone says.
	std::vector<double> m_weight;
	double m_totalMass = 0;                  ///< FEM: sum of node masses
	bool m_anchored = false;                 ///< FEM with fixed nodes: no rigid mode (infinite body mass)
	double m_meanEdge = 0;                   ///< FEM: contact length scale
	btTransform m_T0 = btTransform::getIdentity(); ///< rigid: pose at the start of the substep

	bool isFem() const { return m_fem != nullptr; }
	/// Rigid inverse mass, 0 for static, kinematic or plain collision objects.
	double rigidInvMass() const { return m_rigid && !m_rigid->isStaticOrKinematicObject() ? double(m_rigid->getInvMass()) : 0.0; }
};

enum class btFemContactType : int
{
	VertexFace = 0,  ///< A: one vertex, B: a face (3 nodes)
	EdgeEdge = 1,    ///< A: an edge, B: an edge
	NodeRigid = 2    ///< A: one vertex, B: a point fixed on a rigid object
};

/// Identifies a contact across substeps (warm start): the objects and the features.
struct btFemContactKey
{
	const void* m_a = nullptr;
	const void* m_b = nullptr;
	int m_featureA = 0;
	int m_featureB = 0;
	int m_type = 0;
	bool operator==(const btFemContactKey& o) const
	{
		return m_a == o.m_a && m_b == o.m_b && m_featureA == o.m_featureA && m_featureB == o.m_featureB && m_type == o.m_type;
	}
};

struct btFemContactKeyHash
{
	size_t operator()(const btFemContactKey& k) const
	{
		uint64_t h = uint64_t(reinterpret_cast<uintptr_t>(k.m_a)) * 0x9E3779B97F4A7C15ull;
		h ^= uint64_t(reinterpret_cast<uintptr_t>(k.m_b)) + 0x632BE59BD9B4E019ull + (h << 6) + (h >> 2);
		h ^= (uint64_t(uint32_t(k.m_featureA)) << 32 | uint32_t(k.m_featureB)) + (h << 6) + (h >> 2);
		return size_t(h ^ uint64_t(k.m_type));
	}
};

/// A unilateral constraint n . (pA - pB) >= thickness between weighted node combinations of
/// FEM body A and either FEM body B (nodes) or rigid object B (a point fixed in its frame).
struct btFemContact
{
	btFemContactType m_type = btFemContactType::VertexFace;
	int m_bodyA = -1, m_bodyB = -1;          ///< indices into the stage's bodies
	int m_countA = 0, m_countB = 0;          ///< nodes used on each side
	std::array<int, 3> m_nodeA{{0, 0, 0}}, m_nodeB{{0, 0, 0}};
	std::array<double, 3> m_wA{{0, 0, 0}}, m_wB{{0, 0, 0}};
	Eigen::Vector3d m_normal = Eigen::Vector3d::UnitZ();     ///< unit, from B to A
	Eigen::Vector3d m_rigidLocal = Eigen::Vector3d::Zero();  ///< NodeRigid: point on B in B's frame
	double m_thickness = 0;                  ///< gap to keep (m)
	double m_slack = 0;                      ///< touching when gap < thickness + slack
	double m_toi = 1;                        ///< time of impact in the substep
	double m_friction = 0;                   ///< Coulomb coefficient of the pair
	double m_lambdaN = 0;                    ///< accumulated normal impulse (N s), >= 0
	Eigen::Vector3d m_lambdaT = Eigen::Vector3d::Zero(); ///< accumulated friction impulse
	double m_warmN = 0;                      ///< normal impulse already applied through the FEM solve
	Eigen::Vector3d m_warmT = Eigen::Vector3d::Zero();   ///< friction impulse already applied
	bool m_crossing = false;                 ///< found by a continuous test
	bool m_takeBackOnly = false;             ///< a warm contact not found again: may only withdraw its impulse
	btFemContactKey m_key;
};

#endif

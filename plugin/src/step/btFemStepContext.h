#ifndef BT_FEM_STEP_CONTEXT_H
#define BT_FEM_STEP_CONTEXT_H

// The data of one FEM substep, filled and consumed by the stages of btFemSubstep.h in order.
// Flat arrays indexed by stage body / rigid index; nothing here is public API.

#include "BulletFEM/btFemBody.h"
#include "BulletFEM/btFemContactSettings.h"
#include "btFemBlockMatrix.h"
#include "btFemDirectSolve.h"
#include "btFemTwoLevelPreconditioner.h"
#include "contact/btFemSurface.h"

#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

class btDiscreteDynamicsWorld;
class btFemGroupFactorization;
struct btFemCandidateCache;

/// What the contact solve keeps of a body between substeps (the world's cache, by body id).
struct btFemBodyContactCache
{
	std::unique_ptr<btFemSurface> m_surface;  ///< boundary trees
	btFemBlockMatrix m_matrix;                ///< A plus the body's own contact blocks (preconditioner)
	const btFemSparsityPattern* m_matrixPattern = nullptr; ///< pattern m_matrix was reset to
	btFemDirectSolveWorkspace m_direct;       ///< its factorisation (structure analysed once)
	btFemTwoLevelPreconditioner m_twoLevel;   ///< or its two-level preconditioner (a large body: aggregates built once)
	std::vector<double> m_inversionBand;      ///< per tet, the inversion barrier's band (0, w); 0: not held (btFemInversionBarrier.cpp, nextBand)
	bool m_solvedInContact = false;           ///< the last substep solved it in the coupled contact solve
};

/// One stepped FEM body: its start state, its step system (owned by its integrator) and the
/// unknowns of the coupled solve.
struct btFemStepBody
{
	btFemBody* m_body = nullptr;              ///< the body
	unsigned long m_id = 0;                   ///< its stable id (sort key)
	Eigen::VectorXd m_x0, m_v0;               ///< positions and velocities at the start of the substep (3n)
	const btFemBlockMatrix* m_matrix = nullptr; ///< A of A dv = b (backward Euler, linearised at the start)
	const Eigen::VectorXd* m_rhs = nullptr;   ///< b
	const std::vector<unsigned char>* m_fixed = nullptr; ///< kinematic nodes (dv = 0)
	Eigen::VectorXd m_deltaV;                 ///< unknowns: the substep's velocity change (3n)
	Eigen::VectorXd m_guess;                  ///< extrapolated trend of the last solutions (a first guess in contact)
	bool m_ownSolved = true;                  ///< m_deltaV after predict is the body's own solution (false: that trend, unsolved)
	Eigen::VectorXd m_x;                      ///< positions of the current iterate, x0 + h (v0 + dv)
	std::vector<double> m_stepMass;           ///< per node M (1 + h alpha) + (h^2 + h beta) K diagonal; 0 for fixed (immovable)
	btFemSurface* m_surface = nullptr;        ///< boundary trees (owned by the world's cache)
	btFemBodyContactCache* m_cache = nullptr; ///< the world's cache of this body
	double m_meanEdge = 0;                    ///< contact length scale
	bool m_inContact = false;                 ///< takes part in the coupled contact solve this substep
	Eigen::Vector3d m_sweptMin, m_sweptMax;   ///< bounds of every iterate of the substep so far
	std::vector<unsigned char> m_contactNodes; ///< nodes in an active contact at the end (held by the volume projection)
	int m_offset = 0;                         ///< first unknown in the stacked vector of the coupled solve
};

/// A rigid object some FEM body may touch: static, kinematic or dynamic.
struct btFemStepRigid
{
	btCollisionObject* m_object = nullptr;    ///< the object (pose at the end of Bullet's integration)
	btRigidBody* m_rigid = nullptr;           ///< when it is a btRigidBody
	bool m_dynamic = false;                   ///< moves with the contact solve (six unknowns)
	int m_unknown = -1;                       ///< its entry in the coupled solve's vectors (after the bodies'), -1 if it does not move there
	btTransform m_startPose = btTransform::getIdentity(); ///< pose the solve starts from: Bullet's, taken back by btFemLimitRigidMotion
	Eigen::Matrix<double, 6, 1> m_target = Eigen::Matrix<double, 6, 1>::Zero(); ///< velocity change back to Bullet's own pose (linear, angular)
	Eigen::Matrix<double, 6, 1> m_u = Eigen::Matrix<double, 6, 1>::Zero();      ///< unknowns: velocity change from m_startPose's motion (linear, angular)
	bool m_kinematic = false;                 ///< a kinematic body swept through the substep in the solve (its pose is prescribed: m_endPose)
	btTransform m_endPose = btTransform::getIdentity(); ///< kinematic: where it ends the substep (its world transform after the solve)
	double m_mass = 0;                        ///< kg (a kinematic body: a mass far above its FEM bodies', so it keeps its prescribed motion)
	Eigen::Matrix3d m_inertia = Eigen::Matrix3d::Zero(); ///< world inertia tensor at m_startPose
};

/// Where Bullet integrated a dynamic rigid body to, and where btFemLimitRigidMotion left it.
struct btFemRigidPoses
{
	const btCollisionObject* m_object = nullptr;
	btTransform m_bullet = btTransform::getIdentity();                   ///< Bullet's integrated pose (less the contacts the solve took over)
	btTransform m_limited = btTransform::getIdentity();                   ///< after the motion limit (the contact solve's start)
	btTransform m_start = btTransform::getIdentity();                     ///< pose at the start of the substep, before Bullet moved it
	btVector3 m_linearVelocity = btVector3(0, 0, 0);                      ///< Bullet's velocity at m_bullet (the solve changes it by u - c)
	btVector3 m_angularVelocity = btVector3(0, 0, 0);                     ///< Bullet's angular velocity at m_bullet
	std::vector<const btCollisionObject*> m_takenOver;                    ///< objects whose Bullet contact response was taken back this substep
	bool m_fromStart = false;                                             ///< in a btFemRigidRigidPair: the solve starts it at m_start (m_limited = m_start)
};

/// A dynamic rigid body of the contact solve against a static or kinematic rigid object with a
/// convex signed distance: their contact is a term of the solve (btFemTakeOverRigidContacts took
/// Bullet's response to it back), the body's corners against the object's surface.
struct btFemRigidPair
{
	int m_rigid = -1;                         ///< stage rigid object (dynamic, moves with the solve)
	const btCollisionObject* m_other = nullptr; ///< the static or kinematic object (fixed in the solve)
	double m_dhat = 0;                        ///< barrier activation distance (the smallest of the body's FEM pairs)
	double m_friction = 0;                    ///< Coulomb coefficient (product of the objects' getFriction())
};

/// Two dynamic rigid bodies of the contact solve that touch each other (a stack of boxes on a soft
/// slab, a box pushed by the robot into another): their contact is a term of the solve
/// (btFemRigidRigidTerm.h), Bullet's response to it taken back.
struct btFemRigidRigidPair
{
	int m_a = -1, m_b = -1;                   ///< stage rigid objects (both dynamic, both unknowns of the solve), m_a < m_b
	double m_dhat = 0;                        ///< barrier activation distance (m)
	double m_friction = 0;                    ///< Coulomb coefficient (product of the objects' getFriction())
};

/// A pair of bodies the broadphase found close over the substep: FEM-FEM (b >= 0) or FEM-rigid.
struct btFemStepPair
{
	int m_a = -1;          ///< stage FEM body
	int m_b = -1;          ///< stage FEM body, or -1
	int m_rigid = -1;      ///< stage rigid object, or -1
	double m_dhat = 0;     ///< barrier activation distance of the pair (m)
	double m_friction = 0; ///< Coulomb coefficient (product of the objects' getFriction())
};

/// A stepped FEM body's node tied to a rigid object of the substep (btFemBody::attachNodeToRigidBody).
struct btFemStepAttachment
{
	int m_body = -1;                          ///< stage FEM body
	int m_node = -1;                          ///< its node
	int m_rigid = -1;                         ///< stage rigid object (ctx.m_rigids)
	Eigen::Vector3d m_localPoint = Eigen::Vector3d::Zero(); ///< the held point in the rigid body's centre-of-mass frame
};

/// Everything one substep works on. The stages read what the earlier ones wrote.
struct btFemStepContext
{
	double m_h = 0;                           ///< substep length (s)
	btVector3 m_gravity;                      ///< world gravity
	btDiscreteDynamicsWorld* m_world = nullptr; ///< for the broadphase and rigid objects
	const btFemContactSettings* m_settings = nullptr;
	std::vector<btFemStepBody> m_bodies;      ///< stepped FEM bodies, in id order
	std::vector<btFemStepRigid> m_rigids;     ///< rigid objects in a pair
	std::vector<btFemStepPair> m_pairs;       ///< body pairs of the contact solve, sorted
	std::vector<btFemStepAttachment> m_attachments; ///< attached nodes of the stepped bodies (their rigid objects are in m_rigids)
	btFemContactStats m_stats;                ///< what contact did
	std::vector<btFemRigidPoses> m_rigidPoses; ///< every dynamic rigid body's poses (btFemLimitRigidMotion)
	std::vector<btFemRigidPair> m_rigidPairs;  ///< contacts of the moving rigid bodies with static / kinematic objects
	std::vector<btFemRigidRigidPair> m_rigidRigidPairs; ///< contacts between moving dynamic rigid bodies
	std::vector<std::pair<const btCollisionObject*, btTransform>> m_kinematicStart; ///< each moving kinematic body's pose at the substep's start (its world transform is its end)
	/// The start pose of a kinematic body that moves in this substep, or null.
	const btTransform* kinematicStart(const btCollisionObject* o) const
	{
		for (const auto& k : m_kinematicStart)
			if (k.first == o) return &k.second;
		return nullptr;
	}
	btFemGroupFactorization* m_groupFactor = nullptr; ///< the world's factorisation of the contact group (kept between substeps)
	std::shared_ptr<btFemCandidateCache> m_lastCandidates; ///< the coupled solve's last candidate set, for the CCD of the stages after it
};

#endif

#ifndef BT_FEM_CONTACT_KINEMATICS_H
#define BT_FEM_CONTACT_KINEMATICS_H

// Points, velocities, effective masses and impulse application of a contact's two sides. One
// place for the FEM / rigid distinction so the solver stages stay flat loops over contacts.

#include "btFemContactTypes.h"

#include <Eigen/Geometry>

namespace btFemContactKinematics
{
inline Eigen::Vector3d toEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
inline btVector3 toBullet(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }

/// sum_k w_k x_k over `count` nodes of the 3n vector x.
inline Eigen::Vector3d weightedPoint(const Eigen::VectorXd& x, const std::array<int, 3>& nodes, const std::array<double, 3>& w, int count)
{
	Eigen::Vector3d p = Eigen::Vector3d::Zero();
	for (int k = 0; k < count; ++k) p += w[size_t(k)] * x.segment<3>(3 * nodes[size_t(k)]);
	return p;
}

inline Eigen::Vector3d femPoint(const btFemContactBody&, const Eigen::VectorXd& x, const std::array<int, 3>& nodes, const std::array<double, 3>& w,
								int count)
{
	return weightedPoint(x, nodes, w, count);
}

inline Eigen::Vector3d pointA(const std::vector<btFemContactBody>& bodies, const btFemContact& c)
{
	const btFemContactBody& a = bodies[size_t(c.m_bodyA)];
	return femPoint(a, a.m_x, c.m_nodeA, c.m_wA, c.m_countA);
}

inline Eigen::Vector3d pointB(const std::vector<btFemContactBody>& bodies, const btFemContact& c)
{
	const btFemContactBody& b = bodies[size_t(c.m_bodyB)];
	if (b.isFem()) return femPoint(b, b.m_x, c.m_nodeB, c.m_wB, c.m_countB);
	return toEigen(b.m_object->getWorldTransform() * toBullet(c.m_rigidLocal));
}

/// n . (pA - pB) - thickness: negative when violated.
inline double gap(const std::vector<btFemContactBody>& bodies, const btFemContact& c)
{
	return c.m_normal.dot(pointA(bodies, c) - pointB(bodies, c)) - c.m_thickness;
}

/// Lever arm of B's contact point about a rigid body's centre of mass (world).
inline Eigen::Vector3d rigidArm(const btFemContactBody& b, const Eigen::Vector3d& point)
{
	return point - toEigen(b.m_object->getWorldTransform().getOrigin());
}

inline Eigen::Vector3d relativeVelocity(const std::vector<btFemContactBody>& bodies, const btFemContact& c)
{
	const btFemContactBody& a = bodies[size_t(c.m_bodyA)];
	const btFemContactBody& b = bodies[size_t(c.m_bodyB)];
	Eigen::Vector3d v = femPoint(a, a.m_v, c.m_nodeA, c.m_wA, c.m_countA);
	if (b.isFem())
		v -= femPoint(b, b.m_v, c.m_nodeB, c.m_wB, c.m_countB);
	else if (b.m_rigid)
		v -= toEigen(b.m_rigid->getVelocityInLocalPoint(toBullet(rigidArm(b, pointB(bodies, c)))));
	return v;
}

/// Which per-node weight a stage uses: impulses move nodes by 1 / m (momentum is exchanged
/// exactly, and the impulses fed into the next implicit solve match what they did), position
/// corrections by the step compliance m_weight (a stiff body yields little).
using btFemNodeWeights = std::vector<double> btFemContactBody::*;

/// Inverse effective mass of the contact along unit direction d.
inline double inverseMass(const std::vector<btFemContactBody>& bodies, const btFemContact& c, const Eigen::Vector3d& d,
						  btFemNodeWeights weights = &btFemContactBody::m_invMass)
{
	const btFemContactBody& a = bodies[size_t(c.m_bodyA)];
	const btFemContactBody& b = bodies[size_t(c.m_bodyB)];
	double w = 0;
	for (int k = 0; k < c.m_countA; ++k) w += c.m_wA[size_t(k)] * c.m_wA[size_t(k)] * (a.*weights)[size_t(c.m_nodeA[size_t(k)])];
	if (b.isFem())
	{
		for (int k = 0; k < c.m_countB; ++k)
		{
			const double wk = c.m_wB[size_t(k)];
			// The same node on both sides (self-contact sharing a node) must not be counted twice as free.
			w += wk * wk * (b.*weights)[size_t(c.m_nodeB[size_t(k)])];
		}
	}
	else if (b.rigidInvMass() > 0)
	{
		const Eigen::Vector3d rxd = rigidArm(b, pointB(bodies, c)).cross(d);
		const btVector3 Irxd = b.m_rigid->getInvInertiaTensorWorld() * toBullet(rxd);
		w += b.rigidInvMass() + rxd.dot(toEigen(Irxd));
	}
	return w;
}

/// Adds impulse P to side A and -P to side B (velocities).
inline void applyImpulse(std::vector<btFemContactBody>& bodies, const btFemContact& c, const Eigen::Vector3d& P)
{
	btFemContactBody& a = bodies[size_t(c.m_bodyA)];
	btFemContactBody& b = bodies[size_t(c.m_bodyB)];
	for (int k = 0; k < c.m_countA; ++k)
	{
		const int n = c.m_nodeA[size_t(k)];
		a.m_v.segment<3>(3 * n) += (c.m_wA[size_t(k)] * a.m_invMass[size_t(n)]) * P;
	}
	if (b.isFem())
	{
		for (int k = 0; k < c.m_countB; ++k)
		{
			const int n = c.m_nodeB[size_t(k)];
			b.m_v.segment<3>(3 * n) -= (c.m_wB[size_t(k)] * b.m_invMass[size_t(n)]) * P;
		}
	}
	else if (b.rigidInvMass() > 0)
	{
		b.m_rigid->activate();
		b.m_rigid->applyImpulse(toBullet(-P), toBullet(rigidArm(b, pointB(bodies, c))));
	}
}

/// Moves side A by +lambda d and side B by -lambda d, each weighted by its inverse mass
/// (a position-level impulse: weighted separation, fixed nodes and static objects immovable).
inline void applyPositionImpulse(std::vector<btFemContactBody>& bodies, const btFemContact& c, const Eigen::Vector3d& d, double lambda)
{
	btFemContactBody& a = bodies[size_t(c.m_bodyA)];
	btFemContactBody& b = bodies[size_t(c.m_bodyB)];
	for (int k = 0; k < c.m_countA; ++k)
	{
		const int n = c.m_nodeA[size_t(k)];
		a.m_x.segment<3>(3 * n) += (lambda * c.m_wA[size_t(k)] * a.m_weight[size_t(n)]) * d;
	}
	if (b.isFem())
	{
		for (int k = 0; k < c.m_countB; ++k)
		{
			const int n = c.m_nodeB[size_t(k)];
			b.m_x.segment<3>(3 * n) -= (lambda * c.m_wB[size_t(k)] * b.m_weight[size_t(n)]) * d;
		}
	}
	else if (b.rigidInvMass() > 0)
	{
		// Translate and rotate the rigid body by the position impulse about its centre of mass.
		btTransform t = b.m_object->getWorldTransform();
		const Eigen::Vector3d arm = rigidArm(b, pointB(bodies, c));
		t.setOrigin(t.getOrigin() - toBullet(lambda * b.rigidInvMass() * d));
		const Eigen::Vector3d dTheta = -lambda * toEigen(b.m_rigid->getInvInertiaTensorWorld() * toBullet(arm.cross(d)));
		const double angle = dTheta.norm();
		if (angle > 1e-12)
		{
			const btQuaternion dq(toBullet(dTheta / angle), btScalar(angle));
			t.setRotation((dq * t.getRotation()).normalized());
		}
		b.m_rigid->setWorldTransform(t);
		b.m_rigid->setInterpolationWorldTransform(t);
		b.m_rigid->activate();
	}
}
}  // namespace btFemContactKinematics

#endif

#include "btFemContactImpact.h"
#include "btFemContactKinematics.h"

#include <Eigen/LU>
#include <algorithm>
#include <map>

using namespace btFemContactKinematics;

namespace
{
/// Best-fit rigid velocity field of a free FEM body: v(x) = V + w x (x - com).
struct RigidMode
{
	bool m_valid = false;
	double m_invMass = 0;
	Eigen::Vector3d m_com = Eigen::Vector3d::Zero(), m_V = Eigen::Vector3d::Zero(), m_w = Eigen::Vector3d::Zero();
	Eigen::Matrix3d m_invInertia = Eigen::Matrix3d::Zero();
};

RigidMode femRigidMode(const btFemContactBody& b)
{
	RigidMode mode;
	if (b.m_anchored || !(b.m_totalMass > 0)) return mode;
	const Eigen::Index n = b.m_x.size() / 3;
	const std::vector<double>& m = b.m_fem->getSharedSettings().m_nodeMass;
	Eigen::Vector3d P = Eigen::Vector3d::Zero();
	for (Eigen::Index i = 0; i < n; ++i)
	{
		mode.m_com += m[size_t(i)] * b.m_x.segment<3>(3 * i);
		P += m[size_t(i)] * b.m_v.segment<3>(3 * i);
	}
	mode.m_com /= b.m_totalMass;
	mode.m_V = P / b.m_totalMass;
	Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
	Eigen::Vector3d L = Eigen::Vector3d::Zero();
	for (Eigen::Index i = 0; i < n; ++i)
	{
		const Eigen::Vector3d r = b.m_x.segment<3>(3 * i) - mode.m_com;
		I += m[size_t(i)] * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
		L += m[size_t(i)] * r.cross(b.m_v.segment<3>(3 * i));
	}
	const double scale = I.trace();
	if (scale > 0 && std::abs(I.determinant()) > 1e-9 * scale * scale * scale) mode.m_invInertia = I.inverse();
	mode.m_w = mode.m_invInertia * L;
	mode.m_invMass = 1 / b.m_totalMass;
	mode.m_valid = true;
	return mode;
}

/// Rigid-mode velocity and inverse effective mass of one side at a world point along n.
struct Side
{
	Eigen::Vector3d m_velocity = Eigen::Vector3d::Zero();
	double m_invMass = 0;
};

Side sideAt(const btFemContactBody& b, const RigidMode& mode, const Eigen::Vector3d& point, const Eigen::Vector3d& n)
{
	Side s;
	if (b.isFem())
	{
		if (!mode.m_valid) return s;
		const Eigen::Vector3d r = point - mode.m_com;
		s.m_velocity = mode.m_V + mode.m_w.cross(r);
		const Eigen::Vector3d rn = r.cross(n);
		s.m_invMass = mode.m_invMass + rn.dot(mode.m_invInertia * rn);
		return s;
	}
	if (!b.m_rigid) return s;
	const Eigen::Vector3d r = point - toEigen(b.m_object->getWorldTransform().getOrigin());
	s.m_velocity = toEigen(b.m_rigid->getVelocityInLocalPoint(toBullet(r)));
	if (b.rigidInvMass() > 0)
	{
		const Eigen::Vector3d rn = r.cross(n);
		s.m_invMass = b.rigidInvMass() + rn.dot(toEigen(b.m_rigid->getInvInertiaTensorWorld() * toBullet(rn)));
	}
	return s;
}

/// Adds an impulse J at a world point to a body's rigid mode (FEM: deferred to commit()).
void applyRigidModeImpulse(btFemContactBody& b, RigidMode& mode, const Eigen::Vector3d& point, const Eigen::Vector3d& J)
{
	if (b.isFem())
	{
		if (!mode.m_valid) return;
		mode.m_V += mode.m_invMass * J;
		mode.m_w += mode.m_invInertia * (point - mode.m_com).cross(J);
		return;
	}
	if (b.rigidInvMass() > 0)
	{
		b.m_rigid->activate();
		b.m_rigid->applyImpulse(toBullet(J), toBullet(point - toEigen(b.m_object->getWorldTransform().getOrigin())));
	}
}

/// Rigid modes of the stage's FEM bodies, computed on first use; node velocities get the change
/// of their body's rigid mode once, in commit(), instead of after every impulse.
class RigidModes
{
public:
	explicit RigidModes(const std::vector<btFemContactBody>& bodies) : m_modes(bodies.size()), m_start(bodies.size()), m_have(bodies.size(), 0), m_bodies(bodies) {}
	RigidMode& operator[](int i)
	{
		if (!m_have[size_t(i)] && m_bodies[size_t(i)].isFem())
		{
			m_modes[size_t(i)] = femRigidMode(m_bodies[size_t(i)]);
			m_start[size_t(i)] = m_modes[size_t(i)];
		}
		m_have[size_t(i)] = 1;
		return m_modes[size_t(i)];
	}
	void commit(std::vector<btFemContactBody>& bodies)
	{
		for (size_t i = 0; i < bodies.size(); ++i)
		{
			if (!m_have[i] || !m_modes[i].m_valid) continue;
			const Eigen::Vector3d dV = m_modes[i].m_V - m_start[i].m_V, dW = m_modes[i].m_w - m_start[i].m_w;
			if (dV.isZero(0) && dW.isZero(0)) continue;
			btFemContactBody& b = bodies[i];
			const Eigen::Index n = b.m_x.size() / 3;
			for (Eigen::Index k = 0; k < n; ++k)
				if (b.m_invMass[size_t(k)] > 0) b.m_v.segment<3>(3 * k) += dV + dW.cross(b.m_x.segment<3>(3 * k) - m_modes[i].m_com);
			m_start[i] = m_modes[i];
		}
	}

private:
	std::vector<RigidMode> m_modes, m_start;
	std::vector<char> m_have;
	const std::vector<btFemContactBody>& m_bodies;
};
}  // namespace

int btFemRollbackDeepContacts(std::vector<btFemContactBody>& bodies, const std::vector<btFemContact>& contacts, double rollbackRatio)
{
	const double kMinRollback = 0.05;  // fraction of the substep a rollback must keep
	std::vector<double> rollTo(bodies.size(), 2.0);
	for (const btFemContact& c : contacts)
	{
		if (c.m_takeBackOnly || !c.m_crossing) continue;
		const btFemContactBody& a = bodies[size_t(c.m_bodyA)];
		const btFemContactBody& b = bodies[size_t(c.m_bodyB)];
		const double scale = b.isFem() ? std::min(a.m_meanEdge, b.m_meanEdge) : a.m_meanEdge;
		if (-gap(bodies, c) <= rollbackRatio * scale) continue;
		// Back off a little before the impact so the pair ends apart; the projection does the rest.
		const double t = std::max(0.0, 0.9 * c.m_toi - 0.02);
		// A pair that touched from the start of the substep (a body pushed into another) would
		// roll back to (nearly) where it started, solve the same motion again next substep and
		// never move: the livelock of a soft robot squeezing past a plate's rim. Rolling back is
		// for approach within the substep; a pair touching from the start is projected.
		if (t < kMinRollback) continue;
		rollTo[size_t(c.m_bodyA)] = std::min(rollTo[size_t(c.m_bodyA)], t);
		if (b.isFem()) rollTo[size_t(c.m_bodyB)] = std::min(rollTo[size_t(c.m_bodyB)], t);
	}
	int moved = 0;
	for (size_t i = 0; i < bodies.size(); ++i)
	{
		if (rollTo[i] > 1) continue;
		btFemContactBody& b = bodies[i];
		const Eigen::Index n = b.m_x.size() / 3;
		for (Eigen::Index k = 0; k < n; ++k)
			if (b.m_invMass[size_t(k)] > 0)
			{
				// The substep now ends at t: positions and velocities both at t. Keeping the end
				// velocities would let forces accumulate in nodes that never move (the same motion
				// then rolls back every substep and the body freezes with ever faster nodes).
				b.m_x.segment<3>(3 * k) = b.m_x0.segment<3>(3 * k) + rollTo[i] * (b.m_x.segment<3>(3 * k) - b.m_x0.segment<3>(3 * k));
				if (b.m_v0.size() == b.m_v.size()) b.m_v.segment<3>(3 * k) = b.m_v0.segment<3>(3 * k) + rollTo[i] * (b.m_v.segment<3>(3 * k) - b.m_v0.segment<3>(3 * k));
			}
		++moved;
	}
	return moved;
}

int btFemApplyImpacts(std::vector<btFemContactBody>& bodies, const std::vector<btFemContact>& contacts, const std::vector<btFemBodyPair>& pairs,
					  double velocityThreshold)
{
	// Mean normal and contact point of every body pair (self-contact has no body-level impact).
	struct Patch
	{
		Eigen::Vector3d m_normal = Eigen::Vector3d::Zero(), m_point = Eigen::Vector3d::Zero();
		int m_count = 0;
	};
	std::map<std::pair<int, int>, Patch> patches;
	for (const btFemContact& c : contacts)
	{
		if (c.m_takeBackOnly || c.m_bodyA == c.m_bodyB) continue;
		// Contacts are stored with either body as A; orient each patch by the lower index.
		const bool flip = c.m_bodyA > c.m_bodyB && bodies[size_t(c.m_bodyB)].isFem();
		Patch& p = patches[flip ? std::make_pair(c.m_bodyB, c.m_bodyA) : std::make_pair(c.m_bodyA, c.m_bodyB)];
		p.m_normal += flip ? -c.m_normal : c.m_normal;
		p.m_point += pointA(bodies, c);
		++p.m_count;
	}
	std::map<std::pair<int, int>, double> restitution;
	for (const btFemBodyPair& p : pairs) restitution[std::make_pair(std::min(p.m_a, p.m_b), std::max(p.m_a, p.m_b))] = p.m_restitution;
	RigidModes modes(bodies);
	int impacts = 0;
	for (const auto& entry : patches)
	{
		const Patch& patch = entry.second;
		const double len = patch.m_normal.norm();
		if (!(len > 1e-9 * patch.m_count)) continue;
		const Eigen::Vector3d n = patch.m_normal / len;
		const Eigen::Vector3d point = patch.m_point / patch.m_count;
		const int ia = entry.first.first, ib = entry.first.second;
		const Side sa = sideAt(bodies[size_t(ia)], modes[ia], point, n), sb = sideAt(bodies[size_t(ib)], modes[ib], point, n);
		const double vn = n.dot(sa.m_velocity - sb.m_velocity);
		const double w = sa.m_invMass + sb.m_invMass;
		if (vn >= -velocityThreshold || !(w > 0)) continue;
		auto r = restitution.find(std::make_pair(std::min(ia, ib), std::max(ia, ib)));
		const double e = r != restitution.end() ? r->second : 0.0;
		const Eigen::Vector3d J = (-(1 + e) * vn / w) * n;
		applyRigidModeImpulse(bodies[size_t(ia)], modes[ia], point, J);
		applyRigidModeImpulse(bodies[size_t(ib)], modes[ib], point, -J);
		++impacts;
	}
	modes.commit(bodies);
	return impacts;
}

int btFemSolveRigidModeContacts(std::vector<btFemContactBody>& bodies, std::vector<btFemContact>& contacts, int iterations)
{
	RigidModes modes(bodies);
	int it = 0;
	for (; it < iterations; ++it)
		for (btFemContact& c : contacts)
		{
			if (c.m_bodyA == c.m_bodyB) continue;
			btFemContactBody& a = bodies[size_t(c.m_bodyA)];
			btFemContactBody& b = bodies[size_t(c.m_bodyB)];
			RigidMode& ma = modes[c.m_bodyA];
			RigidMode& mb = modes[c.m_bodyB];
			if (!ma.m_valid && !(b.isFem() ? mb.m_valid : b.rigidInvMass() > 0)) continue;
			const Eigen::Vector3d pa = pointA(bodies, c), pb = pointB(bodies, c);
			// Normal: inelastic, accumulated impulse >= 0 (a take-back contact only withdraws).
			Side sa = sideAt(a, ma, pa, c.m_normal), sb = sideAt(b, mb, pb, c.m_normal);
			const double w = sa.m_invMass + sb.m_invMass;
			if (!(w > 0)) continue;
			const double vn = c.m_normal.dot(sa.m_velocity - sb.m_velocity);
			double target = std::max(0.0, c.m_lambdaN - vn / w);
			if (c.m_takeBackOnly) target = std::min(target, c.m_warmN);
			const double dn = target - c.m_lambdaN;
			c.m_lambdaN = target;
			if (dn != 0)
			{
				applyRigidModeImpulse(a, ma, pa, dn * c.m_normal);
				applyRigidModeImpulse(b, mb, pb, -dn * c.m_normal);
			}
			// Friction: Coulomb cone on the accumulated tangential impulse.
			sa = sideAt(a, ma, pa, c.m_normal);
			sb = sideAt(b, mb, pb, c.m_normal);
			const Eigen::Vector3d v = sa.m_velocity - sb.m_velocity;
			const Eigen::Vector3d vt = v - c.m_normal.dot(v) * c.m_normal;
			const double speed = vt.norm();
			Eigen::Vector3d lt = c.m_lambdaT;
			if (speed > 1e-12)
			{
				const Eigen::Vector3d t = vt / speed;
				const double wt = sideAt(a, ma, pa, t).m_invMass + sideAt(b, mb, pb, t).m_invMass;
				if (wt > 0) lt -= (speed / wt) * t;
			}
			lt -= c.m_normal.dot(lt) * c.m_normal;
			const double limit = c.m_friction * c.m_lambdaN, len = lt.norm();
			if (len > limit) lt *= limit / len;
			const Eigen::Vector3d dt = lt - c.m_lambdaT;
			c.m_lambdaT = lt;
			if (dt.squaredNorm() > 0)
			{
				applyRigidModeImpulse(a, ma, pa, dt);
				applyRigidModeImpulse(b, mb, pb, -dt);
			}
		}
	modes.commit(bodies);
	return it;
}

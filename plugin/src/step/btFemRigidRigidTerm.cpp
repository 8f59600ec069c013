#include "btFemRigidRigidTerm.h"
#include "btFemConvert.h"
#include "contact/btFemBarrier.h"
#include "contact/btFemContactPrimitive.h"
#include "contact/btFemRigidCorner.h"
#include "contact/btFemRigidDistance.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace
{
using Vector6 = Eigen::Matrix<double, 6, 1>;

/// IPC's smoothed Coulomb: f1 rises from 0 to 1 over [0, eps]; F0' = f1.
double f1(double s, double eps) { return s >= eps ? 1.0 : s / eps * (2 - s / eps); }
double f0(double s, double eps) { return s >= eps ? s - eps / 3 : s * s / eps - s * s * s / (3 * eps * eps); }

/// Velocity Jacobian of a point at `arm` from the centre of mass: v + w x arm.
Eigen::Matrix<double, 3, 6> pointJacobian(const Eigen::Vector3d& arm)
{
	Eigen::Matrix<double, 3, 6> J;
	J.leftCols<3>().setIdentity();
	J.rightCols<3>() << 0, arm.z(), -arm.y(), -arm.z(), 0, arm.x(), arm.y(), -arm.x(), 0;
	return J;
}

/// Effective mass of a rigid body at a point `arm` from its centre (the lower bound over directions).
double pointMass(const btFemStepRigid& r, const Eigen::Vector3d& arm)
{
	if (!(r.m_mass > 0)) return 0;
	const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(r.m_inertia, Eigen::EigenvaluesOnly).eigenvalues()(0);
	return smallest > 0 ? 1 / (1 / r.m_mass + arm.squaredNorm() / smallest) : r.m_mass;
}

/// The points of a body's shape that are terms against the other body: its corner points
/// (btFemRigidCornerPoints), and for a box each corner also moved 1 % of the smallest half
/// extent inwards along each face it bounds. Two boxes face to face with coinciding edges (a
/// stack of equal boxes, a box pushed square into another) have every corner exactly on the
/// other box's edges, where the distance is sideways: corners alone would let the faces slide
/// into each other. The inset points lie inside the other face and hold it.
std::vector<btFemRigidCornerPoint> contactPoints(const btCollisionShape* shape)
{
	std::vector<btFemRigidCornerPoint> points;
	if (shape->isCompound())
	{
		// Each child's points in the compound's frame.
		const btCompoundShape* compound = static_cast<const btCompoundShape*>(shape);
		for (int i = 0; i < compound->getNumChildShapes(); ++i)
		{
			const btTransform& T = compound->getChildTransform(i);
			for (btFemRigidCornerPoint p : contactPoints(compound->getChildShape(i)))
			{
				p.m_local = toEigen(T * toBullet(p.m_local));
				points.push_back(p);
			}
		}
		return points;
	}
	btFemRigidCornerPoints(shape, points);
	if (shape->getShapeType() != BOX_SHAPE_PROXYTYPE) return points;
	const btVector3 e = static_cast<const btBoxShape*>(shape)->getHalfExtentsWithMargin();
	const double inset = 0.01 * double(e[e.minAxis()]);
	const size_t numCorners = points.size();
	for (size_t k = 0; k < numCorners; ++k)
		for (int face = 0; face < 3; ++face)
		{
			btFemRigidCornerPoint p = points[k];
			for (int axis = 0; axis < 3; ++axis)
				if (axis != face) p.m_local[axis] -= std::copysign(inset, p.m_local[axis]);
			points.push_back(p);
		}
	return points;
}

btTransform poseAt(const btFemStepContext& ctx, int rigid, int unknown, const btFemRigidRigidTerm::Vectors* disp, double alpha)
{
	const btTransform& T = ctx.m_rigids[size_t(rigid)].m_object->getWorldTransform();
	if (!disp || alpha == 0 || unknown < 0 || size_t(unknown) >= disp->size() || (*disp)[size_t(unknown)].size() != 6) return T;
	return btFemDisplaceRigid(T, Vector6(alpha * (*disp)[size_t(unknown)]));
}

/// The rigid body's velocity (linear, angular) at the iterate: Bullet's, changed by u - c (as
/// the solve's finish() leaves it), plus alpha dir.
Vector6 rigidVelocity(const btFemStepContext& ctx, int rigid, const btFemRigidRigidTerm::Vectors* dir, double alpha)
{
	const btFemStepRigid& r = ctx.m_rigids[size_t(rigid)];
	Vector6 v;
	v << toEigen(r.m_rigid->getLinearVelocity()), toEigen(r.m_rigid->getAngularVelocity());
	if (r.m_unknown < 0) return v;
	v += r.m_u - r.m_target;
	if (dir && alpha != 0 && size_t(r.m_unknown) < dir->size() && (*dir)[size_t(r.m_unknown)].size() == 6) v += alpha * (*dir)[size_t(r.m_unknown)];
	return v;
}
}  // namespace

Eigen::Matrix<double, 1, 6> btFemRigidRigidTerm::rowA(const Corner& c)
{
	Eigen::Matrix<double, 1, 6> r;
	r << c.m_normal.transpose(), c.m_armA.cross(c.m_normal).transpose();
	return r;
}

Eigen::Matrix<double, 1, 6> btFemRigidRigidTerm::rowB(const Corner& c)
{
	Eigen::Matrix<double, 1, 6> r;
	r << -c.m_normal.transpose(), -c.m_armB.cross(c.m_normal).transpose();
	return r;
}

void btFemRigidRigidTerm::begin(const btFemStepContext& ctx, double h, double frictionVelocity, bool friction)
{
	m_corners.clear();
	m_epsilon = std::max(1e-12, frictionVelocity);
	for (size_t k = 0; k < ctx.m_rigidRigidPairs.size(); ++k)
	{
		const btFemRigidRigidPair& pair = ctx.m_rigidRigidPairs[k];
		for (int side = 0; side < 2; ++side)
		{
			const int body = side == 0 ? pair.m_a : pair.m_b, other = side == 0 ? pair.m_b : pair.m_a;
			const btFemStepRigid& rb = ctx.m_rigids[size_t(body)];
			const btFemStepRigid& ro = ctx.m_rigids[size_t(other)];
			std::vector<btFemRigidCornerPoint> points = contactPoints(rb.m_object->getCollisionShape());
			for (const btFemRigidCornerPoint& point : points)
			{
				Corner c;
				c.m_pair = int(k);
				c.m_body = body;
				c.m_other = other;
				c.m_unknown = rb.m_kinematic ? -1 : rb.m_unknown;
				c.m_otherUnknown = ro.m_kinematic ? -1 : ro.m_unknown;
				c.m_local = point.m_local;
				c.m_radius = point.m_radius;
				c.m_dhat = pair.m_dhat;
				m_corners.push_back(c);
			}
		}
	}
	// Offsets and stiffnesses at the start poses; friction lagged from there.
	evaluate(ctx);
	for (Corner& c : m_corners)
	{
		if (c.m_d <= 0.01 * c.m_dhat) c.m_offset = c.m_d - 0.01 * c.m_dhat;  // started inside or touching: may not go deeper
		c.m_d -= c.m_offset;
		const double mA = pointMass(ctx.m_rigids[size_t(c.m_body)], c.m_armA), mB = pointMass(ctx.m_rigids[size_t(c.m_other)], c.m_armB);
		const double inv = (mA > 0 ? 1 / mA : 0) + (mB > 0 ? 1 / mB : 0);
		c.m_kappa = inv > 0 ? ctx.m_settings->m_barrierStiffness / (inv * h * h) : 0;
		const double lambda = c.m_kappa * std::abs(btFemBarrier::first(c.m_d, c.m_dhat));
		const double mu = ctx.m_rigidRigidPairs[size_t(c.m_pair)].m_friction;
		if (friction && lambda > 0 && mu > 0)
		{
			c.m_frictionScale = h * mu * lambda;
			c.m_tangent = Eigen::Matrix3d::Identity() - c.m_normal * c.m_normal.transpose();
			c.m_frictionArmA = c.m_armA;
			c.m_frictionArmB = c.m_armB;
		}
	}
	m_corners.erase(std::remove_if(m_corners.begin(), m_corners.end(), [](const Corner& c) { return !(c.m_kappa > 0); }), m_corners.end());
}

void btFemRigidRigidTerm::evaluate(const btFemStepContext& ctx)
{
	for (Corner& c : m_corners)
	{
		const btTransform& TA = ctx.m_rigids[size_t(c.m_body)].m_object->getWorldTransform();
		const btCollisionObject* other = ctx.m_rigids[size_t(c.m_other)].m_object;
		const btTransform& TB = other->getWorldTransform();
		const Eigen::Vector3d x = toEigen(TA * toBullet(c.m_local));
		btFemRigidDistance d;
		if (!btFemRigidSignedDistance(other->getCollisionShape(), TB, x, d))
		{
			c.m_d = std::numeric_limits<double>::infinity();
			continue;
		}
		c.m_d = d.m_distance - c.m_radius - c.m_offset;
		c.m_normal = d.m_normal;
		c.m_armA = x - toEigen(TA.getOrigin());
		c.m_armB = d.m_closest - toEigen(TB.getOrigin());
	}
}

Eigen::Vector3d btFemRigidRigidTerm::slip(const btFemStepContext& ctx, const Corner& c, const Vectors* dir, double alpha) const
{
	const Eigen::Vector3d va = pointJacobian(c.m_frictionArmA) * rigidVelocity(ctx, c.m_body, dir, alpha);
	const Eigen::Vector3d vb = pointJacobian(c.m_frictionArmB) * rigidVelocity(ctx, c.m_other, dir, alpha);
	return c.m_tangent * (va - vb);
}

Eigen::Matrix3d btFemRigidRigidTerm::frictionHessian(const btFemStepContext& ctx, const Corner& c) const
{
	// IPC's friction Hessian in the relative velocity (as btFemContactNewton.cpp's frictionHessian).
	const Eigen::Vector3d vt = slip(ctx, c, nullptr, 0);
	const double s = vt.norm(), eps = m_epsilon;
	if (!(s > 0)) return c.m_frictionScale * 2 / eps * c.m_tangent;
	const Eigen::Vector3d u = vt / s;
	const double along = s >= eps ? 1 / s : (2 - s / eps) / eps;
	const double slipCurvature = s >= eps ? -1 / s : -s / (eps * eps);
	return c.m_frictionScale * (along * c.m_tangent + slipCurvature * u * u.transpose());
}

double btFemRigidRigidTerm::energy(const btFemStepContext& ctx, const Vectors& disp, const Vectors& dir, double alpha) const
{
	double sum = 0;
	for (const Corner& c : m_corners)
	{
		if (!std::isfinite(c.m_d)) continue;
		const btTransform TA = poseAt(ctx, c.m_body, c.m_unknown, &disp, alpha);
		const btTransform TB = poseAt(ctx, c.m_other, c.m_otherUnknown, &disp, alpha);
		btFemRigidDistance d;
		if (!btFemRigidSignedDistance(ctx.m_rigids[size_t(c.m_other)].m_object->getCollisionShape(), TB, toEigen(TA * toBullet(c.m_local)), d)) continue;
		const double gap = d.m_distance - c.m_radius - c.m_offset;
		if (!(gap > 0)) return std::numeric_limits<double>::infinity();
		sum += c.m_kappa * btFemBarrier::value(gap, c.m_dhat);
		if (c.m_frictionScale > 0) sum += c.m_frictionScale * f0(slip(ctx, c, &dir, alpha).norm(), m_epsilon);
	}
	return sum;
}

void btFemRigidRigidTerm::addGradient(const btFemStepContext& ctx, double h, Vectors& g) const
{
	for (const Corner& c : m_corners)
	{
		if (std::isfinite(c.m_d) && c.m_d < c.m_dhat)
		{
			const double scale = h * c.m_kappa * btFemBarrier::first(c.m_d, c.m_dhat);
			if (c.m_unknown >= 0) g[size_t(c.m_unknown)] += scale * rowA(c).transpose();
			if (c.m_otherUnknown >= 0) g[size_t(c.m_otherUnknown)] += scale * rowB(c).transpose();
		}
		if (!(c.m_frictionScale > 0)) continue;
		const Eigen::Vector3d vt = slip(ctx, c, nullptr, 0);
		const double s = vt.norm();
		if (!(s > 0)) continue;
		const Eigen::Vector3d force = c.m_frictionScale * f1(s, m_epsilon) / s * vt;
		if (c.m_unknown >= 0) g[size_t(c.m_unknown)] += pointJacobian(c.m_frictionArmA).transpose() * force;
		if (c.m_otherUnknown >= 0) g[size_t(c.m_otherUnknown)] -= pointJacobian(c.m_frictionArmB).transpose() * force;
	}
}

void btFemRigidRigidTerm::applyHessian(const btFemStepContext& ctx, double h, const Vectors& p, Vectors& out) const
{
	forEachBlock(ctx, h, [&](size_t a, size_t b, const Matrix6& H) { out[a] += H * p[b]; });
}

void btFemRigidRigidTerm::forEachBlock(const btFemStepContext& ctx, double h, const std::function<void(size_t, size_t, const Matrix6&)>& f) const
{
	for (const Corner& c : m_corners)
	{
		// Both sides' 6-vectors of the term: rows of the barrier, 3x6 Jacobians of the friction.
		const int entries[2] = {c.m_unknown, c.m_otherUnknown};
		if (std::isfinite(c.m_d) && c.m_d < c.m_dhat)
		{
			const double k = h * h * c.m_kappa * btFemBarrier::second(c.m_d, c.m_dhat);
			const Eigen::Matrix<double, 1, 6> rows[2] = {rowA(c), rowB(c)};
			for (int a = 0; a < 2; ++a)
				for (int b = 0; b < 2; ++b)
					if (entries[a] >= 0 && entries[b] >= 0) f(size_t(entries[a]), size_t(entries[b]), Matrix6(k * rows[a].transpose() * rows[b]));
		}
		if (!(c.m_frictionScale > 0)) continue;
		const Eigen::Matrix3d H = frictionHessian(ctx, c);
		const Eigen::Matrix<double, 3, 6> J[2] = {pointJacobian(c.m_frictionArmA), -pointJacobian(c.m_frictionArmB)};
		for (int a = 0; a < 2; ++a)
			for (int b = 0; b < 2; ++b)
				if (entries[a] >= 0 && entries[b] >= 0) f(size_t(entries[a]), size_t(entries[b]), Matrix6(J[a].transpose() * H * J[b]));
	}
}

double btFemRigidRigidTerm::stepBound(const Vectors& disp, double keep) const
{
	// The corner seen from the other body's frame moves by R_B^T (delta_A(x) - delta_B(x)) to
	// first order, delta the displacement of the point x on each body (translation plus
	// rotation x arm): two bodies moving together do not close the gap. The rest is second order
	// in the rotations, bounded by q below for alpha <= 1. The signed distance is 1-Lipschitz,
	// so d(alpha) >= d0 - alpha (|delta_A - delta_B| + q).
	double alpha = 1;
	auto part = [&](int unknown, Eigen::Vector3d& dt, Eigen::Vector3d& theta) {
		dt.setZero();
		theta.setZero();
		if (unknown < 0 || size_t(unknown) >= disp.size() || disp[size_t(unknown)].size() != 6) return;
		dt = disp[size_t(unknown)].head<3>();
		theta = disp[size_t(unknown)].tail<3>();
	};
	for (const Corner& c : m_corners)
	{
		if (!std::isfinite(c.m_d) || !(c.m_d > 0)) continue;
		Eigen::Vector3d tA, thA, tB, thB;
		part(c.m_unknown, tA, thA);
		part(c.m_otherUnknown, tB, thB);
		const Eigen::Vector3d armB = c.m_armB + (c.m_d + c.m_radius + std::abs(c.m_offset)) * c.m_normal;  // the corner from B's centre
		const Eigen::Vector3d relative = (tA + thA.cross(c.m_armA)) - (tB + thB.cross(armB));
		const double q = 0.5 * thA.squaredNorm() * c.m_armA.norm() + 0.5 * thB.squaredNorm() * armB.norm() + thB.norm() * (relative.norm() + thA.norm() * c.m_armA.norm());
		const double L = relative.norm() + q;
		if (L * alpha > (1 - keep) * c.m_d) alpha = (1 - keep) * c.m_d / L;
	}
	return alpha;
}

int btFemRigidRigidTerm::numActive() const
{
	int n = 0;
	for (const Corner& c : m_corners) n += std::isfinite(c.m_d) && c.m_d < c.m_dhat ? 1 : 0;
	return n;
}

#include "btFemContactPrimitive.h"
#include "btFemContactGeometry.h"
#include "btFemConvexDistance.h"
#include "btFemConvert.h"
#include "btFemRigidCorner.h"
#include "btFemRigidDistance.h"

#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

btTransform btFemDisplaceRigid(const btTransform& T, const Eigen::Matrix<double, 6, 1>& d)
{
	const Eigen::Vector3d theta = d.tail<3>();
	const double angle = theta.norm();
	const btQuaternion q = angle > 0 ? btQuaternion(toBullet(theta / angle), btScalar(angle)) : btQuaternion::getIdentity();
	return btTransform(q * T.getRotation(), T.getOrigin() + toBullet(Eigen::Vector3d(d.head<3>())));
}

Eigen::Vector3d btFemRotationVector(const btQuaternion& to, const btQuaternion& from)
{
	const Eigen::Quaterniond a(double(to.getW()), double(to.getX()), double(to.getY()), double(to.getZ()));
	const Eigen::Quaterniond b(double(from.getW()), double(from.getX()), double(from.getY()), double(from.getZ()));
	Eigen::Quaterniond d = a * b.conjugate();
	if (d.w() < 0) d.coeffs() = -d.coeffs();
	const double s = d.vec().norm();
	if (!(s > 0)) return Eigen::Vector3d::Zero();
	return d.vec() * (2 * std::atan2(s, d.w()) / s);
}

btTransform btFemRigidFrame(const btFemStepContext& ctx, const btFemIterateView& at, int rigid)
{
	const btFemStepRigid& r = ctx.m_rigids[size_t(rigid)];
	const btTransform& T = r.m_object->getWorldTransform();
	if (r.m_unknown < 0 || at.m_alpha == 0 || !at.m_displacement || size_t(r.m_unknown) >= at.m_displacement->size()) return T;
	const Eigen::VectorXd& d = (*at.m_displacement)[size_t(r.m_unknown)];
	if (d.size() != 6) return T;
	return btFemDisplaceRigid(T, Eigen::Matrix<double, 6, 1>(at.m_alpha * d));
}

namespace
{
bool hasVertex(btFemPrimitiveKind k)
{
	return k != btFemPrimitiveKind::CornerFace && k != btFemPrimitiveKind::EdgeEdge && k != btFemPrimitiveKind::RigidCorner && k != btFemPrimitiveKind::ShapeFace &&
		   k != btFemPrimitiveKind::RigidEdge;
}

/// The two edges of an EdgeEdge primitive at the view's positions: a0, a1, b0, b1.
std::array<Eigen::Vector3d, 4> edgePoints(const btFemContactPrimitive& p, const btFemIterateView& at)
{
	return {{at.node(p.m_bodyA, p.m_edgeA[0]), at.node(p.m_bodyA, p.m_edgeA[1]), at.node(p.m_bodyB, p.m_face[0]), at.node(p.m_bodyB, p.m_face[1])}};
}

/// Unsigned segment-segment distance and the closest points' parameters.
double edgeDistance(const std::array<Eigen::Vector3d, 4>& e, double& s, double& u, Eigen::Vector3d& delta)
{
	btFemClosestSegmentParams(e[0], e[1], e[2], e[3], s, u);
	delta = (e[0] + s * (e[1] - e[0])) - (e[2] + u * (e[3] - e[2]));
	return delta.norm();
}

/// Earliest alpha in [0, 1] at which the moving segments meet (a root of their coplanarity cubic
/// with the closest points of the segments coinciding), or 2.
double edgeEdgeCrossing(const std::array<Eigen::Vector3d, 4>& e, const std::array<Eigen::Vector3d, 4>& m)
{
	double coeff[4], roots[3];
	btFemTripleProductCubic(e[1] - e[0], m[1] - m[0], e[2] - e[0], m[2] - m[0], e[3] - e[0], m[3] - m[0], coeff);
	const int n = btFemCubicRootsInUnit(coeff[0], coeff[1], coeff[2], coeff[3], roots);
	const double scale = std::max((e[1] - e[0]).norm(), (e[3] - e[2]).norm());
	for (int i = 0; i < n; ++i)
	{
		std::array<Eigen::Vector3d, 4> at;
		for (int k = 0; k < 4; ++k) at[size_t(k)] = e[size_t(k)] + roots[i] * m[size_t(k)];
		double s, u;
		Eigen::Vector3d delta;
		if (edgeDistance(at, s, u, delta) <= 1e-6 * scale) return roots[i];
	}
	return 2;
}
bool hasFace(btFemPrimitiveKind k) { return k == btFemPrimitiveKind::VertexFace || k == btFemPrimitiveKind::CornerFace; }

bool movingRigid(const btFemStepContext& ctx, const btFemContactPrimitive& p) { return p.m_rigid >= 0 && ctx.m_rigids[size_t(p.m_rigid)].m_unknown >= 0; }

/// The point and the triangle of a point-triangle kind at the view's positions (a corner of a
/// moving rigid body at its pose there: m_static[1] holds it in the body's frame).
void pointTriangle(const btFemStepContext& ctx, const btFemContactPrimitive& p, const btFemIterateView& at, Eigen::Vector3d& point, std::array<Eigen::Vector3d, 3>& tri)
{
	if (hasVertex(p.m_kind))
		point = at.node(p.m_bodyA, p.m_nodeA);
	else
		point = movingRigid(ctx, p) ? toEigen(btFemRigidFrame(ctx, at, p.m_rigid) * toBullet(p.m_static[1])) : p.m_static[0];
	for (int j = 0; j < 3; ++j) tri[size_t(j)] = hasFace(p.m_kind) ? at.node(p.m_bodyB, p.m_face[size_t(j)]) : p.m_static[size_t(j)];
}

/// A signed CornerFace's distance: to the plane of the outward triangle, less the offset, with
/// the weights of the point's closest point on the triangle (where the terms act).
double signedCornerDistance(const Eigen::Vector3d& point, const std::array<Eigen::Vector3d, 3>& tri, double offset, std::array<double, 3>& w, Eigen::Vector3d& normal)
{
	w = btFemClosestTriangleWeights(point, tri[0], tri[1], tri[2]);
	const Eigen::Vector3d n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
	const double len = n.norm();
	if (!(len > 0)) return -1e300;
	normal = n / len;
	return normal.dot(point - tri[0]) - offset;
}

/// Unsigned point-triangle distance (and the closest point's weights).
double pointTriangleDistance(const Eigen::Vector3d& point, const std::array<Eigen::Vector3d, 3>& tri, std::array<double, 3>& w, Eigen::Vector3d& closest)
{
	w = btFemClosestTriangleWeights(point, tri[0], tri[1], tri[2]);
	closest = w[0] * tri[0] + w[1] * tri[1] + w[2] * tri[2];
	return (point - closest).norm();
}

double shapeDistance(const btFemStepContext& ctx, const btFemIterateView& at, const btFemContactPrimitive& p, const Eigen::Vector3d& point, btFemRigidDistance& out)
{
	const btCollisionObject* o = ctx.m_rigids[size_t(p.m_rigid)].m_object;
	if (!btFemRigidSignedDistance(o->getCollisionShape(), btFemRigidFrame(ctx, at, p.m_rigid), point, out)) return -1e300;
	return out.m_distance - p.m_offset;
}

/// Point velocity of a collision object (zero for static objects and plain collision objects).
Eigen::Vector3d objectVelocity(const btCollisionObject* o, const Eigen::Vector3d& point)
{
	const btRigidBody* rb = btRigidBody::upcast(o);
	if (!rb) return Eigen::Vector3d::Zero();
	const btVector3 rel = toBullet(point) - rb->getCenterOfMassPosition();
	return toEigen(rb->getVelocityInLocalPoint(rel));
}

Eigen::Vector3d rigidVelocity(const btFemStepContext& ctx, int rigid, const Eigen::Vector3d& point) { return objectVelocity(ctx.m_rigids[size_t(rigid)].m_object, point); }

/// A RigidCorner's distance at the view: the moving body at its pose there, the other object fixed.
bool rigidCornerDistance(const btFemStepContext& ctx, const btFemIterateView& at, const btFemContactPrimitive& p, btFemRigidDistance& out, Eigen::Vector3d& point)
{
	return btFemRigidCornerDistance(ctx.m_rigidPairs[size_t(p.m_rigidPair)], btFemRigidFrame(ctx, at, p.m_rigid), p.m_static[1], p.m_offset, out, point);
}

/// A RigidEdge's distance at the view (less its offset): the FEM edge against the box's edge at
/// the box's pose there; s, u the closest points' parameters, delta FEM point minus rigid point.
double rigidEdgeDistance(const btFemStepContext& ctx, const btFemIterateView& at, const btFemContactPrimitive& p, double& s, double& u, Eigen::Vector3d& delta,
						 Eigen::Vector3d& onRigid)
{
	const btTransform frame = btFemRigidFrame(ctx, at, p.m_rigid);
	const Eigen::Vector3d a0 = at.node(p.m_bodyA, p.m_edgeA[0]), a1 = at.node(p.m_bodyA, p.m_edgeA[1]);
	const Eigen::Vector3d r0 = toEigen(frame * toBullet(p.m_static[0])), r1 = toEigen(frame * toBullet(p.m_static[1]));
	btFemClosestSegmentParams(a0, a1, r0, r1, s, u);
	onRigid = r0 + u * (r1 - r0);
	delta = (a0 + s * (a1 - a0)) - onRigid;
	return delta.norm() - p.m_offset;
}

/// A ShapeFace's rigid surface and the FEM face at the view: the convex part of the rigid
/// object (the shape, or a compound's child) at its pose there against the face.
bool shapeFaceDistance(const btFemStepContext& ctx, const btFemIterateView& at, const btFemContactPrimitive& p, btFemShapeTriangleDistance& out)
{
	const btTransform frame = btFemRigidFrame(ctx, at, p.m_rigid);
	const std::array<Eigen::Vector3d, 3> face{{at.node(p.m_bodyB, p.m_face[0]), at.node(p.m_bodyB, p.m_face[1]), at.node(p.m_bodyB, p.m_face[2])}};
	const btCollisionShape* shape = ctx.m_rigids[size_t(p.m_rigid)].m_object->getCollisionShape();
	bool found;
	if (p.m_child >= 0)
	{
		const btCompoundShape* compound = static_cast<const btCompoundShape*>(shape);
		found = btFemShapeTriangle(compound->getChildShape(p.m_child), frame * compound->getChildTransform(p.m_child), face, out);
	}
	else
		found = btFemShapeTriangle(shape, frame, face, out);
	if (!found) return false;
	out.m_distance -= p.m_offset;
	return true;
}
}  // namespace

namespace
{
/// The rigid side's part of the relative position when the rigid body moves with the solve.
void setRigidSide(const btFemStepContext& ctx, const btFemIterateView& at, double coeff, btFemContactPrimitive& p)
{
	p.m_rigidTerm = btFemRigidTerm();
	if (!movingRigid(ctx, p)) return;
	p.m_rigidTerm.m_unknown = ctx.m_rigids[size_t(p.m_rigid)].m_unknown;
	p.m_rigidTerm.m_coeff = coeff;
	p.m_rigidTerm.m_arm = p.m_rigidPoint - toEigen(btFemRigidFrame(ctx, at, p.m_rigid).getOrigin());
}
}  // namespace

bool btFemEvaluatePrimitive(const btFemStepContext& ctx, const btFemIterateView& at, btFemContactPrimitive& p)
{
	p.m_rigidTerm = btFemRigidTerm();
	p.m_numTerms = 0;
	if (p.m_kind == btFemPrimitiveKind::EdgeEdge)
	{
		double s, u;
		Eigen::Vector3d delta;
		p.m_d = edgeDistance(edgePoints(p, at), s, u, delta);
		if (!(p.m_d > 0)) return true;
		p.m_normal = delta / p.m_d;
		const double w[4] = {1 - s, s, -(1 - u), -u};
		const int nodes[4] = {p.m_edgeA[0], p.m_edgeA[1], p.m_face[0], p.m_face[1]};
		for (int k = 0; k < 4; ++k)
			if (w[k] != 0) p.m_terms[size_t(p.m_numTerms++)] = {k < 2 ? p.m_bodyA : p.m_bodyB, nodes[k], w[k]};
		return true;
	}
	if (p.m_kind == btFemPrimitiveKind::RigidCorner)
	{
		// The corner is "the vertex": n points from the other object to it, the rigid term +1.
		btFemRigidDistance rd;
		Eigen::Vector3d corner;
		if (!rigidCornerDistance(ctx, at, p, rd, corner)) return false;
		p.m_d = rd.m_distance;
		p.m_normal = rd.m_normal;
		p.m_rigidPoint = corner - p.m_radius * rd.m_normal;  // where a round corner touches (the arm of its friction)
		setRigidSide(ctx, at, 1.0, p);
		return true;
	}
	if (p.m_kind == btFemPrimitiveKind::RigidEdge)
	{
		// The FEM edge is "the vertex": n points from the box's edge to it, the rigid term -1.
		double s, u;
		Eigen::Vector3d delta, onRigid;
		p.m_d = rigidEdgeDistance(ctx, at, p, s, u, delta, onRigid);
		if (!(p.m_d > 0)) return true;
		p.m_normal = delta / p.m_d;
		p.m_rigidPoint = onRigid;
		if (1 - s != 0) p.m_terms[size_t(p.m_numTerms++)] = {p.m_bodyA, p.m_edgeA[0], 1 - s};
		if (s != 0) p.m_terms[size_t(p.m_numTerms++)] = {p.m_bodyA, p.m_edgeA[1], s};
		setRigidSide(ctx, at, -1.0, p);
		return true;
	}
	if (p.m_kind == btFemPrimitiveKind::ShapeFace)
	{
		// The rigid surface is "the vertex": n points from the FEM face to it, the rigid term +1.
		btFemShapeTriangleDistance sd;
		if (!shapeFaceDistance(ctx, at, p, sd))
		{
			p.m_d = 0;  // touching cores: the caller treats d <= 0 as a violation
			return true;
		}
		p.m_d = sd.m_distance;
		p.m_normal = sd.m_normal;
		p.m_rigidPoint = sd.m_onShape;
		for (int j = 0; j < 3; ++j)
			if (sd.m_weights[size_t(j)] != 0) p.m_terms[size_t(p.m_numTerms++)] = {p.m_bodyB, p.m_face[size_t(j)], -sd.m_weights[size_t(j)]};
		setRigidSide(ctx, at, 1.0, p);
		return true;
	}
	if (p.m_kind == btFemPrimitiveKind::VertexShape)
	{
		btFemRigidDistance rd;
		const Eigen::Vector3d x = at.node(p.m_bodyA, p.m_nodeA);
		p.m_d = shapeDistance(ctx, at, p, x, rd);
		if (p.m_d <= -1e299) return false;
		p.m_normal = rd.m_normal;
		p.m_rigidPoint = rd.m_closest;
		p.m_terms[0] = {p.m_bodyA, p.m_nodeA, 1.0};
		p.m_numTerms = 1;
		setRigidSide(ctx, at, -1.0, p);
		return true;
	}
	Eigen::Vector3d point, closest;
	std::array<Eigen::Vector3d, 3> tri;
	std::array<double, 3> w;
	pointTriangle(ctx, p, at, point, tri);
	if (p.m_signed)
	{
		p.m_d = signedCornerDistance(point, tri, p.m_offset, w, p.m_normal);
		if (p.m_d <= -1e299) return false;
		p.m_rigidPoint = point;
		for (int j = 0; j < 3; ++j)
			if (w[size_t(j)] != 0) p.m_terms[size_t(p.m_numTerms++)] = {p.m_bodyB, p.m_face[size_t(j)], -w[size_t(j)]};
		setRigidSide(ctx, at, 1.0, p);
		return true;
	}
	p.m_d = pointTriangleDistance(point, tri, w, closest);
	if (!(p.m_d > 0))
	{
		p.m_normal = Eigen::Vector3d::UnitZ();
		return true;  // touching: the barrier is infinite there, the caller treats d <= 0 as a violation
	}
	p.m_normal = (point - closest) / p.m_d;
	p.m_rigidPoint = p.m_kind == btFemPrimitiveKind::CornerFace ? point : closest;
	if (hasVertex(p.m_kind)) p.m_terms[size_t(p.m_numTerms++)] = {p.m_bodyA, p.m_nodeA, 1.0};
	if (hasFace(p.m_kind))
		for (int j = 0; j < 3; ++j)
			if (w[size_t(j)] != 0) p.m_terms[size_t(p.m_numTerms++)] = {p.m_bodyB, p.m_face[size_t(j)], -w[size_t(j)]};
	if (p.m_kind == btFemPrimitiveKind::CornerFace) setRigidSide(ctx, at, 1.0, p);
	return true;
}

namespace
{
/// Earliest alpha in [0, 1] at which the moving point lies in the moving triangle's plane inside
/// the triangle (widened by a small barycentric tolerance), or 2 when it never does: the roots of
/// the coplanarity cubic (p - a) . ((b - a) x (c - a)) = 0.
double pointTriangleCrossing(const Eigen::Vector3d& p, const Eigen::Vector3d& dp, const std::array<Eigen::Vector3d, 3>& t,
							 const std::array<Eigen::Vector3d, 4>& m)
{
	double coeff[4], roots[3];
	btFemTripleProductCubic(p - t[0], dp - m[1], t[1] - t[0], m[2] - m[1], t[2] - t[0], m[3] - m[1], coeff);
	const int n = btFemCubicRootsInUnit(coeff[0], coeff[1], coeff[2], coeff[3], roots);
	const double tolerance = 1e-4;
	for (int i = 0; i < n; ++i)
	{
		const double r = roots[i];
		std::array<double, 3> w;
		if (!btFemPlaneBarycentrics(p + r * dp, t[0] + r * m[1], t[1] + r * m[2], t[2] + r * m[3], w)) return r;  // degenerate: assume a hit
		if (w[0] >= -tolerance && w[1] >= -tolerance && w[2] >= -tolerance) return r;
	}
	return 2;
}
}  // namespace

namespace
{
/// The moving body's corner against the fixed convex shape: the tangent line of the convex
/// signed distance, less a bound on how far the rotation bends the corner's path off it.
double rigidCornerStepBound(const btFemStepContext& ctx, const btFemIterateView& from, const btFemContactPrimitive& p, double keep)
{
	const btFemStepRigid& r = ctx.m_rigids[size_t(p.m_rigid)];
	if (r.m_unknown < 0 || size_t(r.m_unknown) >= from.m_displacement->size()) return 1.0;
	const Eigen::VectorXd& d = (*from.m_displacement)[size_t(r.m_unknown)];
	if (d.size() != 6) return 1.0;
	btFemRigidDistance rd;
	Eigen::Vector3d corner;
	if (!rigidCornerDistance(ctx, from, p, rd, corner)) return 1.0;
	// The view's pose: the rigid body's current one moved by from.m_alpha of its displacement.
	const Eigen::Vector3d com = toEigen(btFemRigidFrame(ctx, from, p.m_rigid).getOrigin());
	return btFemRigidCornerStepBound(rd.m_distance, rd.m_normal, d.head<3>(), d.tail<3>(), corner - com, keep);
}
}  // namespace

namespace
{
/// How the rigid side of a primitive moves over the view's displacement: zero unless it is an
/// unknown of the solve; `reach` bounds its points' distance from its centre of mass.
struct RigidSideMotion
{
	Eigen::Vector3d m_translation = Eigen::Vector3d::Zero();
	double m_turn = 0;   ///< rotation angle (rad)
	double m_reach = 0;  ///< m
};

RigidSideMotion rigidSideMotion(const btFemStepContext& ctx, const std::vector<Eigen::VectorXd>& disp, const btFemContactPrimitive& p, double reach)
{
	RigidSideMotion out;
	const btFemStepRigid& r = ctx.m_rigids[size_t(p.m_rigid)];
	if (r.m_unknown < 0 || size_t(r.m_unknown) >= disp.size() || disp[size_t(r.m_unknown)].size() != 6) return out;
	out.m_translation = disp[size_t(r.m_unknown)].head<3>();
	out.m_turn = disp[size_t(r.m_unknown)].tail<3>().norm();
	out.m_reach = reach;
	return out;
}

/// Motion of the FEM nodes `nodes` of `body` over the view's displacement.
template <size_t N>
std::array<Eigen::Vector3d, N> nodeMotions(const std::vector<Eigen::VectorXd>& disp, int body, const std::array<int, N>& nodes)
{
	std::array<Eigen::Vector3d, N> m;
	const Eigen::VectorXd& d = disp[size_t(body)];
	for (size_t j = 0; j < N; ++j) m[j] = d.size() ? Eigen::Vector3d(d.segment<3>(3 * nodes[j])) : Eigen::Vector3d::Zero();
	return m;
}

/// Conservative advancement of a rigid feature against an FEM feature, with two lower bounds of
/// the distance along the motion, each valid from the point t it is taken at:
///  - the separating plane: at t the two convex features lie on either side of the plane
///    through their closest points (normal n); the gap along n falls at most at `approach(n)`,
///    the FEM side's largest motion towards the rigid side plus the rigid side's towards it (a
///    face sliding along a rigid surface is not slowed at all);
///  - `lipschitz`: how far any two of their points may move relative to each other.
/// Each advance takes the larger of the two; it stops at the first t where neither lets the
/// distance stay above keep times its value at the start. distanceAt(t, n) gives the distance
/// and the separating normal at t.
template <class DistanceAt, class Approach>
double separatingPlaneAdvance(double keep, double lipschitz, DistanceAt&& distanceAt, Approach&& approach)
{
	if (!(lipschitz > 0)) return 1.0;
	Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
	const double d0 = distanceAt(0.0, n);
	if (!(d0 > 0)) return 0.0;
	const double target = keep * d0;
	double t = 0, dist = d0;
	for (int iteration = 0; iteration < 100; ++iteration)
	{
		if (iteration > 0) dist = distanceAt(t, n);
		if (!(dist > target)) break;  // cannot happen with true bounds; round-off guard
		if (iteration > 0 && dist - target < 0.05 * (d0 - target)) break;
		const double rate = std::min(lipschitz, approach(n));
		if (!(rate > 0)) return 1.0;
		const double step = 0.9 * (dist - target) / rate;
		if (t + step >= 1) return 1.0;
		t += step;
	}
	return t;
}

/// A rigid surface against an FEM face (n from the face to the shape): the face's corners
/// approach by max_j n.m_j, the rigid core's points by |dtheta| r - n.dt; the Lipschitz bound
/// takes the face's motions less a common translation c and the rigid side's |dt - c| + |dtheta| r.
double shapeFaceStepBound(const btFemStepContext& ctx, const btFemIterateView& from, const btFemContactPrimitive& p, double keep)
{
	const std::array<Eigen::Vector3d, 3> m = nodeMotions(*from.m_displacement, p.m_bodyB, p.m_face);
	btVector3 centre;
	btScalar radius;
	ctx.m_rigids[size_t(p.m_rigid)].m_object->getCollisionShape()->getBoundingSphere(centre, radius);
	const RigidSideMotion rigid = rigidSideMotion(ctx, *from.m_displacement, p, double(radius) + double(centre.length()));
	auto lipschitzAbout = [&](const Eigen::Vector3d& c) {
		double face = 0;
		for (const Eigen::Vector3d& mj : m) face = std::max(face, (mj - c).norm());
		return face + (rigid.m_translation - c).norm() + rigid.m_turn * rigid.m_reach;
	};
	const double lipschitz = std::min(lipschitzAbout(Eigen::Vector3d::Zero()), lipschitzAbout((m[0] + m[1] + m[2]) / 3));
	btFemIterateView at = from;
	auto distanceAt = [&](double alpha, Eigen::Vector3d& normal) {
		at.m_alpha = from.m_alpha + alpha;
		btFemShapeTriangleDistance sd;
		if (!shapeFaceDistance(ctx, at, p, sd)) return 0.0;
		normal = sd.m_normal;
		return sd.m_distance;
	};
	auto approach = [&](const Eigen::Vector3d& n) {
		return std::max({n.dot(m[0]), n.dot(m[1]), n.dot(m[2])}) + rigid.m_turn * rigid.m_reach - n.dot(rigid.m_translation);
	};
	return separatingPlaneAdvance(keep, lipschitz, distanceAt, approach);
}

/// An FEM edge against a box's edge (n from the box's edge to the FEM edge): the FEM nodes
/// approach by max_j -n.m_j, the box's edge by n.dt + |dtheta| r.
double rigidEdgeStepBound(const btFemStepContext& ctx, const btFemIterateView& from, const btFemContactPrimitive& p, double keep)
{
	const std::array<Eigen::Vector3d, 2> m = nodeMotions(*from.m_displacement, p.m_bodyA, p.m_edgeA);
	const RigidSideMotion rigid = rigidSideMotion(ctx, *from.m_displacement, p, std::max(p.m_static[0].norm(), p.m_static[1].norm()));
	const double lipschitz = std::max(m[0].norm(), m[1].norm()) + rigid.m_translation.norm() + rigid.m_turn * rigid.m_reach;
	btFemIterateView at = from;
	auto distanceAt = [&](double alpha, Eigen::Vector3d& normal) {
		at.m_alpha = from.m_alpha + alpha;
		double s, u;
		Eigen::Vector3d delta, onRigid;
		const double dist = rigidEdgeDistance(ctx, at, p, s, u, delta, onRigid);
		if (delta.norm() > 0) normal = delta.normalized();
		return dist;
	};
	auto approach = [&](const Eigen::Vector3d& n) { return std::max(-n.dot(m[0]), -n.dot(m[1])) + n.dot(rigid.m_translation) + rigid.m_turn * rigid.m_reach; };
	return separatingPlaneAdvance(keep, lipschitz, distanceAt, approach);
}
}  // namespace

double btFemPrimitiveStepBound(const btFemStepContext& ctx, const btFemIterateView& from, const btFemContactPrimitive& p, double keep)
{
	const std::vector<Eigen::VectorXd>& disp = *from.m_displacement;
	auto motion = [&](int body, int node) -> Eigen::Vector3d {
		const Eigen::VectorXd& d = disp[size_t(body)];
		return d.size() ? Eigen::Vector3d(d.segment<3>(3 * node)) : Eigen::Vector3d::Zero();
	};
	if (p.m_kind == btFemPrimitiveKind::RigidCorner) return rigidCornerStepBound(ctx, from, p, keep);
	if (p.m_kind == btFemPrimitiveKind::ShapeFace) return shapeFaceStepBound(ctx, from, p, keep);
	if (p.m_kind == btFemPrimitiveKind::RigidEdge) return rigidEdgeStepBound(ctx, from, p, keep);
	btFemIterateView at = from;
	auto distanceAt = [&](double alpha) {
		at.m_alpha = from.m_alpha + alpha;
		if (p.m_kind == btFemPrimitiveKind::VertexShape)
		{
			btFemRigidDistance rd;
			return shapeDistance(ctx, at, p, at.node(p.m_bodyA, p.m_nodeA), rd);
		}
		if (p.m_kind == btFemPrimitiveKind::EdgeEdge)
		{
			double s, u;
			Eigen::Vector3d delta;
			return edgeDistance(edgePoints(p, at), s, u, delta);
		}
		Eigen::Vector3d point, closest;
		std::array<Eigen::Vector3d, 3> tri;
		std::array<double, 3> w;
		pointTriangle(ctx, p, at, point, tri);
		if (p.m_signed)
		{
			Eigen::Vector3d n;
			return signedCornerDistance(point, tri, p.m_offset, w, n);
		}
		return pointTriangleDistance(point, tri, w, closest);
	};
	// A moving rigid side: its points move by at most |translation| + |rotation| r, r their
	// distance from its centre of mass (bounded by the contact's reach over the step).
	double rigidMotion = 0;
	const bool moving = movingRigid(ctx, p);
	if (moving)
	{
		const btFemStepRigid& r = ctx.m_rigids[size_t(p.m_rigid)];
		const Eigen::VectorXd& d = disp[size_t(r.m_unknown)];
		if (d.size() == 6)
		{
			const Eigen::Vector3d com = toEigen(r.m_object->getWorldTransform().getOrigin());
			const Eigen::Vector3d x = p.m_kind == btFemPrimitiveKind::CornerFace ? toEigen(r.m_object->getWorldTransform() * toBullet(p.m_static[1]))
																				 : at.node(p.m_bodyA, p.m_nodeA);
			const double reach = (x - com).norm() + distanceAt(0) + (p.m_kind == btFemPrimitiveKind::CornerFace ? 0.0 : motion(p.m_bodyA, p.m_nodeA).norm());
			rigidMotion = d.head<3>().norm() + d.tail<3>().norm() * reach;
			at.m_alpha = from.m_alpha;
		}
	}
	double lipschitz = 0;
	std::array<Eigen::Vector3d, 4> m;
	if (p.m_kind == btFemPrimitiveKind::VertexShape)
	{
		const Eigen::Vector3d dp = motion(p.m_bodyA, p.m_nodeA);
		const btCollisionShape* shape = ctx.m_rigids[size_t(p.m_rigid)].m_object->getCollisionShape();
		if (!shape->isCompound() && !moving)
		{
			// The signed distance to a convex set is a convex function: along the motion it stays
			// above its tangent line d0 + alpha (n . dp). Exact for a plane, and no slower for a
			// node sliding along a face than for one at rest.
			btFemRigidDistance rd;
			const double d0 = shapeDistance(ctx, at, p, at.node(p.m_bodyA, p.m_nodeA), rd);
			if (!(d0 > 0)) return 0.0;
			const double slope = rd.m_normal.dot(dp);
			return slope >= 0 ? 1.0 : std::min(1.0, (1 - keep) * d0 / -slope);
		}
		lipschitz = dp.norm();
	}
	else if (p.m_kind == btFemPrimitiveKind::EdgeEdge)
	{
		m = {{motion(p.m_bodyA, p.m_edgeA[0]), motion(p.m_bodyA, p.m_edgeA[1]), motion(p.m_bodyB, p.m_face[0]), motion(p.m_bodyB, p.m_face[1])}};
		const Eigen::Vector3d mean = 0.25 * (m[0] + m[1] + m[2] + m[3]);
		lipschitz = std::max((m[0] - mean).norm(), (m[1] - mean).norm()) + std::max((m[2] - mean).norm(), (m[3] - mean).norm());
	}
	else
	{
		m[0] = hasVertex(p.m_kind) ? motion(p.m_bodyA, p.m_nodeA) : Eigen::Vector3d::Zero();
		for (int j = 0; j < 3; ++j) m[size_t(j + 1)] = hasFace(p.m_kind) ? motion(p.m_bodyB, p.m_face[size_t(j)]) : Eigen::Vector3d::Zero();
		const Eigen::Vector3d mean = 0.25 * (m[0] + m[1] + m[2] + m[3]);
		double face = 0;
		for (int j = 1; j < 4; ++j) face = std::max(face, (m[size_t(j)] - mean).norm());
		lipschitz = (m[0] - mean).norm() + face;
	}
	lipschitz += rigidMotion;
	if (!(lipschitz > 0)) return 1.0;
	// Additive CCD (Li, Kaufman, Jiang 2021): the distance is 1-Lipschitz in each point's motion,
	// so along the step it falls at most by alpha L, L the sum of the largest motions of the two
	// sides (after removing their mean, which does not change a point-triangle distance).
	// Advancing by 0.9 of (d - target) / L never goes below the target; repeating it approaches
	// the first time the distance reaches keep * d0.
	const double d0 = distanceAt(0);
	if (!(d0 > 0)) return 0.0;
	const double target = keep * d0;
	double t = 0;
	bool capped = true;
	for (int iteration = 0; iteration < 200; ++iteration)
	{
		const double d = iteration == 0 ? d0 : distanceAt(t);
		if (!(d > target)) break;  // cannot happen with a true Lipschitz bound; round-off guard
		if (iteration > 0 && d - target < 0.05 * (d0 - target)) break;
		const double dt = 0.9 * (d - target) / lipschitz;
		if (t + dt >= 1)
		{
			capped = false;
			break;
		}
		t += dt;
	}
	if (!capped) return 1.0;
	// (The crossing time below assumes straight paths; a rotating corner's is not.)
	if (p.m_kind == btFemPrimitiveKind::VertexShape || moving || p.m_signed) return t;
	// The Lipschitz bound is blind to direction: a vertex sliding along a face at a tiny distance
	// would advance by that distance per step. The exact crossing time of the coplanarity cubic
	// allows 0.8 of it (IPC's scaling), checked against the separation the step must keep.
	at.m_alpha = from.m_alpha;
	double crossing;
	if (p.m_kind == btFemPrimitiveKind::EdgeEdge)
		crossing = edgeEdgeCrossing(edgePoints(p, at), m);
	else
	{
		Eigen::Vector3d point;
		std::array<Eigen::Vector3d, 3> tri;
		pointTriangle(ctx, p, at, point, tri);
		crossing = pointTriangleCrossing(point, m[0], tri, m);
	}
	double alpha = crossing > 1 ? 1.0 : 0.8 * crossing;
	for (int halving = 0; halving < 40 && alpha > t; ++halving, alpha *= 0.5)
		if (distanceAt(alpha) > target) return alpha;
	return t;
}

Eigen::Vector3d btFemPrimitiveRelativeVelocity(const btFemStepContext& ctx, const btFemContactPrimitive& p)
{
	Eigen::Vector3d v = Eigen::Vector3d::Zero();
	for (int k = 0; k < p.m_numTerms; ++k)
	{
		const btFemContactTerm& t = p.m_terms[size_t(k)];
		const btFemStepBody& b = ctx.m_bodies[size_t(t.m_body)];
		v += t.m_coeff * (b.m_v0.segment<3>(3 * t.m_node) + b.m_deltaV.segment<3>(3 * t.m_node));
	}
	if (p.m_kind == btFemPrimitiveKind::RigidCorner)
		return rigidVelocity(ctx, p.m_rigid, p.m_rigidPoint) - objectVelocity(ctx.m_rigidPairs[size_t(p.m_rigidPair)].m_other, p.m_rigidPoint);
	if (p.m_rigid >= 0)
	{
		// The rigid side moves with its own velocity: subtracted on the vertex side, added for a corner.
		const Eigen::Vector3d vr = rigidVelocity(ctx, p.m_rigid, p.m_rigidPoint);
		v += btFemRigidIsPointSide(p.m_kind) ? vr : Eigen::Vector3d(-vr);
	}
	return v;
}

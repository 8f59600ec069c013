#include "btFemContactCandidates.h"
#include "btFemConvert.h"
#include "contact/btFemRigidCorner.h"
#include "contact/btFemConvexDistance.h"
#include "contact/btFemRigidDistance.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include "contact/btFemContactGeometry.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <tuple>

namespace
{
/// Step mass of a node for the barrier's stiffness; 0 stands for immovable (fixed).
double nodeMass(const btFemStepBody& b, int node) { return b.m_stepMass[size_t(node)]; }

/// kappa = c m / h^2 with m the pair's effective step mass: the barrier is as stiff, relative
/// to the inertia and stiffness it acts against, on every body, so the Newton system stays
/// conditioned alike for a 2 kPa robot and a 1 GPa plate.
double barrierStiffness(const btFemStepContext& ctx, double massA, double massB)
{
	double inv = 0;
	if (massA > 0) inv += 1 / massA;
	if (massB > 0) inv += 1 / massB;
	if (!(inv > 0)) return 0;
	return ctx.m_settings->m_barrierStiffness / (inv * ctx.m_h * ctx.m_h);
}

double faceMass(const btFemStepBody& b, const std::array<int, 3>& face)
{
	double sum = 0;
	for (int n : face)
	{
		const double m = nodeMass(b, n);
		if (!(m > 0)) return 0;  // a face with a fixed node: treat as immovable
		sum += m;
	}
	return sum / 3;
}

/// Bounds of a node over the motion searched.
Eigen::Vector3d nodeLo(const btFemStepBody& b, const btFemCandidateBounds& bounds, size_t body, int node)
{
	return bounds.m_lo[body].size() ? Eigen::Vector3d(bounds.m_lo[body].segment<3>(3 * node)) : Eigen::Vector3d(b.m_x.segment<3>(3 * node));
}
Eigen::Vector3d nodeHi(const btFemStepBody& b, const btFemCandidateBounds& bounds, size_t body, int node)
{
	return bounds.m_hi[body].size() ? Eigen::Vector3d(bounds.m_hi[body].segment<3>(3 * node)) : Eigen::Vector3d(b.m_x.segment<3>(3 * node));
}

void femPair(btFemStepContext& ctx, int pairIndex, int a, int b, std::vector<btFemContactPrimitive>& out)
{
	const btFemStepPair& pair = ctx.m_pairs[size_t(pairIndex)];
	btFemStepBody& A = ctx.m_bodies[size_t(a)];
	btFemStepBody& B = ctx.m_bodies[size_t(b)];
	std::vector<std::pair<int, int>> leaves;
	A.m_surface->getNodeTree().query(B.m_surface->getTriangleTree(), leaves);
	for (const auto& [nodeLeaf, triangle] : leaves)
	{
		btFemContactPrimitive p;
		p.m_kind = btFemPrimitiveKind::VertexFace;
		p.m_pair = pairIndex;
		p.m_bodyA = a;
		p.m_nodeA = A.m_surface->getNodes()[size_t(nodeLeaf)];
		p.m_bodyB = b;
		const btFemTetMesh::Triangle& t = B.m_surface->getTriangles()[size_t(triangle)];
		p.m_face = {{t[0], t[1], t[2]}};
		p.m_dhat = pair.m_dhat;
		p.m_friction = pair.m_friction;
		p.m_kappa = barrierStiffness(ctx, nodeMass(A, p.m_nodeA), faceMass(B, p.m_face));
		if (p.m_kappa > 0) out.push_back(p);
	}
}

double edgeMass(const btFemStepBody& b, const std::array<int, 2>& edge)
{
	const double m0 = nodeMass(b, edge[0]), m1 = nodeMass(b, edge[1]);
	return m0 > 0 && m1 > 0 ? 0.5 * (m0 + m1) : 0.0;
}

void edgePairs(btFemStepContext& ctx, int pairIndex, std::vector<btFemContactPrimitive>& out)
{
	const btFemStepPair& pair = ctx.m_pairs[size_t(pairIndex)];
	btFemStepBody& A = ctx.m_bodies[size_t(pair.m_a)];
	btFemStepBody& B = ctx.m_bodies[size_t(pair.m_b)];
	std::vector<std::pair<int, int>> leaves;
	A.m_surface->getEdgeTree().query(B.m_surface->getEdgeTree(), leaves);
	for (const auto& [ea, eb] : leaves)
	{
		btFemContactPrimitive p;
		p.m_kind = btFemPrimitiveKind::EdgeEdge;
		p.m_pair = pairIndex;
		p.m_bodyA = pair.m_a;
		const std::array<int, 2>& edgeA = A.m_surface->getEdges()[size_t(ea)];
		const std::array<int, 2>& edgeB = B.m_surface->getEdges()[size_t(eb)];
		p.m_edgeA = edgeA;
		p.m_bodyB = pair.m_b;
		p.m_face = {{edgeB[0], edgeB[1], 0}};
		p.m_dhat = pair.m_dhat;
		p.m_friction = pair.m_friction;
		const double mA = edgeMass(A, edgeA), mB = edgeMass(B, edgeB);
		p.m_kappa = barrierStiffness(ctx, mA, mB);
		if (p.m_kappa > 0) out.push_back(p);
	}
}

/// Where an FEM node starts the substep: a free node at x0, a kinematic (fixed) one where it
/// ends (its prescribed motion is not the solve's).
Eigen::Vector3d startPosition(const btFemStepBody& b, int n, double h)
{
	return b.m_x0.segment<3>(3 * n) + h * b.m_v0.segment<3>(3 * n) * ((*b.m_fixed)[size_t(n)] ? 1.0 : 0.0);
}

/// Where an FEM face starts the substep.
std::array<Eigen::Vector3d, 3> startFace(const btFemStepBody& b, const std::array<int, 3>& face, double h)
{
	return {{startPosition(b, face[0], h), startPosition(b, face[1], h), startPosition(b, face[2], h)}};
}

/// A ShapeFace of rigid part `child` against `face`: kept with the offset of a part that starts
/// touching or inside (it may not go deeper), dropped when their cores start touching (no
/// direction to push along).
void addShapeFace(btFemStepContext& ctx, int pairIndex, int child, const btTransform& startFrame, const std::array<int, 3>& face, std::vector<btFemContactPrimitive>& out)
{
	const btFemStepPair& pair = ctx.m_pairs[size_t(pairIndex)];
	const btFemStepBody& A = ctx.m_bodies[size_t(pair.m_a)];
	const btFemStepRigid& rigid = ctx.m_rigids[size_t(pair.m_rigid)];
	btFemContactPrimitive p;
	p.m_kind = btFemPrimitiveKind::ShapeFace;
	p.m_pair = pairIndex;
	p.m_bodyB = pair.m_a;
	p.m_face = face;
	p.m_rigid = pair.m_rigid;
	p.m_child = child;
	p.m_dhat = pair.m_dhat;
	p.m_friction = pair.m_friction;
	p.m_kappa = barrierStiffness(ctx, 0, faceMass(A, face));
	if (!(p.m_kappa > 0)) return;
	const std::array<Eigen::Vector3d, 3> tri = startFace(A, face, ctx.m_h);
	btFemShapeTriangleDistance start;
	const btCollisionShape* shape = rigid.m_object->getCollisionShape();
	bool found;
	if (child >= 0)
	{
		const btCompoundShape* compound = static_cast<const btCompoundShape*>(shape);
		found = btFemShapeTriangle(compound->getChildShape(child), startFrame * compound->getChildTransform(child), tri, start);
	}
	else
		found = btFemShapeTriangle(shape, startFrame, tri, start);
	if (!found) return;
	if (start.m_distance <= 0) p.m_offset = std::min(-0.02 * pair.m_dhat, start.m_distance - 0.01 * pair.m_dhat);  // a fixed level for a round-off start (no creep)
	out.push_back(p);
}

/// A box's sharp features against the FEM surface: its corners against the FEM faces
/// (CornerFace) and its edges against the FEM boundary edges (RigidEdge), each near the box
/// (grown by `grow`). The FEM nodes against the box's faces are VertexShape terms. A box's flat
/// face resting on flat FEM faces then has one closest point per term, where a face-to-box
/// distance would have a whole patch of them.
void boxFeatures(btFemStepContext& ctx, int pairIndex, const btBoxShape* box, const btTransform& boxFrame, const btTransform& objectFrame, const btTransform& startFrame,
				 const Eigen::Vector3d& grow, std::vector<btFemContactPrimitive>& out)
{
	const btFemStepPair& pair = ctx.m_pairs[size_t(pairIndex)];
	btFemStepBody& A = ctx.m_bodies[size_t(pair.m_a)];
	const btTransform toObject = objectFrame.inverse();
	const btVector3 e = box->getHalfExtentsWithMargin();
	std::array<Eigen::Vector3d, 8> corners;  // world, at the box's current pose
	for (int k = 0; k < 8; ++k) corners[size_t(k)] = toEigen(boxFrame * btVector3((k & 1) ? e.x() : -e.x(), (k & 2) ? e.y() : -e.y(), (k & 4) ? e.z() : -e.z()));
	std::vector<int> found;
	for (const Eigen::Vector3d& corner : corners)
	{
		found.clear();
		A.m_surface->getTriangleTree().query(btFemBvh::Box(corner - grow, corner + grow), found);
		for (int triangle : found)
		{
			btFemContactPrimitive p;
			p.m_kind = btFemPrimitiveKind::CornerFace;
			p.m_pair = pairIndex;
			p.m_bodyB = pair.m_a;
			const btFemTetMesh::Triangle& t = A.m_surface->getTriangles()[size_t(triangle)];
			p.m_face = {{t[0], t[1], t[2]}};
			p.m_rigid = pair.m_rigid;
			p.m_static[0] = corner;
			p.m_static[1] = toEigen(toObject * toBullet(corner));  // in the body's frame, for a body that moves with the solve
			p.m_dhat = pair.m_dhat;
			p.m_friction = pair.m_friction;
			p.m_kappa = barrierStiffness(ctx, 0, faceMass(A, p.m_face));
			if (!(p.m_kappa > 0)) continue;
			// A corner that starts a round-off on the inner side of the face, over its inside (an
			// earlier substep's float pose, a box placed touching): the unsigned distance would hold
			// it on the wrong side and let it sink (2.3 mm in a second, FemContactRigid's hair-inside
			// box). Its distance is then the signed one to the face's plane, kept above its start.
			const Eigen::Vector3d s = toEigen(startFrame * toBullet(p.m_static[1]));
			const std::array<Eigen::Vector3d, 3> st{{startPosition(A, t[0], ctx.m_h), startPosition(A, t[1], ctx.m_h), startPosition(A, t[2], ctx.m_h)}};
			const Eigen::Vector3d n = (st[1] - st[0]).cross(st[2] - st[0]);
			const std::array<double, 3> w = btFemClosestTriangleWeights(s, st[0], st[1], st[2]);
			if (n.norm() > 0 && std::min({w[0], w[1], w[2]}) > 0)
			{
				const double side = n.normalized().dot(s - st[0]);
				if (side <= 0 && side > -p.m_dhat)
				{
					// Held above a fixed level 2 % of dhat below the plane (an offset from each
					// substep's own start would let a loaded corner sink by a little every substep).
					p.m_signed = true;
					p.m_offset = std::min(-0.02 * p.m_dhat, side - 0.01 * p.m_dhat);
				}
			}
			out.push_back(p);
		}
	}
	for (int i = 0; i < 8; ++i)
		for (int axis = 0; axis < 3; ++axis)
		{
			if (i & (1 << axis)) continue;
			const int j = i | (1 << axis);  // the box's 12 edges: corners that differ in one bit
			const Eigen::Vector3d lo = corners[size_t(i)].cwiseMin(corners[size_t(j)]) - grow, hi = corners[size_t(i)].cwiseMax(corners[size_t(j)]) + grow;
			const Eigen::Vector3d r0 = toEigen(toObject * toBullet(corners[size_t(i)])), r1 = toEigen(toObject * toBullet(corners[size_t(j)]));
			const Eigen::Vector3d s0 = toEigen(startFrame * toBullet(r0)), s1 = toEigen(startFrame * toBullet(r1));
			found.clear();
			A.m_surface->getEdgeTree().query(btFemBvh::Box(lo, hi), found);
			for (int edge : found)
			{
				btFemContactPrimitive p;
				p.m_kind = btFemPrimitiveKind::RigidEdge;
				p.m_pair = pairIndex;
				p.m_bodyA = pair.m_a;
				p.m_edgeA = A.m_surface->getEdges()[size_t(edge)];
				p.m_rigid = pair.m_rigid;
				p.m_static[0] = r0;
				p.m_static[1] = r1;
				p.m_dhat = pair.m_dhat;
				p.m_friction = pair.m_friction;
				p.m_kappa = barrierStiffness(ctx, edgeMass(A, p.m_edgeA), 0);
				if (!(p.m_kappa > 0)) continue;
				// Where it starts: touching or crossing it may not go deeper; crossing: no term.
				const std::array<int, 2>& ea = p.m_edgeA;
				const Eigen::Vector3d a0 = startPosition(A, ea[0], ctx.m_h), a1 = startPosition(A, ea[1], ctx.m_h);
				double s, u;
				btFemClosestSegmentParams(a0, a1, s0, s1, s, u);
				const double start = ((a0 + s * (a1 - a0)) - (s0 + u * (s1 - s0))).norm();
				if (!(start > 1e-12)) continue;  // crossing at the start: no direction to push along (the box's faces hold the nodes)
				out.push_back(p);
			}
		}
}

/// The rigid object's surface against the FEM surface near it (its box grown by `grow`: dhat and
/// the object's motion in the solve): a box's corners and edges (boxFeatures), every other convex
/// part's surface (the shape, or a compound's convex children) against the FEM faces (ShapeFace).
void shapeFaces(btFemStepContext& ctx, int pairIndex, const btTransform& startFrame, const Eigen::Vector3d& grow, std::vector<btFemContactPrimitive>& out)
{
	const btFemStepPair& pair = ctx.m_pairs[size_t(pairIndex)];
	btFemStepBody& A = ctx.m_bodies[size_t(pair.m_a)];
	const btFemStepRigid& rigid = ctx.m_rigids[size_t(pair.m_rigid)];
	const btCollisionShape* shape = rigid.m_object->getCollisionShape();
	const btTransform& frame = rigid.m_object->getWorldTransform();
	std::vector<int> triangles;
	auto faceOf = [&](int triangle) {
		const btFemTetMesh::Triangle& t = A.m_surface->getTriangles()[size_t(triangle)];
		return std::array<int, 3>{{t[0], t[1], t[2]}};
	};
	auto convexPart = [&](const btCollisionShape* part, const btTransform& partFrame, int child) {
		if (!btFemHasConvexCore(part)) return;
		if (part->getShapeType() == BOX_SHAPE_PROXYTYPE)
		{
			boxFeatures(ctx, pairIndex, static_cast<const btBoxShape*>(part), partFrame, frame, startFrame, grow, out);
			return;
		}
		btVector3 lo, hi;
		part->getAabb(partFrame, lo, hi);
		triangles.clear();
		A.m_surface->getTriangleTree().query(btFemBvh::Box(toEigen(lo) - grow, toEigen(hi) + grow), triangles);
		for (int triangle : triangles) addShapeFace(ctx, pairIndex, child, startFrame, faceOf(triangle), out);
	};
	if (shape->isCompound())
	{
		const btCompoundShape* compound = static_cast<const btCompoundShape*>(shape);
		for (int i = 0; i < compound->getNumChildShapes(); ++i) convexPart(compound->getChildShape(i), frame * compound->getChildTransform(i), i);
	}
	else
		convexPart(shape, frame, kFemWholeShape);
}

void rigidPair(btFemStepContext& ctx, int pairIndex, const btFemCandidateBounds& bounds, const std::vector<Eigen::VectorXd>& displacement, std::vector<btFemContactPrimitive>& out)
{
	const btFemStepPair& pair = ctx.m_pairs[size_t(pairIndex)];
	btFemStepBody& A = ctx.m_bodies[size_t(pair.m_a)];
	const btFemStepRigid& rigid = ctx.m_rigids[size_t(pair.m_rigid)];
	const btCollisionShape* shape = rigid.m_object->getCollisionShape();
	const btTransform& frame = rigid.m_object->getWorldTransform();
	const double dhat = pair.m_dhat;
	btVector3 lo, hi;
	shape->getAabb(frame, lo, hi);
	// A rigid body moving with the solve sweeps its points by at most |translation| + |rotation| r.
	double sweep = 0;
	if (rigid.m_unknown >= 0 && size_t(rigid.m_unknown) < displacement.size() && displacement[size_t(rigid.m_unknown)].size() == 6)
	{
		const Eigen::VectorXd& d = displacement[size_t(rigid.m_unknown)];
		btVector3 centre;
		btScalar radius;
		shape->getBoundingSphere(centre, radius);
		sweep = d.head<3>().norm() + d.tail<3>().norm() * (double(radius) + double(centre.length()));
	}
	const Eigen::Vector3d grow = Eigen::Vector3d::Constant(dhat + sweep);
	std::vector<int> nodes;
	A.m_surface->getNodeTree().query(btFemBvh::Box(toEigen(lo) - grow, toEigen(hi) + grow), nodes);
	const bool signedDistance = btFemHasSignedDistance(shape);
	// A node "starts inside" against the pose the rigid body started the solve at: a dynamic one
	// moves with the solve, and its current pose may have been pushed over where the node started.
	// (ctx.m_rigidPoses outlives the solve's rounds: the volume stage after it sees the same start.)
	btTransform startFrame = frame;
	for (const btFemRigidPoses& poses : ctx.m_rigidPoses)
		if (poses.m_object == rigid.m_object) startFrame = poses.m_limited;
	if (const btTransform* kinematic = ctx.kinematicStart(rigid.m_object)) startFrame = *kinematic;  // swept from there
	for (int leaf : nodes)
	{
		const int node = A.m_surface->getNodes()[size_t(leaf)];
		const double kappa = barrierStiffness(ctx, nodeMass(A, node), 0);
		if (!(kappa > 0)) continue;
		btFemContactPrimitive p;
		p.m_pair = pairIndex;
		p.m_bodyA = pair.m_a;
		p.m_nodeA = node;
		p.m_rigid = pair.m_rigid;
		p.m_dhat = dhat;
		p.m_friction = pair.m_friction;
		p.m_kappa = kappa;
		if (signedDistance)
		{
			p.m_kind = btFemPrimitiveKind::VertexShape;
			// A node that starts this substep inside (or touching) the shape: the barrier keeps
			// it from going deeper and pushes it out, instead of being undefined.
			btFemRigidDistance start;
			const Eigen::Vector3d x0 = startPosition(A, node, ctx.m_h);
			// It may not go deeper than it started (by 1 % of dhat at most); touching (d = 0) counts as inside.
			// A round-off start is held above a fixed level, 2 % of dhat inside: an offset from each
			// substep's own start let a loaded node creep 1e-6 m deeper every substep.
			if (btFemRigidSignedDistance(shape, startFrame, x0, start) && start.m_distance <= 0) p.m_offset = std::min(-0.02 * dhat, start.m_distance - 0.01 * dhat);
			out.push_back(p);
		}
		const Eigen::Vector3d nlo = nodeLo(A, bounds, size_t(pair.m_a), node) - Eigen::Vector3d::Constant(dhat);
		const Eigen::Vector3d nhi = nodeHi(A, bounds, size_t(pair.m_a), node) + Eigen::Vector3d::Constant(dhat);
		btFemForEachRigidTriangle(shape, frame, nlo, nhi, [&](const std::array<Eigen::Vector3d, 3>& tri, int) {
			btFemContactPrimitive t = p;
			t.m_kind = btFemPrimitiveKind::VertexTriangle;
			t.m_offset = 0;
			t.m_static = tri;
			out.push_back(t);
		});
	}
	shapeFaces(ctx, pairIndex, startFrame, grow, out);
}

/// Effective mass of a rigid body at a point `arm` from its centre of mass, in its stiffest
/// direction: 1 / (1/m + |arm|^2 / I_min), for the barrier's stiffness.
double rigidPointMass(const btFemStepRigid& r, const Eigen::Vector3d& arm)
{
	if (!(r.m_mass > 0)) return 0;
	const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(r.m_inertia, Eigen::EigenvaluesOnly).eigenvalues()(0);
	return smallest > 0 ? 1 / (1 / r.m_mass + arm.squaredNorm() / smallest) : r.m_mass;
}

/// The corners of a rigid body moving with the solve against a static / kinematic object: those
/// that its motion (grown by dhat) may bring within dhat of the object.
void rigidCornerPair(btFemStepContext& ctx, int pairIndex, const std::vector<Eigen::VectorXd>& displacement, std::vector<btFemContactPrimitive>& out)
{
	const btFemRigidPair& pair = ctx.m_rigidPairs[size_t(pairIndex)];
	const btFemStepRigid& rigid = ctx.m_rigids[size_t(pair.m_rigid)];
	if (rigid.m_unknown < 0) return;
	const btCollisionShape* shape = rigid.m_object->getCollisionShape();
	const btTransform& frame = rigid.m_object->getWorldTransform();
	double move = 0, turn = 0;
	if (size_t(rigid.m_unknown) < displacement.size() && displacement[size_t(rigid.m_unknown)].size() == 6)
	{
		move = displacement[size_t(rigid.m_unknown)].head<3>().norm();
		turn = displacement[size_t(rigid.m_unknown)].tail<3>().norm();
	}
	btTransform start = frame;
	for (const btFemRigidPoses& poses : ctx.m_rigidPoses)
		if (poses.m_object == rigid.m_object) start = poses.m_start;
	std::vector<btFemRigidCornerPoint> corners;
	btFemRigidCornerPoints(shape, corners);
	for (const btFemRigidCornerPoint& corner : corners)
	{
		btFemContactPrimitive p;
		p.m_kind = btFemPrimitiveKind::RigidCorner;
		p.m_pair = -1;
		p.m_rigidPair = pairIndex;
		p.m_rigid = pair.m_rigid;
		p.m_static[1] = corner.m_local;
		p.m_static[0] = toEigen(frame * toBullet(corner.m_local));
		p.m_radius = corner.m_radius;
		p.m_offset = btFemRigidCornerOffset(pair, start, corner);
		btFemRigidDistance d;
		Eigen::Vector3d point;
		if (!btFemRigidCornerDistance(pair, frame, p.m_static[1], p.m_offset, d, point)) continue;
		if (d.m_distance > pair.m_dhat + move + turn * p.m_static[1].norm()) continue;
		p.m_dhat = pair.m_dhat;
		p.m_friction = pair.m_friction;
		p.m_kappa = barrierStiffness(ctx, rigidPointMass(rigid, point - corner.m_radius * d.m_normal - toEigen(frame.getOrigin())), 0);
		if (p.m_kappa > 0) out.push_back(p);
	}
}
}  // namespace

void btFemSweptBounds(const btFemStepContext& ctx, const std::vector<Eigen::VectorXd>& displacement, double margin, btFemCandidateBounds& out)
{
	out.m_lo.resize(ctx.m_bodies.size());
	out.m_hi.resize(ctx.m_bodies.size());
	for (size_t i = 0; i < ctx.m_bodies.size(); ++i)
	{
		const btFemStepBody& b = ctx.m_bodies[i];
		if (!b.m_inContact)
		{
			out.m_lo[i].resize(0);
			out.m_hi[i].resize(0);
			continue;
		}
		const bool moves = i < displacement.size() && displacement[i].size() == b.m_x.size();
		out.m_lo[i] = moves ? b.m_x.cwiseMin(b.m_x + displacement[i]) : b.m_x;
		out.m_hi[i] = moves ? b.m_x.cwiseMax(b.m_x + displacement[i]) : b.m_x;
		out.m_lo[i].array() -= margin;
		out.m_hi[i].array() += margin;
	}
}

bool btFemBoundsCover(const btFemStepContext& ctx, const btFemCandidateBounds& bounds, const std::vector<Eigen::VectorXd>& displacement)
{
	if (bounds.m_lo.size() != ctx.m_bodies.size()) return false;
	for (size_t i = 0; i < ctx.m_bodies.size(); ++i)
	{
		const btFemStepBody& b = ctx.m_bodies[i];
		if (!b.m_inContact) continue;
		if (bounds.m_lo[i].size() != b.m_x.size()) return false;
		const bool moves = i < displacement.size() && displacement[i].size() == b.m_x.size();
		for (Eigen::Index k = 0; k < b.m_x.size(); ++k)
		{
			const double d = moves ? displacement[i][k] : 0.0;
			if (b.m_x[k] + std::min(d, 0.0) < bounds.m_lo[i][k] || b.m_x[k] + std::max(d, 0.0) > bounds.m_hi[i][k]) return false;
		}
	}
	return true;
}

namespace
{
bool samePairs(const std::vector<btFemStepPair>& a, const std::vector<btFemStepPair>& b)
{
	if (a.size() != b.size()) return false;
	for (size_t i = 0; i < a.size(); ++i)
		if (a[i].m_a != b[i].m_a || a[i].m_b != b[i].m_b || a[i].m_rigid != b[i].m_rigid || a[i].m_dhat != b[i].m_dhat || a[i].m_friction != b[i].m_friction) return false;
	return true;
}

std::vector<const btCollisionObject*> rigidObjects(const btFemStepContext& ctx)
{
	std::vector<const btCollisionObject*> objects;
	for (const btFemStepRigid& r : ctx.m_rigids) objects.push_back(r.m_object);
	return objects;
}
}  // namespace

void btFemKeepCandidates(btFemStepContext& ctx, const std::vector<btFemContactPrimitive>& prims, const btFemCandidateBounds& bounds)
{
	if (!ctx.m_lastCandidates) ctx.m_lastCandidates = std::make_shared<btFemCandidateCache>();
	btFemCandidateCache& cache = *ctx.m_lastCandidates;
	cache.m_prims = prims;
	cache.m_bounds = bounds;
	cache.m_pairs = ctx.m_pairs;
	cache.m_rigids = rigidObjects(ctx);
}

void btFemCandidatesOf(btFemStepContext& ctx, const std::vector<Eigen::VectorXd>& displacement, std::vector<btFemContactPrimitive>& out)
{
	const btFemCandidateCache* cache = ctx.m_lastCandidates.get();
	if (cache && samePairs(cache->m_pairs, ctx.m_pairs) && cache->m_rigids == rigidObjects(ctx) && btFemBoundsCover(ctx, cache->m_bounds, displacement))
	{
		out = cache->m_prims;
		return;
	}
	btFemFindCandidates(ctx, displacement, out);
}

void btFemFindCandidates(btFemStepContext& ctx, const std::vector<Eigen::VectorXd>& displacement, std::vector<btFemContactPrimitive>& out)
{
	btFemCandidateBounds bounds;
	btFemSweptBounds(ctx, displacement, 0.0, bounds);
	btFemFindCandidates(ctx, bounds, displacement, out);
}

void btFemFindCandidates(btFemStepContext& ctx, const btFemCandidateBounds& bounds, const std::vector<Eigen::VectorXd>& displacement, std::vector<btFemContactPrimitive>& out)
{
	out.clear();
	// Refit each body's trees once to its motion, grown by the largest dhat of its pairs.
	std::vector<double> reach(ctx.m_bodies.size(), 0.0);
	for (const btFemStepPair& pair : ctx.m_pairs)
	{
		reach[size_t(pair.m_a)] = std::max(reach[size_t(pair.m_a)], pair.m_dhat);
		if (pair.m_b >= 0) reach[size_t(pair.m_b)] = std::max(reach[size_t(pair.m_b)], pair.m_dhat);
	}
	for (size_t i = 0; i < ctx.m_bodies.size(); ++i)
	{
		btFemStepBody& b = ctx.m_bodies[i];
		if (!b.m_inContact) continue;
		// Half the reach per side: two leaves grown by dhat / 2 each overlap when within dhat.
		if (bounds.m_lo[i].size())
			b.m_surface->refit(bounds.m_lo[i], bounds.m_hi[i], 0.5 * reach[i]);
		else
			b.m_surface->refit(b.m_x, b.m_x, 0.5 * reach[i]);
	}
	for (size_t k = 0; k < ctx.m_pairs.size(); ++k)
	{
		const btFemStepPair& pair = ctx.m_pairs[k];
		if (pair.m_b >= 0)
		{
			femPair(ctx, int(k), pair.m_a, pair.m_b, out);
			femPair(ctx, int(k), pair.m_b, pair.m_a, out);
			if (ctx.m_settings->m_edgeEdge) edgePairs(ctx, int(k), out);
		}
		else
		{
			// Rigid trees are tested against the FEM trees grown by dhat / 2: grow the rigid side by the rest.
			rigidPair(ctx, int(k), bounds, displacement, out);
		}
	}
	for (size_t k = 0; k < ctx.m_rigidPairs.size(); ++k) rigidCornerPair(ctx, int(k), displacement, out);
	auto key = [](const btFemContactPrimitive& p) {
		return std::make_tuple(p.m_pair, int(p.m_kind), p.m_rigidPair, p.m_bodyA, p.m_nodeA, p.m_edgeA[0], p.m_edgeA[1], p.m_bodyB, p.m_face[0], p.m_face[1], p.m_face[2], p.m_static[0].x(),
							   p.m_static[0].y(), p.m_static[0].z(), p.m_static[1].x(), p.m_static[2].x(), p.m_child);
	};
	// Sorted through an index array with the keys computed once: the primitives are large, and
	// sorting them in place spent more time in the merge than the solve spent on them. The
	// collection order breaks ties, as a stable sort of the primitives would.
	using Key = decltype(key(out.front()));
	std::vector<std::pair<Key, size_t>> order;
	order.reserve(out.size());
	for (size_t i = 0; i < out.size(); ++i) order.emplace_back(key(out[i]), i);
	std::sort(order.begin(), order.end());
	// Applied in place, cycle by cycle (no second array of primitives to allocate each call).
	for (size_t i = 0; i < order.size(); ++i)
	{
		if (order[i].second == i) continue;
		btFemContactPrimitive held = out[i];
		size_t at = i;
		while (order[at].second != i)
		{
			const size_t from = order[at].second;
			out[at] = out[from];
			order[at].second = at;
			at = from;
		}
		out[at] = held;
		order[at].second = at;
	}
}

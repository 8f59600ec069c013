#include "btFemDeformableNarrowPhase.h"
#include "btFemContactGeometry.h"
#include "BulletFEM/btFemError.h"

#include <algorithm>
#include <string>

namespace
{
/// Collects leaf index pairs of two trees (btDbvt::collideTT handles a tree against itself).
struct LeafPairCollector : btDbvt::ICollide
{
	std::vector<std::pair<int, int>>* m_out = nullptr;
	void Process(const btDbvtNode* a, const btDbvtNode* b) override { m_out->emplace_back(btFemSurface::leafIndex(a), btFemSurface::leafIndex(b)); }
};

// Issue 8: the SEGV reported in collectPairs (build-planner-asan, TestPlannerFollower, 05:12 UTC
// 2026-12-13, a robot sphere created around a second ball) read address 0x3f800000: the floats
// (1.0f, 0.0f), the first row of an identity btTransform, taken as a pointer, i.e. the m_surface
// of a btFemContactBody read where another body's m_T0 lay. The traversal cannot produce that:
// collideTT keeps its own heap stack, the leaves are inserted once and only moved by
// btDbvt::update (leaf nodes, primitive indices and trees live as long as the surface), and
// non-finite or huge swept bounds only make Intersect false. The binary was built from an
// uncommitted tree (its stack has btFemDetectDeformablePair called from btFemContactSolver.cpp:134;
// the committed file had the call at line 115) while btFemContactBody was being changed (m_weight,
// commit 2a1871e): most likely objects compiled against two layouts of btFemContactBody in one
// binary. Not reproduced on HEAD: tests/TestFemContactOverlap.cpp (deep overlap, fully inside,
// identical, that test's concentric spheres; 60 substeps each) runs clean under ASan/UBSan. What a
// consistent build can still get wrong fails with a btFemError instead of a wild read: a pair whose
// sides are not both FEM bodies with a surface (btFemDetectDeformablePair), and a refit with
// positions of another mesh (btFemSurface::refit: e.g. a surface cached for a body that was replaced
// by a body of another mesh at the same address).
void collectPairs(btDbvt& t0, btDbvt& t1, std::vector<std::pair<int, int>>& out)
{
	out.clear();
	if (!t0.m_root || !t1.m_root) return;
	LeafPairCollector collector;
	collector.m_out = &out;
	t0.collideTT(t0.m_root, t1.m_root, collector);
}

void nodeAt(const btFemContactBody& b, int node, Eigen::Vector3d out[2])
{
	out[0] = b.m_x0.segment<3>(3 * node);
	out[1] = b.m_x.segment<3>(3 * node);
}

/// Vertices of `vb` against faces of `fb`. In self-contact faces touching the vertex are skipped.
int vertexFace(const std::vector<btFemContactBody>& bodies, int vi, int fi, const btFemBodyPair& pair, btFemNarrowPhaseScratch& scratch,
			   std::vector<btFemContact>& out)
{
	const btFemContactBody& vb = bodies[size_t(vi)];
	const btFemContactBody& fb = bodies[size_t(fi)];
	collectPairs(vb.m_surface->getNodeTree(), fb.m_surface->getTriangleTree(), scratch.m_candidates);
	const double reach = pair.m_thickness + pair.m_slack;
	const double baryTolerance = std::min(0.05, reach / std::max(fb.m_meanEdge, 1e-12));
	const bool self = vi == fi;
	// One face per vertex: where a vertex sits over a shared edge or corner several faces claim it
	// with the same normal; keeping them all makes the set (and warm start) flicker between them.
	// The earliest crossing wins, else the face the vertex projects most deeply inside.
	std::vector<std::pair<int, double>>& best = scratch.m_best;  // (contact index, score) per surface node
	best.assign(vb.m_surface->getNodes().size(), std::make_pair(-1, 0.0));
	for (const auto& cand : scratch.m_candidates)
	{
		const int node = vb.m_surface->getNodes()[size_t(cand.first)];
		const btFemTetMesh::Triangle& tri = fb.m_surface->getTriangles()[size_t(cand.second)];
		if (self && (tri[0] == node || tri[1] == node || tri[2] == node)) continue;
		// Both ends immovable: nothing the contact could do.
		if (vb.m_invMass[size_t(node)] == 0 && fb.m_invMass[size_t(tri[0])] == 0 && fb.m_invMass[size_t(tri[1])] == 0 && fb.m_invMass[size_t(tri[2])] == 0)
			continue;
		Eigen::Vector3d p[2], a[2], b[2], c[2];
		nodeAt(vb, node, p);
		nodeAt(fb, tri[0], a);
		nodeAt(fb, tri[1], b);
		nodeAt(fb, tri[2], c);
		btFemPrimitiveHit hit;
		if (!btFemVertexFaceTest(p, a, b, c, reach, pair.m_thickness, baryTolerance, hit)) continue;
		btFemContact contact;
		contact.m_type = btFemContactType::VertexFace;
		contact.m_bodyA = vi;
		contact.m_bodyB = fi;
		contact.m_countA = 1;
		contact.m_nodeA = {{node, 0, 0}};
		contact.m_wA = {{1, 0, 0}};
		contact.m_countB = 3;
		contact.m_nodeB = {{tri[0], tri[1], tri[2]}};
		contact.m_wB = hit.m_weights;
		contact.m_normal = hit.m_normal;
		contact.m_thickness = pair.m_thickness;
		contact.m_slack = pair.m_slack;
		contact.m_toi = hit.m_toi;
		contact.m_friction = pair.m_friction;
		contact.m_crossing = hit.m_crossing;
		// Keyed by the vertex alone, so a vertex sliding onto the next face keeps its warm impulse.
		contact.m_key = {vb.m_object, fb.m_object, node, -1, int(btFemContactType::VertexFace)};
		const double score = hit.m_crossing ? hit.m_toi : 2 - std::min({hit.m_weights[0], hit.m_weights[1], hit.m_weights[2]});
		std::pair<int, double>& slot = best[size_t(cand.first)];
		if (slot.first < 0)
		{
			slot = std::make_pair(int(out.size()), score);
			out.push_back(contact);
		}
		else if (score < slot.second)
		{
			slot.second = score;
			out[size_t(slot.first)] = contact;
		}
	}
	return int(scratch.m_candidates.size());
}

int edgeEdge(const std::vector<btFemContactBody>& bodies, const btFemBodyPair& pair, btFemNarrowPhaseScratch& scratch, std::vector<btFemContact>& out)
{
	const btFemContactBody& ba = bodies[size_t(pair.m_a)];
	const btFemContactBody& bb = bodies[size_t(pair.m_b)];
	collectPairs(ba.m_surface->getEdgeTree(), bb.m_surface->getEdgeTree(), scratch.m_candidates);
	const double reach = pair.m_thickness + pair.m_slack;
	const bool self = pair.m_a == pair.m_b;
	for (const auto& cand : scratch.m_candidates)
	{
		const auto& ea = ba.m_surface->getEdges()[size_t(cand.first)];
		const auto& eb = bb.m_surface->getEdges()[size_t(cand.second)];
		if (self && (ea[0] == eb[0] || ea[0] == eb[1] || ea[1] == eb[0] || ea[1] == eb[1])) continue;
		if (ba.m_invMass[size_t(ea[0])] == 0 && ba.m_invMass[size_t(ea[1])] == 0 && bb.m_invMass[size_t(eb[0])] == 0 && bb.m_invMass[size_t(eb[1])] == 0)
			continue;
		Eigen::Vector3d p1[2], p2[2], q1[2], q2[2];
		nodeAt(ba, ea[0], p1);
		nodeAt(ba, ea[1], p2);
		nodeAt(bb, eb[0], q1);
		nodeAt(bb, eb[1], q2);
		btFemPrimitiveHit hit;
		if (!btFemEdgeEdgeTest(p1, p2, q1, q2, reach, hit)) continue;
		btFemContact contact;
		contact.m_type = btFemContactType::EdgeEdge;
		contact.m_bodyA = pair.m_a;
		contact.m_bodyB = pair.m_b;
		contact.m_countA = 2;
		contact.m_nodeA = {{ea[0], ea[1], 0}};
		contact.m_wA = {{hit.m_weights[0], hit.m_weights[1], 0}};
		contact.m_countB = 2;
		contact.m_nodeB = {{eb[0], eb[1], 0}};
		contact.m_wB = {{1 - hit.m_edgeParamB, hit.m_edgeParamB, 0}};
		contact.m_normal = hit.m_normal;
		contact.m_thickness = pair.m_thickness;
		contact.m_slack = pair.m_slack;
		contact.m_toi = hit.m_toi;
		contact.m_friction = pair.m_friction;
		contact.m_crossing = hit.m_crossing;
		contact.m_key = {ba.m_object, bb.m_object, cand.first, cand.second, int(btFemContactType::EdgeEdge)};
		out.push_back(contact);
	}
	return int(scratch.m_candidates.size());
}
}  // namespace

int btFemDetectDeformablePair(const std::vector<btFemContactBody>& bodies, const btFemBodyPair& pair, const btFemContactSettings& settings,
							  btFemNarrowPhaseScratch& scratch, std::vector<btFemContact>& out)
{
	const auto isFemWithSurface = [&](int i) { return i >= 0 && size_t(i) < bodies.size() && bodies[size_t(i)].isFem() && bodies[size_t(i)].m_surface; };
	if (!isFemWithSurface(pair.m_a) || !isFemWithSurface(pair.m_b))
		throw btFemError("btFemDetectDeformablePair: pair (" + std::to_string(pair.m_a) + ", " + std::to_string(pair.m_b) + ") of " +
						 std::to_string(bodies.size()) + " bodies is not a pair of FEM bodies with contact surfaces");
	int candidates = vertexFace(bodies, pair.m_a, pair.m_b, pair, scratch, out);
	if (pair.m_a != pair.m_b) candidates += vertexFace(bodies, pair.m_b, pair.m_a, pair, scratch, out);
	if (settings.m_edgeEdge) candidates += edgeEdge(bodies, pair, scratch, out);
	return candidates;
}

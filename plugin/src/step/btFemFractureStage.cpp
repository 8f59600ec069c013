#include "btFemFractureStage.h"

#include "btFemBodyAccess.h"
#include "fracture/btFemCrack.h"
#include "fracture/btFemPrincipalStress.h"

#include <algorithm>
#include <cmath>

namespace
{
/// A tet whose stress reached its toughness.
struct Overstressed
{
	double m_ratio = 0;          ///< stress / toughness (>= 1)
	int m_tet = -1;
	btFemPrincipalStress m_stress;
};

std::vector<Overstressed> findOverstressed(const btFemBody& body)
{
	std::vector<Overstressed> out;
	const std::vector<btFemTetRestData>& tets = body.getSharedSettings().m_tets;
	const std::vector<Eigen::Matrix3d>& rotations = body.getTetRotations();
	for (size_t e = 0; e < tets.size(); ++e)
	{
		const btFemTetRestData& t = tets[e];
		if (!(t.m_toughness > 0)) continue;
		const btFemPrincipalStress s = btFemTetPrincipalStress(t, body.getPositions(), rotations[e]);
		if (s.m_valid && s.m_value >= t.m_toughness) out.push_back({s.m_value / t.m_toughness, int(e), s});
	}
	// The most overstressed first; ties by index, so the order never depends on anything else.
	std::sort(out.begin(), out.end(), [](const Overstressed& a, const Overstressed& b) { return a.m_ratio != b.m_ratio ? a.m_ratio > b.m_ratio : a.m_tet < b.m_tet; });
	return out;
}

Eigen::Vector3d nodeAt(const Eigen::VectorXd& x, int i) { return x.segment<3>(3 * i); }

/// The interior face of `tet` whose normal is most nearly along `direction`, within minAlignment
/// (|cos|), or -1; `normal` and
/// `centre` get its unit normal (out of the tet) and centre.
int chooseFace(const btFemCrackState& s, const std::vector<std::vector<int>>& stars, int tet, const Eigen::Vector3d& direction, double minAlignment,
			   Eigen::Vector3d& normal, Eigen::Vector3d& centre)
{
	const btFemTetMesh::Tet& t = s.m_tets[size_t(tet)];
	int best = -1;
	double bestAlignment = -1;
	for (int f = 0; f < 4; ++f)
	{
		if (btFemTetAcross(s.m_tets, stars, tet, f) < 0) continue;
		Eigen::Vector3d p[3];
		for (int k = 0, j = 0; k < 4; ++k)
			if (k != f) p[j++] = nodeAt(s.m_positions, t[size_t(k)]);
		Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
		if (!(n.norm() > 0)) continue;
		n.normalize();
		const double alignment = std::abs(n.dot(direction));
		if (alignment >= minAlignment && alignment > bestAlignment)
		{
			bestAlignment = alignment;
			best = f;
			const Eigen::Vector3d centreOfFace = (p[0] + p[1] + p[2]) / 3;
			normal = (centreOfFace - nodeAt(s.m_positions, t[size_t(f)])).dot(n) >= 0 ? n : Eigen::Vector3d(-n);
			centre = centreOfFace;
		}
	}
	return best;
}

btVector3 toBullet(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }

/// Splits one body at up to its settings' number of overstressed tets; the events it made.
std::vector<btFemFractureEvent> fractureBody(btFemBody& body, double time, long substep)
{
	std::vector<btFemFractureEvent> events;
	const std::vector<Overstressed> overstressed = findOverstressed(body);
	if (overstressed.empty()) return events;
	btFemCrackState state;
	state.m_tets = body.getMesh().getTets();
	state.m_numNodes = body.getNumNodes();
	state.m_positions = body.getPositions();
	btFemCutFaces& cuts = btFemBodyAccess::cutFaces(body);
	std::vector<unsigned char> nearSplit(state.m_tets.size(), 0), inverted(state.m_tets.size(), 0);
	for (size_t e = 0; e < state.m_tets.size(); ++e)
		inverted[e] = !(btFemTetKernels::deformationGradient(body.getSharedSettings().m_tets[e], body.getPositions()).determinant() > 0);
	const int maxSplits = std::max(0, body.getSolverSettings().m_maxFracturesPerSubstep);
	for (const Overstressed& o : overstressed)
	{
		if (int(events.size()) >= maxSplits) break;
		if (nearSplit[size_t(o.m_tet)]) continue;
		const std::vector<std::vector<int>> stars = btFemNodeStars(state.m_tets, state.totalNodes());
		Eigen::Vector3d normal = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
		const int face = chooseFace(state, stars, o.m_tet, o.m_stress.m_direction, body.getSolverSettings().m_minFractureFaceAlignment, normal, centre);
		if (face < 0) continue;  // no interior face across the stress: a neighbour cracks first
		// The tets about the face's nodes had their stress from before this split. If one of them
		// is inverted the material there is folded over itself: its stresses are not the
		// material's, and a split would expose nodes of the fold (inside another body, where the
		// fold reaches into one: stress seed 40770). It waits until the fold has come undone.
		bool nearInverted = false;
		for (int k = 0; k < 4; ++k)
			if (k != face)
				for (int e : stars[size_t(state.m_tets[size_t(o.m_tet)][size_t(k)])])
				{
					nearSplit[size_t(e)] = 1;
					nearInverted = nearInverted || inverted[size_t(e)];
				}
		if (nearInverted) continue;
		const btFemCrackState before = state;
		const btFemCutFaces cutsBefore = cuts;
		const int smallestBefore = btFemSmallestComponentTets(state.m_tets, state.totalNodes());
		const btFemCrackResult cut = btFemCutAlongFace(state, cuts, o.m_tet, face, body.getMesh().getNodes());
		const int smallestAfter = btFemSmallestComponentTets(state.m_tets, state.totalNodes());
		if (smallestAfter < smallestBefore && smallestAfter < body.getSolverSettings().m_minFractureFragmentTets)
		{
			state = before;  // it would chip off a piece the mesh does not resolve
			cuts = cutsBefore;
			continue;
		}
		btFemFractureEvent ev;
		ev.m_time = time;
		ev.m_substep = substep;
		ev.m_bodyId = body.getId();
		ev.m_bodyName = body.getName();
		ev.m_tet = o.m_tet;
		ev.m_face = face;
		ev.m_position = toBullet(centre);
		ev.m_normal = toBullet(normal);
		ev.m_stress = o.m_stress.m_value;
		ev.m_toughness = body.getSharedSettings().m_tets[size_t(o.m_tet)].m_toughness;
		ev.m_newNodes = cut.m_newNodes;
		ev.m_separatedFaces = cut.m_separatedFaces;
		ev.m_newSurfaceArea = 2 * cut.m_separatedRestArea;
		events.push_back(ev);
	}
	if (events.empty()) return events;
	btFemBodyAccess::replaceTopology(body, state.m_tets, state.m_copiedFrom);
	const int components = btFemCountComponents(state.m_tets, state.totalNodes());
	for (btFemFractureEvent& ev : events)
	{
		ev.m_components = components;
		btFemBodyAccess::recordFracture(body, components);
	}
	return events;
}
}  // namespace

std::vector<btFemBody*> btFemFractureBodies(const std::vector<btFemBody*>& bodies, double time, long substep, std::vector<btFemFractureEvent>& events)
{
	std::vector<btFemBody*> sorted;
	for (btFemBody* b : bodies)
		if (b->canFracture()) sorted.push_back(b);
	std::sort(sorted.begin(), sorted.end(), [](const btFemBody* a, const btFemBody* b) { return a->getId() < b->getId(); });
	std::vector<btFemBody*> changed;
	for (btFemBody* body : sorted)
	{
		std::vector<btFemFractureEvent> made = fractureBody(*body, time, substep);
		if (made.empty()) continue;
		changed.push_back(body);
		events.insert(events.end(), made.begin(), made.end());
	}
	return changed;
}

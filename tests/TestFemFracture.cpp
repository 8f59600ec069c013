// Fracture along tet faces (issue 36, btFemFracture.h): a bar pulled at a constant rate breaks when
// its stress reaches the toughness, at every resolution, and one held at 80 % of it never does;
// a split keeps mass, momentum, volume and every tet's shape and energy; cuts are deterministic.
// (Momentum is checked on the split itself: over a run, the float end loads do not cancel to 1e-9.)
#include "FemTestUtil.h"
#include "btFemBodyAccess.h"
#include "fracture/btFemCrack.h"
#include "fracture/btFemPrincipalStress.h"

#include <gtest/gtest.h>
#include <cmath>
#include <random>

namespace
{
const double kE = 1e6, kToughness = 1e4;  // breaks at 1 % strain
const double kHalfLength = 0.5, kHalfWidth = 0.05;
const btScalar kH = btScalar(1.0 / 240);

btFemMaterial barMaterial(double toughness = kToughness)
{
	btFemMaterial m(btScalar(kE), 0.3f, 1000, 2.0f, 0);
	m.m_toughness = btScalar(toughness);
	return m;
}

btFemTetMesh barMesh(int cellsAcross)
{
	return btFemTetMesh::box(btVector3(btScalar(kHalfWidth), btScalar(kHalfWidth), btScalar(kHalfLength)),
							 {cellsAcross, cellsAcross, 5 * cellsAcross});
}

/// Nodal share of a unit traction on each end face (the consistent load of linear triangles: a
/// third of each triangle's area to each of its nodes), +z on the top end, -z on the bottom.
std::vector<double> endLoadShares(const btFemBody& body)
{
	std::vector<double> share(size_t(body.getNumNodes()), 0.0);
	for (const btFemTetMesh::Triangle& tri : body.getMesh().getBoundaryTriangles())
	{
		const btVector3 a = body.getNodeRestPosition(tri[0]), b = body.getNodeRestPosition(tri[1]), c = body.getNodeRestPosition(tri[2]);
		double side = 0;
		for (double end : {-kHalfLength, kHalfLength})
			if (std::abs(a.z() - end) < 1e-6 && std::abs(b.z() - end) < 1e-6 && std::abs(c.z() - end) < 1e-6) side = end > 0 ? 1 : -1;
		if (side == 0) continue;
		const double area = 0.5 * double((b - a).cross(c - a).length());
		for (int n : tri) share[size_t(n)] += side * area / 3;
	}
	return share;
}

/// Pulls the bar's ends apart with a traction that grows at `rate` (Pa/s) up to `hold` (Pa), then
/// stays; returns the nominal stress (traction) at the first separation, or -1 if none by `duration`.
struct PullResult
{
	double m_breakStress = -1;
	int m_components = 1;
	std::vector<btFemFractureEvent> m_events;
	Eigen::VectorXd m_finalPositions;
	double m_massChange = 0, m_restVolumeChange = 0; ///< relative, from the start to the end
	int m_badTets = 0;             ///< tets with a rest volume or det F that is not > 0, or not finite
};

PullResult pullBar(int cellsAcross, double rate, double hold, double duration, bool stopAtSeparation = false)
{
	FemTestWorld w;
	btFemBody body(barMesh(cellsAcross), barMaterial());
	w.m_world.addFemBody(&body);
	const std::vector<double> share = endLoadShares(body);  // node indices of the original mesh stay
	PullResult out;
	const double mass0 = body.getSharedSettings().m_totalMass, volume0 = body.getSharedSettings().m_restVolume;
	const int substeps = int(std::lround(duration / double(kH)));
	for (int s = 0; s < substeps; ++s)
	{
		const double traction = std::min(hold, rate * (s + 1) * double(kH));
		for (size_t n = 0; n < share.size(); ++n)
			if (share[n] != 0) body.addNodeForceForSubstep(int(n), btVector3(0, 0, btScalar(traction * share[n])));
		w.step(1, kH);
		if (out.m_breakStress < 0 && body.getNumFractures() > 0) out.m_breakStress = traction;
		if (stopAtSeparation && body.getNumComponents() > 1) break;
	}
	const btFemSharedSettings& rest = body.getSharedSettings();
	out.m_massChange = std::abs(rest.m_totalMass / mass0 - 1);
	out.m_restVolumeChange = std::abs(rest.m_restVolume / volume0 - 1);
	for (int e = 0; e < body.getNumTets(); ++e)
	{
		const double J = btFemTetKernels::deformationGradient(rest.m_tets[size_t(e)], body.getPositions()).determinant();
		if (!(rest.m_tets[size_t(e)].m_volume > 0) || !(J > 0) || !std::isfinite(J)) ++out.m_badTets;
	}
	out.m_components = body.getNumComponents();
	out.m_events = w.m_world.getFractureEvents();
	out.m_finalPositions = body.getPositions();
	return out;
}
}  // namespace

TEST(FemFracture, PulledBarBreaksAtItsToughnessAtEveryResolution)
{
	for (int cells : {2, 3, 4})
	{
		const PullResult r = pullBar(cells, kToughness / 1.0, 2 * kToughness, 3.0, true);
		ASSERT_GT(r.m_breakStress, 0) << cells << " cells across: never broke";
		std::printf("%d cells across: broke at %.4f of the toughness; %zu events, %d pieces\n", cells, r.m_breakStress / kToughness, r.m_events.size(), r.m_components);
		EXPECT_GE(r.m_breakStress, 0.9 * kToughness) << cells;
		EXPECT_LE(std::abs(r.m_breakStress / kToughness - 1), 0.1) << cells;
		EXPECT_EQ(r.m_components, 2) << cells << " cells across: the bar should come apart in two";
		EXPECT_LT(r.m_massChange, 1e-9) << cells;
		EXPECT_LT(r.m_restVolumeChange, 1e-9) << cells;
		EXPECT_EQ(r.m_badTets, 0) << cells;
	}
}

TEST(FemFracture, BarHeldAtEightyPercentOfItsToughnessNeverBreaks)
{
	// Loaded over 0.5 s (no dynamic overshoot past the hold), then held for 10 s.
	const PullResult r = pullBar(3, 0.8 * kToughness / 0.5, 0.8 * kToughness, 10.5);
	EXPECT_TRUE(r.m_events.empty()) << r.m_events.size() << " separations, the first at t = " << r.m_events.front().m_time;
	EXPECT_EQ(r.m_components, 1);
}

TEST(FemFracture, SameInputSameFractures)
{
	const PullResult a = pullBar(3, kToughness, 2 * kToughness, 1.2);
	const PullResult b = pullBar(3, kToughness, 2 * kToughness, 1.2);
	ASSERT_FALSE(a.m_events.empty());
	ASSERT_EQ(a.m_events.size(), b.m_events.size());
	for (size_t k = 0; k < a.m_events.size(); ++k)
	{
		EXPECT_EQ(a.m_events[k].m_substep, b.m_events[k].m_substep);
		EXPECT_EQ(a.m_events[k].m_tet, b.m_events[k].m_tet);
		EXPECT_EQ(a.m_events[k].m_face, b.m_events[k].m_face);
		EXPECT_EQ(a.m_events[k].m_stress, b.m_events[k].m_stress);
	}
	ASSERT_EQ(a.m_finalPositions.size(), b.m_finalPositions.size());
	EXPECT_TRUE(a.m_finalPositions == b.m_finalPositions) << "positions differ after the same fractures";
}

namespace
{
/// What a split must not change, summed over the body.
struct Invariants
{
	double m_mass, m_restVolume, m_volume, m_kinetic, m_elastic;
	Eigen::Vector3d m_momentum;
	std::vector<double> m_tetVolumes, m_tetEnergies;
};

Invariants invariantsOf(const btFemBody& body)
{
	Invariants v;
	v.m_mass = body.getSharedSettings().m_totalMass;
	v.m_restVolume = body.getSharedSettings().m_restVolume;
	v.m_volume = double(body.getVolume());
	v.m_kinetic = double(body.getKineticEnergy());
	v.m_elastic = double(body.getElasticEnergy());
	v.m_momentum.setZero();
	for (int i = 0; i < body.getNumNodes(); ++i) v.m_momentum += body.getSharedSettings().m_nodeMass[size_t(i)] * body.getVelocities().segment<3>(3 * i);
	for (int e = 0; e < body.getNumTets(); ++e) v.m_tetVolumes.push_back(body.getMesh().getTetVolume(e));
	body.computeTetEnergies(v.m_tetEnergies);
	return v;
}

double relative(double a, double b) { return std::abs(a - b) / std::max(std::abs(a), 1e-300); }
}  // namespace

TEST(FemFracture, SplitKeepsMassMomentumVolumesAndEveryTet)
{
	// A deformed, moving box cut along every interior face of its mid plane: its two halves.
	btFemBody body(btFemTetMesh::box(btVector3(0.2f, 0.15f, 0.1f), {4, 3, 2}), barMaterial());
	std::mt19937 rng(36);
	std::uniform_real_distribution<double> u(-1, 1);
	Eigen::VectorXd x = body.getPositions(), v(x.size());
	for (Eigen::Index i = 0; i < x.size(); ++i)
	{
		x[i] += 0.01 * u(rng);
		v[i] = u(rng);
	}
	body.setPositions(x);
	body.setVelocities(v);
	const Invariants before = invariantsOf(body);

	btFemCrackState state;
	state.m_tets = body.getMesh().getTets();
	state.m_numNodes = body.getNumNodes();
	state.m_positions = body.getPositions();
	btFemCutFaces cuts;
	int cutsMade = 0;
	// Every face of the rest plane x = 0 (exact: box nodes lie on it), cut one after another.
	for (int e = 0; e < body.getNumTets(); ++e)
		for (int f = 0; f < 4; ++f)
		{
			const std::vector<std::vector<int>> stars = btFemNodeStars(state.m_tets, state.totalNodes());
			bool onPlane = true;
			for (int k = 0; k < 4; ++k)
				if (k != f) onPlane = onPlane && std::abs(body.getMesh().getNode(state.originOf(state.m_tets[size_t(e)][size_t(k)])).x()) < 1e-6f;
			if (!onPlane || btFemTetAcross(state.m_tets, stars, e, f) < 0) continue;
			btFemCutAlongFace(state, cuts, e, f, body.getMesh().getNodes());
			++cutsMade;
		}
	ASSERT_GT(cutsMade, 0);
	btFemBodyAccess::replaceTopology(body, state.m_tets, state.m_copiedFrom);
	EXPECT_EQ(btFemCountComponents(body.getMesh().getTets(), body.getNumNodes()), 2);
	// The box has 5 x 4 x 3 nodes; each of the 4 x 3 on the plane got one copy.
	EXPECT_EQ(body.getNumNodes(), 5 * 4 * 3 + 4 * 3);

	const Invariants after = invariantsOf(body);
	EXPECT_LT(relative(before.m_mass, after.m_mass), 1e-12);
	EXPECT_LT(relative(before.m_restVolume, after.m_restVolume), 1e-12);
	EXPECT_LT(relative(before.m_volume, after.m_volume), 1e-9);
	EXPECT_LT(relative(before.m_kinetic, after.m_kinetic), 1e-9);
	EXPECT_LT(relative(before.m_elastic, after.m_elastic), 1e-9);
	EXPECT_LT((before.m_momentum - after.m_momentum).norm() / before.m_momentum.norm(), 1e-9);
	ASSERT_EQ(before.m_tetVolumes.size(), after.m_tetVolumes.size());
	for (size_t e = 0; e < before.m_tetVolumes.size(); ++e)
	{
		EXPECT_EQ(before.m_tetVolumes[e], after.m_tetVolumes[e]) << "tet " << e << " changed shape";
		EXPECT_LT(std::abs(before.m_tetEnergies[e] - after.m_tetEnergies[e]), 1e-9 * before.m_elastic + 1e-300) << "tet " << e;
	}
	// Each half holds half the box.
	double left = 0;
	for (int e = 0; e < body.getNumTets(); ++e)
	{
		btVector3 c(0, 0, 0);
		for (int n : body.getMesh().getTet(e)) c += body.getNodeRestPosition(n) / 4;
		if (c.x() < 0) left += body.getMesh().getTetVolume(e);
	}
	EXPECT_NEAR(left / after.m_restVolume, 0.5, 1e-9);
}

TEST(FemFracture, CallbackSeesEveryEventAfterTheRebuild)
{
	FemTestWorld w;
	btFemBody body(barMesh(2), barMaterial());
	w.m_world.addFemBody(&body);
	int calls = 0, lastNodes = body.getNumNodes();
	w.m_world.setFractureCallback([&](btFemDynamicsWorld&, btFemBody& b, const btFemFractureEvent& e) {
		++calls;
		EXPECT_EQ(b.getId(), e.m_bodyId);
		EXPECT_EQ(&b, &body);
		// The body is rebuilt before the callback: its nodes include this event's copies.
		EXPECT_GE(b.getNumNodes(), lastNodes + e.m_newNodes);
		lastNodes = b.getNumNodes();
		EXPECT_GE(e.m_stress, e.m_toughness);
		EXPECT_GT(e.m_newSurfaceArea, 0);
		EXPECT_NEAR(double(e.m_normal.length()), 1.0, 1e-6);
	});
	const std::vector<double> share = endLoadShares(body);
	for (int s = 0; s < 300 && body.getNumComponents() == 1; ++s)
	{
		const double traction = kToughness * (s + 1) * double(kH);
		for (size_t n = 0; n < share.size(); ++n)
			if (share[n] != 0) body.addNodeForceForSubstep(int(n), btVector3(0, 0, btScalar(traction * share[n])));
		w.step(1, kH);
	}
	EXPECT_GT(calls, 0);
	EXPECT_EQ(calls, int(w.m_world.getFractureEvents().size()));
	EXPECT_EQ(calls, body.getNumFractures());
}

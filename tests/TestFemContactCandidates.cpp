// The coupled solve reuses a candidate set while its steps stay inside the bounds the set was
// searched for (btFemContactCandidates.h). That is sound only if a set searched for bounds holds
// every primitive pair that a fresh search of any motion inside them finds: checked here on two
// soft boxes a hair apart over a static ground box, against fresh searches of random motions.
#include "FemContactTestUtil.h"
#include "step/btFemContactCandidates.h"
#include "step/btFemSubstep.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <gtest/gtest.h>

#include <random>
#include <set>
#include <tuple>

namespace
{
using Key = std::tuple<int, int, int, int, int, int, int, int, int, int, double, double, double>;

Key keyOf(const btFemContactPrimitive& p)
{
	return Key(int(p.m_kind), p.m_pair, p.m_bodyA, p.m_nodeA, p.m_edgeA[0], p.m_edgeA[1], p.m_bodyB, p.m_face[0], p.m_face[1], p.m_face[2],
			   p.m_static[0].x(), p.m_static[0].y(), p.m_static[0].z());
}

std::set<Key> keysOf(const std::vector<btFemContactPrimitive>& prims)
{
	std::set<Key> keys;
	for (const btFemContactPrimitive& p : prims) keys.insert(keyOf(p));
	return keys;
}

/// Uniform in [-r, r] per coordinate, for every node of every body.
std::vector<Eigen::VectorXd> randomMotion(const btFemStepContext& ctx, double r, std::mt19937& rng)
{
	std::uniform_real_distribution<double> u(-r, r);
	std::vector<Eigen::VectorXd> d(ctx.m_bodies.size());
	for (size_t b = 0; b < d.size(); ++b)
	{
		d[b].resize(ctx.m_bodies[b].m_x.size());
		for (Eigen::Index k = 0; k < d[b].size(); ++k) d[b][k] = u(rng);
	}
	return d;
}
}  // namespace

TEST(FemContactCandidates, SetSearchedForBoundsHoldsEveryMotionInsideThem)
{
	FemTestWorld w;
	btBoxShape groundShape(btVector3(1, 1, 0.1f));
	btRigidBody ground(btRigidBody::btRigidBodyConstructionInfo(0, nullptr, &groundShape));
	ground.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0, -0.1f)));
	RigidInWorld keep(w.m_world, &ground);
	const btFemMaterial material(1e5f, 0.3f, 1000, 0.0f, 0.0f);
	// 0.2 m boxes of 3 cells: mean edge ~0.08 m, dhat ~8e-4 m; 3e-4 m gaps: upper to lower, lower to the ground.
	auto lower = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}, material, btVector3(0, 0, 0.1003f), "lower");
	auto upper = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}, material, btVector3(0.05f, 0.02f, 0.3006f), "upper");
	w.m_world.addFemBody(lower.get());
	w.m_world.addFemBody(upper.get());

	btFemStepContext ctx;
	ctx.m_h = 1.0 / 60;
	ctx.m_gravity = btVector3(0, 0, 0);
	ctx.m_world = &w.m_world;
	ctx.m_settings = &w.m_world.getContactSettings();
	btFemSurfaceCache surfaces;
	btFemGatherBodies(ctx, {lower.get(), upper.get()}, surfaces);
	btFemPredict(ctx);
	btFemFindBodyPairs(ctx);
	ASSERT_EQ(ctx.m_pairs.size(), 2u) << "box-box, and the lower box against the ground";
	for (const btFemStepBody& b : ctx.m_bodies) ASSERT_TRUE(b.m_inContact);

	// Motions and margins of a fair part of an edge (0.067 m), so that nodes pass over faces and
	// the pairs change from one motion to the next.
	const double edge = ctx.m_bodies[0].m_meanEdge, margin = 0.1 * edge;
	std::mt19937 rng(7);
	std::vector<Eigen::VectorXd> start(ctx.m_bodies.size());
	for (size_t b = 0; b < start.size(); ++b) start[b] = ctx.m_bodies[b].m_x;

	int trials = 0, nonEmpty = 0, changed = 0;
	std::vector<btFemContactPrimitive> atStart;
	btFemFindCandidates(ctx, std::vector<Eigen::VectorXd>(ctx.m_bodies.size()), atStart);
	const std::set<Key> startKeys = keysOf(atStart);
	for (int search = 0; search < 5; ++search)
	{
		for (size_t b = 0; b < start.size(); ++b) ctx.m_bodies[b].m_x = start[b];
		const std::vector<Eigen::VectorXd> motion = randomMotion(ctx, 0.3 * edge, rng);
		btFemCandidateBounds bounds;
		btFemSweptBounds(ctx, motion, margin, bounds);
		std::vector<btFemContactPrimitive> covering;
		btFemFindCandidates(ctx, bounds, motion, covering);
		const std::set<Key> held = keysOf(covering);
		for (int trial = 0; trial < 20; ++trial, ++trials)
		{
			// An iterate somewhere along the motion, moved by up to half the margin, and a step of
			// up to half the margin from it: inside the bounds.
			const double along = std::uniform_real_distribution<double>(0, 1)(rng);
			const std::vector<Eigen::VectorXd> shift = randomMotion(ctx, 0.5 * margin, rng);
			const std::vector<Eigen::VectorXd> step = randomMotion(ctx, 0.499 * margin, rng);
			for (size_t b = 0; b < start.size(); ++b) ctx.m_bodies[b].m_x = start[b] + along * motion[b] + shift[b];
			ASSERT_TRUE(btFemBoundsCover(ctx, bounds, step)) << "search " << search << ", trial " << trial;
			std::vector<btFemContactPrimitive> fresh;
			btFemFindCandidates(ctx, step, fresh);
			nonEmpty += fresh.empty() ? 0 : 1;
			changed += keysOf(fresh) != startKeys ? 1 : 0;
			for (const btFemContactPrimitive& p : fresh)
				ASSERT_TRUE(held.count(keyOf(p))) << "search " << search << ", trial " << trial << ": kind " << int(p.m_kind) << " of pair " << p.m_pair
												  << " found fresh but not in the set searched for the bounds";
			// Leaving the bounds by a hair on one coordinate is seen.
			std::vector<Eigen::VectorXd> out = step;
			const size_t b = size_t(trial) % out.size();
			out[b][0] = bounds.m_hi[b][0] - ctx.m_bodies[b].m_x[0] + 1e-9;
			EXPECT_FALSE(btFemBoundsCover(ctx, bounds, out));
		}
	}
	EXPECT_EQ(trials, 100);
	EXPECT_GE(nonEmpty, 90) << "the motions should bring the boxes within dhat of each other and the ground";
	EXPECT_GT(changed, 50) << "the fresh sets should differ from the search at the start";
}

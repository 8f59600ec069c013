// Penalty regions of the guide path (issue 14, re-planning after a stall): the search keeps out of
// them, they accumulate, and they never make the start or the goal invalid.
#include "PlannerTestScenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace
{
/// Where the path crosses the plates' height y = 1 (x of the first crossing).
double crossingX(const std::vector<btVector3>& path)
{
	for (size_t i = 1; i < path.size(); ++i)
	{
		const double y0 = double(path[i - 1].y()) - 1, y1 = double(path[i].y()) - 1;
		if ((y0 <= 0) != (y1 <= 0))
		{
			const double t = y0 / (y0 - y1);
			return double(path[i - 1].x()) + t * double(path[i].x() - path[i - 1].x());
		}
	}
	return NAN;
}

/// Nearest approach of the polyline to a point (independent of the planner's own geometry).
double nearestApproach(const std::vector<btVector3>& path, const btVector3& c) { return pointPolylineDistance(c, path); }

/// A passage between the plates is a slot 0.6 deep in z: three balls of radius 0.15 at z = -0.2,
/// 0, 0.2 close it for a point (between two balls one still reaches 0.11 in x from the centre).
const btScalar kSlotZ[3] = {-0.2f, 0, 0.2f};

void penaliseSlot(btFemGuidePathPlanner& planner, double x)
{
	for (btScalar z : kSlotZ) planner.addPenaltyRegion(btVector3(btScalar(x), 1, z), 0.15);
}

double nearestApproachToSlot(const std::vector<btVector3>& path, double x)
{
	double best = HUGE_VAL;
	for (btScalar z : kSlotZ) best = std::min(best, nearestApproach(path, btVector3(btScalar(x), 1, z)));
	return best;
}
}  // namespace

// makeParallelPlates(1e3): plates 1000 times stiffer than the robot, so not shrunk at all. They
// span |x| in [0.1, 1.1] at y = 1; the ways up are the 0.2 wide centre gap and the 0.1 wide
// passages at |x| in [1.1, 1.2] beside their outer ends.
TEST(PlannerReplan, APenaltyOnTheOnlyShortRouteSendsThePathAnotherWay)
{
	PlannerScene scene = makeParallelPlates(1e3);
	auto planner = scene.makePlanner();
	const btFemGuidePathResult before = planner.plan(scene.m_goal);
	ASSERT_TRUE(before.found) << before.error;
	EXPECT_LT(std::abs(crossingX(before.path)), 0.1);  // through the centre gap

	penaliseSlot(planner, 0);
	const btFemGuidePathResult after = planner.plan(scene.m_goal);
	ASSERT_TRUE(after.found) << after.error;
	EXPECT_GE(nearestApproachToSlot(after.path, 0), 0.15 - 1e-5);
	EXPECT_GT(std::abs(crossingX(after.path)), 1.1);  // beside an outer end
	EXPECT_TRUE(planner.isPathFree(after.path));      // still clear of the plates
	// Round a plate's end: at least up and 1.1 m across and back, against about 2 m straight up.
	EXPECT_GT(after.length, before.length + 1.0);
	EXPECT_EQ(after.path.front(), planner.getControlPoint());
	EXPECT_EQ(after.path.back(), scene.m_goal);
}

TEST(PlannerReplan, PenaltiesAccumulateUntilCleared)
{
	PlannerScene scene = makeParallelPlates(1e3);
	btFemGuidePathSettings settings = heuristicSettings();
	settings.m_timeLimit = 0.25;  // the last search has no path and runs to the limit
	auto planner = scene.makePlanner(settings);
	const btFemGuidePathResult first = planner.plan(scene.m_goal);
	penaliseSlot(planner, 0);
	const btFemGuidePathResult second = planner.plan(scene.m_goal);
	ASSERT_TRUE(second.found) << second.error;
	const double side = crossingX(second.path);
	ASSERT_GT(std::abs(side), 1.1);
	// Penalise that passage too: the third path takes the other one, and keeps out of every ball.
	const double passage = side > 0 ? 1.15 : -1.15;
	penaliseSlot(planner, passage);
	EXPECT_EQ(planner.getNumPenaltyRegions(), 6);
	const btFemGuidePathResult third = planner.plan(scene.m_goal);
	ASSERT_TRUE(third.found) << third.error;
	EXPECT_GT(std::abs(crossingX(third.path)), 1.1);
	EXPECT_LT(crossingX(third.path) * side, 0) << "the same side again";
	EXPECT_GE(nearestApproachToSlot(third.path, 0), 0.15 - 1e-5);
	EXPECT_GE(nearestApproachToSlot(third.path, passage), 0.15 - 1e-5);
	// Every way up penalised: no path, and the message says why.
	penaliseSlot(planner, -passage);
	const btFemGuidePathResult none = planner.plan(scene.m_goal);
	EXPECT_FALSE(none.found);
	EXPECT_EQ(none.status, btFemGuidePathStatus::NoPath);
	EXPECT_NE(none.error.find("9 penalty region"), std::string::npos) << none.error;
	// Cleared: the first path again (same seed, same obstacles).
	planner.clearPenaltyRegions();
	EXPECT_EQ(planner.getNumPenaltyRegions(), 0);
	const btFemGuidePathResult again = planner.plan(scene.m_goal);
	ASSERT_TRUE(again.found) << again.error;
	EXPECT_EQ(again.path, first.path);
}

TEST(PlannerReplan, APenaltyHoldingTheStartOrTheGoalDoesNotMakeThemInvalid)
{
	PlannerScene scene = makeParallelPlates(1e3);
	auto planner = scene.makePlanner();
	const btVector3 start = planner.getControlPoint();
	// The robot stalled inside the ball: the path leaves, but never goes deeper into it than the start.
	const btVector3 centre = start + btVector3(0, 0.1f, 0);
	planner.addPenaltyRegion(centre, 0.3);
	const btFemGuidePathResult r = planner.plan(scene.m_goal);
	ASSERT_TRUE(r.found) << r.error;
	EXPECT_EQ(r.path.front(), start);
	EXPECT_GE(nearestApproach(r.path, centre), 0.1 - 1e-4);
	// Without the ball the path goes straight up through it (the gap is right above the start).
	PlannerScene plain = makeParallelPlates(1e3);
	EXPECT_LT(nearestApproach(plain.makePlanner().plan(plain.m_goal).path, centre), 0.01);
	// The goal inside another ball: still reached, exactly.
	planner.addPenaltyRegion(scene.m_goal + btVector3(0.05f, 0, 0), 0.2);
	const btFemGuidePathResult g = planner.plan(scene.m_goal);
	ASSERT_TRUE(g.found) << g.error;
	EXPECT_EQ(g.path.back(), scene.m_goal);
	// A penalty is no obstacle: the point queries ignore it.
	EXPECT_TRUE(planner.isPointFree(centre));
}

TEST(PlannerReplan, BadPenaltyRegionsAreRefusedWithAMessage)
{
	PlannerScene scene = makeParallelPlates(1e3);
	auto planner = scene.makePlanner();
	for (double radius : {0.0, -0.1, double(NAN), double(INFINITY)})
	{
		try
		{
			planner.addPenaltyRegion(btVector3(0, 1, 0), radius);
			ADD_FAILURE() << "radius " << radius << " accepted";
		}
		catch (const btFemError& e)
		{
			EXPECT_NE(std::string(e.what()).find("radius"), std::string::npos) << e.what();
		}
	}
	try
	{
		planner.addPenaltyRegion(btVector3(btScalar(INFINITY), 1, 0), 0.1);
		ADD_FAILURE() << "an infinite centre accepted";
	}
	catch (const btFemError& e)
	{
		EXPECT_NE(std::string(e.what()).find("centre"), std::string::npos) << e.what();
	}
	EXPECT_EQ(planner.getNumPenaltyRegions(), 0);
}

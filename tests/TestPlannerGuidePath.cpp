// Guide path (paper III.A): OMPL planning for a point among shrunk FEM obstacles.
#include "PlannerTestScenes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace
{
/// A wall of extents (0.1, 2, 2) at x = 0 filling the whole cross-section of the bounds
/// [-1, 1] x [-1, 1] x [-1, 1], between a start at x = -0.8 and a goal at x = +0.8.
/// wallStiffness = E_wall / E_robot.
struct WallScene
{
	btFemBody m_robot{btFemTetMesh::sphere(btScalar(0.1), 3), btFemMaterial(btScalar(1e5), btScalar(0.3), btScalar(1000))};
	btFemBody m_wall;
	btVector3 m_start{-0.8f, 0.1f, -0.2f}, m_goal{0.8f, -0.1f, 0.3f};
	btVector3 m_min{-1, -1, -1}, m_max{1, 1, 1};

	explicit WallScene(double wallStiffness, btScalar halfHeight = 1)
		: m_wall(btFemTetMesh::box(btVector3(0.05f, halfHeight, 1), {1, 8, 8}),
				 btFemMaterial(btScalar(1e5 * wallStiffness), btScalar(0.3), btScalar(1000)))
	{
		m_wall.setName("wall");
		m_robot.transform(btTransform(btQuaternion::getIdentity(), m_start));
	}
	btFemGuidePathPlanner planner(const btFemGuidePathSettings& settings = heuristicSettings())
	{
		return btFemGuidePathPlanner(&m_robot, {&m_wall}, m_min, m_max, settings);
	}
};

/// Independent slab test: does segment a-b touch the box [lo, hi]?
bool segmentTouchesBox(const btVector3& a, const btVector3& b, const btVector3& lo, const btVector3& hi)
{
	double t0 = 0, t1 = 1;
	for (int k = 0; k < 3; ++k)
	{
		const double d = double(b[k] - a[k]);
		if (std::abs(d) < 1e-12)
		{
			if (a[k] < lo[k] || a[k] > hi[k]) return false;
			continue;
		}
		double ta = (double(lo[k]) - a[k]) / d, tb = (double(hi[k]) - a[k]) / d;
		if (ta > tb) std::swap(ta, tb);
		t0 = std::max(t0, ta);
		t1 = std::min(t1, tb);
		if (t0 > t1) return false;
	}
	return true;
}

bool pathTouchesBox(const std::vector<btVector3>& path, const btVector3& lo, const btVector3& hi)
{
	for (size_t i = 1; i < path.size(); ++i)
		if (segmentTouchesBox(path[i - 1], path[i], lo, hi)) return true;
	return false;
}

void expectEndpoints(const btFemGuidePathResult& r, const btVector3& start, const btVector3& goal)
{
	ASSERT_TRUE(r.found) << r.error;
	ASSERT_GE(r.path.size(), 2u);
	EXPECT_EQ(r.path.front(), start);
	EXPECT_EQ(r.path.back(), goal);
}
}  // namespace

TEST(PlannerGuidePath, AvoidsAVeryStiffObstacle)
{
	// The wall leaves a 0.3 high opening at the top (y in [0.7, 1]); a rigid wall must be gone around.
	WallScene scene(1e3, btScalar(0.85));
	scene.m_wall.transform(btTransform(btQuaternion::getIdentity(), btVector3(0, -0.15f, 0)));
	auto planner = scene.planner();
	const btFemGuidePathResult r = planner.plan(scene.m_start, scene.m_goal);
	expectEndpoints(r, scene.m_start, scene.m_goal);
	EXPECT_TRUE(planner.isPathFree(r.path));
	// Geometric truth, independent of the planner: no segment touches the wall's box.
	EXPECT_FALSE(pathTouchesBox(r.path, btVector3(-0.05f, -1, -1), btVector3(0.05f, 0.7f, 1)));
	double highest = -1;
	for (const btVector3& p : r.path) highest = std::max(highest, double(p.y()));
	EXPECT_GT(highest, 0.7);  // it went over the top
	EXPECT_GT(r.length, double((scene.m_goal - scene.m_start).length()));
}

TEST(PlannerGuidePath, MayCrossAVerySoftObstacle)
{
	// The same wall filling the whole cross-section, a thousand times softer than the robot: it is
	// shrunk away from the bounds, and the path goes through where the wall was.
	WallScene scene(1e-3);
	auto planner = scene.planner();
	const btFemGuidePathResult r = planner.plan(scene.m_start, scene.m_goal);
	expectEndpoints(r, scene.m_start, scene.m_goal);
	EXPECT_TRUE(planner.isPathFree(r.path));
	EXPECT_TRUE(pathTouchesBox(r.path, btVector3(-0.05f, -1, -1), btVector3(0.05f, 1, 1)));
}

TEST(PlannerGuidePath, UnreachableGoalIsAClearFailure)
{
	// The rigid wall fills the cross-section: there is no way through within any time.
	WallScene scene(1e3);
	btFemGuidePathSettings settings = heuristicSettings();
	settings.m_timeLimit = 0.05;
	auto planner = scene.planner(settings);
	const btFemGuidePathResult r = planner.plan(scene.m_start, scene.m_goal);
	EXPECT_FALSE(r.found);
	EXPECT_EQ(r.status, btFemGuidePathStatus::NoPath);
	EXPECT_TRUE(r.path.empty());
	EXPECT_NE(r.error.find("no guide path in 0.05 s"), std::string::npos) << r.error;
	EXPECT_GE(r.planningTime, 0.05);
	EXPECT_LT(r.planningTime, 1.0);
}

TEST(PlannerGuidePath, InvalidStartAndGoalAreReportedBeforePlanning)
{
	WallScene scene(1e3);
	btFemGuidePathSettings settings = heuristicSettings();
	settings.m_timeLimit = 5;  // planning would take this long; the checks must not
	auto planner = scene.planner(settings);

	btFemGuidePathResult r = planner.plan(btVector3(0, 0.2f, 0.1f), scene.m_goal);  // inside the rigid wall
	EXPECT_FALSE(r.found);
	EXPECT_EQ(r.status, btFemGuidePathStatus::InvalidStart);
	EXPECT_NE(r.error.find("start"), std::string::npos) << r.error;
	EXPECT_NE(r.error.find("'wall'"), std::string::npos) << r.error;
	EXPECT_LT(r.planningTime, 0.5);

	r = planner.plan(scene.m_start, btVector3(0.5f, 1.5f, 0));  // above the bounds
	EXPECT_EQ(r.status, btFemGuidePathStatus::InvalidGoal);
	EXPECT_NE(r.error.find("outside the bounds"), std::string::npos) << r.error;
	EXPECT_LT(r.planningTime, 0.5);

	r = planner.plan(btVector3(-2, 0, 0), scene.m_goal);
	EXPECT_EQ(r.status, btFemGuidePathStatus::InvalidStart);
	EXPECT_NE(r.error.find("outside the bounds"), std::string::npos) << r.error;

	r = planner.plan(scene.m_start, btVector3(0.01f, -0.5f, 0.5f));  // goal inside the wall
	EXPECT_EQ(r.status, btFemGuidePathStatus::InvalidGoal);
	EXPECT_NE(r.error.find("'wall'"), std::string::npos) << r.error;
	EXPECT_TRUE(r.path.empty());
}

TEST(PlannerGuidePath, ThePathStartsAtTheControlPoint)
{
	PlannerScene scene = makeParallelPlates();
	auto planner = scene.makePlanner();
	// The control node is the node nearest the ball's centre (its placement: the origin).
	const int control = planner.getControlNode();
	for (int i = 0; i < scene.m_robot->getNumNodes(); ++i)
		EXPECT_LE(scene.m_robot->getNodePosition(control).length(), scene.m_robot->getNodePosition(i).length() + 1e-6);
	const btFemGuidePathResult r = planner.plan(scene.m_goal);
	expectEndpoints(r, scene.m_robot->getNodePosition(control), scene.m_goal);
	EXPECT_TRUE(planner.isPathFree(r.path));
	EXPECT_GT(r.planningTime, 0);
}

TEST(PlannerGuidePath, SameSeedGivesTheIdenticalPath)
{
	PlannerScene scene = makeParallelPlates(100);  // plates stiffer than the robot: little shrink
	btFemGuidePathSettings settings = heuristicSettings();
	settings.m_seed = 7;
	auto first = scene.makePlanner(settings);
	const btFemGuidePathResult a = first.plan(scene.m_goal);
	const btFemGuidePathResult b = first.plan(scene.m_goal);
	auto second = scene.makePlanner(settings);
	const btFemGuidePathResult c = second.plan(scene.m_goal);
	ASSERT_TRUE(a.found) << a.error;
	EXPECT_EQ(a.path, b.path);
	EXPECT_EQ(a.path, c.path);
}

TEST(PlannerGuidePath, DifferentSeedsGiveValidPaths)
{
	// Over the rigid wall with an opening at the top: a detour through random milestones.
	WallScene scene(1e3, btScalar(0.85));
	scene.m_wall.transform(btTransform(btQuaternion::getIdentity(), btVector3(0, -0.15f, 0)));
	std::vector<std::vector<btVector3>> paths;
	for (unsigned int seed = 1; seed <= 6; ++seed)
	{
		btFemGuidePathSettings settings = heuristicSettings();
		settings.m_seed = seed;
		auto planner = scene.planner(settings);
		const btFemGuidePathResult r = planner.plan(scene.m_start, scene.m_goal);
		expectEndpoints(r, scene.m_start, scene.m_goal);
		EXPECT_TRUE(planner.isPathFree(r.path)) << "seed " << seed;
		EXPECT_FALSE(pathTouchesBox(r.path, btVector3(-0.05f, -1, -1), btVector3(0.05f, 0.7f, 1))) << "seed " << seed;
		paths.push_back(r.path);
	}
	// The seed does drive the sampling: not every seed gives the same path.
	int distinct = 1;
	for (size_t i = 1; i < paths.size(); ++i)
		if (std::find(paths.begin(), paths.begin() + long(i), paths[i]) == paths.begin() + long(i)) ++distinct;
	EXPECT_GE(distinct, 2);
}

TEST(PlannerGuidePath, AnyOmplGeometricPlannerByName)
{
	PlannerScene scene = makeParallelPlates();
	for (const char* name : {"RRTConnect", "RRT", "RRTstar", "PRMstar", "LazyPRM", "BITstar", "KPIECE1", "EST"})
	{
		btFemGuidePathSettings settings = heuristicSettings();
		settings.m_plannerName = name;
		settings.m_timeLimit = 2;
		auto planner = scene.makePlanner(settings);
		const btFemGuidePathResult r = planner.plan(scene.m_goal);
		expectEndpoints(r, planner.getControlPoint(), scene.m_goal);
		EXPECT_TRUE(planner.isPathFree(r.path)) << name;
		EXPECT_LT(r.planningTime, 1.0) << name << " must stop at its first solution";
	}
	btFemGuidePathSettings bad = heuristicSettings();
	bad.m_plannerName = "NoSuchPlanner";
	EXPECT_THROW(scene.makePlanner(bad), btFemError);
}

TEST(PlannerGuidePath, EveryListedPlannerFindsAValidReproduciblePath)
{
	// The whole name list on the spheres scene (a detour is needed): found, valid, and the same
	// path again on a second plan() with the same seed.
	PlannerScene scene = makeSpheres();
	const std::vector<std::string> names = btFemGuidePathPlanner::getAvailablePlanners();
	EXPECT_GE(names.size(), 30u);
	for (const std::string& name : names)
	{
		btFemGuidePathSettings settings = heuristicSettings();
		settings.m_plannerName = name;
		settings.m_timeLimit = 5;
		auto planner = scene.makePlanner(settings);
		const btFemGuidePathResult a = planner.plan(scene.m_goal);
		const btFemGuidePathResult b = planner.plan(scene.m_goal);
		expectEndpoints(a, planner.getControlPoint(), scene.m_goal);
		EXPECT_TRUE(planner.isPathFree(a.path)) << name;
		EXPECT_EQ(a.path, b.path) << name;
		EXPECT_LT(a.planningTime, 2.0) << name << " must stop at its first solution";
	}
}

TEST(PlannerGuidePath, RrtConnectIsReproducibleToo)
{
	PlannerScene scene = makeSpheres();
	btFemGuidePathSettings settings = heuristicSettings();
	settings.m_plannerName = "RRTConnect";
	settings.m_seed = 3;
	auto planner = scene.makePlanner(settings);
	const btFemGuidePathResult a = planner.plan(scene.m_goal);
	const btFemGuidePathResult b = planner.plan(scene.m_goal);
	ASSERT_TRUE(a.found) << a.error;
	EXPECT_EQ(a.path, b.path);
}

TEST(PlannerGuidePath, PaperScenesPlanValidPaths)
{
	std::vector<PlannerScene> scenes;
	scenes.push_back(makeParallelPlates());
	scenes.push_back(makeParallelPlates(100));
	scenes.push_back(makeOffsetPlates());
	scenes.push_back(makeSpheres());
	for (PlannerScene& scene : scenes)
	{
		auto planner = scene.makePlanner();
		const btFemGuidePathResult r = planner.plan(scene.m_goal);
		expectEndpoints(r, planner.getControlPoint(), scene.m_goal);
		EXPECT_TRUE(planner.isPathFree(r.path)) << scene.m_name;
		// Interpolated for the follower: no piece longer than 1/100 of the bounds diagonal.
		const double step = double((scene.m_boundsMax - scene.m_boundsMin).length()) / 100;
		for (size_t i = 1; i < r.path.size(); ++i) EXPECT_LE((r.path[i] - r.path[i - 1]).length(), step * (1 + 1e-5));
	}
}

TEST(PlannerGuidePath, RigidClosedPlatesAreGoneAroundThroughTheNarrowPassage)
{
	// The plates touch over x in [-1, 1] and fill z: the only way up is past an outer end (|x| > 1).
	PlannerScene scene = makeClosedRigidPlates();
	auto planner = scene.makePlanner();
	const btFemGuidePathResult r = planner.plan(scene.m_goal);
	expectEndpoints(r, planner.getControlPoint(), scene.m_goal);
	EXPECT_TRUE(planner.isPathFree(r.path));
	EXPECT_FALSE(pathTouchesBox(r.path, btVector3(-1, 0.975f, -0.3f), btVector3(1, 1.025f, 0.3f)));
	double widest = 0;
	for (const btVector3& p : r.path) widest = std::max(widest, double(std::abs(p.x())));
	EXPECT_GT(widest, 1.0);
}

TEST(PlannerGuidePath, SoftPlatesOpenTheGapStiffPlatesDoNot)
{
	// Shrinking as the paper wants it: with soft plates the point between them at the gap's edge
	// (0.12 from the centre line, inside the right plate) is free; with rigid plates it is solid.
	PlannerScene soft = makeParallelPlates(0.01), rigid = makeParallelPlates(1e3);
	const btVector3 inRightPlate(0.12f, 1.0f, 0);
	EXPECT_TRUE(soft.makePlanner().isPointFree(inRightPlate));
	EXPECT_FALSE(rigid.makePlanner().isPointFree(inRightPlate));
}

TEST(PlannerGuidePath, BadArgumentsThrow)
{
	PlannerScene scene = makeParallelPlates();
	EXPECT_THROW(btFemGuidePathPlanner(nullptr, scene.m_obstacles, scene.m_boundsMin, scene.m_boundsMax), btFemError);
	EXPECT_THROW(btFemGuidePathPlanner(scene.m_robot, {nullptr}, scene.m_boundsMin, scene.m_boundsMax), btFemError);
	EXPECT_THROW(btFemGuidePathPlanner(scene.m_robot, scene.m_obstacles, scene.m_boundsMax, scene.m_boundsMin), btFemError);
	btFemGuidePathSettings settings = heuristicSettings();
	settings.m_timeLimit = 0;
	EXPECT_THROW(scene.makePlanner(settings), btFemError);
	// The robot in the obstacle list (world.getFemBodies()) is skipped, not planned around.
	std::vector<btFemBody*> all = scene.m_obstacles;
	all.push_back(scene.m_robot);
	btFemGuidePathPlanner planner(scene.m_robot, all, scene.m_boundsMin, scene.m_boundsMax, heuristicSettings());
	EXPECT_EQ(planner.getNumObstacles(), 2);
}

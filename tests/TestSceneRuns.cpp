// The paper's experiments run end to end (no rendering): goal reached, nothing penetrates,
// volumes kept, and who deforms matches the stiffness ratio (Figs. 1-4).
#include "scene/SceneRunner.h"
#include "ReleasePassOnly.h"
#include "scene/SceneWorld.h"

#include "SceneTestUtil.h"

#include <BulletFEM/btFemError.h>
#include <gtest/gtest.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

namespace
{
nlohmann::json run(const std::string& name, int threads = -1, std::vector<Eigen::VectorXd>* finalPositions = nullptr)
{
	SceneRunOptions options;
	options.m_render = false;
	options.m_quiet = true;
	options.m_numThreads = threads;
	options.m_finalPositions = finalPositions;
	return runScene(loadSceneFile(std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/" + name + ".json"), options);
}

void expectAccepted(const nlohmann::json& m)
{
	ASSERT_TRUE(m["planning"]["found"].get<bool>()) << m["planning"]["error"];
	EXPECT_TRUE(m["outcome"]["goal_reached"].get<bool>()) << m.dump(1);
	EXPECT_LT(m["contact"]["max_penetration_m"].get<double>(), m["checks"]["penetration_limit_m"].get<double>());
	for (const auto& entry : m["volume"]["max_relative_change"].items()) EXPECT_LT(entry.value().get<double>(), 0.01) << entry.key();
	EXPECT_FALSE(m["stability"]["nan"].get<bool>());
	EXPECT_TRUE(m["passed"].get<bool>()) << m["failures"];
}

double strain(const nlohmann::json& m, const char* body) { return m["deformation"]["peak_rms_strain"][body].get<double>(); }
}  // namespace

// Defect 11 (issue 13): the limit came from the robot's deformed bounding box at the end of the
// run. It must be 1e-3 of the robot's rest size, whatever the run did to the robot.
TEST(SceneRuns, PenetrationLimitIsTakenFromTheRobotsRestSize)
{
	const SceneDescription scene = loadSceneFile(std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/parallel_plates_soft_robot.json");
	size_t robot = 0;
	while (!scene.m_bodies[robot].m_robot) ++robot;
	const btFemTetMesh rest = SceneWorld::buildMesh(scene, robot);  // the sphere is not rotated: the placement keeps its box
	btVector3 lo = rest.getNode(0), hi = lo;
	for (int i = 1; i < rest.getNumNodes(); ++i) lo.setMin(rest.getNode(i)), hi.setMax(rest.getNode(i));
	const double expected = 1e-3 * double((hi - lo).length());
	SceneRunOptions options;
	options.m_render = false;
	options.m_quiet = true;
	options.m_duration = 2.0;  // in the gap, squeezed
	const nlohmann::json m = runScene(scene, options);
	EXPECT_NEAR(m["checks"]["penetration_limit_m"].get<double>(), expected, 1e-9 * expected);
}

namespace
{
const char* kRobotInsideWall = R"({
  "name": "inside", "bounds": {"min": [-1, -1, -1], "max": [1, 1, 1]}, "duration": 2,
  "bodies": [{"name": "probe", "robot": true, "mesh": {"generator": "sphere", "radius": 0.1, "resolution": 3}, "position": [POS, 0, 0],
              "material": {"youngs_modulus": 1e4, "poisson_ratio": 0.3, "density": 1000}},
             {"name": "wall", "mesh": {"generator": "box", "half_extents": [0.1, 0.3, 0.3], "cells": [2, 4, 4]}, "position": [0.2, 0, 0],
              "fixed": [{"min": [0, -1, -1], "max": [0.4, 1, 1]}],
              "material": {"youngs_modulus": 1e4, "poisson_ratio": 0.3, "density": 1000}}],
  "goal": [-0.6, 0, 0]
})";

void expectStartsInsideError(const std::string& position)
{
	std::string text = kRobotInsideWall;
	text.replace(text.find("POS"), 3, position);
	const SceneDescription scene = parseScene(text, "inside.json");
	SceneRunOptions options;
	options.m_render = false;
	options.m_quiet = true;
	const auto start = std::chrono::steady_clock::now();
	try
	{
		runScene(scene, options);
		FAIL() << "a robot placed inside 'wall' (x = " << position << ") was accepted";
	}
	catch (const btFemError& e)
	{
		const std::string what = e.what();
		EXPECT_NE(what.find("inside.json"), std::string::npos) << what;
		EXPECT_NE(what.find("'probe'"), std::string::npos) << what;
		EXPECT_NE(what.find("'wall'"), std::string::npos) << what;
	}
	EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0) << "reported only after simulating";
}
}  // namespace

// Defect 7 (issue 13): a robot placed inside an obstacle was planned and simulated for the whole
// duration; the failure named only the symptoms. It is an error naming both, before simulating.
TEST(SceneRuns, RobotPlacedInsideAnObstacleIsAnErrorNamingBoth)
{
	expectStartsInsideError("0.2");   // the robot's centre inside the wall
	expectStartsInsideError("0.05");  // half of it inside: the control point is outside the (shrunk) wall
}

// Issue 13: a soft robot pushed between two soft organs that rest under gravity on a rigid
// ground plane. It reaches the goal, nothing sinks into the ground or the organs, and the organs
// give way: with the robot between them they hold more elastic energy than settled on their own.
TEST(SceneRuns, OrgansOnTheGroundLetTheRobotThrough)
{
	BULLETFEM_RELEASE_PASS_ONLY("SceneRuns.Spheres and the other coarse scenes (the same scene runner)");
	char dir[] = "/tmp/bulletfem_organs_XXXXXX";
	ASSERT_NE(mkdtemp(dir), nullptr);
	SceneRunOptions options;
	options.m_outDir = dir;
	options.m_render = false;
	options.m_quiet = true;
	const nlohmann::json m = runScene(loadSceneFile(std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/organs.json"), options);
	expectAccepted(m);
	EXPECT_EQ(m["rigid_bodies"]["ground"]["motion"], "static");
	EXPECT_EQ(m["rigid_bodies"]["ground"]["moved_m"].get<double>(), 0.0);

	std::ifstream in(std::string(dir) + "/series.csv");
	std::string line;
	ASSERT_TRUE(std::getline(in, line));
	const std::vector<std::string> header = splitCsv(line);
	const auto column = [&](const std::string& name) { return size_t(std::find(header.begin(), header.end(), name) - header.begin()); };
	std::vector<std::vector<double>> rows;
	while (std::getline(in, line))
	{
		rows.emplace_back();
		for (const std::string& cell : splitCsv(line)) rows.back().push_back(std::strtod(cell.c_str(), nullptr));
	}
	// Settled: t = 1 s, the robot still 10 cm before the organs' middle. Between: the frames whose
	// control point is within the robot's radius (3 cm) of the middle (z = 0), and the most any
	// organ holds there. Not the one frame nearest z = 0: the organs ring as the robot slips
	// through (their energy swings by 10 % between frames), and which phase that frame catches
	// moved it from 1.075 to 1.045 of settled between runs whose substeps start the coupled solve
	// at different points (btFemContactSettings::m_startFromTrend); the peak was 1.11-1.14 in both.
	const size_t t = column("time_s"), z = column("control_z");
	ASSERT_LT(z, header.size());
	size_t settled = 0;
	for (size_t r = 0; r < rows.size(); ++r)
		if (std::abs(rows[r][t] - 1.0) < std::abs(rows[settled][t] - 1.0)) settled = r;
	const double robotRadius = 0.03;
	for (const char* organ : {"left_organ", "right_organ"})
	{
		const size_t e = column(std::string("elastic_J_") + organ);
		ASSERT_LT(e, header.size()) << organ;
		double peak = 0, peakTime = 0;
		for (const std::vector<double>& row : rows)
			if (std::abs(row[z]) < robotRadius && row[e] > peak)
			{
				peak = row[e];
				peakTime = row[t];
			}
		EXPECT_GT(peak, 1.05 * rows[settled][e]) << organ << " peaks at t = " << peakTime << " s vs settled at " << rows[settled][t] << " s";
	}
	std::system((std::string("rm -rf '") + dir + "'").c_str());
}

TEST(SceneRuns, ParallelPlatesStiffRobotBendsThePlates)
{
	const nlohmann::json m = run("parallel_plates");
	expectAccepted(m);
	EXPECT_GT(strain(m, "left_plate"), 2 * strain(m, "robot"));
	EXPECT_GT(strain(m, "right_plate"), 2 * strain(m, "robot"));
}

TEST(SceneRuns, ParallelPlatesSoftRobotSqueezes)
{
	// Fig. 2: plates much stiffer than the robot, so the robot, not the plates, deforms.
	const nlohmann::json m = run("parallel_plates_soft_robot");
	ASSERT_TRUE(m["planning"]["found"].get<bool>()) << m["planning"]["error"];
	EXPECT_FALSE(m["stability"]["nan"].get<bool>());
	EXPECT_GT(strain(m, "robot"), 2 * strain(m, "left_plate"));
	EXPECT_GT(strain(m, "robot"), 2 * strain(m, "right_plate"));
}

// The soft robot squeezes through a gap 10 % narrower than itself (docs/results.md says which
// narrower gaps and stronger pushes still stall).
TEST(SceneRuns, ParallelPlatesSoftRobotReachesTheGoal) { expectAccepted(run("parallel_plates_soft_robot")); }

TEST(SceneRuns, OffsetPlates)
{
	const nlohmann::json m = run("offset_plates");
	expectAccepted(m);
	EXPECT_GT(strain(m, "left_plate") + strain(m, "right_plate"), strain(m, "robot"));
}

TEST(SceneRuns, Spheres)
{
	const nlohmann::json m = run("spheres");
	expectAccepted(m);
	double obstacles = 0;
	for (const char* s : {"sphere_a", "sphere_b", "sphere_c", "sphere_d"}) obstacles = std::max(obstacles, strain(m, s));
	EXPECT_GT(obstacles, 1e-4);  // the robot pushed at least one sphere aside
}

TEST(SceneRuns, SameSceneTwiceGivesIdenticalMetrics)
{
	// Twice on one thread, once on two (issue 8): metrics minus wall times and the final node
	// positions must be bit-identical (the solver's threads never change a sum's order).
	std::vector<Eigen::VectorXd> xa, xb, xc;
	nlohmann::json a = run("offset_plates", 1, &xa), b = run("offset_plates", 1, &xb), c = run("offset_plates", 2, &xc);
	for (nlohmann::json* m : {&a, &b, &c})
	{
		for (const char* key : {"wall_s", "steps_per_s", "frames_per_s", "realtime_factor", "fem_solve_s", "contact_s"}) (*m)["simulation"].erase(key);
		(*m)["planning"].erase("time_s");
	}
	EXPECT_EQ(c["simulation"]["threads"].get<int>(), 2);  // the setting, the only difference allowed
	c["simulation"]["threads"] = a["simulation"]["threads"];
	EXPECT_EQ(a.dump(), b.dump());
	EXPECT_EQ(a.dump(), c.dump());
	ASSERT_EQ(xa.size(), xb.size());
	ASSERT_EQ(xa.size(), xc.size());
	for (size_t i = 0; i < xa.size(); ++i)
	{
		EXPECT_TRUE(xa[i] == xb[i]) << "body " << i << " differs between two single-thread runs";
		EXPECT_TRUE(xa[i] == xc[i]) << "body " << i << " differs between one and two threads";
	}
}

// The fine variants run the same code as the paper-sized scenes above at 10x their tets; under
// AddressSanitizer (5-10x slower) they would take most of the CI budget, so the sanitizer pass
// leaves them to the Release pass.

// The fine variant (4,074 tets, a 512-node robot): its 2 kPa robot met the plates' rims with a
// few nodes, was frozen by rollbacks that kept nothing of the substep, and lost 2-5 % of its
// volume while rollbacks suspended the volume constraint (docs/contact.md).
TEST(SceneRuns, ParallelPlatesSoftRobotFineReachesTheGoal)
{
	BULLETFEM_RELEASE_PASS_ONLY("the coarse variant of the same scene");
	const nlohmann::json m = run("parallel_plates_soft_robot_fine");
	expectAccepted(m);
	EXPECT_GT(strain(m, "robot"), 2 * std::max(strain(m, "left_plate"), strain(m, "right_plate")));  // the robot squeezes
}

// The other finer variants (>= 10x the paper's tets) meet the same acceptance.
TEST(SceneRuns, ParallelPlatesFineReachesTheGoal)
{
	BULLETFEM_RELEASE_PASS_ONLY("the coarse variant of the same scene");
	const nlohmann::json m = run("parallel_plates_fine");
	expectAccepted(m);
	EXPECT_GT(std::min(strain(m, "left_plate"), strain(m, "right_plate")), 2 * strain(m, "robot"));  // the plates bend
}

TEST(SceneRuns, OffsetPlatesFineReachesTheGoal)
{
	BULLETFEM_RELEASE_PASS_ONLY("the coarse variant of the same scene");
	const nlohmann::json m = run("offset_plates_fine");
	expectAccepted(m);
	EXPECT_GT(strain(m, "left_plate") + strain(m, "right_plate"), strain(m, "robot"));
}
TEST(SceneRuns, SpheresFineReachesTheGoal)
{
	BULLETFEM_RELEASE_PASS_ONLY("the coarse variant of the same scene");
	expectAccepted(run("spheres_fine"));
}

// Issue 34: a scene without a robot is a simulation: data/scenes/drop.json (three soft bodies of
// three stiffnesses and a rigid box dropped onto a rigid table) runs for its duration with no
// planner and no follower, passes its checks (the penetration limit from the smallest body), and
// everything comes to rest: every node and the rigid box slower than 1 cm/s at the end, resting
// on the table's top (y = 0), not in it.
TEST(SceneRuns, DropWithoutARobotSimulatesAndComesToRest)
{
	const nlohmann::json m = run("drop");
	EXPECT_TRUE(m["passed"].get<bool>()) << m["failures"];
	EXPECT_FALSE(m.contains("planning"));
	EXPECT_FALSE(m.contains("outcome"));
	EXPECT_TRUE(m["warnings"].empty()) << m["warnings"];
	EXPECT_NEAR(m["simulation"]["sim_time_s"].get<double>(), 4.0, 1e-9);
	EXPECT_LE(m["contact"]["max_penetration_m"].get<double>(), m["checks"]["penetration_limit_m"].get<double>());
	EXPECT_NEAR(m["checks"]["penetration_limit_m"].get<double>(), 1e-3 * 2 * 0.06 * std::sqrt(3.0), 2e-5);  // a 0.12 m cube's diagonal
	ASSERT_EQ(m["motion"]["final_max_node_speed_m_s"].size(), 3u);
	for (const auto& body : m["motion"]["final_max_node_speed_m_s"].items()) EXPECT_LT(body.value().get<double>(), 0.01) << body.key();
	const nlohmann::json& block = m["rigid_bodies"]["block"];
	EXPECT_LT(block["final_speed_m_s"].get<double>(), 0.01);
	EXPECT_NEAR(block["final_position"][1].get<double>(), 0.05, 2e-3);  // its half height above the table's top
	EXPECT_EQ(m["rigid_bodies"]["table"]["moved_m"].get<double>(), 0);
}

// A robot-less scene is checked like any other: a bad key is named with its path.
TEST(SceneRuns, ARobotlessSceneWithABadKeyNamesTheKey)
{
	std::ifstream in(std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/drop.json");
	std::ostringstream text;
	text << in.rdbuf();
	std::string scene = text.str();
	scene.replace(scene.find("\"mass_damping\": 2.0"), 19, "\"mass_dampin\": 2.0");
	try
	{
		parseScene(scene, "drop.json");
		FAIL() << "expected an error";
	}
	catch (const btFemError& e)
	{
		EXPECT_NE(std::string(e.what()).find("bodies[0].material.mass_dampin: unknown key"), std::string::npos) << e.what();
	}
}

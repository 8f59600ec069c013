// femplan as a user meets it (issue 13): help, option checks, output folders, scene search,
// progress on a pipe. Each test runs the femplan executable the way a shell would.
// BULLETFEM_FEMPLAN=/path/to/femplan runs the same tests against another build of it.
#include "ReleasePassOnly.h"
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <utility>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace
{
struct Result
{
	int m_status = -1;    ///< exit status as a shell reports it (134: aborted)
	std::string m_output; ///< stdout and stderr together
};

std::string femplanPath()
{
	const char* other = std::getenv("BULLETFEM_FEMPLAN");
	return other ? other : FEMPLAN_EXE;
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

/// Runs `femplan ARGS` in `folder` (the test's current folder when empty).
Result femplan(const std::string& args, const fs::path& folder = fs::path())
{
	const std::string command = (folder.empty() ? std::string() : "cd " + quoted(folder.string()) + " && ") + quoted(femplanPath()) + " " + args + " 2>&1";
	Result result;
	std::FILE* pipe = ::popen(command.c_str(), "r");
	if (!pipe) return result;
	char buffer[4096];
	size_t n;
	while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) result.m_output.append(buffer, n);
	const int status = ::pclose(pipe);
	result.m_status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
	return result;
}

/// A fresh folder for one test, deleted afterwards.
class ScratchFolder
{
public:
	ScratchFolder()
	{
		const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
		m_path = fs::temp_directory_path() / ("femplan-cli-" + std::string(test->name()) + "-" + std::to_string(::getpid()));
		fs::remove_all(m_path);
		fs::create_directories(m_path);
	}
	~ScratchFolder() { fs::remove_all(m_path); }
	const fs::path& path() const { return m_path; }

private:
	fs::path m_path;
};

std::string sceneFile(const std::string& name) { return std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/" + name + ".json"; }

json readJson(const fs::path& path)
{
	std::ifstream in(path);
	return json::parse(in);
}

void writeText(const fs::path& path, const std::string& text)
{
	fs::create_directories(path.parent_path());
	std::ofstream(path) << text;
}

std::string readText(const fs::path& path)
{
	std::ifstream in(path);
	std::stringstream s;
	s << in.rdbuf();
	return s.str();
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// spheres.json with its goal moved to `goal`: the planner cannot reach it.
fs::path spheresWithGoal(const fs::path& folder, const json& goal)
{
	json scene = readJson(sceneFile("spheres"));
	scene["goal"] = goal;
	const fs::path path = folder / "unreachable.json";
	std::ofstream(path) << scene.dump(2);
	return path;
}

/// A PNG's size from its IHDR chunk; {0, 0} when the file is not a PNG.
std::pair<int, int> pngSize(const fs::path& path)
{
	const std::string bytes = readText(path);
	const std::string signature = "\x89PNG\r\n\x1a\n";
	if (bytes.size() < 24 || bytes.compare(0, 8, signature) != 0 || bytes.compare(12, 4, "IHDR") != 0) return {0, 0};
	const auto bigEndian = [&](size_t at) {
		int value = 0;
		for (size_t k = 0; k < 4; ++k) value = value * 256 + int(static_cast<unsigned char>(bytes[at + k]));
		return value;
	};
	return {bigEndian(16), bigEndian(20)};
}

/// How many cells of each VTK type a .vtu holds (its "types" array).
std::map<int, int> vtuCellTypes(const std::string& vtu)
{
	std::map<int, int> count;
	const size_t types = vtu.find("Name=\"types\"");
	if (types == std::string::npos) return count;
	std::istringstream cells(vtu.substr(vtu.find('>', types) + 1));
	for (int type; cells >> type;) ++count[type];
	return count;
}

/// The planning section without what differs from one call to the next (wall times) or what
/// only a simulation adds (replan).
json comparablePlanning(json planning)
{
	for (const char* key : {"time_s", "probe_time_s", "replan"}) planning.erase(key);
	return planning;
}
}  // namespace

// Defect 5: --help and -h were "unknown command" (exit 2); `femplan run --help` a usage error.
TEST(FemplanCli, HelpExitsZeroForTheToolAndEveryCommand)
{
	for (const char* args : {"--help", "-h", "help"})
	{
		const Result r = femplan(args);
		EXPECT_EQ(r.m_status, 0) << args << ":\n" << r.m_output;
		for (const char* command : {"mesh-info", "convert", "run", "plan", "table1"}) EXPECT_TRUE(contains(r.m_output, command)) << args << ":\n" << r.m_output;
	}
	const std::pair<const char*, const char*> commands[] = {
		{"run", "--duration"}, {"plan", "--out"}, {"mesh-info", "--edge"}, {"convert", "--edge"}, {"table1", "--scenes"}};
	for (const auto& [command, option] : commands)
		for (const char* flag : {"--help", "-h"})
		{
			const Result r = femplan(std::string(command) + " " + flag);
			EXPECT_EQ(r.m_status, 0) << command << " " << flag << ":\n" << r.m_output;
			EXPECT_TRUE(contains(r.m_output, option)) << command << " " << flag << ":\n" << r.m_output;
		}
	for (const char* command : {"run", "plan"})
	{
		const Result r = femplan(std::string("help ") + command);
		EXPECT_EQ(r.m_status, 0) << command << ":\n" << r.m_output;
		EXPECT_TRUE(contains(r.m_output, "--out")) << command << ":\n" << r.m_output;
	}
}

TEST(FemplanCli, UsageErrorsExitTwoWithAMessage)
{
	const std::pair<const char*, const char*> cases[] = {{"bogus", "unknown command 'bogus'"},
														 {"run", "SCENE is required"},
														 {"run spheres", "--out is required"},
														 {"run spheres --out x --frobnicate", "--frobnicate"},
														 {"plan", "SCENE is required"},
														 {"plan spheres", "--out is required"},
														 {"mesh-info", "FILE is required"}};
	for (const auto& [args, message] : cases)
	{
		const Result r = femplan(args);
		EXPECT_EQ(r.m_status, 2) << args << ":\n" << r.m_output;
		EXPECT_TRUE(contains(r.m_output, message)) << args << ":\n" << r.m_output;
	}
}

// Defect 6: --duration abc, -1, 0 and nan were silently ignored (the scene's duration ran).
TEST(FemplanCli, BadNumbersAreRejectedBeforeAnythingRuns)
{
	ScratchFolder scratch;
	for (const char* value : {"abc", "-1", "0", "nan", "inf", "1s"})
	{
		const fs::path out = scratch.path() / "out";
		const Result r = femplan("run " + quoted(sceneFile("spheres")) + " --out " + quoted(out.string()) + " --no-render --duration " + value);
		EXPECT_EQ(r.m_status, 2) << value << ":\n" << r.m_output;
		EXPECT_TRUE(contains(r.m_output, "--duration")) << value << ":\n" << r.m_output;
		EXPECT_TRUE(contains(r.m_output, std::string("'") + value + "'")) << value << ":\n" << r.m_output;
		EXPECT_FALSE(fs::exists(out)) << value << ": the run started anyway";
		fs::remove_all(out);
	}
	const Result edge = femplan("mesh-info " + quoted(std::string(BULLETFEM_SOURCE_DIR) + "/data/meshes/bullet3/surfaces/bunny.obj") + " --edge nan");
	EXPECT_EQ(edge.m_status, 2) << edge.m_output;
	EXPECT_TRUE(contains(edge.m_output, "--edge")) << edge.m_output;
}

// Defect 3: an output folder that cannot be written aborted (uncaught exception, exit 134).
TEST(FemplanCli, UnwritableOutputFolderIsAOneLineError)
{
	ScratchFolder scratch;
	writeText(scratch.path() / "a_file", "not a folder\n");
	std::vector<fs::path> outs = {scratch.path() / "a_file" / "out"};  // unwritable even for root
	if (::geteuid() != 0)
	{
		fs::create_directories(scratch.path() / "read_only");
		fs::permissions(scratch.path() / "read_only", fs::perms::owner_read | fs::perms::owner_exec);
		outs.push_back(scratch.path() / "read_only");
	}
	for (const fs::path& out : outs)
	{
		const Result r = femplan("run " + quoted(sceneFile("spheres")) + " --out " + quoted(out.string()) + " --duration 0.05 --quiet");
		EXPECT_EQ(r.m_status, 1) << out << ":\n" << r.m_output;
		EXPECT_EQ(std::count(r.m_output.begin(), r.m_output.end(), '\n'), 1) << out << ":\n" << r.m_output;
		EXPECT_TRUE(contains(r.m_output, "cannot write the output folder")) << r.m_output;
		EXPECT_TRUE(contains(r.m_output, out.string())) << r.m_output;
	}
	if (fs::exists(scratch.path() / "read_only")) fs::permissions(scratch.path() / "read_only", fs::perms::owner_all);
}

namespace
{
/// Goals of spheres.json no path can reach: above bounds.max.y = 0.9, and the centre of sphere_a.
std::vector<json> unplannableGoals() { return {json{0, 2.5, 0}, json{-0.19, 0, -0.19}}; }
}  // namespace

// Defect 1: a planning failure printed "outputs in DIR" but wrote nothing, and an earlier
// run's metrics.json there still said passed: true.
TEST(FemplanCli, PlanningFailureWritesMetricsSayingSo)
{
	ScratchFolder scratch;
	for (const json& goal : unplannableGoals())
	{
		const fs::path out = scratch.path() / "out";
		writeText(out / "metrics.json", "{\"passed\": true}\n");
		const Result r = femplan("run " + quoted(spheresWithGoal(scratch.path(), goal).string()) + " --out " + quoted(out.string()) + " --no-render");
		EXPECT_EQ(r.m_status, 1) << goal << ":\n" << r.m_output;
		ASSERT_TRUE(fs::exists(out / "metrics.json")) << r.m_output;
		const json metrics = readJson(out / "metrics.json");
		ASSERT_TRUE(metrics.contains("planning")) << metrics.dump(2);
		EXPECT_FALSE(metrics["planning"]["found"].get<bool>()) << metrics.dump(2);
		EXPECT_FALSE(metrics["planning"]["error"].get<std::string>().empty()) << metrics.dump(2);
		EXPECT_FALSE(metrics["passed"].get<bool>()) << metrics.dump(2);
		ASSERT_EQ(metrics["failures"].size(), 1u) << metrics.dump(2);
		EXPECT_TRUE(contains(metrics["failures"][0].get<std::string>(), metrics["planning"]["error"].get<std::string>())) << metrics.dump(2);
		EXPECT_TRUE(contains(r.m_output, "outputs in " + out.string() + " (metrics.json)")) << r.m_output;
	}
}

// Defect 2: an earlier, longer run's frames stayed in DIR/frames/ (and went into the new video).
// femplan deletes what it wrote itself before a run, and keeps everything else.
TEST(FemplanCli, ARunDeletesThePreviousRunsOutputsOnly)
{
	ScratchFolder scratch;
	const fs::path out = scratch.path() / "out";
	for (const char* stale : {"frames/frame_0999.png", "video.mp4", "plots.png", "series.csv", "vtk/series.pvd", "vtk/frame_0999.vtu", "plan.png", "vtk/plan.vtu"})
		writeText(out / stale, "stale\n");
	writeText(out / "notes.txt", "mine\n");
	writeText(out / "frames" / "notes.txt", "mine\n");
	const Result r = femplan("run " + quoted(sceneFile("spheres")) + " --out " + quoted(out.string()) + " --no-render --duration 0.05 --quiet");
	EXPECT_EQ(r.m_status, 1) << r.m_output;  // the goal is not reached in 0.05 s
	for (const char* stale : {"frames/frame_0999.png", "video.mp4", "vtk/series.pvd", "vtk/frame_0999.vtu", "plan.png", "vtk/plan.vtu"})
		EXPECT_FALSE(fs::exists(out / stale)) << stale;
	for (const char* rewritten : {"plots.png", "series.csv", "metrics.json"})
	{
		EXPECT_TRUE(fs::exists(out / rewritten)) << rewritten;
		EXPECT_NE(readText(out / rewritten), "stale\n") << rewritten;
	}
	EXPECT_EQ(readText(out / "notes.txt"), "mine\n");
	EXPECT_EQ(readText(out / "frames" / "notes.txt"), "mine\n");
}

// Defect 4: with stdout a pipe, the progress lines all arrived at exit.
TEST(FemplanCli, ProgressLinesArriveWhileTheRunIsGoing)
{
	ScratchFolder scratch;
	const std::string command = quoted(femplanPath()) + " run " + quoted(sceneFile("spheres")) + " --out " + quoted((scratch.path() / "out").string()) +
								" --no-render --duration 1.5";
	using Clock = std::chrono::steady_clock;
	const Clock::time_point start = Clock::now();
	std::FILE* pipe = ::popen(command.c_str(), "r");
	ASSERT_NE(pipe, nullptr);
	char line[1024];
	double firstProgress = -1;
	while (std::fgets(line, sizeof line, pipe))
		if (firstProgress < 0 && contains(line, "10%")) firstProgress = std::chrono::duration<double>(Clock::now() - start).count();
	const double end = std::chrono::duration<double>(Clock::now() - start).count();
	::pclose(pipe);
	ASSERT_GE(firstProgress, 0) << "no 10% progress line";
	// The 10 % line is printed after a tenth of the simulation; unflushed, it came with the last.
	EXPECT_GT(end - firstProgress, 0.3 * end) << "10% line at " << firstProgress << " s, exit at " << end << " s";
}

// Defect 10 and the install (issue 13): shipped scenes are found by name from any folder.
TEST(FemplanCli, RunFindsAShippedSceneByNameFromAnyFolder)
{
	ScratchFolder scratch;
	const Result r = femplan("run spheres --out out --no-render --duration 0.05 --quiet", scratch.path());
	EXPECT_EQ(r.m_status, 1) << r.m_output;  // the goal is not reached in 0.05 s
	ASSERT_TRUE(fs::exists(scratch.path() / "out" / "metrics.json")) << r.m_output;
	EXPECT_EQ(readJson(scratch.path() / "out" / "metrics.json")["scene"], "spheres");

	const Result missing = femplan("run no_such_scene --out out", scratch.path());
	EXPECT_EQ(missing.m_status, 1) << missing.m_output;
	EXPECT_TRUE(contains(missing.m_output, "scene 'no_such_scene' not found")) << missing.m_output;
	EXPECT_TRUE(contains(missing.m_output, "data/scenes/no_such_scene.json")) << missing.m_output;
}

TEST(FemplanCli, Table1RunsFromAnyFolder)
{
	BULLETFEM_RELEASE_PASS_ONLY("SceneRuns' coarse scenes (its four scene runs are theirs)");
	ScratchFolder scratch;
	const Result r = femplan("table1 --out table.md", scratch.path());
	EXPECT_EQ(r.m_status, 0) << r.m_output;
	const std::string table = readText(scratch.path() / "table.md");
	for (const char* row : {"| Parallel Plates |", "| Parallel Plates (soft robot) |", "| Offset Plates |", "| Spheres |"})
		EXPECT_TRUE(contains(table, row)) << row << " missing:\n" << table;
	EXPECT_FALSE(contains(table, "NOT reached")) << table;
}

// The sanitizer pass plans without the picture: Mesa's EGL driver leaks 240 bytes in a module it
// has unloaded by exit, which LeakSanitizer cannot name (so no suppression can single it out).
// The picture is checked in the Release pass; everything else in both.
#if defined(__SANITIZE_ADDRESS__)
const bool kDrawsPicture = false;
#else
const bool kDrawsPicture = true;
#endif
const std::string kPictureOption = kDrawsPicture ? "" : " --no-render";

// Issue 31, item 7: femplan plan plans and draws the plan without simulating.
TEST(FemplanCli, PlanWritesThePlanItsPictureAndItsVtu)
{
	ScratchFolder scratch;
	const fs::path out = scratch.path() / "out";
	const Result r = femplan("plan " + quoted(sceneFile("parallel_plates_soft_robot")) + " --out " + quoted(out.string()) + kPictureOption);
	ASSERT_EQ(r.m_status, 0) << r.m_output;
	const json metrics = readJson(out / "metrics.json");
	EXPECT_EQ(metrics["scene"], "parallel_plates_soft_robot");
	EXPECT_TRUE(metrics["planning"]["found"].get<bool>()) << metrics.dump(2);
	EXPECT_FALSE(metrics["planning"]["path"].empty()) << metrics.dump(2);
	EXPECT_FALSE(metrics.contains("simulation")) << "nothing is simulated";
	EXPECT_FALSE(fs::exists(out / "series.csv"));

	const json render = readJson(sceneFile("parallel_plates_soft_robot"))["render"];
	if (kDrawsPicture) EXPECT_EQ(pngSize(out / "plan.png"), std::make_pair(render["width"].get<int>(), render["height"].get<int>()));

	ASSERT_TRUE(fs::exists(out / "vtk" / "plan.vtu"));
	const std::string vtu = readText(out / "vtk" / "plan.vtu");
	const std::map<int, int> types = vtuCellTypes(vtu);
	EXPECT_GT(types.count(10) ? types.at(10) : 0, 0) << "no tets";
	EXPECT_EQ(types.count(4) ? types.at(4) : 0, 1) << "one robot, one path";
	for (const char* part : {"solid of left_plate", "solid of right_plate", "guide path", "Name=\"solid_of_obstacle\"", "Name=\"centre_space\""})
		EXPECT_TRUE(contains(vtu, part)) << part;
}

// The plan is the one `femplan run` starts from: one function plans for both.
TEST(FemplanCli, PlanWritesThePlanningSectionARunWrites)
{
	ScratchFolder scratch;
	const std::string scene = quoted(sceneFile("parallel_plates_soft_robot"));
	const Result plan = femplan("plan " + scene + " --out plan --no-render --quiet", scratch.path());
	ASSERT_EQ(plan.m_status, 0) << plan.m_output;
	EXPECT_FALSE(fs::exists(scratch.path() / "plan" / "plan.png")) << "--no-render";
	const Result run = femplan("run " + scene + " --out run --no-render --quiet --duration 0.05", scratch.path());
	EXPECT_EQ(run.m_status, 1) << run.m_output;  // the goal is not reached in 0.05 s
	const json planned = readJson(scratch.path() / "plan" / "metrics.json")["planning"];
	const json ran = readJson(scratch.path() / "run" / "metrics.json")["planning"];
	EXPECT_EQ(comparablePlanning(planned), comparablePlanning(ran)) << planned.dump(2) << "\n" << ran.dump(2);
}

// Several robots: btFemMultiRobotPlanner plans them all, and every path is drawn.
TEST(FemplanCli, PlanDrawsEveryRobotsPath)
{
	ScratchFolder scratch;
	const Result r = femplan("plan two_robots_swap --out out --quiet" + kPictureOption, scratch.path());
	ASSERT_EQ(r.m_status, 0) << r.m_output;
	const json metrics = readJson(scratch.path() / "out" / "metrics.json");
	EXPECT_EQ(metrics["planning"]["robots"].size(), 2u) << metrics.dump(2);
	const std::map<int, int> types = vtuCellTypes(readText(scratch.path() / "out" / "vtk" / "plan.vtu"));
	EXPECT_EQ(types.count(4) ? types.at(4) : 0, 2) << "two robots, two paths";
	if (kDrawsPicture) EXPECT_NE(pngSize(scratch.path() / "out" / "plan.png"), std::make_pair(0, 0));
}

// No path: exit 1 with the planner's message, and metrics.json says so; a bad scene: exit 2.
TEST(FemplanCli, PlanWithoutAPathExitsOneAndABadSceneTwo)
{
	ScratchFolder scratch;
	for (const json& goal : unplannableGoals())
	{
		const fs::path out = scratch.path() / "out";
		const Result r = femplan("plan " + quoted(spheresWithGoal(scratch.path(), goal).string()) + " --out " + quoted(out.string()) + " --no-render");
		EXPECT_EQ(r.m_status, 1) << goal << ":\n" << r.m_output;
		EXPECT_TRUE(contains(r.m_output, "femplan plan: btFemGuidePathPlanner: invalid goal")) << goal << ":\n" << r.m_output;
		const json metrics = readJson(out / "metrics.json");
		EXPECT_FALSE(metrics["planning"]["found"].get<bool>()) << metrics.dump(2);
		EXPECT_TRUE(contains(r.m_output, metrics["planning"]["error"].get<std::string>())) << r.m_output;
		EXPECT_TRUE(fs::exists(out / "vtk" / "plan.vtu")) << "the solids that block the goal, to look at";
	}
	const Result missing = femplan("plan no_such_scene --out out", scratch.path());
	EXPECT_EQ(missing.m_status, 2) << missing.m_output;
	EXPECT_TRUE(contains(missing.m_output, "scene 'no_such_scene' not found")) << missing.m_output;
	writeText(scratch.path() / "broken.json", "{\"name\": \"broken\", \"bodies\": 3}\n");
	const Result broken = femplan("plan broken.json --out out", scratch.path());
	EXPECT_EQ(broken.m_status, 2) << broken.m_output;
	EXPECT_EQ(std::count(broken.m_output.begin(), broken.m_output.end(), '\n'), 1) << broken.m_output;
}

// Issue 34: a scene without a robot runs as a simulation (exit 0, its one-line summary says so);
// `femplan plan` on it is a bad invocation (exit 2) that says there is nothing to plan.
TEST(FemplanCli, ARobotlessSceneRunsAndHasNothingToPlan)
{
	ScratchFolder scratch;
	const Result run = femplan("run drop --out out --no-render --duration 0.5", scratch.path());
	EXPECT_EQ(run.m_status, 0) << run.m_output;
	EXPECT_NE(run.m_output.find("simulation only (no robot)"), std::string::npos) << run.m_output;
	EXPECT_TRUE(fs::exists(scratch.path() / "out" / "series.csv"));
	const Result plan = femplan("plan drop --out planned --quiet --no-render", scratch.path());
	EXPECT_EQ(plan.m_status, 2) << plan.m_output;
	EXPECT_NE(plan.m_output.find("nothing to plan"), std::string::npos) << plan.m_output;
}

// Issue 33: `femplan run --threads N` sets every body's solver threads (0: all hardware threads);
// the results do not depend on it (the solver is deterministic over thread counts), only the wall
// time. A negative count is a usage error.
TEST(FemplanCli, ThreadsOptionGivesTheSameResults)
{
	ScratchFolder scratch;
	json metrics[2];
	for (int threads = 1; threads <= 2; ++threads)
	{
		const std::string out = "out" + std::to_string(threads);
		const Result r = femplan("run parallel_plates --out " + out + " --no-render --quiet --threads " + std::to_string(threads), scratch.path());
		ASSERT_EQ(r.m_status, 0) << r.m_output;
		json m = readJson(scratch.path() / out / "metrics.json");
		EXPECT_EQ(m["simulation"]["threads"].get<int>(), threads);  // the option reached the solver
		for (const char* key : {"threads", "wall_s", "steps_per_s", "frames_per_s", "realtime_factor", "fem_solve_s", "contact_s"}) m["simulation"].erase(key);
		for (const char* key : {"time_s", "probe_time_s"}) m["planning"].erase(key);
		metrics[threads - 1] = m;
	}
	EXPECT_EQ(metrics[0].dump(), metrics[1].dump());
	const Result bad = femplan("run parallel_plates --out bad --threads -1", scratch.path());
	EXPECT_EQ(bad.m_status, 2) << bad.m_output;
	EXPECT_NE(bad.m_output.find("--threads"), std::string::npos) << bad.m_output;
}

// Issue 33: `femplan run --profile` adds simulation.stages to metrics.json (the stages'
// consistency is TestSceneProfile's); without the flag there is none.
TEST(FemplanCli, ProfileOptionWritesTheStages)
{
	ScratchFolder scratch;
	const Result profiled = femplan("run parallel_plates --out profiled --no-render --quiet --duration 0.5 --profile", scratch.path());
	ASSERT_EQ(profiled.m_status, 1) << profiled.m_output;  // 0.5 s: the goal is not reached yet
	const json m = readJson(scratch.path() / "profiled" / "metrics.json");
	ASSERT_TRUE(m["simulation"].contains("stages")) << m["simulation"].dump(1);
	EXPECT_EQ(m["simulation"]["stages"]["substeps"].get<long>(), m["simulation"]["steps"].get<long>());
	EXPECT_GT(m["simulation"]["stages"]["counts"]["newton_iterations"].get<long>(), 0);
	const Result plain = femplan("run parallel_plates --out plain --no-render --quiet --duration 0.5", scratch.path());
	EXPECT_FALSE(readJson(scratch.path() / "plain" / "metrics.json")["simulation"].contains("stages"));
}

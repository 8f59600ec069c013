// femplan sweep (issue 16, docs/sweeps.md): KEY_PATH patching, grid and seeded random variants,
// linspace/logspace, Wilson intervals, SWEEP.json validation naming the key path; and, through the
// femplan executable, a sweep killed halfway and finished with --resume without rerunning the
// variants that were done.
#include "scene/SceneDescription.h"
#include "sweep/SweepCollect.h"
#include "sweep/SweepKeyPath.h"
#include "sweep/SweepSpec.h"
#include "sweep/SweepVariants.h"

#include <BulletFEM/btFemError.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <random>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;
using json = nlohmann::json;
using ordered_json = nlohmann::ordered_json;

namespace
{
const std::string kSoftRobot = std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/parallel_plates_soft_robot.json";

json readJson(const std::string& path)
{
	std::ifstream in(path);
	return json::parse(in);
}

std::string readText(const std::string& path)
{
	std::ifstream in(path);
	std::stringstream s;
	s << in.rdbuf();
	return s.str();
}

SweepSpec specOf(const std::string& sweepText) { return readSweepSpec(ordered_json::parse(sweepText), "test.json", readJson(kSoftRobot), kSoftRobot); }

/// The message of the btFemError that reading the sweep throws ("" if none).
std::string specError(const std::string& sweepText)
{
	try
	{
		specOf(sweepText);
	}
	catch (const btFemError& e)
	{
		return e.what();
	}
	return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string shippedSweep(const std::string& name) { return std::string(BULLETFEM_SOURCE_DIR) + "/data/sweeps/" + name + ".json"; }

SweepSpec loadShipped(const std::string& name)
{
	return parseSweepSpec(readText(shippedSweep(name)), shippedSweep(name), [](const std::string& scene, const std::string& folder) { return folder + "/" + scene; });
}
}  // namespace

TEST(FemplanSweep, KeyPathsPatchTheSceneByBodyName)
{
	json scene = readJson(kSoftRobot);
	setSweepKeyPath(scene, "bodies[left_plate].material.youngs_modulus", 7e7);
	setSweepKeyPath(scene, "bodies[right_plate].position[0]", 0.4);
	setSweepKeyPath(scene, "follower.acceleration", 6);
	setSweepKeyPath(scene, "bodies[1].fixed[0].min[0]", -0.7);
	setSweepKeyPath(scene, "follower.goal_tolerance", 0.04); // present in the scene
	setSweepKeyPath(scene, "planner.interpolation_step", 0.01); // absent: a key left at its default
	EXPECT_EQ(scene["bodies"][1]["material"]["youngs_modulus"], 7e7);
	EXPECT_EQ(scene["bodies"][2]["position"][0], 0.4);
	EXPECT_EQ(scene["follower"]["acceleration"], 6);
	EXPECT_EQ(scene["bodies"][1]["fixed"][0]["min"][0], -0.7);
	EXPECT_EQ(scene["planner"]["interpolation_step"], 0.01);
	EXPECT_NO_THROW(parseScene(scene.dump(), "patched.json"));
}

// Integer keys stay integers: a sweep over planner.seed (a whole number written as 3.0 is refused
// by the loader: "planner.seed: expected an integer").
TEST(FemplanSweep, WholeValuesOfIntegerKeysStayIntegers)
{
	json scene = readJson(kSoftRobot);
	setSweepKeyPath(scene, "planner.seed", 3);
	setSweepKeyPath(scene, "planner.time_limit", 2);  // a number key: 2 reads as 2.0
	setSweepKeyPath(scene, "follower.acceleration", 2.5);
	EXPECT_TRUE(scene["planner"]["seed"].is_number_integer());
	EXPECT_EQ(scene["planner"]["seed"], 3);
	EXPECT_TRUE(scene["follower"]["acceleration"].is_number_float());
	const SceneDescription parsed = parseScene(scene.dump(), "patched.json");
	EXPECT_EQ(parsed.m_planner.m_seed, 3u);
	EXPECT_DOUBLE_EQ(parsed.m_planner.m_timeLimit, 2.0);
}

TEST(FemplanSweep, BadKeyPathsAreErrorsNamingThePath)
{
	const json scene = readJson(kSoftRobot);
	const std::pair<const char*, const char*> cases[] = {
		{"bodies[middle_plate].material.youngs_modulus", "no element named 'middle_plate'"},
		{"bodies[left_plate].position[3]", "index 3 out of range"},
		{"bodies[left_plate].position[99999999999999999999]", "out of range"},
		{"bodies[robot].name", "expected a number"},
		{"follower.nonexistent.x", "no key 'nonexistent'"},
		{"bodies[left_plate].material", "expected a number"},
		{"bodies[left_plate", "'[' without ']'"},
		{"follower..acceleration", "unexpected character"},
	};
	for (const auto& [path, what] : cases)
	{
		try
		{
			resolveSweepKeyPath(scene, path);
			ADD_FAILURE() << path << " was accepted";
		}
		catch (const btFemError& e)
		{
			EXPECT_TRUE(contains(e.what(), path) && contains(e.what(), what)) << path << ": " << e.what();
		}
	}
}

TEST(FemplanSweep, GridIsEveryCombinationFirstParameterOutermost)
{
	const SweepSpec spec = loadShipped("squeeze_grid");
	const std::vector<SweepVariant> variants = makeSweepVariants(spec);
	ASSERT_EQ(variants.size(), 20u); // 5 gaps x 4 pushes
	EXPECT_EQ(variants[0].m_name, "v0001");
	EXPECT_EQ(variants[0].m_values, (std::vector<double>{0.18, 3}));
	EXPECT_EQ(variants[1].m_values, (std::vector<double>{0.18, 6}));
	EXPECT_EQ(variants[19].m_values, (std::vector<double>{0.10, 15}));
	// The derived gap moves both plates and their clamps: g = 0.18 is the shipped scene.
	const json shipped = variantScene(spec, variants[0]), narrow = variantScene(spec, variants[19]);
	EXPECT_NEAR(shipped["bodies"][1]["position"][0].get<double>(), -0.36, 1e-12);
	EXPECT_NEAR(shipped["bodies"][2]["fixed"][0]["max"][0].get<double>(), 0.64, 1e-12);
	const double leftInner = narrow["bodies"][1]["position"][0].get<double>() + 0.27, rightInner = narrow["bodies"][2]["position"][0].get<double>() - 0.27;
	EXPECT_NEAR(rightInner - leftInner, 0.10, 1e-12);
	EXPECT_NEAR(narrow["bodies"][1]["fixed"][0]["min"][0].get<double>(), -0.64 + 0.04, 1e-12);
	EXPECT_EQ(narrow["follower"]["acceleration"], 15);
	EXPECT_NO_THROW(parseScene(narrow.dump(), "narrow.json"));
}

TEST(FemplanSweep, LinspaceAndLogspaceValues)
{
	const SweepSpec spec = specOf(R"({"vary": {"follower.acceleration": {"linspace": [2, 4, 5]},
		"bodies[left_plate].material.youngs_modulus": {"logspace": [1e6, 1e9, 4]}, "follower.max_speed": {"linspace": [0.3, 0.9, 1]}}})");
	const std::vector<double> lin{2, 2.5, 3, 3.5, 4}, log{1e6, 1e7, 1e8, 1e9};
	ASSERT_EQ(spec.m_parameters[0].m_values.m_list.size(), 5u);
	for (size_t i = 0; i < lin.size(); ++i) EXPECT_DOUBLE_EQ(spec.m_parameters[0].m_values.m_list[i], lin[i]);
	for (size_t i = 0; i < log.size(); ++i) EXPECT_NEAR(spec.m_parameters[1].m_values.m_list[i], log[i], 1e-6 * log[i]);
	EXPECT_EQ(spec.m_parameters[2].m_values.m_list, std::vector<double>{0.3});
	EXPECT_EQ(makeSweepVariants(spec).size(), 20u);
}

TEST(FemplanSweep, SeededRandomVariantsAreReproducible)
{
	const std::string text = R"({"mode": "random", "samples": 50, "seed": SEED, "vary": {
		"bodies[left_plate].material.youngs_modulus": {"normal": [1e8, 3e7]}, "follower.acceleration": {"uniform": [3, 15]},
		"follower.max_speed": [0.2, 0.3, 0.4]}})";
	auto withSeed = [&](int seed) {
		std::string t = text;
		t.replace(t.find("SEED"), 4, std::to_string(seed));
		return makeSweepVariants(specOf(t));
	};
	const std::vector<SweepVariant> a = withSeed(7), b = withSeed(7), c = withSeed(8);
	ASSERT_EQ(a.size(), 50u);
	double sum = 0, sum2 = 0;
	for (size_t i = 0; i < a.size(); ++i)
	{
		EXPECT_EQ(a[i].m_values, b[i].m_values);
		EXPECT_GE(a[i].m_values[1], 3);
		EXPECT_LE(a[i].m_values[1], 15);
		EXPECT_TRUE(a[i].m_values[2] == 0.2 || a[i].m_values[2] == 0.3 || a[i].m_values[2] == 0.4);
		sum += a[i].m_values[0];
		sum2 += a[i].m_values[0] * a[i].m_values[0];
	}
	EXPECT_NE(a[0].m_values, c[0].m_values);
	const double mean = sum / 50, sd = std::sqrt(sum2 / 50 - mean * mean);
	EXPECT_NEAR(mean, 1e8, 3 * 3e7 / std::sqrt(50.0)); // 3 standard errors
	EXPECT_NEAR(sd, 3e7, 0.35 * 3e7);
	// Our transforms on mt19937_64's raw output: the same numbers with every standard library.
	SweepRandom random(1);
	EXPECT_DOUBLE_EQ(random.uniform01(), double(std::mt19937_64(1)() >> 11) * 0x1.0p-53);
}

TEST(FemplanSweep, WilsonIntervalMatchesTheTextbook)
{
	const auto [lo, hi] = wilsonInterval(8, 10);
	EXPECT_NEAR(lo, 0.490, 5e-4);
	EXPECT_NEAR(hi, 0.943, 5e-4);
	const auto [lo0, hi0] = wilsonInterval(0, 20);
	EXPECT_EQ(lo0, 0);
	EXPECT_NEAR(hi0, 0.161, 5e-4);
	const auto [lo1, hi1] = wilsonInterval(200, 200);
	EXPECT_NEAR(lo1, 0.981, 5e-4);
	EXPECT_EQ(hi1, 1);
}

TEST(FemplanSweep, ValidationNamesTheKeyPath)
{
	const std::pair<const char*, const char*> cases[] = {
		{R"({"vary": {"bodies[lft_plate].material.youngs_modulus": [1e7]}})", "test.json: vary.bodies[lft_plate].material.youngs_modulus: not in the scene"},
		{R"({"vary": {"follower.acceleration": {"normal": [10, -1]}}, "mode": "random", "samples": 3})", "vary.follower.acceleration.normal[1]: sd must be >= 0"},
		{R"({"vary": {"follower.acceleration": {"linspace": [1, 2, 0]}}})", "vary.follower.acceleration.linspace[2]: n must be a whole number >= 1"},
		{R"({"vary": {"follower.acceleration": {"logspace": [0, 2, 3]}}})", "vary.follower.acceleration.logspace: logspace needs a > 0"},
		{R"({"vary": {"follower.acceleration": {"uniform": [3, 15]}}, "mode": "random"})", "samples: mode random needs"},
		{R"({"vary": {"follower.acceleration": {"uniform": [3, 15]}}})", "vary.follower.acceleration: a grid needs a list of values"},
		{R"({"vary": {"follower.acceleration": [3, "six"]}})", "vary.follower.acceleration[1]: expected a number"},
		{R"({"vary": {"bodies[robot].name": [1]}})", "vary.bodies[robot].name: not in the scene: bodies[robot].name: expected a number"},
		{R"({"vary": {"gap": {"values": [0.1], "sets": {"bodies[left_plate].position[7]": {"scale": 1}}}}})", "vary.gap.sets.bodies[left_plate].position[7]: not in the scene"},
		{R"({"vary": {"gap": {"values": [0.1], "sets": {"follower.acceleration": {"slope": 1}}}}})", "vary.gap.sets.follower.acceleration.slope: unknown key"},
		{R"({"vary": {"follower.acceleration": [1], "a": {"values": [2], "sets": {"follower.acceleration": 1}}}})", "vary.a.sets.follower.acceleration: this scene number"},
		{R"({"vary": {"follower.acceleration": [1]}, "mode": "grids"})", "mode: expected \"grid\" or \"random\""},
		{R"({"vary": {"follower.acceleration": [1]}, "jobs": 2})", "jobs: unknown key"},
		{R"({"vary": {}})", "vary: expected an object"},
		{R"({"vary": {"follower.acceleration": [1]}, "run_args": ["--out", "x"]})", "run_args[0]: --out is set by the sweep"},
	};
	for (const auto& [text, what] : cases) EXPECT_TRUE(contains(specError(text), what)) << text << "\n  gave: " << specError(text);
}

TEST(FemplanSweep, OutcomesSayWhyAVariantHasNoVerdict)
{
	const fs::path dir = fs::temp_directory_path() / ("femplan-sweep-outcomes-" + std::to_string(::getpid()));
	const SweepLayout layout{dir.string()};
	auto run = [&](const std::string& name, const std::string& exitCode, const std::string& metrics, const std::string& log) {
		fs::create_directories(layout.runDir(name));
		if (!exitCode.empty()) std::ofstream(layout.exitCodeFile(name)) << exitCode << "\n";
		if (!metrics.empty()) std::ofstream(layout.metricsFile(name)) << metrics;
		if (!log.empty()) std::ofstream(layout.logFile(name)) << log;
		return readSweepOutcome(layout, name, 300);
	};
	EXPECT_EQ(run("crash", "139", "", "").m_reason, "signal 11 (SIGSEGV)");
	EXPECT_EQ(run("slow", "124", "", "").m_reason, "timeout after 300 s");
	EXPECT_EQ(run("error", "1", "", "progress\nfemplan run: x.json: goal: expected an array\n").m_reason, "exit 1: femplan run: x.json: goal: expected an array");
	EXPECT_EQ(run("never", "", "", "").m_reason, "not run (no exit_code, no metrics.json)");
	EXPECT_EQ(run("cut", "137", "{\"passed\": tr", "").m_reason, "signal 9 (SIGKILL)"); // killed while writing metrics.json
	const SweepOutcome failed = run("failed", "1", R"({"passed": false, "failures": ["goal not reached within 8 s"], "outcome": {"goal_reached": false, "time_to_goal_s": null}})", "");
	EXPECT_TRUE(failed.m_hasMetrics);
	EXPECT_FALSE(failed.success());
	EXPECT_EQ(failed.m_reason, "failed checks: goal not reached within 8 s");
	EXPECT_EQ(failed.m_timeToGoal, -1);
	fs::remove_all(dir);
}

TEST(FemplanSweep, SummaryGroupsValuesOrQuantileBinsWithWilsonIntervals)
{
	std::vector<SweepOutcome> outcomes;
	for (int i = 0; i < 20; ++i)
	{
		SweepOutcome o;
		o.m_name = "v" + std::to_string(i);
		o.m_values = {double(i % 2), 0.1 * i}; // 2 distinct values; 20 distinct values
		o.m_hasMetrics = true;
		o.m_passed = o.m_goalReached = i >= 4; // 16 of 20
		outcomes.push_back(o);
	}
	const ordered_json summary = sweepSummary({"a", "b"}, outcomes);
	EXPECT_EQ(summary["overall"]["successes"], 16);
	EXPECT_NEAR(summary["overall"]["wilson95"][0].get<double>(), wilsonInterval(16, 20).first, 1e-12);
	const ordered_json& a = summary["per_parameter"]["a"]["groups"];
	ASSERT_EQ(a.size(), 2u);
	EXPECT_EQ(a[0]["value"], 0);
	EXPECT_EQ(a[0]["successes"], 8); // i = 4, 6, ..., 18
	const ordered_json& b = summary["per_parameter"]["b"]["groups"];
	ASSERT_EQ(b.size(), 5u); // quantile bins of 4
	EXPECT_EQ(b[0]["n"], 4);
	EXPECT_EQ(b[0]["successes"], 0);
	EXPECT_EQ(b[1]["successes"], 4);
	EXPECT_NEAR(b[0]["range"][1].get<double>(), 0.3, 1e-12);
}

// --- Through the femplan executable --------------------------------------------------------

namespace
{
/// A scratch folder for one test, deleted afterwards.
struct Scratch
{
	fs::path m_path = fs::temp_directory_path() / ("femplan-sweep-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" + std::to_string(::getpid()));
	Scratch()
	{
		fs::remove_all(m_path);
		fs::create_directories(m_path);
	}
	~Scratch() { fs::remove_all(m_path); }
};

/// Six short variants of the soft-robot scene (0.3 simulated s each).
fs::path writeSmallSweep(const fs::path& folder)
{
	const fs::path path = folder / "small.json";
	std::ofstream(path) << R"({"scene": ")" << kSoftRobot << R"(", "vary": {"follower.acceleration": [8, 9, 10, 11, 12, 13]},
		"run_args": ["--no-render", "--quiet", "--duration", "0.3"], "timeout_s": 120})";
	return path;
}

int shell(const std::string& command)
{
	const int status = std::system(command.c_str());
	return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool haveParallel() { return shell("command -v parallel > /dev/null 2>&1") == 0; }

struct FileStamp
{
	ino_t m_inode;
	long long m_mtimeNs;
	bool operator==(const FileStamp& o) const { return m_inode == o.m_inode && m_mtimeNs == o.m_mtimeNs; }
};

FileStamp stamp(const fs::path& file)
{
	struct stat s{};
	::stat(file.c_str(), &s);
	return {s.st_ino, (long long)s.st_mtim.tv_sec * 1000000000LL + s.st_mtim.tv_nsec};
}
}  // namespace

TEST(FemplanSweep, BadSweepFileIsExitOneNamingTheKeyPath)
{
	Scratch scratch;
	const fs::path sweep = scratch.m_path / "bad.json";
	std::ofstream(sweep) << R"({"scene": ")" << kSoftRobot << R"(", "vary": {"bodies[left_plate].material.youngs_modulusx": [1e7]}})";
	const std::string out = (scratch.m_path / "out.txt").string();
	const int status = shell("'" FEMPLAN_EXE "' sweep '" + sweep.string() + "' --out '" + (scratch.m_path / "dir").string() + "' > '" + out + "' 2>&1");
	EXPECT_EQ(status, 1);
	EXPECT_TRUE(contains(readText(out), "vary.bodies[left_plate].material.youngs_modulusx")) << readText(out);
}

// Acceptance: --resume after killing a sweep halfway finishes it without rerunning done variants.
TEST(FemplanSweep, ResumeAfterAKillRunsOnlyTheVariantsNotDone)
{
	if (!haveParallel()) GTEST_SKIP() << "GNU parallel is not installed (tools/install-deps.sh --tests installs it)";
	Scratch scratch;
	const fs::path sweep = writeSmallSweep(scratch.m_path), dir = scratch.m_path / "sweep";
	// Its own process group, so that killing it kills parallel and the running jobs too.
	const pid_t pid = ::fork();
	ASSERT_GE(pid, 0);
	if (pid == 0)
	{
		::setpgid(0, 0);
		::execl(FEMPLAN_EXE, FEMPLAN_EXE, "sweep", sweep.c_str(), "--out", dir.c_str(), "--jobs", "1", "--quiet", (char*)nullptr);
		::_exit(127);
	}
	::setpgid(pid, pid);
	const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
	while (!fs::exists(dir / "runs/v0002/metrics.json") && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
	::kill(-pid, SIGKILL);
	int status = 0;
	::waitpid(pid, &status, 0);
	ASSERT_TRUE(fs::exists(dir / "runs/v0002/metrics.json")) << "the sweep did not get two variants done in 60 s";

	std::vector<std::string> done;
	std::map<std::string, FileStamp> before;
	for (int i = 1; i <= 6; ++i)
	{
		const std::string name = "v000" + std::to_string(i);
		if (!fs::exists(dir / "runs" / name / "metrics.json")) continue;
		done.push_back(name);
		before[name] = stamp(dir / "runs" / name / "metrics.json");
	}
	ASSERT_LT(done.size(), 6u) << "the sweep finished before it was killed: nothing left to resume";

	const std::string log = (scratch.m_path / "resume.txt").string();
	EXPECT_EQ(shell("'" FEMPLAN_EXE "' sweep '" + sweep.string() + "' --out '" + dir.string() + "' --jobs 2 --resume > '" + log + "' 2>&1"), 0) << readText(log);
	const std::string output = readText(log);
	EXPECT_TRUE(contains(output, std::to_string(done.size()) + " already have a metrics.json")) << output;
	for (const std::string& name : done)
	{
		EXPECT_TRUE(stamp(dir / "runs" / name / "metrics.json") == before[name]) << name << " was run again";
		EXPECT_FALSE(contains(output, "] " + name + " ")) << name << " was run again:\n" << output;
	}
	const json summary = readJson((dir / "summary.json").string());
	EXPECT_EQ(summary["variants"], 6);
	EXPECT_EQ(summary["with_verdict"], 6) << summary.dump(2);
	for (int i = 1; i <= 6; ++i) EXPECT_TRUE(fs::exists(dir / "runs" / ("v000" + std::to_string(i)) / "metrics.json")) << i;
	// A progress line a job: "[k/K] NAME passed|failed (...)".
	const std::string todo = std::to_string(6 - done.size());
	EXPECT_TRUE(contains(output, "[" + todo + "/" + todo + "] v000")) << output;
	EXPECT_TRUE(contains(output, "/" + todo + "] v0006 failed (failed checks: goal not reached")) << output;
	EXPECT_TRUE(fs::exists(dir / "summary.png"));
	const std::string csv = readText((dir / "summary.csv").string());
	EXPECT_TRUE(contains(csv, "name,follower.acceleration,goal_reached,time_to_goal_s,max_penetration_m,frames_per_s,passed,exit_code")) << csv;
}

// A variant that fails (here: the loader rejects its value; then a timeout) is recorded with its
// reason and does not stop the others; --emit slurm writes the array script without running anything.
TEST(FemplanSweep, FailedVariantIsRecordedAndSlurmScriptIsAnArrayOverJobsTxt)
{
	if (!haveParallel()) GTEST_SKIP() << "GNU parallel is not installed (tools/install-deps.sh --tests installs it)";
	Scratch scratch;
	const fs::path sweep = scratch.m_path / "fail.json", dir = scratch.m_path / "sweep";
	std::ofstream(sweep) << R"({"scene": ")" << kSoftRobot << R"(", "vary": {"bodies[robot].material.poisson_ratio": [0.3, 0.5]},
		"run_args": ["--no-render", "--quiet", "--duration", "0.2"]})";
	const std::string log = (scratch.m_path / "log.txt").string();
	EXPECT_EQ(shell("'" FEMPLAN_EXE "' sweep '" + sweep.string() + "' --out '" + dir.string() + "' --jobs 2 > '" + log + "' 2>&1"), 0) << readText(log);
	const std::string csv = readText((dir / "summary.csv").string());
	EXPECT_TRUE(contains(csv, "v0002,0.5,,,,,false,1,\"exit 1: femplan run:")) << csv;
	EXPECT_TRUE(contains(csv, "poisson_ratio: Poisson ratio = 0.5 is invalid")) << csv;
	EXPECT_TRUE(contains(readText(log), "v0002 failed (exit 1")) << readText(log);

	// A run past timeout_s is killed by the job line's `timeout` (exit status 124).
	const fs::path slow = scratch.m_path / "slow.json";
	std::ofstream(slow) << R"({"scene": ")" << kSoftRobot << R"(", "vary": {"follower.acceleration": [3]}, "timeout_s": 0.05})";
	EXPECT_EQ(shell("'" FEMPLAN_EXE "' sweep '" + slow.string() + "' --out '" + (scratch.m_path / "slow").string() + "' --jobs 1 > '" + log + "' 2>&1"), 0) << readText(log);
	EXPECT_TRUE(contains(readText((scratch.m_path / "slow/summary.csv").string()), "v0001,3,,,,,false,124,timeout after 0.05 s"))
		<< readText((scratch.m_path / "slow/summary.csv").string());

	const fs::path slurmDir = scratch.m_path / "slurm";
	EXPECT_EQ(shell("'" FEMPLAN_EXE "' sweep '" + sweep.string() + "' --out '" + slurmDir.string() + "' --emit slurm > '" + log + "' 2>&1"), 0) << readText(log);
	const std::string sbatch = readText((slurmDir / "sweep.sbatch").string());
	EXPECT_TRUE(contains(sbatch, "#SBATCH --array=1-2\n")) << sbatch;
	EXPECT_TRUE(contains(sbatch, "${SLURM_ARRAY_TASK_ID}p")) << sbatch;
	EXPECT_FALSE(fs::exists(slurmDir / "runs/v0001/metrics.json"));
	const std::string jobs = readText((slurmDir / "jobs.txt").string());
	EXPECT_EQ(std::count(jobs.begin(), jobs.end(), '\n'), 2) << jobs;
}

// femplan run --profile (issue 33): metrics.json's simulation.stages says where the physics time
// of a run went. The stages must not overlap (they add up to the time measured around them), the
// counts must be the work of the whole run, and profiling must not change the run.
#include "scene/SceneRunner.h"

#include <gtest/gtest.h>
#include <string>

namespace
{
nlohmann::json run(const std::string& name, double duration, bool profile, std::vector<Eigen::VectorXd>* finalPositions = nullptr)
{
	SceneRunOptions options;
	options.m_render = false;
	options.m_quiet = true;
	options.m_duration = duration;
	options.m_profile = profile;
	options.m_finalPositions = finalPositions;
	return runScene(loadSceneFile(std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/" + name + ".json"), options);
}

double seconds(const nlohmann::json& stages, const char* name) { return stages["seconds"][name].get<double>(); }
long count(const nlohmann::json& stages, const char* name) { return stages["counts"][name].get<long>(); }
}  // namespace

// The robot presses into the hollow between the spheres from the first second: contact in every
// substep, so every stage of the coupled solve runs.
TEST(SceneProfile, StagesAddUpToTheTimeAroundThemAndCountTheWholeRun)
{
	const nlohmann::json m = run("spheres", 1.5, true);
	ASSERT_TRUE(m["simulation"].contains("stages")) << m["simulation"].dump(1);
	const nlohmann::json& stages = m["simulation"]["stages"];
	EXPECT_EQ(stages["substeps"].get<long>(), m["simulation"]["steps"].get<long>());  // one substep a step in femplan's runs
	EXPECT_DOUBLE_EQ(seconds(stages, "physics"), m["simulation"]["wall_s"].get<double>());
	for (const auto& [name, value] : stages["seconds"].items()) EXPECT_GE(value.get<double>(), 0.0) << name;

	// The FEM step's stages are disjoint: their sum cannot exceed the step's own clock.
	const double fem = seconds(stages, "fem_step");
	const double femParts = seconds(stages, "own_solves") + seconds(stages, "pairs") + seconds(stages, "newton") + seconds(stages, "constraints");
	EXPECT_LE(femParts, fem * (1 + 1e-9));
	EXPECT_NEAR(femParts + seconds(stages, "fem_other"), fem, 1e-9 * fem);
	EXPECT_LE(fem, seconds(stages, "physics") * (1 + 1e-9));
	// Newton's parts are disjoint too.
	double newtonParts = 0;
	for (const char* part : {"newton_candidates", "newton_evaluate", "newton_preconditioner", "newton_pcg", "newton_line_search", "newton_relinearize"})
		newtonParts += seconds(stages, part);
	EXPECT_LE(newtonParts, seconds(stages, "newton") * (1 + 1e-9));
	EXPECT_GT(seconds(stages, "newton"), 0.0);

	// The work behind it: contact in most substeps, every Newton iteration one PCG solve at least
	// and one line-search trial at least (or the solve ended before its first direction).
	const long substeps = stages["substeps"].get<long>();
	EXPECT_GE(count(stages, "newton_solves"), substeps / 2);
	EXPECT_GE(count(stages, "newton_iterations"), count(stages, "newton_solves") / 2);
	EXPECT_GE(count(stages, "newton_pcg_iterations"), count(stages, "newton_iterations"));
	EXPECT_GE(count(stages, "line_search_trials"), count(stages, "newton_iterations"));
	EXPECT_GT(count(stages, "ccd_tests"), 0);
	EXPECT_GT(count(stages, "candidate_searches"), 0);
	EXPECT_GT(count(stages, "factorizations") + count(stages, "factor_updates"), 0);
	EXPECT_GT(count(stages, "own_cg_iterations"), 0);
	EXPECT_NEAR(stages["per_substep"]["newton_iterations"].get<double>(), double(count(stages, "newton_iterations")) / double(substeps), 1e-12);
	EXPECT_NEAR(stages["per_substep"]["newton_ms"].get<double>(), 1e3 * seconds(stages, "newton") / double(substeps), 1e-9);
}

TEST(SceneProfile, ProfilingChangesNothingAndIsOffByDefault)
{
	std::vector<Eigen::VectorXd> plain, profiled;
	const nlohmann::json a = run("parallel_plates", 1.0, false, &plain);
	const nlohmann::json b = run("parallel_plates", 1.0, true, &profiled);
	EXPECT_FALSE(a["simulation"].contains("stages"));
	ASSERT_TRUE(b["simulation"].contains("stages"));
	ASSERT_EQ(plain.size(), profiled.size());
	for (size_t i = 0; i < plain.size(); ++i) EXPECT_EQ(plain[i], profiled[i]) << "body " << i;  // bit for bit
	EXPECT_EQ(a["contact"], b["contact"]);
}

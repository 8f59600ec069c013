// femplan run and femplan table1 (the paper's experiments, section IV and Table I).
#include "FemplanCommands.h"
#include "FemplanOptions.h"
#include "FemplanSceneSearch.h"

#include "scene/SceneRunner.h"

#include <BulletFEM/btFemError.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

namespace
{
std::string cpuName()
{
	std::ifstream in("/proc/cpuinfo");
	std::string line;
	while (std::getline(in, line))
		if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
	return "unknown CPU";
}

struct RunArguments
{
	std::string m_scene;
	double m_duration = -1;  ///< < 0: the scene's
	SceneRunOptions m_options;
	bool m_noRender = false;
};

/// The one-line summary of a run, and where its outputs are.
void printSummary(const SceneDescription& scene, const SceneRunOptions& options, const nlohmann::json& metrics)
{
	const bool simulated = metrics.contains("simulation");
	if (!metrics.contains("planning"))  // simulation only (issue 34): no robot, no plan, no goal
	{
		std::printf("%s: %d tets, simulation only (no robot), %.2f s simulated, %.0f frames/s (physics only), max penetration %.2e m\n",
					scene.m_name.c_str(), metrics["tets_total"].get<int>(), metrics["simulation"]["sim_time_s"].get<double>(),
					metrics["simulation"]["frames_per_s"].get<double>(), metrics["contact"]["max_penetration_m"].get<double>());
	}
	else
	{
		std::printf("%s: %d tets, planning %.1f ms (%s), %s after %.2f s simulated, %.0f frames/s (physics only), max penetration %.2e m\n",
					scene.m_name.c_str(), metrics["tets_total"].get<int>(), 1000 * metrics["planning"]["time_s"].get<double>(),
					metrics["planning"]["found"].get<bool>() ? "found" : "not found",
					simulated && metrics["outcome"]["goal_reached"].get<bool>() ? "goal reached" : "goal NOT reached",
					simulated ? metrics["simulation"]["sim_time_s"].get<double>() : 0.0, simulated ? metrics["simulation"]["frames_per_s"].get<double>() : 0.0,
					simulated ? metrics["contact"]["max_penetration_m"].get<double>() : 0.0);
	}
	for (const auto& failure : metrics["failures"]) std::printf("  FAILED: %s\n", failure.get<std::string>().c_str());
	// Without a guide path nothing is simulated: metrics.json is the only output.
	const std::string outputs = !simulated ? "metrics.json" : std::string("metrics.json, series.csv, plots.png") + (options.m_render ? ", frames/" : "") + (options.m_writeVtk ? ", vtk/" : "");
	std::printf("outputs in %s (%s)\n", options.m_outDir.c_str(), outputs.c_str());
}

int runSceneCommand(const RunArguments& arguments)
{
	SceneRunOptions options = arguments.m_options;
	options.m_render = !arguments.m_noRender;
	options.m_duration = arguments.m_duration;
	const SceneDescription scene = loadSceneFile(femplanFindScene(arguments.m_scene));
	const nlohmann::json metrics = runScene(scene, options);
	if (!options.m_quiet) printSummary(scene, options, metrics);
	return metrics["passed"].get<bool>() ? 0 : 1;
}
}  // namespace

FemplanCommand addRunCommand(CLI::App& app)
{
	auto arguments = std::make_shared<RunArguments>();
	CLI::App* command = app.add_subcommand("run", "plan, simulate and render a scene (docs/scene-format.md); exit 0 when it passes its checks");
	command->add_option("SCENE", arguments->m_scene, "a scene file, or the name of a shipped scene (spheres, parallel_plates, ...)")->required();
	command->add_option("--out", arguments->m_options.m_outDir,
						"output folder: metrics.json, series.csv, plots.png, frames/, video.mp4; the previous run's outputs there are deleted first")
		->required();
	command->add_flag("--no-render", arguments->m_noRender, "no frames, no video");
	command->add_option("--duration", arguments->m_duration, "simulated seconds at most, instead of the scene's duration")->check(femplanPositive("duration (s)"));
	command->add_flag("--quiet", arguments->m_options.m_quiet, "no progress and no summary");
	command->add_flag("--vtk", arguments->m_options.m_writeVtk, "also write DIR/vtk/series.pvd and one .vtu a frame (ParaView)");
	command->add_flag("--profile", arguments->m_options.m_profile,
					  "metrics.json gets simulation.stages: wall seconds per stage of the physics and the work behind them (Newton iterations, "
					  "PCG iterations, line-search trials, CCD tests, factorisations, candidate searches)");
	command->add_option("--threads", arguments->m_options.m_numThreads,
						"solver threads of every body (0: all hardware threads; default: the bodies' own, 1); results are the same for any count")
		->check(CLI::Range(0, 1024));
	return {command, [arguments] { return runSceneCommand(*arguments); }};
}

namespace
{
/// The scene file of a Table I row: in --scenes DIR when given, else where femplan run finds it.
std::string table1Scene(const std::string& directory, const std::string& name)
{
	return directory.empty() ? femplanFindScene(name) : directory + "/" + name + ".json";
}

int printTable1(const std::string& directory, const std::string& out)
{
	struct Row
	{
		const char* m_scene;
		const char* m_paperName;
		int m_paperTets;
		double m_paperPlanning, m_paperFps;
	};
	const Row rows[] = {{"parallel_plates", "Parallel Plates", 376, 0.7, 8.1},
						{"parallel_plates_soft_robot", "Parallel Plates (soft robot)", 376, 0.7, 8.1},
						{"offset_plates", "Offset Plates", 376, 0.9, 8.0},
						{"spheres", "Spheres", 1753, 3.4, 1.1}};
	std::ostringstream table;
	table << "Table I, reproduced: " << cpuName() << ", one thread, physics only (frames of 1/30 s simulated per wall second).\n"
		  << "Paper: 2.0 GHz Core 2 Duo notebook (2008).\n\n"
		  << "| scene | tets (paper) | tets (ours) | planning s (paper) | planning ms (ours) | fps (paper) | fps (ours) | speed-up | goal | max penetration m |\n"
		  << "|---|---|---|---|---|---|---|---|---|---|\n";
	bool allPassed = true;
	for (const Row& row : rows)
	{
		SceneRunOptions options;
		options.m_render = false;
		options.m_quiet = true;
		const nlohmann::json m = runScene(loadSceneFile(table1Scene(directory, row.m_scene)), options);
		const bool simulated = m.contains("simulation");
		const double fps = simulated ? m["simulation"]["frames_per_s"].get<double>() : 0;
		char line[512];
		std::snprintf(line, sizeof line, "| %s | %d | %d | %.1f | %.2f | %.1f | %.0f | %.0fx | %s | %.2e |\n", row.m_paperName, row.m_paperTets,
					  m["tets_total"].get<int>(), row.m_paperPlanning, 1000 * m["planning"]["time_s"].get<double>(), row.m_paperFps, fps,
					  fps / row.m_paperFps, simulated && m["outcome"]["goal_reached"].get<bool>() ? "reached" : "NOT reached",
					  simulated ? m["contact"]["max_penetration_m"].get<double>() : 0.0);
		table << line;
		allPassed = allPassed && m["passed"].get<bool>();
	}
	std::printf("%s", table.str().c_str());
	if (!out.empty())
	{
		std::ofstream file(out);
		file << table.str();
		if (!file.flush()) throw btFemError("cannot write " + out);
	}
	return allPassed ? 0 : 1;
}
}  // namespace

FemplanCommand addTable1Command(CLI::App& app)
{
	struct Table1Arguments
	{
		std::string m_scenes, m_out;
	};
	auto arguments = std::make_shared<Table1Arguments>();
	CLI::App* command = app.add_subcommand("table1", "the paper's Table I beside ours (no rendering); exit 0 when every scene passes");
	command->add_option("--scenes", arguments->m_scenes, "folder of the scene files (default: the shipped scenes, found as for femplan run)")
		->check(CLI::ExistingDirectory);
	command->add_option("--out", arguments->m_out, "also write the table to this Markdown file");
	return {command, [arguments] { return printTable1(arguments->m_scenes, arguments->m_out); }};
}

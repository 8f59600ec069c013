// femplan run and femplan table1 (the paper's experiments, section IV and Table I).
#include "FemplanCommands.h"

#include "scene/SceneRunner.h"

#include <BulletFEM/btFemError.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace
{
/// Removes "name VALUE" from args; returns VALUE or `fallback`.
std::string takeOption(std::vector<std::string>& args, const std::string& name, const std::string& fallback)
{
	for (size_t i = 0; i < args.size(); ++i)
		if (args[i] == name)
		{
			if (i + 1 >= args.size()) throw btFemError(name + " needs a value");
			const std::string value = args[i + 1];
			args.erase(args.begin() + long(i), args.begin() + long(i) + 2);
			return value;
		}
	return fallback;
}

bool takeFlag(std::vector<std::string>& args, const std::string& name)
{
	for (size_t i = 0; i < args.size(); ++i)
		if (args[i] == name)
		{
			args.erase(args.begin() + long(i));
			return true;
		}
	return false;
}

std::string cpuName()
{
	std::ifstream in("/proc/cpuinfo");
	std::string line;
	while (std::getline(in, line))
		if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
	return "unknown CPU";
}
}  // namespace

int femplanRun(std::vector<std::string> args)
{
	SceneRunOptions options;
	options.m_outDir = takeOption(args, "--out", "");
	options.m_render = !takeFlag(args, "--no-render");
	options.m_quiet = takeFlag(args, "--quiet");
	options.m_writeVtk = takeFlag(args, "--vtk");
	const std::string duration = takeOption(args, "--duration", "");
	if (!duration.empty()) options.m_duration = std::atof(duration.c_str());
	if (args.size() != 1 || options.m_outDir.empty()) throw btFemError("usage: femplan run SCENE.json --out DIR [--no-render] [--duration S] [--quiet]");
	const SceneDescription scene = loadSceneFile(args[0]);
	const nlohmann::json metrics = runScene(scene, options);
	if (!options.m_quiet)
	{
		std::printf("%s: %d tets, planning %.1f ms (%s), %s after %.2f s simulated, %.0f frames/s (physics only), max penetration %.2e m\n",
					scene.m_name.c_str(), metrics["tets_total"].get<int>(), 1000 * metrics["planning"]["time_s"].get<double>(),
					metrics["planning"]["found"].get<bool>() ? "found" : "not found",
					metrics.contains("outcome") && metrics["outcome"]["goal_reached"].get<bool>() ? "goal reached" : "goal NOT reached",
					metrics.contains("simulation") ? metrics["simulation"]["sim_time_s"].get<double>() : 0.0,
					metrics.contains("simulation") ? metrics["simulation"]["frames_per_s"].get<double>() : 0.0,
					metrics.contains("contact") ? metrics["contact"]["max_penetration_m"].get<double>() : 0.0);
		for (const auto& failure : metrics["failures"]) std::printf("  FAILED: %s\n", failure.get<std::string>().c_str());
		std::printf("outputs in %s (metrics.json, series.csv, plots.png%s%s)\n", options.m_outDir.c_str(), options.m_render ? ", frames/" : "",
					options.m_writeVtk ? ", vtk/series.pvd" : "");
	}
	return metrics["passed"].get<bool>() ? 0 : 1;
}

int femplanTable1(std::vector<std::string> args)
{
	const std::string directory = takeOption(args, "--scenes", "data/scenes");
	const std::string out = takeOption(args, "--out", "");
	if (!args.empty()) throw btFemError("usage: femplan table1 [--scenes DIR] [--out FILE.md]");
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
		const nlohmann::json m = runScene(loadSceneFile(directory + "/" + row.m_scene + ".json"), options);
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
	if (!out.empty()) std::ofstream(out) << table.str();
	return allPassed ? 0 : 1;
}

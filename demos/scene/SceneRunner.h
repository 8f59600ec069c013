#ifndef BULLETFEM_DEMOS_SCENE_RUNNER_H
#define BULLETFEM_DEMOS_SCENE_RUNNER_H

#include "SceneDescription.h"
#include "ScenePlanning.h"  // scenePlannerSettings

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

/// Options of one scene run (femplan run).
struct SceneRunOptions
{
	std::string m_outDir;        ///< where frames, metrics.json, series.csv, plots.png go ("" = nothing written)
	bool m_render = true;        ///< frames (and video when ffmpeg is installed)
	bool m_progress = true;      ///< progress bar on a terminal, plain lines otherwise
	double m_duration = -1;      ///< override of the scene's duration (s), < 0: the scene's
	bool m_quiet = false;        ///< no progress output at all (tests)
	int m_numThreads = -1;       ///< solver threads of every body (0: all hardware threads), < 0: the bodies' default
	bool m_writeVtk = false;     ///< ParaView output: DIR/vtk/series.pvd and one .vtu a frame (docs/scene-format.md)
	bool m_profile = false;      ///< metrics.json gets simulation.stages: seconds and counts per stage (SceneProfile.h)
	/// When set, receives every body's final node positions (scene order), for determinism checks.
	std::vector<Eigen::VectorXd>* m_finalPositions = nullptr;
};

/// Plans the guide path, simulates until the goal or the duration, checks the acceptance
/// criteria and returns metrics.json's content. "passed" says whether the goal was reached
/// with no failed check. With an output folder, the previous run's outputs there are deleted
/// first (SceneOutputFolder.h), and metrics.json is written even when no guide path is found.
nlohmann::json runScene(const SceneDescription& scene, const SceneRunOptions& options);

#endif

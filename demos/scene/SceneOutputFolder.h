#ifndef BULLETFEM_DEMOS_SCENE_OUTPUT_FOLDER_H
#define BULLETFEM_DEMOS_SCENE_OUTPUT_FOLDER_H

#include <nlohmann/json.hpp>
#include <string>

/// Makes `folder` ready for a scene run (femplan run --out, femplan plan --out): creates it,
/// checks that it can be written, and deletes what an earlier run or plan wrote there
/// (metrics.json, series.csv, plots.png, video.mp4, plan.png, frames/frame_NNNN.png,
/// vtk/series.pvd, vtk/*.vtu), so that no output of a longer or more successful earlier run is
/// taken for this one's. Other files are kept. Throws btFemError, one line naming the folder and
/// the reason, when it cannot be written.
void prepareSceneOutputFolder(const std::string& folder);

/// Writes FOLDER/metrics.json (indented); throws btFemError when it cannot.
void writeSceneMetrics(const std::string& folder, const nlohmann::json& metrics);

#endif

#ifndef BULLETFEM_DEMOS_SCENE_VTK_OUTPUT_H
#define BULLETFEM_DEMOS_SCENE_VTK_OUTPUT_H

#include "ScenePlanning.h"
#include "SceneWorld.h"

#include <BulletFEM/btFemVtkWriter.h>

#include <string>
#include <vector>

/// femplan run --vtk: DIR/vtk/series.pvd and one .vtu a frame (series_data/frame_NNNNNN.vtu),
/// each holding every FEM body, every rigid body as a surface and the guide path as a polyline
/// (btFemVtkFrame). The .pvd is rewritten after each frame, so a run that stops early opens too.
class SceneVtkOutput
{
public:
	/// Creates `directory` (and its parents).
	explicit SceneVtkOutput(const std::string& directory);
	void writeFrame(double time, SceneWorld& world, const std::vector<btVector3>& guidePath);

private:
	btFemPvdSeries m_series;
};

/// femplan plan: DIR/vtk/plan.vtu, the scene as a frame of the series above has it (FEM bodies,
/// rigid bodies), plus each obstacle's solid as tets, added after the bodies, and every robot's
/// guide path as a polyline (`guidePaths`: SceneWorld::robotIndices order). Cell fields on top of
/// btFemVtkFrame's: `solid_of_obstacle` (the solid's obstacle index, the scene order of the bodies
/// that are not robots; -1 on every other cell) and `centre_space` (1 on a probe cell, a region of
/// the robot's centre, 0 elsewhere). Creates the folder of `path`.
void writeScenePlanVtu(const std::string& path, SceneWorld& world, const std::vector<SceneSolid>& solids,
					   const std::vector<std::vector<btVector3>>& guidePaths);

#endif

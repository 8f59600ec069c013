#ifndef BULLETFEM_DEMOS_SCENE_VTK_OUTPUT_H
#define BULLETFEM_DEMOS_SCENE_VTK_OUTPUT_H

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

#endif

#ifndef BULLETFEM_DEMOS_SCENE_FRAME_RENDERER_H
#define BULLETFEM_DEMOS_SCENE_FRAME_RENDERER_H

#include "SceneWorld.h"

#include "render/SceneRenderer.h"

#include <Eigen/Core>
#include <string>
#include <vector>

/// What the legend of one frame says.
struct SceneFrameInfo
{
	double m_time;                 ///< simulated time (s)
	int m_index;                   ///< frame number
	double m_distanceToGoal;       ///< of the control point (m)
	std::vector<double> m_elastic; ///< elastic energy per FEM body (J), scene order
};

/// The pictures of femplan run: every FEM body (coloured by body or by strain-energy density),
/// every rigid body at its pose (a plane as the ground, where it is; without one, a floor at the
/// bottom of the bounds), the shrunk obstacles when the scene asks, the guide path as a tube, and
/// a legend. The path and shrunk obstacles are read at each frame (they are planned after this
/// is made).
class SceneFrameRenderer
{
public:
	SceneFrameRenderer(const SceneDescription& scene, SceneWorld& world, const std::vector<btVector3>& guidePath,
					   const std::vector<std::vector<Eigen::Vector3d>>& shrunk);
	const std::string& getRenderer() const { return m_renderer.getRenderer(); }
	/// Renders the world's current state and writes it as a PNG.
	void renderFrame(const SceneFrameInfo& info, const std::string& pngPath);

private:
	/// Strain-energy density at each node: the energy of its tets over their rest volume (J/m^3).
	static std::vector<double> nodeEnergyDensity(const btFemBody& body);
	void addFemMeshes();
	/// The obstacles as the planner shrank them, translucent (render.show_shrunk).
	void addShrunkMeshes();
	/// The rigid bodies at their current poses; true if one of them is a plane (the ground).
	bool addRigidMeshes();
	void drawLegend(Image& image, const SceneFrameInfo& info);

	const SceneDescription& m_scene;
	SceneWorld& m_world;
	const std::vector<btVector3>& m_guidePath;                    ///< the runner's, not owned
	const std::vector<std::vector<Eigen::Vector3d>>& m_shrunk;    ///< the runner's, not owned
	SceneRenderer m_renderer;
};

#endif

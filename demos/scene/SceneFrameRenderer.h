#ifndef BULLETFEM_DEMOS_SCENE_FRAME_RENDERER_H
#define BULLETFEM_DEMOS_SCENE_FRAME_RENDERER_H

#include "ScenePlanning.h"
#include "SceneWorld.h"

#include "render/SceneRenderer.h"

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

/// What the legend of one frame says.
struct SceneFrameInfo
{
	double m_time;                 ///< simulated time (s)
	int m_index;                   ///< frame number
	double m_distanceToGoal;       ///< of the control point (m)
	std::vector<double> m_elastic; ///< elastic energy per FEM body (J), scene order
	std::vector<bool> m_arrived;   ///< per robot (SceneWorld::robotIndices order): at its goal
};

/// The pictures of femplan run: every FEM body (coloured by body or by strain-energy density),
/// every rigid body at its pose (a plane as the ground, where it is; without one, a floor at the
/// bottom of the bounds), the shrunk obstacles when the scene asks, each robot's guide path as a
/// tube (one robot: blue; several: each in its robot's colour), and a legend that names each
/// robot and, with several, whether it has arrived. The path and shrunk obstacles are read at each frame (they are planned after this
/// is made). With the planner's solids (showSolids, femplan plan), the obstacles are translucent
/// and their solids shaded inside them.
class SceneFrameRenderer
{
public:
	/// `guidePaths`: one per robot, in SceneWorld::robotIndices order.
	SceneFrameRenderer(const SceneDescription& scene, SceneWorld& world, const std::vector<std::vector<btVector3>>& guidePaths,
					   const std::vector<std::vector<Eigen::Vector3d>>& shrunk);
	const std::string& getRenderer() const { return m_renderer.getRenderer(); }
	/// Draws these solids from now on (scene order of the obstacles): their material opaque, the
	/// probe cells in the robot centre's space translucent, the obstacles around them translucent.
	void showSolids(const std::vector<SceneSolid>& solids) { m_solids = solids; }
	/// Renders the world's current state and writes it as a PNG.
	void renderFrame(const SceneFrameInfo& info, const std::string& pngPath);

private:
	/// Strain-energy density at each node: the energy of its tets over their rest volume (J/m^3).
	static std::vector<double> nodeEnergyDensity(const btFemBody& body);
	void addFemMeshes();
	/// The obstacles as the planner shrank them, translucent (render.show_shrunk).
	void addShrunkMeshes();
	/// The solids' surfaces (showSolids): material and probe cells, one mesh each.
	void addSolidMeshes();
	/// The rigid bodies at their current poses; true if one of them is a plane (the ground).
	bool addRigidMeshes();
	void drawLegend(Image& image, const SceneFrameInfo& info);
	/// The colour of robot k's guide path.
	Eigen::Vector3f pathColor(size_t k) const;
	/// The legend's rows for the solids: what each colour is.
	std::vector<std::pair<std::string, Eigen::Vector3f>> solidLegend() const;

	const SceneDescription& m_scene;
	SceneWorld& m_world;
	const std::vector<std::vector<btVector3>>& m_guidePaths;      ///< the runner's, not owned
	const std::vector<std::vector<Eigen::Vector3d>>& m_shrunk;    ///< the runner's, not owned
	std::vector<SceneSolid> m_solids;                             ///< showSolids
	SceneRenderer m_renderer;
};

#endif

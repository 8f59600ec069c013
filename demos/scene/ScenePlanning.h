#ifndef BULLETFEM_DEMOS_SCENE_PLANNING_H
#define BULLETFEM_DEMOS_SCENE_PLANNING_H

// A scene's guide paths, planned among its bodies as they are: what `femplan run` does before it
// simulates, and all that `femplan plan` does. One robot: btFemGuidePathPlanner; several:
// btFemMultiRobotPlanner (issue 17).
#include "SceneWorld.h"

#include <BulletFEM/BulletFEMPlanner.h>

#include <Eigen/Core>
#include <array>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

/// The plan of a scene and metrics.json's "planning" section for it.
struct ScenePlan
{
	bool m_found = false;
	nlohmann::json m_metrics;                    ///< metrics.json's "planning" section
	std::vector<std::vector<btVector3>> m_paths; ///< every robot's guide path, SceneWorld::robotIndices order; empty unless found
	std::vector<btFemRobotPlan> m_robots;        ///< several robots: each one's schedule (waits, start gates, helper), same order
	/// One robot: the planner, holding the solids of its plan (getShrunkObstacle) and kept for
	/// re-planning after a stall; null with several robots.
	std::unique_ptr<btFemGuidePathPlanner> m_planner;
	double m_robotRadius = 0;                    ///< one robot: its farthest node from the control point at the start (m)
};

/// Plans every robot of `world` (the bodies where they are now). Throws btFemError for a bad
/// "planner" object (scenePlannerSettings); a path that is not found is m_found false, with the
/// planner's message in m_metrics["error"].
ScenePlan planScene(const SceneDescription& scene, SceneWorld& world);

/// The guide-path settings a scene's "planner" object asks for. Throws btFemError naming the key
/// for objective "energy" with a planner that does not optimise.
btFemGuidePathSettings scenePlannerSettings(const ScenePlanner& planner);

/// One entry of planning.paths: when (simulated time, s) and from where a path was planned, and why.
nlohmann::json scenePlannedPathJson(double time, const btVector3& start, const btFemGuidePathResult& plan, const std::string& reason);

/// One obstacle's solid, the region the guide path keeps out of (btFemShrunkObstacle), copied
/// so that it outlives the planner.
struct SceneSolid
{
	std::string m_name;                     ///< the obstacle's
	std::vector<Eigen::Vector3d> m_nodes;   ///< corner positions (m)
	std::vector<std::array<int, 4>> m_tets; ///< corners into m_nodes
	/// The leading tets that are regions of the robot's centre (the physical shrink's probe
	/// cells); the others are the obstacle's material (heuristic: shrunk; physical: immovable).
	int m_numCentreSpaceTets = 0;
};

/// The solids of the last plan, in the planner's obstacle order (the scene's bodies that are not
/// robots). Empty with several robots: btFemMultiRobotPlanner keeps no robot's solids.
std::vector<SceneSolid> scenePlanSolids(const ScenePlan& plan);

#endif

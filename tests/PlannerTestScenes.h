#ifndef PLANNER_TEST_SCENES_H
#define PLANNER_TEST_SCENES_H

// The paper's three planning scenes (section IV) and small helpers, shared by the planner tests
// and planner/bench. y is up; no gravity (the paper's plate scenes have none).
#include <BulletFEM/BulletFEM.h>
#include <BulletFEM/BulletFEMPlanner.h>

#include <memory>
#include <string>
#include <vector>

/// The paper's method (shrink toward the centroid): the default became the physical shrink in
/// issue 14, and these tests check the heuristic.
inline btFemGuidePathSettings heuristicSettings()
{
	btFemGuidePathSettings settings;
	settings.m_shrinkMethod = btFemShrinkMethod::Heuristic;
	return settings;
}

struct PlannerScene
{
	std::string m_name;
	std::vector<std::unique_ptr<btFemBody>> m_bodies; ///< owns the robot (first) and the obstacles
	btFemBody* m_robot = nullptr;
	std::vector<btFemBody*> m_obstacles;
	btVector3 m_boundsMin, m_boundsMax, m_goal;

	btFemBody* add(const btFemTetMesh& mesh, const btFemMaterial& material, const btVector3& at, const std::string& name)
	{
		m_bodies.push_back(std::make_unique<btFemBody>(mesh, material));
		btFemBody* body = m_bodies.back().get();
		body->setName(name);
		body->transform(btTransform(btQuaternion::getIdentity(), at));
		if (!m_robot) m_robot = body;
		else m_obstacles.push_back(body);
		return body;
	}
	int totalTets() const
	{
		int n = 0;
		for (const auto& b : m_bodies) n += b->getNumTets();
		return n;
	}
	btFemGuidePathPlanner makePlanner(const btFemGuidePathSettings& settings = heuristicSettings()) const
	{
		return btFemGuidePathPlanner(m_robot, m_obstacles, m_boundsMin, m_boundsMax, settings);
	}
};

/// A plate of extents (1, 0.05, 0.6): thin along y, 6 x 1 x 3 Kuhn cells (108 tets).
inline btFemTetMesh plannerPlateMesh() { return btFemTetMesh::box(btVector3(0.5f, 0.025f, 0.3f), {6, 1, 3}); }

/// Two plates at equal height above a ball robot (radius 0.2), gap 0.2 between them (narrower than
/// the robot), goal above. 378 tets (paper: 376). plateStiffness = E_plate / E_robot.
inline PlannerScene makeParallelPlates(double plateStiffness = 0.01, double rightPlateLift = 0)
{
	PlannerScene scene;
	scene.m_name = rightPlateLift == 0 ? "parallel plates" : "offset plates";
	const btFemMaterial robot(btScalar(1e5), btScalar(0.3), btScalar(1000));
	const btFemMaterial plate(btScalar(1e5 * plateStiffness), btScalar(0.3), btScalar(1000));
	scene.add(btFemTetMesh::sphere(btScalar(0.2), 3), robot, btVector3(0, 0, 0), "robot");
	scene.add(plannerPlateMesh(), plate, btVector3(-0.6f, 1.0f, 0), "left plate");
	scene.add(plannerPlateMesh(), plate, btVector3(0.6f, btScalar(1.0 + rightPlateLift), 0), "right plate");
	scene.m_boundsMin = btVector3(-1.2f, -0.4f, -0.3f);
	scene.m_boundsMax = btVector3(1.2f, 2.2f, 0.3f);
	scene.m_goal = btVector3(0, 2.0f, 0);
	return scene;
}

/// Not a paper scene: the two plates touch (no gap) and are rigid (1000 times the robot's E), so
/// the point must go round an outer end of the plates through a 0.2 wide passage. A harder case
/// for the planner than the paper's scenes, where the goal is straight above the gap.
inline PlannerScene makeClosedRigidPlates()
{
	PlannerScene scene = makeParallelPlates(1e3);
	scene.m_name = "closed rigid plates";
	scene.m_obstacles[0]->transform(btTransform(btQuaternion::getIdentity(), btVector3(0.1f, 0, 0)));
	scene.m_obstacles[1]->transform(btTransform(btQuaternion::getIdentity(), btVector3(-0.1f, 0, 0)));
	return scene;
}

/// The offset plates: the right plate 0.4 higher than the left (paper IV.B).
inline PlannerScene makeOffsetPlates(double plateStiffness = 0.01)
{
	PlannerScene scene = makeParallelPlates(plateStiffness, 0.4);
	return scene;
}

/// Four balls of various sizes in a box, robot at the bottom, goal at the top; robot and balls of
/// the same stiffness and density (paper IV.C). 1698 tets (paper: 1753).
inline PlannerScene makeSpheres()
{
	PlannerScene scene;
	scene.m_name = "spheres";
	const btFemMaterial material(btScalar(1e5), btScalar(0.3), btScalar(1000));
	scene.add(btFemTetMesh::sphere(btScalar(0.25), 4), material, btVector3(0, 0.2f, 0), "robot");
	// Ball 1 sits right above the robot and ball 4 right below the goal: no straight way up.
	scene.add(btFemTetMesh::sphere(btScalar(0.5), 4), material, btVector3(0.05f, 1.0f, 0.05f), "ball 1");
	scene.add(btFemTetMesh::sphere(btScalar(0.45), 4), material, btVector3(-0.5f, 1.7f, 0.45f), "ball 2");
	scene.add(btFemTetMesh::sphere(btScalar(0.4), 4), material, btVector3(0.5f, 1.75f, -0.45f), "ball 3");
	scene.add(btFemTetMesh::sphere(btScalar(0.35), 3), material, btVector3(-0.05f, 2.3f, -0.05f), "ball 4");
	scene.m_boundsMin = btVector3(-1, -0.2f, -1);
	scene.m_boundsMax = btVector3(1, 3.0f, 1);
	scene.m_goal = btVector3(0, 2.8f, 0);
	return scene;
}

/// Distance from p to segment a-b, computed here independently of btFemGuidePath.
inline double pointSegmentDistance(const btVector3& p, const btVector3& a, const btVector3& b)
{
	const btVector3 ab = b - a;
	const double len2 = double(ab.length2());
	double t = len2 > 0 ? double((p - a).dot(ab)) / len2 : 0;
	t = t < 0 ? 0 : (t > 1 ? 1 : t);
	return double((p - (a + btScalar(t) * ab)).length());
}

/// Distance from p to a polyline.
inline double pointPolylineDistance(const btVector3& p, const std::vector<btVector3>& path)
{
	if (path.size() == 1) return double((p - path[0]).length());
	double best = 1e300;
	for (size_t i = 1; i < path.size(); ++i)
	{
		const double d = pointSegmentDistance(p, path[i - 1], path[i]);
		if (d < best) best = d;
	}
	return best;
}

#endif

#include "SceneStartCheck.h"

#include <BulletFEM/btFemRigidObstacle.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace
{
std::string formatDepth(double depth, double tolerance)
{
	std::ostringstream out;
	out << depth << " m deep; the scene's penetration limit is " << tolerance << " m";
	return out.str();
}

[[noreturn]] void failInside(SceneWorld& world, btFemBody& robot, const std::string& other, const std::string& detail)
{
	throw btFemError(world.scene().m_file + ": robot '" + robot.getName() + "' starts inside '" + other + "' (" + detail +
					 "): move them apart");
}

void checkAgainstFemBodies(SceneWorld& world, int robotIndex, double tolerance)
{
	btFemBody& robot = world.body(robotIndex);
	for (int i = 0; i < world.getNumBodies(); ++i)
	{
		if (i == robotIndex) continue;
		btFemBody& other = world.body(i);
		const btFemPenetrationResult r = btFemMeasurePenetration(std::vector<btFemBody*>{&robot, &other});
		if (r.m_depth <= tolerance) continue;
		const std::string who = r.m_body == &robot ? "a node of '" + robot.getName() + "' is " : "a node of '" + other.getName() + "' is ";
		failInside(world, robot, other.getName(), who + formatDepth(r.m_depth, tolerance));
	}
}

void checkAgainstRigidBodies(SceneWorld& world, int robotIndex, double tolerance)
{
	btFemBody& robot = world.body(robotIndex);
	for (int i = 0; i < world.getNumRigidBodies(); ++i)
	{
		const btFemRigidObstacle solid(&world.rigidBody(i), world.rigidDescription(i).m_name);
		double deepest = 0;
		for (int n = 0; n < robot.getNumNodes(); ++n)
		{
			const btVector3 p = robot.getNodePosition(n);
			deepest = std::max(deepest, -solid.signedDistance(Eigen::Vector3d(p.x(), p.y(), p.z())));
		}
		if (deepest > tolerance) failInside(world, robot, solid.getName(), "a node of '" + robot.getName() + "' is " + formatDepth(deepest, tolerance));
	}
}
}  // namespace

void checkRobotStartsFree(SceneWorld& world, double tolerance)
{
	for (int robot : world.robotIndices())  // every robot, against obstacles and the other robots
	{
		checkAgainstFemBodies(world, robot, tolerance);
		checkAgainstRigidBodies(world, robot, tolerance);
	}
}

double robotRestSize(const btFemBody& robot)
{
	btVector3 lo = robot.getNodeRestPosition(0), hi = lo;
	for (int n = 1; n < robot.getNumNodes(); ++n)
	{
		lo.setMin(robot.getNodeRestPosition(n));
		hi.setMax(robot.getNodeRestPosition(n));
	}
	return double((hi - lo).length());
}

double scenePenetrationLimit(SceneWorld& world)
{
	// 1e-3 of the smallest robot's rest size; with no robot (issue 34), of the smallest body's.
	double size = HUGE_VAL;
	for (int i : world.robotIndices()) size = std::min(size, robotRestSize(world.body(i)));
	if (world.robotIndices().empty())
		for (int i = 0; i < world.getNumBodies(); ++i) size = std::min(size, robotRestSize(world.body(i)));
	return 1e-3 * size;
}

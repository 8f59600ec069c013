#include "BulletFEM/btFemMultiRobotPlanner.h"

#include <BulletFEM/btFemBody.h>
#include <BulletFEM/btFemControlNode.h>
#include <BulletFEM/btFemError.h>

#include <BulletCollision/CollisionDispatch/btCollisionObject.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <sstream>

namespace
{
std::string formatNumber(double value)
{
	std::ostringstream out;
	out << value;
	return out.str();
}

void require(bool ok, const char* field, double value, const char* rule)
{
	if (!ok) throw btFemError(std::string("btFemMultiRobotSettings: ") + field + " = " + formatNumber(value) + " must be " + rule);
}

/// Largest distance of a node from the control node: the robot's reach about its control point.
double robotRadius(const btFemBody& robot)
{
	const btVector3 c = robot.getNodePosition(btFemControlNode::find(robot));
	double r = 0;
	for (int n = 0; n < robot.getNumNodes(); ++n) r = std::max(r, double((robot.getNodePosition(n) - c).length()));
	return r;
}

double polylineLength(const std::vector<btVector3>& path)
{
	double length = 0;
	for (size_t i = 1; i < path.size(); ++i) length += double((path[i] - path[i - 1]).length());
	return length;
}

/// A solid sphere the guide-path search keeps out of (another robot's start or goal).
struct btFemRobotBlocker
{
	btFemRobotBlocker(const btVector3& centre, double radius, const std::string& name) : m_shape(btScalar(radius)), m_name(name)
	{
		m_object.setCollisionShape(&m_shape);
		m_object.setWorldTransform(btTransform(btQuaternion::getIdentity(), centre));
	}
	btSphereShape m_shape;
	btCollisionObject m_object;
	std::string m_name;
};
}  // namespace

void btFemMultiRobotSettings::validate() const
{
	m_guide.validate();
	require(m_timeLimit > 0 && std::isfinite(m_timeLimit), "m_timeLimit", m_timeLimit, "> 0 and finite");
	require(m_margin >= 0 && std::isfinite(m_margin), "m_margin", m_margin, ">= 0");
	require(m_timeStep > 0 && std::isfinite(m_timeStep), "m_timeStep", m_timeStep, "> 0");
	require(m_timeSlack >= 0 && std::isfinite(m_timeSlack), "m_timeSlack", m_timeSlack, ">= 0");
	require(m_delayStep > 0 && std::isfinite(m_delayStep), "m_delayStep", m_delayStep, "> 0");
	require(m_maxDelay >= 0 && std::isfinite(m_maxDelay), "m_maxDelay", m_maxDelay, ">= 0");
	require(m_speedFraction > 0 && m_speedFraction <= 1, "m_speedFraction", m_speedFraction, "in (0, 1]");
}

double btFemRobotPlan::progressAt(double t) const { return std::min(m_length, std::max(0.0, t - m_startDelay) * m_speed); }

btVector3 btFemRobotPlan::positionAt(double t) const
{
	if (m_path.empty()) return btVector3(0, 0, 0);
	double s = std::max(0.0, t - m_startDelay) * m_speed;
	for (size_t i = 1; i < m_path.size(); ++i)
	{
		const double piece = double((m_path[i] - m_path[i - 1]).length());
		if (s <= piece && piece > 0) return m_path[i - 1] + btScalar(s / piece) * (m_path[i] - m_path[i - 1]);
		s -= piece;
	}
	return m_path.back();
}

btFemMultiRobotPlanner::btFemMultiRobotPlanner(const std::vector<btFemBody*>& obstacles, const btVector3& boundsMin, const btVector3& boundsMax,
											   const btFemMultiRobotSettings& settings)
	: m_obstacles(obstacles), m_boundsMin(boundsMin), m_boundsMax(boundsMax), m_settings(settings)
{
	for (size_t i = 0; i < obstacles.size(); ++i)
		if (!obstacles[i]) throw btFemError("btFemMultiRobotPlanner: obstacle " + std::to_string(i) + " is null");
	m_settings.validate();
}

int btFemMultiRobotPlanner::addRobot(btFemBody* robot, const btVector3& goal, double maxSpeed)
{
	if (!robot) throw btFemError("btFemMultiRobotPlanner: null robot");
	for (const Robot& r : m_robots)
		if (r.m_body == robot) throw btFemError("btFemMultiRobotPlanner: robot '" + robot->getName() + "' added twice");
	if (robot->getNumFixedNodes() == robot->getNumNodes())
		throw btFemError("btFemMultiRobotPlanner: every node of robot '" + robot->getName() + "' is fixed, so it cannot move along a path");
	if (!(maxSpeed > 0) || !std::isfinite(maxSpeed))
		throw btFemError("btFemMultiRobotPlanner: maxSpeed of robot '" + robot->getName() + "' = " + formatNumber(maxSpeed) + " must be > 0");
	m_robots.push_back({robot, goal, maxSpeed});
	return int(m_robots.size()) - 1;
}

void btFemMultiRobotPlanner::addRigidObstacle(const btCollisionObject* object, const std::string& name) { m_rigid.emplace_back(object, name); }

double btFemMultiRobotPlanner::scheduleClearance(const btFemRobotPlan& a, const btFemRobotPlan& b, double margin, double timeStep, double slack)
{
	const double required = a.m_radius + b.m_radius + margin;
	const double end = std::max(a.m_arrivalTime, b.m_arrivalTime) + slack + timeStep;
	const int window = int(std::ceil(slack / timeStep));
	std::vector<btVector3> bAt;  // b's positions on the grid, from -slack
	for (int i = -window; double(i) * timeStep <= end + slack; ++i) bAt.push_back(b.positionAt(double(i) * timeStep));
	double clearance = HUGE_VAL;
	for (int i = 0; double(i) * timeStep <= end; ++i)
	{
		const btVector3 p = a.positionAt(double(i) * timeStep);
		for (int j = i; j <= i + 2 * window && j < int(bAt.size()); ++j)  // b within [t - slack, t + slack]
			clearance = std::min(clearance, double((p - bAt[size_t(j)]).length()) - required);
	}
	return clearance;
}

btFemGuidePathResult btFemMultiRobotPlanner::planPath(int k, const std::vector<btFemRobotPlan>& plans) const
{
	btFemBody* robot = m_robots[size_t(k)].m_body;
	btFemGuidePathSettings guide = m_settings.m_guide;
	if (guide.m_seed > 0) guide.m_seed += unsigned(k);
	btFemGuidePathPlanner planner(robot, m_obstacles, m_boundsMin, m_boundsMax, guide);
	for (const auto& rigid : m_rigid) planner.addRigidObstacle(rigid.first, rigid.second);
	// Earlier robots end at their goals and stay; later ones sit at their starts until they move.
	std::vector<std::unique_ptr<btFemRobotBlocker>> blockers;
	const double radius = plans[size_t(k)].m_radius;
	for (size_t j = 0; j < m_robots.size(); ++j)
	{
		if (int(j) == k) continue;
		const bool earlier = int(j) < k;
		const btVector3 at = earlier ? m_robots[j].m_goal : plans[j].m_path.front();
		blockers.push_back(std::make_unique<btFemRobotBlocker>(at, radius + plans[j].m_radius + m_settings.m_margin,
															   (earlier ? "goal of robot '" : "start of robot '") + plans[j].m_name + "'"));
		planner.addRigidObstacle(&blockers.back()->m_object, blockers.back()->m_name);
	}
	return planner.plan(m_robots[size_t(k)].m_goal);
}

bool btFemMultiRobotPlanner::findDelay(btFemRobotPlan& plan, const std::vector<btFemRobotPlan>& earlier, std::string& blocker) const
{
	for (double delay = 0; delay <= m_settings.m_maxDelay + 1e-9; delay += m_settings.m_delayStep)
	{
		plan.m_startDelay = delay;
		plan.m_arrivalTime = delay + (plan.m_speed > 0 ? plan.m_length / plan.m_speed : 0);
		blocker.clear();
		for (const btFemRobotPlan& other : earlier)
			if (scheduleClearance(plan, other, m_settings.m_margin, m_settings.m_timeStep, m_settings.m_timeSlack) < 0)
			{
				blocker = other.m_name;
				break;
			}
		if (blocker.empty()) return true;
	}
	return false;
}

btFemMultiRobotResult btFemMultiRobotPlanner::plan()
{
	const auto begin = std::chrono::steady_clock::now();
	auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count(); };
	m_settings.validate();
	btFemMultiRobotResult result;
	// Starts and radii first: a robot's path keeps clear of the later robots' starts.
	for (size_t k = 0; k < m_robots.size(); ++k)
	{
		btFemRobotPlan p;
		p.m_name = m_robots[k].m_body->getName();
		p.m_radius = robotRadius(*m_robots[k].m_body);
		p.m_speed = m_settings.m_speedFraction * m_robots[k].m_maxSpeed;
		p.m_priority = int(k);
		p.m_path = {m_robots[k].m_body->getNodePosition(btFemControlNode::find(*m_robots[k].m_body))};
		result.m_robots.push_back(p);
	}
	for (size_t k = 0; k < m_robots.size(); ++k)
	{
		btFemRobotPlan& p = result.m_robots[k];
		if (elapsed() > m_settings.m_timeLimit)
		{
			result.m_error = "btFemMultiRobotPlanner: time limit of " + formatNumber(m_settings.m_timeLimit) + " s reached before robot '" + p.m_name + "'";
			break;
		}
		const btFemGuidePathResult path = planPath(int(k), result.m_robots);
		if (!path.found)
		{
			result.m_error = "btFemMultiRobotPlanner: robot '" + p.m_name + "': " + path.error;
			break;
		}
		p.m_path = path.path;
		p.m_length = polylineLength(p.m_path);
		std::string blocker;
		const std::vector<btFemRobotPlan> earlier(result.m_robots.begin(), result.m_robots.begin() + long(k));
		if (!findDelay(p, earlier, blocker))
		{
			result.m_error = "btFemMultiRobotPlanner: robot '" + p.m_name + "': no start delay up to " + formatNumber(m_settings.m_maxDelay) +
							 " s keeps it clear of robot '" + blocker + "'";
			break;
		}
		if (p.m_startDelay > 0) p.m_waits.push_back({0.0, p.m_startDelay});
		// A robot that waits, waits for the earlier ones to be where their schedules have them.
		for (size_t j = 0; j < k && p.m_startDelay > 0; ++j)
			if (result.m_robots[j].progressAt(p.m_startDelay) > 0) p.m_startGates.push_back({int(j), result.m_robots[j].progressAt(p.m_startDelay)});
	}
	result.m_found = result.m_error.empty();
	result.m_planningTime = elapsed();
	return result;
}

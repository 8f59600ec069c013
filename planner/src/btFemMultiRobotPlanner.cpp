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

/// Radius of the sphere of the robot's rest volume: how far it reaches into an obstacle it
/// brushes. (m_radius, the farthest node from the control node, is for keeping robots apart: it
/// is larger, by the control node's offset from the centre, and would see overlaps that are not.)
double volumeRadius(const btFemBody& robot) { return std::cbrt(3 * double(robot.getRestVolume()) / (4 * M_PI)); }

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

namespace
{
/// The waits on the way (s > 0), in order along the path.
std::vector<btFemPathFollowerWait> holdsOnTheWay(const btFemRobotPlan& p)
{
	std::vector<btFemPathFollowerWait> holds;
	for (const btFemPathFollowerWait& w : p.m_waits)
		if (w.m_s > 0) holds.push_back(w);
	std::sort(holds.begin(), holds.end(), [](const btFemPathFollowerWait& a, const btFemPathFollowerWait& b) { return a.m_s < b.m_s; });
	return holds;
}
}  // namespace

double btFemRobotPlan::progressAt(double t) const
{
	double time = m_startDelay, s = 0;
	for (const btFemPathFollowerWait& w : holdsOnTheWay(*this))
	{
		const double reach = time + (w.m_s - s) / m_speed;
		if (t <= reach) return std::min(m_length, s + std::max(0.0, t - time) * m_speed);
		const double leave = std::max(reach, w.m_until);
		if (t <= leave) return std::min(m_length, w.m_s);
		time = leave;
		s = w.m_s;
	}
	return std::min(m_length, s + std::max(0.0, t - time) * m_speed);
}

double btFemRobotPlan::timeAt(double target) const
{
	double time = m_startDelay, s = 0;
	for (const btFemPathFollowerWait& w : holdsOnTheWay(*this))
	{
		if (target <= w.m_s) break;
		time = std::max(time + (w.m_s - s) / m_speed, w.m_until);
		s = w.m_s;
	}
	return time + std::max(0.0, std::min(target, m_length) - s) / m_speed;
}

void btFemRobotPlan::updateArrival() { m_arrivalTime = m_speed > 0 ? timeAt(m_length) : m_startDelay; }

btVector3 btFemRobotPlan::positionAt(double t) const
{
	if (m_path.empty()) return btVector3(0, 0, 0);
	double s = progressAt(t);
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

int btFemMultiRobotPlanner::addRobot(btFemBody* robot, const btVector3& goal, double maxSpeed, double maxForce, double acceleration)
{
	if (!robot) throw btFemError("btFemMultiRobotPlanner: null robot");
	for (const Robot& r : m_robots)
		if (r.m_body == robot) throw btFemError("btFemMultiRobotPlanner: robot '" + robot->getName() + "' added twice");
	if (robot->getNumFixedNodes() == robot->getNumNodes())
		throw btFemError("btFemMultiRobotPlanner: every node of robot '" + robot->getName() + "' is fixed, so it cannot move along a path");
	if (!(maxSpeed > 0) || !std::isfinite(maxSpeed))
		throw btFemError("btFemMultiRobotPlanner: maxSpeed of robot '" + robot->getName() + "' = " + formatNumber(maxSpeed) + " must be > 0");
	if (!(maxForce > 0))
		throw btFemError("btFemMultiRobotPlanner: maxForce of robot '" + robot->getName() + "' = " + formatNumber(maxForce) + " must be > 0");
	if (!(acceleration >= 0) || !std::isfinite(acceleration))
		throw btFemError("btFemMultiRobotPlanner: acceleration of robot '" + robot->getName() + "' = " + formatNumber(acceleration) +
						 " must be >= 0 and finite (0: the guide settings')");
	m_robots.push_back({robot, goal, maxSpeed, maxForce, acceleration});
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

btVector3 btFemMultiRobotPlanner::restingPlace(const btFemRobotPlan& p, Stage stage)
{
	return stage == Stage::Unscheduled ? p.m_path.front() : p.m_path.back();
}

btFemGuidePathResult btFemMultiRobotPlanner::planPath(int k, const std::vector<btFemRobotPlan>& plans, const std::vector<Stage>& stage,
													   const btVector3& to, bool ignoreUnscheduled) const
{
	btFemBody* robot = m_robots[size_t(k)].m_body;
	btFemGuidePathSettings guide = m_settings.m_guide;
	if (guide.m_seed > 0) guide.m_seed += unsigned(k);
	// Issue 31: the push this robot's follower really has.
	if (m_robots[size_t(k)].m_acceleration > 0) guide.m_physical.m_pushAcceleration = m_robots[size_t(k)].m_acceleration;
	guide.m_physical.m_pushForceLimit = std::min(guide.m_physical.m_pushForceLimit, m_robots[size_t(k)].m_maxForce);
	btFemGuidePathPlanner planner(robot, m_obstacles, m_boundsMin, m_boundsMax, guide);
	for (const auto& rigid : m_rigid) planner.addRigidObstacle(rigid.first, rigid.second);
	// Where the others stay put while k moves: scheduled robots at their goals (they end there and
	// stay), the others at their parking points or starts (until they move).
	std::vector<std::unique_ptr<btFemRobotBlocker>> blockers;
	const double radius = plans[size_t(k)].m_radius;
	// The sphere is where k's control point must not come: the planner keeps its own distance from
	// a rigid surface on top (physical: k's squeezed half-width), which the radius already holds.
	const double kept = planner.getRigidKeptDistance();
	for (size_t j = 0; j < m_robots.size(); ++j)
	{
		if (int(j) == k || (ignoreUnscheduled && stage[j] == Stage::Unscheduled)) continue;
		const btVector3 at = stage[j] == Stage::Scheduled ? m_robots[j].m_goal : restingPlace(plans[j], stage[j]);
		const char* what = stage[j] == Stage::Scheduled ? "goal of robot '" : stage[j] == Stage::Parked ? "parking point of robot '" : "start of robot '";
		const double reach = radius + plans[j].m_radius + m_settings.m_margin;
		blockers.push_back(std::make_unique<btFemRobotBlocker>(at, std::max(0.5 * reach, reach - kept), what + plans[j].m_name + "'"));
		planner.addRigidObstacle(&blockers.back()->m_object, blockers.back()->m_name);
	}
	if (stage[size_t(k)] == Stage::Parked) return planner.plan(restingPlace(plans[size_t(k)], Stage::Parked), to);
	return planner.plan(to);
}

bool btFemMultiRobotPlanner::findDelay(btFemRobotPlan& plan, const std::vector<btFemRobotPlan>& earlier, double minDelay, std::string& blocker) const
{
	const double first = std::max(0.0, m_settings.m_delayStep * std::ceil(minDelay / m_settings.m_delayStep - 1e-9));
	for (double delay = first; delay <= m_settings.m_maxDelay + first + 1e-9; delay += m_settings.m_delayStep)
	{
		plan.m_startDelay = delay;
		plan.updateArrival();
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

std::vector<btFemMultiRobotPlanner::Help> btFemMultiRobotPlanner::findHelpers(std::vector<btFemRobotPlan>& plans) const
{
	std::vector<Help> help(m_robots.size());
	bool limited = false;
	for (const Robot& r : m_robots) limited = limited || std::isfinite(r.m_maxForce);
	if (!limited) return help;  // nobody is weak: plan exactly as without limits
	// Each robot's path alone (no other robot), and the force each obstacle on it needs.
	std::vector<std::vector<btFemPassageForce>> needs(m_robots.size());
	const std::vector<Stage> nobody(m_robots.size(), Stage::Scheduled);  // only the others' goals
	for (size_t k = 0; k < m_robots.size(); ++k)
	{
		const btFemGuidePathResult alone = planPath(int(k), plans, nobody, m_robots[k].m_goal);
		if (alone.found) needs[k] = btFemEstimatePassageForces(*m_robots[k].m_body, volumeRadius(*m_robots[k].m_body), alone.path, plans[k].m_speed, m_obstacles);
		for (const btFemPassageForce& f : needs[k]) plans[k].m_neededForce = std::max(plans[k].m_neededForce, f.m_force);
	}
	for (size_t k = 0; k < m_robots.size(); ++k)
		for (const btFemPassageForce& f : needs[k])
		{
			if (f.m_force <= m_robots[k].m_maxForce || help[k].m_helper >= 0) continue;
			for (size_t j = 0; j < m_robots.size() && help[k].m_helper < 0; ++j)
			{
				if (j == k || help[j].m_helper >= 0) continue;  // a robot that needs help cannot give it
				for (const btFemPassageForce& g : needs[j])
					if (g.m_obstacle == f.m_obstacle && g.m_force <= m_robots[j].m_maxForce) help[k] = {int(j), f.m_obstacle};
			}
		}
	return help;
}

std::vector<int> btFemMultiRobotPlanner::planningOrder(const std::vector<Help>& help) const
{
	std::vector<int> order;
	std::vector<bool> placed(m_robots.size(), false);
	for (size_t k = 0; k < m_robots.size(); ++k)
	{
		const int helper = help[k].m_helper;
		if (helper >= 0 && !placed[size_t(helper)]) order.push_back(helper), placed[size_t(helper)] = true;
		if (!placed[k]) order.push_back(int(k)), placed[k] = true;
	}
	return order;
}

bool btFemMultiRobotPlanner::scheduleRobot(int k, const std::vector<Help>& help, std::vector<btFemRobotPlan>& plans, const std::vector<bool>& planned)
{
	btFemRobotPlan& p = plans[size_t(k)];
	const btFemBody& body = *m_robots[size_t(k)].m_body;
	// A helper holds in the middle of its overlap with the obstacle: there, wedged in, it keeps the
	// passage open (the deepest point is no better a choice: the overlap is flat across a plate's
	// thickness, and the inflated-tet measure overstates it near edges). Until
	// the helped robot is scheduled, the hold lasts as long as the longest delay.
	for (size_t w = 0; w < help.size(); ++w)
	{
		if (help[w].m_helper != k) continue;
		const std::vector<btFemBody*> obstacle{m_obstacles[size_t(help[w].m_obstacle)]};
		const std::vector<btFemPassageForce> f = btFemEstimatePassageForces(body, volumeRadius(body), p.m_path, p.m_speed, obstacle);
		if (f.empty()) break;
		p.m_helps = int(w);
		p.m_holdS = 0.5 * (f.front().m_sEnter + f.front().m_sExit);
		p.m_waits.push_back({p.m_holdS, m_settings.m_maxDelay + p.m_length / p.m_speed});
	}
	// A helped robot reaches the obstacle only once its helper holds there (plus the slack).
	double minDelay = 0;
	const int helper = help[size_t(k)].m_helper;
	double exitS = -1;
	if (helper >= 0 && plans[size_t(helper)].m_helps == k)
	{
		const std::vector<btFemBody*> obstacle{m_obstacles[size_t(help[size_t(k)].m_obstacle)]};
		const std::vector<btFemPassageForce> f = btFemEstimatePassageForces(body, volumeRadius(body), p.m_path, p.m_speed, obstacle);
		if (!f.empty())
		{
			p.m_helper = helper;
			exitS = f.front().m_sExit;
			const btFemRobotPlan& h = plans[size_t(helper)];
			minDelay = std::max(0.0, h.timeAt(h.m_holdS) + m_settings.m_timeSlack - f.front().m_sEnter / p.m_speed);
		}
	}
	std::vector<btFemRobotPlan> earlier;
	for (size_t j = 0; j < plans.size(); ++j)
		if (planned[j]) earlier.push_back(plans[j]);
	if (!findDelay(p, earlier, minDelay, m_blocker)) return false;
	if (p.m_startDelay > 0) p.m_waits.push_back({0.0, p.m_startDelay});
	// A robot that waits, waits for the earlier ones to be where their schedules have them.
	for (size_t j = 0; j < plans.size() && p.m_startDelay > 0; ++j)
		if (planned[j] && plans[j].progressAt(p.m_startDelay) > 0) p.m_startGates.push_back({int(j), plans[j].progressAt(p.m_startDelay)});
	// The helper's hold ends (nominally) a slack after the helped robot is through.
	if (exitS >= 0)
	{
		btFemRobotPlan& h = plans[size_t(helper)];
		h.m_releaseS = exitS;
		for (btFemPathFollowerWait& w : h.m_waits)
			if (w.m_s == h.m_holdS) w.m_until = p.timeAt(exitS) + m_settings.m_timeSlack;
		h.updateArrival();
	}
	return true;
}

namespace
{
/// Distance of a point from a polyline (m).
double distanceToPath(const btVector3& p, const std::vector<btVector3>& path)
{
	double best = path.empty() ? HUGE_VAL : double((p - path.front()).length());
	for (size_t i = 1; i < path.size(); ++i)
	{
		const btVector3 d = path[i] - path[i - 1];
		const double len2 = double(d.length2());
		const double t = len2 > 0 ? std::clamp(double((p - path[i - 1]).dot(d)) / len2, 0.0, 1.0) : 0.0;
		best = std::min(best, double((p - (path[i - 1] + btScalar(t) * d)).length()));
	}
	return best;
}

/// Arc length of the point of a polyline nearest to p (m).
double arcLengthNearest(const btVector3& p, const std::vector<btVector3>& path)
{
	double best = HUGE_VAL, at = 0, s = 0;
	for (size_t i = 1; i < path.size(); ++i)
	{
		const btVector3 d = path[i] - path[i - 1];
		const double len = double(d.length());
		const double t = len > 0 ? std::clamp(double((p - path[i - 1]).dot(d)) / (len * len), 0.0, 1.0) : 0.0;
		const double dist = double((p - (path[i - 1] + btScalar(t) * d)).length());
		if (dist < best) best = dist, at = s + t * len;
		s += len;
	}
	return at;
}

/// Unit directions to step aside in: a Fibonacci sphere, with the axes along which the planning
/// box is too thin for the robot to move flattened out (a box one robot thick is a plane).
std::vector<btVector3> asideDirections(const btVector3& boundsMin, const btVector3& boundsMax, double radius)
{
	const int count = 64;
	std::vector<btVector3> out;
	for (int i = 0; i < count; ++i)
	{
		const double z = 1 - (2 * i + 1) / double(count), ring = std::sqrt(std::max(0.0, 1 - z * z));
		const double phi = i * M_PI * (3 - std::sqrt(5.0));
		btVector3 d(btScalar(ring * std::cos(phi)), btScalar(ring * std::sin(phi)), btScalar(z));
		for (int a = 0; a < 3; ++a)
			if (double(boundsMax[a] - boundsMin[a]) < 2 * radius) d[a] = 0;
		if (d.length2() < 1e-6) continue;
		d.normalize();
		bool seen = false;
		for (const btVector3& e : out) seen = seen || e.dot(d) > btScalar(0.999);
		if (!seen) out.push_back(d);
	}
	return out;
}
}  // namespace

std::vector<btFemRobotPlan> btFemMultiRobotPlanner::scheduledOthers(int k, const Progress& progress) const
{
	std::vector<btFemRobotPlan> out;
	for (size_t j = 0; j < m_robots.size(); ++j)
		if (int(j) != k && progress.m_stage[j] != Stage::Unscheduled) out.push_back(progress.m_plans[j]);
	return out;
}

std::vector<int> btFemMultiRobotPlanner::robotsInTheWay(int k, const std::vector<btVector3>& path, const Progress& progress) const
{
	std::vector<std::pair<double, int>> found;  // (arc length where the path passes it, robot)
	for (size_t j = 0; j < m_robots.size(); ++j)
	{
		if (int(j) == k || progress.m_stage[j] != Stage::Unscheduled) continue;
		const btFemRobotPlan& other = progress.m_plans[j];
		const double reach = progress.m_plans[size_t(k)].m_radius + other.m_radius + m_settings.m_margin;
		if (distanceToPath(other.m_path.front(), path) < reach) found.emplace_back(arcLengthNearest(other.m_path.front(), path), int(j));
	}
	std::sort(found.begin(), found.end());  // the first in the way first
	std::vector<int> out;
	for (const auto& f : found) out.push_back(f.second);
	return out;
}

bool btFemMultiRobotPlanner::park(int j, int k, const std::vector<btVector3>& way, Progress& progress)
{
	btFemRobotPlan& p = progress.m_plans[size_t(j)];
	const btVector3 from = p.m_path.front();
	const double needed = p.m_radius + progress.m_plans[size_t(k)].m_radius + m_settings.m_margin;
	// Candidates about the start, nearest first and, at one distance, farthest from the way first.
	struct Candidate
	{
		double m_distance, m_offWay;
		btVector3 m_point;
	};
	std::vector<Candidate> candidates;
	for (double step : {0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0})
		for (const btVector3& d : asideDirections(m_boundsMin, m_boundsMax, p.m_radius))
		{
			const btVector3 q = from + btScalar(step * needed) * d;
			bool ok = q.x() >= m_boundsMin.x() && q.y() >= m_boundsMin.y() && q.z() >= m_boundsMin.z() &&
					  q.x() <= m_boundsMax.x() && q.y() <= m_boundsMax.y() && q.z() <= m_boundsMax.z();
			const double offWay = distanceToPath(q, way);
			ok = ok && offWay >= needed * (1 + 1e-3);
			for (size_t i = 0; i < m_robots.size() && ok; ++i)
			{
				if (int(i) == j || int(i) == k) continue;
				const btVector3 at = progress.m_stage[i] == Stage::Scheduled ? m_robots[i].m_goal : restingPlace(progress.m_plans[i], progress.m_stage[i]);
				ok = double((q - at).length()) >= p.m_radius + progress.m_plans[i].m_radius + m_settings.m_margin;
			}
			if (ok) candidates.push_back({step * needed, offWay, q});
		}
	std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
		return a.m_distance != b.m_distance ? a.m_distance < b.m_distance : a.m_offWay > b.m_offWay;
	});
	const int maxTries = 12;  // each is a guide-path search
	btFemGuidePathResult leg;
	for (int n = 0; n < int(candidates.size()) && n < maxTries && !leg.found; ++n) leg = planPath(j, progress.m_plans, progress.m_stage, candidates[size_t(n)].m_point);
	if (!leg.found)
	{
		progress.m_error = "btFemMultiRobotPlanner: robot '" + p.m_name + "' sits in the only way of robot '" + progress.m_plans[size_t(k)].m_name +
						   "' and has no reachable place to step aside to (" + std::to_string(std::min(int(candidates.size()), maxTries)) +
						   " tried, " + formatNumber(needed) + " m off that way)";
		return false;
	}
	p.m_path = leg.path;
	p.m_length = polylineLength(p.m_path);
	p.m_parkS = p.m_length;
	p.m_parking = p.m_path.back();
	if (!findDelay(p, scheduledOthers(j, progress), 0, m_blocker))
	{
		progress.m_error = "btFemMultiRobotPlanner: robot '" + p.m_name + "': no start delay up to " + formatNumber(m_settings.m_maxDelay) +
						   " s keeps its way to its parking point clear of robot '" + m_blocker + "'";
		return false;
	}
	if (p.m_startDelay > 0) p.m_waits.push_back({0.0, p.m_startDelay});
	for (size_t i = 0; i < m_robots.size() && p.m_startDelay > 0; ++i)
		if (int(i) != j && progress.m_stage[i] != Stage::Unscheduled && progress.m_plans[i].progressAt(p.m_startDelay) > 0)
			p.m_startGates.push_back({int(i), progress.m_plans[i].progressAt(p.m_startDelay)});
	progress.m_stage[size_t(j)] = Stage::Parked;
	return true;
}

namespace
{
/// The arc length along `path` after which it keeps farther than `reach` from `other` (m): 0 when
/// it never comes that close, its length when its end does.
double clearOfAfter(const std::vector<btVector3>& path, const std::vector<btVector3>& other, double reach)
{
	const double step = 0.25 * reach;
	double s = 0, last = -1;
	for (size_t i = 1; i < path.size(); ++i)
	{
		const btVector3 d = path[i] - path[i - 1];
		const double len = double(d.length());
		const int n = std::max(1, int(std::ceil(len / step)));
		for (int m = 0; m <= n; ++m)
			if (distanceToPath(path[i - 1] + btScalar(double(m) / n) * d, other) < reach) last = s + len * m / n;
		s += len;
	}
	return last < 0 ? 0 : std::min(s, last + step);
}
}  // namespace

bool btFemMultiRobotPlanner::scheduleContinuation(int k, const std::vector<btVector3>& leg, Progress& progress)
{
	btFemRobotPlan& p = progress.m_plans[size_t(k)];
	const double holdS = p.m_length;
	const double arrival = p.timeAt(holdS);  // at the parking point
	// It leaves only once each scheduled robot is past every place within reach of its way on (or
	// arrived): then their speeds cannot bring them together, however late one is. Gates on that
	// progress hold it in the simulation; the nominal hold lasts at least as long.
	double earliest = arrival;
	for (size_t j = 0; j < m_robots.size(); ++j)
	{
		if (int(j) == k || progress.m_stage[j] == Stage::Unscheduled) continue;
		const btFemRobotPlan& other = progress.m_plans[j];
		const double s = clearOfAfter(other.m_path, leg, p.m_radius + other.m_radius + m_settings.m_margin);
		if (s <= 0) continue;
		p.m_holdGates.push_back({holdS, int(j), s});
		earliest = std::max(earliest, other.timeAt(s));
	}
	p.m_path.insert(p.m_path.end(), leg.begin() + 1, leg.end());
	p.m_length = polylineLength(p.m_path);
	p.m_waits.push_back({holdS, arrival});
	const size_t hold = p.m_waits.size() - 1;
	const std::vector<btFemRobotPlan> others = scheduledOthers(k, progress);
	const double first = m_settings.m_delayStep * std::ceil(earliest / m_settings.m_delayStep - 1e-9);
	bool clear = false;
	for (double until = first; until <= first + m_settings.m_maxDelay + 1e-9 && !clear; until += m_settings.m_delayStep)
	{
		p.m_waits[hold].m_until = until;
		p.updateArrival();
		clear = true;
		for (const btFemRobotPlan& other : others)
			if (scheduleClearance(p, other, m_settings.m_margin, m_settings.m_timeStep, m_settings.m_timeSlack) < 0)
			{
				m_blocker = other.m_name, clear = false;
				break;
			}
	}
	if (!clear)
	{
		progress.m_error = "btFemMultiRobotPlanner: robot '" + p.m_name + "': no hold at its parking point up to " + formatNumber(m_settings.m_maxDelay) +
						   " s keeps it clear of robot '" + m_blocker + "'";
		return false;
	}
	return true;
}

bool btFemMultiRobotPlanner::planRobot(int k, const std::vector<Help>& help, Progress& progress, const std::function<double()>& elapsed)
{
	std::vector<btFemRobotPlan>& plans = progress.m_plans;
	btFemRobotPlan& p = plans[size_t(k)];
	if (progress.m_stage[size_t(k)] == Stage::Scheduled) return true;
	if (elapsed() > m_settings.m_timeLimit)
	{
		progress.m_error = "btFemMultiRobotPlanner: time limit of " + formatNumber(m_settings.m_timeLimit) + " s reached before robot '" + p.m_name + "'";
		return false;
	}
	progress.m_open.push_back(k);
	const btVector3& goal = m_robots[size_t(k)].m_goal;
	btFemGuidePathResult path = planPath(k, plans, progress.m_stage, goal);
	if (!path.found)
	{
		// Blocked by robots that are only waiting where they are? Then they go first, so that they
		// have left in time; one whose planning is open (it waits on k: a cycle) steps aside.
		const btFemGuidePathResult way = planPath(k, plans, progress.m_stage, goal, true);
		const std::vector<int> inTheWay = way.found ? robotsInTheWay(k, way.path, progress) : std::vector<int>();
		for (int j : inTheWay)
		{
			if (progress.m_stage[size_t(j)] != Stage::Unscheduled) continue;  // scheduled meanwhile
			const bool open = std::find(progress.m_open.begin(), progress.m_open.end(), j) != progress.m_open.end();
			if (open ? !park(j, k, way.path, progress) : !planRobot(j, help, progress, elapsed)) return false;
		}
		if (!inTheWay.empty()) path = planPath(k, plans, progress.m_stage, goal);
	}
	if (!path.found)
	{
		progress.m_error = "btFemMultiRobotPlanner: robot '" + p.m_name + "': " + path.error;
		return false;
	}
	if (progress.m_stage[size_t(k)] == Stage::Parked)
	{
		if (!scheduleContinuation(k, path.path, progress)) return false;
	}
	else
	{
		p.m_path = path.path;
		p.m_length = polylineLength(p.m_path);
		std::vector<bool> scheduled(m_robots.size());
		for (size_t j = 0; j < m_robots.size(); ++j) scheduled[j] = int(j) != k && progress.m_stage[j] != Stage::Unscheduled;
		if (!scheduleRobot(k, help, plans, scheduled))
		{
			progress.m_error = "btFemMultiRobotPlanner: robot '" + p.m_name + "': no start delay up to " + formatNumber(m_settings.m_maxDelay) +
							   " s keeps it clear of robot '" + m_blocker + "'";
			return false;
		}
	}
	progress.m_stage[size_t(k)] = Stage::Scheduled;
	p.m_priority = progress.m_nextPriority++;
	progress.m_open.pop_back();
	return true;
}

btFemMultiRobotResult btFemMultiRobotPlanner::plan()
{
	const auto begin = std::chrono::steady_clock::now();
	const std::function<double()> elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count(); };
	m_settings.validate();
	btFemMultiRobotResult result;
	// Starts and radii first: a robot's path keeps clear of the later robots' starts.
	for (size_t k = 0; k < m_robots.size(); ++k)
	{
		btFemRobotPlan p;
		p.m_name = m_robots[k].m_body->getName();
		p.m_radius = robotRadius(*m_robots[k].m_body);
		p.m_speed = m_settings.m_speedFraction * m_robots[k].m_maxSpeed;
		p.m_path = {m_robots[k].m_body->getNodePosition(btFemControlNode::find(*m_robots[k].m_body))};
		result.m_robots.push_back(p);
	}
	const std::vector<Help> help = findHelpers(result.m_robots);
	Progress progress{result.m_robots, std::vector<Stage>(m_robots.size(), Stage::Unscheduled), {}, 0, ""};
	for (int k : planningOrder(help))
		if (!planRobot(k, help, progress, elapsed))
		{
			result.m_error = progress.m_error;
			break;
		}
	result.m_found = result.m_error.empty();
	result.m_planningTime = elapsed();
	return result;
}

#ifndef BT_FEM_MULTI_ROBOT_PLANNER_H
#define BT_FEM_MULTI_ROBOT_PLANNER_H

#include "btFemGuidePathPlanner.h"
#include "btFemPassageForce.h"
#include "btFemPathFollower.h"

#include <LinearMath/btVector3.h>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

class btFemBody;
class btCollisionObject;

/// Settings of btFemMultiRobotPlanner (docs/planner.md, "Several robots").
struct btFemMultiRobotSettings
{
	/// Every robot's guide path: planner, seed (robot k of the priority order is searched with
	/// seed + k, so that the robots do not share one random stream), per-robot time limit, shrink.
	btFemGuidePathSettings m_guide;
	/// Wall-clock limit of the whole plan() (s), > 0: checked before each robot is planned.
	double m_timeLimit = 10;
	/// Clearance added to the two robots' radii (m), >= 0.
	double m_margin = 0.03;
	/// Resolution of the timed schedules (s), > 0.
	double m_timeStep = 0.05;
	/// A robot reserves each of its positions from this long before to this long after its
	/// nominal time there (s), >= 0: the real robot is slower than the nominal one where it pushes
	/// an obstacle aside, and faster or slower around corners.
	double m_timeSlack = 1.0;
	/// Start delays tried: 0, m_delayStep, 2 m_delayStep, ... up to m_maxDelay (s).
	double m_delayStep = 0.25;
	double m_maxDelay = 60;
	/// Nominal speed of a robot along its path: this fraction of its follower's v_max, in (0, 1].
	double m_speedFraction = 0.7;

	/// Throws btFemError naming the bad field.
	void validate() const;
};

/// A start condition in progress rather than time: start only once robot m_robot (index in the
/// plan) has come m_s along its path, as far as its schedule has it at this robot's start. The
/// schedule's timing is nominal; the gate keeps the order when an earlier robot is late.
struct btFemRobotStartGate
{
	int m_robot = 0;  ///< an earlier robot
	double m_s = 0;   ///< arc length it must have reached (m)
};

/// A hold on the way that waits for another robot's progress: a robot that stepped aside (to its
/// parking point) stays there until each robot it yields to is past every place within reach of
/// its way on (or arrived). The schedule's timing is nominal; the gates keep them apart when one
/// is late, however late.
struct btFemRobotHoldGate
{
	double m_holdS = 0; ///< arc length of this robot's path where it holds (m)
	int m_robot = 0;    ///< the robot it waits for (index in the plan)
	double m_s = 0;     ///< arc length that robot must have reached, or its goal (m)
};

/// One robot's part of the plan.
struct btFemRobotPlan
{
	std::string m_name;               ///< the body's name
	std::vector<btVector3> m_path;    ///< guide path, start (control point) to goal
	double m_length = 0;              ///< of m_path (m)
	double m_radius = 0;              ///< largest distance of a node from the control point (m)
	double m_speed = 0;               ///< nominal speed of the schedule (m/s)
	double m_startDelay = 0;          ///< holds at its start this long (s): wait and yield
	double m_arrivalTime = 0;         ///< nominal arrival: delay + length / speed (s)
	int m_priority = 0;               ///< place in the planning order (0 first)
	/// The follower's waits that realise the schedule (a start delay is a wait at s = 0).
	std::vector<btFemPathFollowerWait> m_waits;
	/// Progress of the earlier robots this robot's start waits for (in addition to the delay).
	std::vector<btFemRobotStartGate> m_startGates;
	/// Cooperation: the largest force its path needs (btFemEstimatePassageForces, N), and the
	/// robot that opens the passage for it (index in the plan, -1: none) or that it opens for.
	double m_neededForce = 0;
	int m_helper = -1;
	int m_helps = -1;
	/// A helper holds at arc length m_holdS (a wait there) until the robot it helps has come
	/// m_releaseS along its own path (the end of its overlap with the obstacle), at the earliest at
	/// the wait's nominal time.
	double m_holdS = 0, m_releaseS = 0;
	/// Yielding (issue 31): a robot whose place another robot's only way runs through steps aside
	/// first, to m_parking (at arc length m_parkS of m_path; -1: it does not park), holds there
	/// (a wait, and m_holdGates) until the others are by, then goes on to its goal.
	double m_parkS = -1;
	btVector3 m_parking = btVector3(0, 0, 0);
	std::vector<btFemRobotHoldGate> m_holdGates;

	/// Nominal position of the control point at time t (s): at the start until the delay is over,
	/// then along the path at m_speed, holding at each wait (s > 0) until its time, then at the goal.
	btVector3 positionAt(double t) const;
	/// Nominal arc length along the path at time t (m).
	double progressAt(double t) const;
	/// Nominal time at which the robot reaches arc length s (s): the first, if it holds there.
	double timeAt(double s) const;
	/// Sets m_arrivalTime from the schedule.
	void updateArrival();
};

/// What plan() returns. When !m_found, m_error says which robot failed and why.
struct btFemMultiRobotResult
{
	bool m_found = false;
	std::vector<btFemRobotPlan> m_robots; ///< in the order the robots were added
	double m_planningTime = 0;            ///< wall time of plan() (s)
	std::string m_error;                  ///< empty when found
};

/// Guide paths for several FEM robots in one deformable world (issue 17, the paper's section V):
/// prioritized planning with a reservation table in space-time.
///
/// Robots are planned one at a time in the order they were added (deterministic; the scene's
/// order). Robot k's guide path is btFemGuidePathPlanner's among the shrunk obstacles, with
/// solid spheres, of radius r_k + r_j + margin about the control point, where the other robots
/// stay put while k moves: each scheduled robot's goal (it ends up there and stays), and each
/// unscheduled robot's start (it sits there until it moves) or parking point. A scheduled robot's
/// start is no sphere: it is reserved only over the time the robot is there, by its schedule. In
/// time, robot k then waits: the smallest start delay (0, step, 2 step, ...) whose timed schedule
/// keeps its control point at least r_k + r_j + margin from every scheduled robot's reserved
/// positions (its nominal position within +-m_timeSlack) is taken. Robots are never obstacles
/// that get pushed: they wait and yield.
///
/// Yielding (issue 31, "robots in space and time"): when k's only way runs through the place of
/// an unscheduled robot j (each goal where another starts: a swap, a rotation), j is scheduled
/// first, recursively, so that it has left in time; where that comes back round to a robot
/// whose planning is in progress (a cycle), that robot steps aside first, to the nearest point
/// off the way of the robot it blocks (m_parkS, m_parking), waits there until it is by
/// (m_holdGates), and goes on afterwards.
///
/// Bodies and rigid objects are not owned and must outlive the planner.
class btFemMultiRobotPlanner
{
public:
	/// `obstacles`: the FEM bodies that are not robots (shrunk as in btFemGuidePathPlanner).
	btFemMultiRobotPlanner(const std::vector<btFemBody*>& obstacles, const btVector3& boundsMin, const btVector3& boundsMax,
						   const btFemMultiRobotSettings& settings = btFemMultiRobotSettings());

	btFemMultiRobotSettings& getSettings() { return m_settings; }
	const btFemMultiRobotSettings& getSettings() const { return m_settings; }
	void setSeed(unsigned int seed) { m_settings.m_guide.m_seed = seed; }
	void setTimeLimit(double seconds) { m_settings.m_timeLimit = seconds; }

	/// Adds a robot; its priority is its place in the order of the calls. maxSpeed: its
	/// follower's v_max (m/s, > 0). Throws btFemError for a null robot, a robot added twice or
	/// a robot with every node fixed. Returns its index.
	/// maxForce: the robot's "limits.max_force" (N, > 0; infinite: none). A robot whose path
	/// needs more (btFemEstimatePassageForces) gets a helper that can push hard enough, if one
	/// has a path through the same obstacle: the helper is planned first, holds in the passage
	/// (a wait at its deepest overlap) while the weak robot passes, then goes on.
	/// acceleration: its follower's a (m/s^2, > 0), the push the physical shrink allows it (robot
	/// mass x a, capped by maxForce; issue 31); 0: m_guide.m_physical.m_pushAcceleration.
	int addRobot(btFemBody* robot, const btVector3& goal, double maxSpeed, double maxForce = HUGE_VAL, double acceleration = 0);
	int getNumRobots() const { return int(m_robots.size()); }
	/// A solid obstacle for every robot (btFemGuidePathPlanner::addRigidObstacle).
	void addRigidObstacle(const btCollisionObject* object, const std::string& name);

	/// Plans every robot; deterministic for a seed > 0.
	btFemMultiRobotResult plan();

	/// Smallest distance minus the required clearance between two schedules over time (m),
	/// sampled every `timeStep`, each position compared with the other's within +-`slack`:
	/// >= 0 when the schedules never come closer than r_a + r_b + margin.
	static double scheduleClearance(const btFemRobotPlan& a, const btFemRobotPlan& b, double margin, double timeStep, double slack);

private:
	struct Robot
	{
		btFemBody* m_body;
		btVector3 m_goal;
		double m_maxSpeed;
		double m_maxForce;
		double m_acceleration; ///< follower's a (m/s^2); 0: the guide settings'
	};
	/// Who helps whom, through which obstacle.
	struct Help
	{
		int m_helper = -1, m_obstacle = -1;
	};

	/// Where a robot is in the planning: not yet scheduled (at its start), scheduled up to its
	/// parking point (and waiting there), or scheduled to its goal.
	enum class Stage
	{
		Unscheduled,
		Parked,
		Scheduled
	};
	/// Planning in progress: the plans, each robot's stage and the robots whose planning is open.
	struct Progress
	{
		std::vector<btFemRobotPlan>& m_plans;
		std::vector<Stage> m_stage;
		std::vector<int> m_open;   ///< robots whose planning has begun and not ended (a stack)
		int m_nextPriority = 0;    ///< the next robot scheduled to its goal gets this priority
		std::string m_error;
	};

	/// Where a robot stays put while another robot moves, by its stage: its start, its parking
	/// point, or its goal (a scheduled robot's start is reserved in time only, by its schedule).
	static btVector3 restingPlace(const btFemRobotPlan& p, Stage stage);
	/// Robot k's guide path among the obstacles and the spheres about where the other robots stay
	/// put, from k's start (or its parking point) to `to`. ignoreUnscheduled: leave out the
	/// unscheduled robots' starts (the way k would take if they had left).
	btFemGuidePathResult planPath(int k, const std::vector<btFemRobotPlan>& plans, const std::vector<Stage>& stage, const btVector3& to,
								  bool ignoreUnscheduled = false) const;
	/// Plans and schedules robot k to its goal, scheduling first the robots in its way (yielding).
	bool planRobot(int k, const std::vector<Help>& help, Progress& progress, const std::function<double()>& elapsed);
	/// The unscheduled robots (other than k) whose starts lie within reach of robot k's path.
	std::vector<int> robotsInTheWay(int k, const std::vector<btVector3>& path, const Progress& progress) const;
	/// Robot j steps aside: the nearest reachable point off `way` (robot k's path) and off every
	/// place where another robot stays put; its path there is scheduled (stage Parked).
	bool park(int j, int k, const std::vector<btVector3>& way, Progress& progress);
	/// A parked robot's way on from its parking point: it holds there until every scheduled robot
	/// is past the places within reach of `leg` (gates on their progress, so that lateness cannot
	/// bring them together) and its timed schedule keeps clear of them all.
	bool scheduleContinuation(int k, const std::vector<btVector3>& leg, Progress& progress);
	/// The scheduled robots' plans other than k's (what k must keep clear of).
	std::vector<btFemRobotPlan> scheduledOthers(int k, const Progress& progress) const;
	/// For each robot, the helper it needs (Help::m_helper -1: none), from each robot's path alone.
	std::vector<Help> findHelpers(std::vector<btFemRobotPlan>& plans) const;
	/// The planning order: the robots as added, each helper moved just before the robot it helps.
	std::vector<int> planningOrder(const std::vector<Help>& help) const;
	/// The smallest start delay >= minDelay that keeps robot k clear of the robots planned before it.
	bool findDelay(btFemRobotPlan& plan, const std::vector<btFemRobotPlan>& earlier, double minDelay, std::string& blocker) const;
	/// Robot k's timing: a helper's hold, the delay, the start gates, and the release of its helper.
	bool scheduleRobot(int k, const std::vector<Help>& help, std::vector<btFemRobotPlan>& plans, const std::vector<bool>& planned);

	std::string m_blocker; ///< the robot the last failed scheduleRobot could not keep clear of

	std::vector<btFemBody*> m_obstacles;
	btVector3 m_boundsMin, m_boundsMax;
	btFemMultiRobotSettings m_settings;
	std::vector<Robot> m_robots;
	std::vector<std::pair<const btCollisionObject*, std::string>> m_rigid;
};

#endif

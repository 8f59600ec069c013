#ifndef BT_FEM_PATH_FOLLOWER_H
#define BT_FEM_PATH_FOLLOWER_H

#include "btFemGuidePath.h"

#include <BulletDynamics/Dynamics/btActionInterface.h>
#include <LinearMath/btVector3.h>
#include <cmath>
#include <vector>

class btFemBody;

/// Hold at arc length m_s of the path until the follower's clock reaches m_until (s): how a
/// robot waits for another one (btFemMultiRobotPlanner). m_s = 0 is a start delay.
struct btFemPathFollowerWait
{
	double m_s = 0;      ///< where (arc length, m)
	double m_until = 0;  ///< until when (s since the follower's first update)
};

/// Tuning of btFemPathFollower beyond the paper's three numbers (see docs/planner.md).
struct btFemPathFollowerSettings
{
	/// Goal reached when the control point is this close to the last waypoint (m); 0: d_max / 2.
	double m_goalTolerance = 0;
	/// How far ahead of the current progress (arc length, m) the nearest path point is searched;
	/// 0: 4 d_max. Progress never goes back and never jumps further than this in one substep.
	double m_searchWindow = 0;
	/// The drive fades out linearly over the last m_speedBand * v_max below the speed limit (> 0).
	double m_speedBand = 0.2;
	/// Speed allowed at a corner of turning angle theta: m_cornerSpeedFactor * sqrt(a d_max) /
	/// sin(theta) (sin taken as 1 beyond 90 degrees), so the overshoot past a corner stays well
	/// inside d_max. <= 0 disables corner slowing (the paper's plain law).
	double m_cornerSpeedFactor = 0.5;
	/// Fraction of the acceleration planned for braking before corners and the goal, in (0, 1].
	double m_brakingFraction = 0.5;
	/// Cap of the magnitude of the summed control force (N, > 0; infinite: none): the acceleration
	/// is scaled down so that total mass * |a| <= m_maxForce (issue 17, "limits.max_force").
	double m_maxForce = HUGE_VAL;
	/// RMS strain (sqrt(2 W / (E V)), W the robot's elastic energy, E its mean Young's modulus, V
	/// its rest volume) above which the follower backs off: the acceleration is scaled by
	/// m_maxStrain / strain (> 0; infinite: never). Issue 17, "limits.max_strain".
	double m_maxStrain = HUGE_VAL;
	/// Holds on the way (wait and yield, btFemMultiRobotPlanner): the speed limit is 0 at each
	/// wait's arc length until its time has come.
	std::vector<btFemPathFollowerWait> m_waits;
	/// isStalled() after this long (s, > 0; infinite: never) without progress beyond m_stallDistance.
	double m_stallTime = 2.0;
	/// Progress along the path (arc length, m, >= 0) that counts as moving on; 0: d_max / 2.
	double m_stallDistance = 0;

	/// Throws btFemError naming the bad field.
	void validate() const;
};

/// Drives an FEM robot along a guide path (paper section III.B). Add it with world.addAction().
///
/// Every substep (btFemDynamicsWorld runs actions right before the FEM solve) it applies one
/// acceleration to every robot node (force m_i a, btFemBody::addAccelerationForSubstep):
///  - control point: the robot node nearest the robot's geometric centre (btFemControlNode);
///  - progress s: the arc-length parameter of the nearest path point, searched only in
///    [s, s + window], so it is monotone and cannot skip a loop of the path;
///  - with d the distance to that point and w = min(d / d_max, 1), the command is
///    (1 - w) a_along + w a_back: a_along drives along the path tangent toward the goal, a_back
///    straight back toward the path; each has magnitude up to `acceleration`, scaled down linearly
///    as the matching speed nears its limit (the speed cap of the paper);
///  - the speed limit along the path is v_max, lowered ahead of sharp corners and of the goal so
///    the robot can turn within d_max and stop at the goal; the approach speed toward the path is
///    limited to what can be stopped on it;
///  - any part of the acceleration that would take the control point's speed past v_max in this
///    substep is removed (a projection of the predicted velocity onto the v_max ball);
///  - goal reached when the control point is within the tolerance of the goal: from then on the
///    follower only brakes the robot to rest and holds it there.
class btFemPathFollower : public btActionInterface
{
public:
	/// `path` as btFemGuidePathResult::path. maxDistance (d_max, m), acceleration (m/s^2) and
	/// maxSpeed (v_max, m/s) must be > 0. Throws btFemError on bad arguments, and for a robot with
	/// every node fixed. updateAction throws btFemError when the robot is not a body of the
	/// btFemDynamicsWorld running the action.
	btFemPathFollower(btFemBody* robot, const std::vector<btVector3>& path, btScalar maxDistance, btScalar acceleration,
					  btScalar maxSpeed, const btFemPathFollowerSettings& settings = btFemPathFollowerSettings());

	void updateAction(btCollisionWorld* world, btScalar timeStep) override;
	void debugDraw(btIDebugDraw* drawer) override;

	bool goalReached() const { return m_goalReached; }
	int getControlNode() const { return m_controlNode; }
	btFemBody* getRobot() const { return m_robot; }
	const btFemGuidePath& getPath() const { return m_path; }
	const btFemPathFollowerSettings& getSettings() const { return m_settings; }
	btScalar getMaxDistance() const { return btScalar(m_maxDistance); }
	btScalar getAcceleration() const { return btScalar(m_acceleration); }
	btScalar getMaxSpeed() const { return btScalar(m_maxSpeed); }

	/// Arc-length progress along the path (m), monotone.
	double getProgress() const { return m_progress; }
	/// Distance from the control point to the path at the last update (m).
	double getDistanceToPath() const { return m_distance; }
	/// The acceleration applied in the last update.
	btVector3 getLastAcceleration() const;
	/// Magnitude of the summed control force of the last update: total mass * |a| (N).
	double getLastForce() const { return m_lastForce; }
	/// The robot's RMS strain at the last update (0 unless m_maxStrain is finite).
	double getLastRmsStrain() const { return m_lastRmsStrain; }
	/// The push added to the capped command because contact holds the robot (m/s^2, 0 when it
	/// moves freely; docs/planner.md section 4, "Speed cap and a blocked robot").
	double getBlockedPush() const { return m_push; }
	/// Simulated time the follower has run (s): the clock of the waits.
	double getTime() const { return m_time; }
	/// While held, the speed limit is 0 everywhere: the robot brakes and stays (a wait whose end
	/// is not a time but an event, e.g. another robot's progress).
	void setHeld(bool held) { m_held = held; }
	bool isHeld() const { return m_held; }
	/// The along-path speed limit at arc length s (v_max lowered before corners and the goal).
	double speedLimitAt(double s) const;
	/// Net work the control forces have done on the robot so far (J): sum over substeps and nodes
	/// of f_i . v_i h, f_i = m_i a the substep's force and v_i the node's velocity at the end of that
	/// substep (backward Euler moves a node by h v_end, so f . v_end h is exactly the force's work
	/// over the substep). Braking counts negative. Read it between world steps.
	double getTotalWork() const;
	/// No progress beyond the stall distance for the stall time (issue 14): the robot is stuck.
	/// Never after the goal is reached, and the clock does not run while the robot is held or
	/// waits on purpose (setHeld, a wait not yet over that it is braking for or standing at).
	bool isStalled() const { return m_stalled; }
	/// Time since the progress last moved on by the stall distance (s); 0 while waiting on purpose.
	double getTimeWithoutProgress() const { return m_time - m_stallSince; }

private:
	void checkRobotInWorld(btCollisionWorld* world) const;
	Eigen::Vector3d followAcceleration(const Eigen::Vector3d& x, const Eigen::Vector3d& v);
	Eigen::Vector3d holdAcceleration(const Eigen::Vector3d& v, double h) const;
	Eigen::Vector3d capSpeed(const Eigen::Vector3d& v, const Eigen::Vector3d& a, double h) const;
	/// Adds the blocked robot's push (issue 32): while the body, below the speed limit, takes up
	/// less than half of the capped push along the path, contact is holding it, and m_push grows
	/// to the full a.
	Eigen::Vector3d addBlockedPush(const Eigen::Vector3d& uncapped, const Eigen::Vector3d& capped, double h);
	/// The robot's mass-weighted mean node velocity.
	Eigen::Vector3d bodyVelocity() const;
	void computeCornerSpeeds();
	/// Scales the command down to the robot's limits (max force, strain back-off).
	Eigen::Vector3d applyLimits(const Eigen::Vector3d& a);
	/// The robot's RMS strain from its elastic energy.
	double rmsStrain() const;
	/// Work of the last update's acceleration over its substep, with the robot's current velocities (J).
	double lastSubstepWork() const;
	/// True while a wait not yet over holds the robot here or makes it brake toward it.
	bool waitingOnPurpose() const;
	/// Advances the stall clock after an update.
	void updateStall();

	btFemBody* m_robot;                  ///< not owned
	btFemGuidePath m_path;               ///< arc-length polyline
	double m_maxDistance, m_acceleration, m_maxSpeed; ///< d_max, a, v_max
	btFemPathFollowerSettings m_settings;
	double m_goalTolerance, m_searchWindow; ///< resolved from the settings
	int m_controlNode;                   ///< robot node nearest the geometric centre
	std::vector<double> m_cornerSpeed;   ///< speed allowed at each waypoint (0 at the goal)
	double m_progress = 0;               ///< arc-length parameter, monotone
	double m_distance = 0;               ///< last distance to the path
	Eigen::Vector3d m_lastAcceleration = Eigen::Vector3d::Zero();
	double m_push = 0;                   ///< blocked robot's added push (m/s^2), in [0, a]
	Eigen::Vector3d m_tangent = Eigen::Vector3d::Zero(); ///< path tangent at the progress, last update
	Eigen::Vector3d m_lastBodyVelocity = Eigen::Vector3d::Zero(); ///< body's mean velocity at the last update
	bool m_goalReached = false;
	double m_time = 0;                   ///< clock of the waits (s)
	bool m_held = false;                 ///< setHeld
	double m_lastForce = 0;              ///< N
	double m_lastRmsStrain = 0;
	double m_youngsModulus = 0;          ///< volume-weighted mean E of the robot (Pa)
	double m_work = 0;                   ///< work of every substep's force but the last (J)
	double m_lastStep = 0;               ///< h of the last update (s): its work is settled at the next one
	double m_stallDistance = 0;          ///< resolved from the settings (m)
	double m_stallS = 0;                 ///< progress when the stall clock last restarted (m)
	double m_stallSince = 0;             ///< follower time when it last restarted (s)
	bool m_stalled = false;              ///< isStalled
};

#endif

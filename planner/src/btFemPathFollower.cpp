#include "BulletFEM/btFemPathFollower.h"

#include <BulletFEM/btFemBody.h>
#include <BulletFEM/btFemControlNode.h>
#include <BulletFEM/btFemDynamicsWorld.h>
#include <BulletFEM/btFemError.h>
#include <BulletFEM/btFemObstacleShrinker.h>

#include <LinearMath/btIDebugDraw.h>
#include <algorithm>
#include <cmath>

namespace
{
Eigen::Vector3d toEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
btVector3 toBullet(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }

void requirePositive(double value, const char* what)
{
	if (!(value > 0) || !std::isfinite(value)) throw btFemError(std::string("btFemPathFollower: ") + what + " = " + std::to_string(value) + " must be > 0");
}
}  // namespace

void btFemPathFollowerSettings::validate() const
{
	auto fail = [](const char* field, double value, const char* rule) {
		throw btFemError(std::string("btFemPathFollowerSettings: ") + field + " = " + std::to_string(value) + " must be " + rule);
	};
	if (!(m_goalTolerance >= 0) || !std::isfinite(m_goalTolerance)) fail("m_goalTolerance", m_goalTolerance, ">= 0");
	if (!(m_searchWindow >= 0) || !std::isfinite(m_searchWindow)) fail("m_searchWindow", m_searchWindow, ">= 0");
	if (!(m_speedBand > 0) || !std::isfinite(m_speedBand)) fail("m_speedBand", m_speedBand, "> 0");
	if (!std::isfinite(m_cornerSpeedFactor)) fail("m_cornerSpeedFactor", m_cornerSpeedFactor, "finite");
	if (!(m_brakingFraction > 0 && m_brakingFraction <= 1)) fail("m_brakingFraction", m_brakingFraction, "in (0, 1]");
	if (!(m_maxForce > 0)) fail("m_maxForce", m_maxForce, "> 0");
	if (!(m_maxStrain > 0)) fail("m_maxStrain", m_maxStrain, "> 0");
	for (const btFemPathFollowerWait& w : m_waits)
		if (!(w.m_s >= 0) || !std::isfinite(w.m_s) || !std::isfinite(w.m_until)) fail("m_waits[].m_s", w.m_s, ">= 0, with a finite m_until");
	if (!(m_stallTime > 0)) fail("m_stallTime", m_stallTime, "> 0 (infinite: never stalled)");
	if (!(m_stallDistance >= 0) || !std::isfinite(m_stallDistance)) fail("m_stallDistance", m_stallDistance, ">= 0 and finite");
}

btFemPathFollower::btFemPathFollower(btFemBody* robot, const std::vector<btVector3>& path, btScalar maxDistance, btScalar acceleration,
									 btScalar maxSpeed, const btFemPathFollowerSettings& settings)
	: m_robot(robot), m_path(path), m_maxDistance(maxDistance), m_acceleration(acceleration), m_maxSpeed(maxSpeed), m_settings(settings)
{
	if (!robot) throw btFemError("btFemPathFollower: null robot");
	// A robot with every node clamped cannot move: no force the follower applies would act.
	if (robot->getNumFixedNodes() == robot->getNumNodes())
		throw btFemError("btFemPathFollower: every node of robot '" + robot->getName() + "' is fixed, so it cannot follow a path");
	requirePositive(m_maxDistance, "maxDistance (d_max)");
	requirePositive(m_acceleration, "acceleration");
	requirePositive(m_maxSpeed, "maxSpeed (v_max)");
	m_settings.validate();
	m_goalTolerance = m_settings.m_goalTolerance > 0 ? m_settings.m_goalTolerance : 0.5 * m_maxDistance;
	m_searchWindow = m_settings.m_searchWindow > 0 ? m_settings.m_searchWindow : 4 * m_maxDistance;
	m_stallDistance = m_settings.m_stallDistance > 0 ? m_settings.m_stallDistance : 0.5 * m_maxDistance;
	m_controlNode = btFemControlNode::find(*robot);
	m_youngsModulus = btFemObstacleShrinker::meanYoungsModulus(*robot);
	computeCornerSpeeds();
}

btVector3 btFemPathFollower::getLastAcceleration() const { return toBullet(m_lastAcceleration); }

void btFemPathFollower::computeCornerSpeeds()
{
	// The overshoot past a corner is about (v sin theta)^2 / a for the velocity that must be turned;
	// the corner speed keeps it a fraction of d_max.
	const int n = m_path.getNumWaypoints();
	m_cornerSpeed.assign(size_t(n), m_maxSpeed);
	const double base = m_settings.m_cornerSpeedFactor * std::sqrt(m_acceleration * m_maxDistance);
	for (int i = 1; i + 1 < n && m_settings.m_cornerSpeedFactor > 0; ++i)
	{
		const double theta = m_path.turnAngle(i);
		const double turn = theta >= M_PI / 2 ? 1.0 : std::sin(theta);
		if (turn > 1e-9) m_cornerSpeed[size_t(i)] = std::min(m_maxSpeed, base / turn);
	}
	m_cornerSpeed.back() = 0;  // stop at the goal
}

double btFemPathFollower::speedLimitAt(double s) const
{
	// Largest speed from which every upcoming corner (and the goal) can still be met at its own
	// speed, braking at m_brakingFraction * a: v^2 <= v_corner^2 + 2 a_brake (s_corner - s).
	const double brake = m_settings.m_brakingFraction * m_acceleration;
	const double reach = m_maxSpeed * m_maxSpeed / (2 * brake);  // beyond this no corner matters
	if (m_held) return 0;
	double limit = m_maxSpeed;
	// A wait not yet over is a stop: ahead of it the robot brakes as for the goal, at or past it
	// (and at s = 0 for a start delay) the limit is 0, so the along-path command holds it there.
	for (const btFemPathFollowerWait& w : m_settings.m_waits)
	{
		if (w.m_until <= m_time) continue;
		const double ahead = w.m_s - s;
		limit = std::min(limit, ahead <= 0 ? 0.0 : std::sqrt(2 * brake * ahead));
	}
	for (int j = 0; j < m_path.getNumWaypoints(); ++j)
	{
		const double ahead = m_path.getWaypointS(j) - s;
		if (ahead < 0) continue;
		if (ahead > reach) break;
		const double vc = m_cornerSpeed[size_t(j)];
		limit = std::min(limit, std::sqrt(vc * vc + 2 * brake * ahead));
	}
	return limit;
}

Eigen::Vector3d btFemPathFollower::followAcceleration(const Eigen::Vector3d& x, const Eigen::Vector3d& v)
{
	const btFemGuidePath::Projection p = m_path.project(x, m_progress, m_progress + m_searchWindow);
	m_progress = std::max(m_progress, p.m_s);
	m_tangent = p.m_tangent;
	m_distance = p.m_distance;
	const double band = m_settings.m_speedBand * m_maxSpeed;
	double w = std::min(1.0, m_distance / m_maxDistance);

	// Along the path: track the speed limit (drive below it, brake above it).
	Eigen::Vector3d along = Eigen::Vector3d::Zero();
	if (p.m_tangent.squaredNorm() > 0)
		along = m_acceleration * std::clamp((speedLimitAt(m_progress) - v.dot(p.m_tangent)) / band, -1.0, 1.0) * p.m_tangent;
	else  // a one-point path: its only point is the goal
		w = 1;
	// Back to the path: approach no faster than can be stopped on it.
	Eigen::Vector3d back = Eigen::Vector3d::Zero();
	if (m_distance > 0)
	{
		const Eigen::Vector3d n = (p.m_point - x) / m_distance;
		const double approach = std::min(m_maxSpeed, std::sqrt(2 * m_settings.m_brakingFraction * m_acceleration * m_distance));
		back = m_acceleration * std::clamp((approach - v.dot(n)) / band, -1.0, 1.0) * n;
	}
	return (1 - w) * along + w * back;
}

Eigen::Vector3d btFemPathFollower::holdAcceleration(const Eigen::Vector3d& v, double h) const
{
	// Brake to rest within this substep if the acceleration allows, else as hard as it allows.
	Eigen::Vector3d a = -v / h;
	const double norm = a.norm();
	return norm > m_acceleration ? Eigen::Vector3d(a * (m_acceleration / norm)) : a;
}

Eigen::Vector3d btFemPathFollower::capSpeed(const Eigen::Vector3d& v, const Eigen::Vector3d& a, double h) const
{
	// Remove the part of the command that would take the predicted speed past v_max (a turn at
	// full speed then rotates the velocity instead of adding to it).
	Eigen::Vector3d next = v + h * a;
	const double speed = next.norm();
	if (speed <= m_maxSpeed) return a;
	next *= m_maxSpeed / speed;
	Eigen::Vector3d capped = (next - v) / h;
	const double norm = capped.norm();
	if (norm > m_acceleration) capped *= m_acceleration / norm;  // already too fast: brake as hard as allowed
	return capped;
}

Eigen::Vector3d btFemPathFollower::bodyVelocity() const
{
	const double mass = double(m_robot->getTotalMass());
	return mass > 0 ? Eigen::Vector3d(toEigen(m_robot->getLinearMomentum()) / mass) : Eigen::Vector3d::Zero();
}

Eigen::Vector3d btFemPathFollower::addBlockedPush(const Eigen::Vector3d& uncapped, const Eigen::Vector3d& capped, double h)
{
	// The cap predicts the next speed as if the robot moved freely: v + h a. Held by contact it
	// does not, and the cap would leave it m v_max / h at most, however hard it should push. The
	// signature of that: the body (its mean velocity: a squeezed soft robot's control node
	// rattles inside it) took up less than half of the last substep's push along the path while
	// below the speed limit. Then the push grows, over kPushRise, to the full acceleration along
	// the path, and shrinks at the same rate while the body takes up most of it or nears the
	// speed limit (integral action: a squeezed robot's rebound does not undo it, and releasing it
	// at once would let the squeezed robot spring back); at the limit it is gone.
	const double kPushRise = 0.25;  // s from nothing to the full a
	const Eigen::Vector3d body = bodyVelocity();
	const Eigen::Vector3d& t = m_tangent;
	const double commanded = m_lastStep * m_lastAcceleration.dot(t);  // along the path, last substep
	const double realised = (body - m_lastBodyVelocity).dot(t);
	m_lastBodyVelocity = body;
	const double limit = speedLimitAt(m_progress), slow = limit - m_settings.m_speedBand * m_maxSpeed;
	const double speed = body.dot(t);
	const bool forward = uncapped.dot(t) > 0.5 * uncapped.norm();
	const bool measurable = commanded > 0.05 * m_lastStep * m_acceleration;
	const double rate = h * m_acceleration / kPushRise;
	if (!forward || !(limit > 0) || speed >= limit) m_push = 0;  // braking, held, or fast enough
	else if (speed < slow && measurable && realised < 0.5 * commanded) m_push = std::min(m_acceleration, m_push + rate);
	else if (speed >= slow || (measurable && realised > 0.8 * commanded)) m_push = std::max(0.0, m_push - rate);
	Eigen::Vector3d out = capped + m_push * t;
	const double norm = out.norm();
	if (norm > m_acceleration) out *= m_acceleration / norm;
	return out;
}

double btFemPathFollower::rmsStrain() const
{
	const double volume = double(m_robot->getRestVolume());
	if (!(volume > 0) || !(m_youngsModulus > 0)) return 0;
	return std::sqrt(std::max(0.0, 2 * double(m_robot->getElasticEnergy()) / (m_youngsModulus * volume)));
}

Eigen::Vector3d btFemPathFollower::applyLimits(const Eigen::Vector3d& a)
{
	Eigen::Vector3d out = a;
	// Back off while the robot is strained beyond what it can withstand: pushing less lets it
	// relax instead of forcing its way on.
	if (std::isfinite(m_settings.m_maxStrain))
	{
		m_lastRmsStrain = rmsStrain();
		if (m_lastRmsStrain > m_settings.m_maxStrain) out *= m_settings.m_maxStrain / m_lastRmsStrain;
	}
	const double mass = double(m_robot->getTotalMass());
	const double force = mass * out.norm();
	// A hair below the cap, so that rounding never takes the applied force above it.
	if (force > m_settings.m_maxForce) out *= (1 - 1e-12) * m_settings.m_maxForce / force;
	m_lastForce = mass * out.norm();
	return out;
}

void btFemPathFollower::updateAction(btCollisionWorld* world, btScalar timeStep)
{
	// Forces on a body the world does not step would pile up silently: say so instead.
	const btFemDynamicsWorld* femWorld = dynamic_cast<const btFemDynamicsWorld*>(world);
	if (!femWorld || std::find(femWorld->getFemBodies().begin(), femWorld->getFemBodies().end(), m_robot) == femWorld->getFemBodies().end())
		throw btFemError("btFemPathFollower: robot '" + m_robot->getName() + "' is not a body of the btFemDynamicsWorld that runs this action");
	const double h = double(timeStep);
	if (!(h > 0)) return;
	// The previous substep has been solved: its velocities are the ones its force worked against.
	m_work += lastSubstepWork();
	const Eigen::Vector3d x = toEigen(m_robot->getNodePosition(m_controlNode));
	const Eigen::Vector3d v = toEigen(m_robot->getNodeVelocity(m_controlNode));
	if (!m_goalReached && (x - m_path.getGoal()).norm() <= m_goalTolerance)
	{
		m_goalReached = true;
		m_progress = m_path.getLength();
	}
	if (m_goalReached)
	{
		m_distance = m_path.project(x, m_progress, m_progress).m_distance;
		m_lastAcceleration = holdAcceleration(v, h);
	}
	else
	{
		const Eigen::Vector3d command = followAcceleration(x, v);
		m_lastAcceleration = addBlockedPush(command, capSpeed(v, command, h), h);
	}
	m_lastAcceleration = applyLimits(m_lastAcceleration);
	m_time += h;
	m_lastStep = h;
	updateStall();
	m_robot->addAccelerationForSubstep(toBullet(m_lastAcceleration));
}

double btFemPathFollower::lastSubstepWork() const
{
	if (!(m_lastStep > 0)) return 0;
	// sum_i m_i a . v_i h = h a . (sum_i m_i v_i): the acceleration is the same at every node.
	const Eigen::VectorXd& v = m_robot->getVelocities();
	Eigen::Vector3d momentum = Eigen::Vector3d::Zero();
	const std::vector<double>& mass = m_robot->getSharedSettings().m_nodeMass;
	for (int n = 0; n < m_robot->getNumNodes(); ++n) momentum += mass[size_t(n)] * v.segment<3>(3 * n);
	// The applied acceleration went through btScalar: use the same rounded value.
	return m_lastStep * toEigen(toBullet(m_lastAcceleration)).dot(momentum);
}

double btFemPathFollower::getTotalWork() const { return m_work + lastSubstepWork(); }

bool btFemPathFollower::waitingOnPurpose() const
{
	if (m_held) return true;
	// A wait ahead within braking reach slows the robot down on purpose, as does one it stands at.
	const double reach = m_maxSpeed * m_maxSpeed / (2 * m_settings.m_brakingFraction * m_acceleration);
	for (const btFemPathFollowerWait& w : m_settings.m_waits)
		if (w.m_until > m_time && w.m_s - m_progress <= reach) return true;
	return false;
}

void btFemPathFollower::updateStall()
{
	// A robot at its goal, held, or braking for a wait is where it is meant to be: restart the
	// clock, so that a stall only counts time the robot was meant to move and did not.
	if (m_goalReached || waitingOnPurpose() || m_progress - m_stallS > m_stallDistance)
	{
		m_stallS = m_progress;
		m_stallSince = m_time;
		m_stalled = false;
		return;
	}
	m_stalled = m_time - m_stallSince >= m_settings.m_stallTime;
}

void btFemPathFollower::debugDraw(btIDebugDraw* drawer)
{
	if (!drawer) return;
	const btVector3 pathColor(0.2f, 0.8f, 0.2f), linkColor(0.9f, 0.6f, 0.1f);
	for (int i = 1; i < m_path.getNumWaypoints(); ++i)
		drawer->drawLine(toBullet(m_path.getWaypoint(i - 1)), toBullet(m_path.getWaypoint(i)), pathColor);
	const btVector3 x = m_robot->getNodePosition(m_controlNode);
	drawer->drawLine(x, toBullet(m_path.pointAt(m_progress)), linkColor);
}

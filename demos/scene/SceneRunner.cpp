// femplan run: guide path -> simulation with the follower -> metrics, series, frames, plots.
#include "SceneRunner.h"
#include "SceneBodyVolume.h"
#include "SceneOutputFolder.h"
#include "SceneProfile.h"
#include "SceneFrameRenderer.h"
#include "SceneStartCheck.h"
#include "SceneVtkOutput.h"
#include "SceneWorld.h"

#include "render/Plot.h"

#include <BulletFEM/BulletFEMPlanner.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <set>
#include <sys/stat.h>
#include <unistd.h>

namespace
{
using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

Rgb toRgb(const btVector3& v) { return Rgb{v.x(), v.y(), v.z()}; }

void makeDirectory(const std::string& path)
{
	if (path.empty()) return;
	size_t pos = 0;
	while ((pos = path.find('/', pos + 1)) != std::string::npos) ::mkdir(path.substr(0, pos).c_str(), 0755);
	::mkdir(path.c_str(), 0755);
}

/// Per-frame record (series.csv, plots.png).
struct FrameRecord
{
	double m_time;
	btVector3 m_controlPoint;
	double m_distanceToGoal;
	std::vector<double> m_elastic;
	std::vector<double> m_volumeRatio;
	double m_penetration;
	int m_cgIterations;
	int m_contacts;
	std::vector<double> m_robotDistance; ///< per robot, to its goal (m)
	std::vector<bool> m_arrived;         ///< per robot
};

class Runner
{
public:
	Runner(const SceneDescription& scene, const SceneRunOptions& options)
		: m_scene(scene), m_options(options), m_world(scene), m_penetrationLimit(scenePenetrationLimit(m_world))
	{
		if (m_options.m_numThreads >= 0)
			for (int i = 0; i < m_world.getNumBodies(); ++i) m_world.body(i).getSolverSettings().m_numThreads = m_options.m_numThreads;
	}

	~Runner()
	{
		if (!m_options.m_finalPositions) return;
		m_options.m_finalPositions->clear();
		for (int i = 0; i < m_world.getNumBodies(); ++i) m_options.m_finalPositions->push_back(m_world.body(i).getPositions());
	}

	json run()
	{
		json metrics;
		metrics["scene"] = m_scene.m_name;
		metrics["tets_total"] = m_world.totalTets();
		metrics["nodes_total"] = m_world.totalNodes();
		checkRobotStartsFree(m_world, m_penetrationLimit);
		if (m_world.robotIndices().empty())
		{
			// Simulation only (issue 34): the bodies run for the duration; no planning, no follower.
			simulate(metrics);
			return metrics;
		}
		ScenePlan plan = planScene(m_scene, m_world);
		metrics["planning"] = plan.m_metrics;
		if (!plan.m_found)
		{
			metrics["passed"] = false;
			metrics["failures"] = json::array({"planning: " + metrics["planning"]["error"].get<std::string>()});
			writeMetrics(metrics);  // the failure, in place of any earlier run's metrics
			return metrics;
		}
		adoptPlan(std::move(plan));
		for (auto& f : m_followers) m_world.world().addAction(f.get());
		simulate(metrics);
		for (auto& f : m_followers) m_world.world().removeAction(f.get());
		return metrics;
	}

private:
	/// Takes over the paths, the planner (one robot: for re-planning) and the schedules (several
	/// robots), and makes every robot's follower.
	void adoptPlan(ScenePlan plan)
	{
		m_paths = std::move(plan.m_paths);
		m_path = m_paths.front();
		m_planner = std::move(plan.m_planner);
		m_robotRadius = plan.m_robotRadius;
		if (m_planner) m_plannedPaths = plan.m_metrics["paths"];
		if (m_planner && m_scene.m_render.m_showShrunk)
			for (int i = 0; i < m_planner->getNumObstacles(); ++i) m_shrunk.push_back(m_planner->getShrunkObstacle(i).getNodes());
		m_plans = std::move(plan.m_robots);
		for (const btFemRobotPlan& p : m_plans) m_startGates.push_back(p.m_startGates);
		const std::vector<btFemPathFollowerWait> noWaits;  // one robot
		for (size_t k = 0; k < m_paths.size(); ++k) m_followers.push_back(makeFollower(k, k < m_plans.size() ? m_plans[k].m_waits : noWaits));
	}

	/// Every penalty region the planner holds (planning.paths[i].penalties).
	json penaltiesJson() const
	{
		json out = json::array();
		for (int i = 0; i < m_planner->getNumPenaltyRegions(); ++i)
		{
			const btFemPenaltyRegion& r = m_planner->getPenaltyRegion(i);
			out.push_back({{"center", {r.m_center.x(), r.m_center.y(), r.m_center.z()}}, {"radius_m", r.m_radius}});
		}
		return out;
	}

	/// Robot k's follower: its own or the scene's settings, its limits and its waits.
	std::unique_ptr<btFemPathFollower> makeFollower(size_t k, const std::vector<btFemPathFollowerWait>& waits)
	{
		const int i = m_world.robotIndices()[k];
		const SceneFollower& f = m_scene.followerOf(i);
		btFemPathFollowerSettings settings;
		settings.m_goalTolerance = f.m_goalTolerance;
		settings.m_maxForce = m_scene.m_bodies[size_t(i)].m_limits.m_maxForce;
		settings.m_maxStrain = m_scene.m_bodies[size_t(i)].m_limits.m_maxStrain;
		settings.m_waits = waits;
		settings.m_stallTime = m_scene.m_planner.m_replan.m_stallTime;
		settings.m_stallDistance = m_scene.m_planner.m_replan.m_stallDistance;
		return std::make_unique<btFemPathFollower>(&m_world.body(i), m_paths[k], btScalar(f.m_maxDistance), btScalar(f.m_acceleration),
												   btScalar(f.m_maxSpeed), settings);
	}

	std::vector<btFemBody*> robotBodies()
	{
		std::vector<btFemBody*> out;
		for (int i : m_world.robotIndices()) out.push_back(&m_world.body(i));
		return out;
	}

	/// A waiting robot starts only when the robots it waits for are as far as their schedules
	/// have them at its start (btFemRobotStartGate); once it has started it is never held again,
	/// since a robot stopped on its way could block a passage.
	void applyHolds()
	{
		for (size_t k = 0; k < m_startGates.size() && k < m_followers.size(); ++k) m_followers[k]->setHeld(startGateClosed(k) || holdingForAnother(k) || waitingAside(k));
	}

	/// A robot that stepped aside (btFemRobotPlan::m_parkS) stays at its parking point until the
	/// robots it yields to are as far as the schedule has them when it leaves (m_holdGates), however
	/// late they are; then it goes on and is not held there again.
	bool waitingAside(size_t k)
	{
		const btFemRobotPlan& p = m_plans[k];
		if (p.m_holdGates.empty() || m_leftParking.count(k)) return false;
		const btFemPathFollower& f = *m_followers[k];
		if (f.getProgress() < p.m_parkS - 1e-6) return false;  // not there yet
		bool open = true;
		for (const btFemRobotHoldGate& g : p.m_holdGates)
		{
			const btFemPathFollower& other = *m_followers[size_t(g.m_robot)];
			open = open && (other.goalReached() || other.getProgress() >= g.m_s - 1e-6);
		}
		if (open) m_leftParking.insert(k);
		return !open;
	}

	/// A helper that has reached its hold point stays there until the robot it helps has come
	/// through the passage (or arrived), however long that takes.
	bool holdingForAnother(size_t k)
	{
		const btFemRobotPlan& p = m_plans[k];
		if (p.m_helps < 0 || m_released.count(k)) return false;
		const btFemPathFollower& helped = *m_followers[size_t(p.m_helps)];
		if (helped.goalReached() || helped.getProgress() >= p.m_releaseS) m_released.insert(k);
		return !m_released.count(k) && m_followers[k]->getProgress() >= p.m_holdS - 1e-6;
	}

	bool startGateClosed(size_t k)
	{
		{
			btFemPathFollower& f = *m_followers[k];
			if (m_started.count(k)) return false;
			bool open = true;
			for (const btFemRobotStartGate& g : m_startGates[k])
			{
				// The follower measures its path in btScalar waypoints: allow for the rounding.
				const btFemPathFollower& other = *m_followers[size_t(g.m_robot)];
				open = open && (other.goalReached() || other.getProgress() >= g.m_s - 1e-6);
			}
			if (open && f.getTime() >= startDelay(k)) m_started.insert(k);
			return !open;
		}
	}

	double startDelay(size_t k) const
	{
		double d = 0;
		for (const btFemPathFollowerWait& w : m_followers[k]->getSettings().m_waits)
			if (w.m_s == 0) d = std::max(d, w.m_until);
		return d;
	}

	/// Re-planning applies to one-robot scenes: several robots' paths are tied together by the
	/// reservation table (btFemMultiRobotPlanner), which a new path for one of them would break.
	bool replanningEnabled() const { return m_scene.m_planner.m_replan.m_enabled && m_followers.size() == 1 && m_planner; }

	/// After each step: a stalled robot gets a new path, at most max_replans times, and a failed
	/// attempt is retried only after another stall time (the obstacles may have moved by then).
	void checkStall(double t)
	{
		const btFemPathFollower& follower = *m_followers.front();
		if (!follower.isStalled()) return;
		const SceneReplan& replan = m_scene.m_planner.m_replan;
		if (!replanningEnabled() || m_replans >= replan.m_maxReplans || t - m_lastReplan < replan.m_stallTime) return;
		this->replan(t);
	}

	/// The stall: plan again from the control point, among the obstacles as they are now, with the
	/// old path penalised where the body could not go (addPenaltyRegion), and swap in a follower
	/// on the new path. Penalties accumulate over the run. The balls lie at s + 2 r and s + 3 r:
	/// they close the old path from one to four robot radii ahead and leave a radius of room in
	/// front of the robot, so the new path can leave the stall point sideways (balls at s + r
	/// touch the robot and left it only the way back: 2 of 8 seeds of staggered_plates arrived,
	/// against 5 of 8; docs/results.md).
	void replan(double t)
	{
		const btFemPathFollower& old = *m_followers.front();
		const btVector3 start = m_world.robot().getNodePosition(old.getControlNode());
		const double s = old.getProgress();
		for (int k = 2; k <= 3; ++k)
		{
			const Eigen::Vector3d c = old.getPath().pointAt(std::min(old.getPath().getLength(), s + k * m_robotRadius));
			m_planner->addPenaltyRegion(btVector3(btScalar(c.x()), btScalar(c.y()), btScalar(c.z())), m_robotRadius);
		}
		const btFemGuidePathResult plan = m_planner->plan(start, m_scene.goalOf(m_world.robotIndex()));
		++m_replans;
		m_lastReplan = t;
		char reason[160];
		std::snprintf(reason, sizeof reason, "stalled at s = %.3f m of %.3f m for %.2f s", s, old.getPath().getLength(), old.getTimeWithoutProgress());
		m_plannedPaths.push_back(scenePlannedPathJson(t, start, plan, reason));
		m_plannedPaths.back()["penalties"] = penaltiesJson();
		if (!plan.found) return;  // keep the old path; retried after another stall time
		m_world.world().removeAction(m_followers.front().get());
		m_paths.front() = plan.path;
		m_path = plan.path;
		m_followers.front() = makeFollower(0, {});
		m_world.world().addAction(m_followers.front().get());
	}

	/// Issue 36: a fracture of an obstacle changes what the robot can pass through, so the path is
	/// planned again among the obstacles as they are now (planning.paths[i].reason says which
	/// body), at most once per kTopologyReplanGap of simulated time while a crack runs, so that a
	/// tear of many separations costs a few plans, not one per substep.
	void checkTopology(double t)
	{
		const std::vector<btFemFractureEvent>& events = m_world.world().getFractureEvents();
		const btFemBody& robot = m_world.robot();
		for (; m_seenFractures < events.size(); ++m_seenFractures)
			if (events[m_seenFractures].m_bodyId != robot.getId())
			{
				m_topologyChanged.insert(events[m_seenFractures].m_bodyName);
				++m_pendingFractures;
			}
		if (m_topologyChanged.empty() || !replanningEnabled() || m_followers.front()->goalReached()) return;
		if (m_topologyReplans > 0 && t - m_lastTopologyReplan < kTopologyReplanGap) return;
		std::string bodies;
		for (const std::string& b : m_topologyChanged) bodies += (bodies.empty() ? "'" : ", '") + b + "'";
		char reason[256];
		std::snprintf(reason, sizeof reason, "topology of %s changed (%d separations since the last plan)", bodies.c_str(), m_pendingFractures);
		m_topologyChanged.clear();
		m_pendingFractures = 0;
		++m_topologyReplans;
		m_lastTopologyReplan = t;
		const btFemPathFollower& old = *m_followers.front();
		const btVector3 start = m_world.robot().getNodePosition(old.getControlNode());
		const btFemGuidePathResult plan = m_planner->plan(start, m_scene.goalOf(m_world.robotIndex()));
		m_plannedPaths.push_back(scenePlannedPathJson(t, start, plan, reason));
		if (!plan.found) return;  // keep the old path
		m_world.world().removeAction(m_followers.front().get());
		m_paths.front() = plan.path;
		m_path = plan.path;
		m_followers.front() = makeFollower(0, {});
		m_world.world().addAction(m_followers.front().get());
	}

	/// metrics.json "fracture" (issue 36): every separation, and the new surface per body.
	json fractureMetrics()
	{
		json events = json::array(), area = json::object(), count = json::object(), pieces = json::object(), pieceTets = json::object();
		for (const btFemFractureEvent& e : m_world.world().getFractureEvents())
		{
			events.push_back({{"time_s", e.m_time},
							  {"body", e.m_bodyName},
							  {"tet", e.m_tet},
							  {"position", {e.m_position.x(), e.m_position.y(), e.m_position.z()}},
							  {"normal", {e.m_normal.x(), e.m_normal.y(), e.m_normal.z()}},
							  {"stress_Pa", e.m_stress},
							  {"toughness_Pa", e.m_toughness},
							  {"new_nodes", e.m_newNodes},
							  {"new_surface_area_m2", e.m_newSurfaceArea},
							  {"components", e.m_components}});
			area[e.m_bodyName] = (area.contains(e.m_bodyName) ? area[e.m_bodyName].get<double>() : 0.0) + e.m_newSurfaceArea;
		}
		for (int i = 0; i < m_world.getNumBodies(); ++i)
		{
			const btFemBody& b = m_world.body(i);
			if (!b.canFracture()) continue;
			count[b.getName()] = b.getNumFractures();
			pieces[b.getName()] = b.getNumComponents();
			pieceTets[b.getName()] = b.computePieceTetCounts();
			if (!area.contains(b.getName())) area[b.getName()] = 0.0;
		}
		return {{"events", events}, {"separations", count}, {"components", pieces}, {"piece_tets", pieceTets}, {"new_surface_area_m2", area}, {"topology_replans", m_topologyReplans}};
	}

	bool anyStalled() const
	{
		for (const auto& f : m_followers)
			if (f->isStalled()) return true;
		return false;
	}

	bool allArrived() const
	{
		for (const auto& f : m_followers)
			if (!f->goalReached()) return false;
		return true;
	}

	/// RMS strain of a body: the strain whose energy E eps^2 V / 2 is its elastic energy.
	double rmsStrain(int i)
	{
		return std::sqrt(2 * double(m_world.body(i).getElasticEnergy()) /
						 (double(m_world.bodyDescription(i).m_material.m_youngsModulus) * m_world.body(i).getRestVolume()));
	}

	bool insideBounds(const btVector3& p, double margin) const
	{
		for (int a = 0; a < 3; ++a)
			if (double(p[a]) < double(m_scene.m_boundsMin[a]) - margin || double(p[a]) > double(m_scene.m_boundsMax[a]) + margin) return false;
		return true;
	}

	/// metrics.json "warnings" (issue 34): what passed the checks but is likely not what was meant.
	json runWarnings(const std::vector<double>& leftBoundsAt, const std::vector<double>& robotTravel, int cgNotConverged) const
	{
		json out = json::array();
		char line[256];
		for (int i = 0; i < m_world.getNumBodies(); ++i)
			if (leftBoundsAt[size_t(i)] >= 0)
			{
				std::snprintf(line, sizeof line, "body '%s' left the scene's bounds at t = %.3f s (its centre of mass, by more than its half-size)", m_world.bodyDescription(i).m_name.c_str(),
							  leftBoundsAt[size_t(i)]);
				out.push_back(line);
			}
		for (size_t k = 0; k < robotTravel.size(); ++k)
		{
			// A millimetre, or a thousandth of its size for a tiny robot: it never got going.
			const btFemPathFollower& f = *m_followers[k];
			btVector3 lo, hi;
			f.getRobot()->getAabb(lo, hi);
			if (robotTravel[k] < std::min(1e-3, 1e-3 * double((hi - lo).length())))
			{
				std::snprintf(line, sizeof line, "robot '%s' never moved (its control point came %.2g m from its start)", f.getRobot()->getName().c_str(), robotTravel[k]);
				out.push_back(line);
			}
		}
		if (cgNotConverged > 0)
		{
			std::snprintf(line, sizeof line, "%d body solves hit the conjugate-gradient iteration cap (stability.cg_not_converged_steps)", cgNotConverged);
			out.push_back(line);
		}
		return out;
	}

	/// outcome and planning.replan (scenes with robots).
	void robotMetrics(json& metrics, double timeToGoal, const std::vector<double>& robotTimeToGoal, const std::vector<double>& peakForce,
					  const std::vector<double>& peakStrain)
	{
		const size_t numRobots = m_followers.size();
		const btFemPathFollower& follower = *m_followers.front();  // the last one, after any re-plan
		const btVector3 controlPoint = m_world.robot().getNodePosition(follower.getControlNode());
		// Several robots: the goal is reached when every robot has arrived, at the last arrival;
		// final_distance_m is the largest of the robots'.
		double finalDistance = double((controlPoint - m_scene.goalOf(m_world.robotIndex())).length());
		const json robots = robotOutcomes(robotTimeToGoal, peakForce, peakStrain);
		for (const auto& r : robots.items()) finalDistance = std::max(finalDistance, r.value()["final_distance_m"].get<double>());
		metrics["outcome"] = {{"goal_reached", allArrived()},
							  {"time_to_goal_s", timeToGoal >= 0 ? json(timeToGoal) : json(nullptr)},
							  {"final_distance_m", finalDistance},
							  {"robots", robots},
							  {"replans", m_replans},
							  {"stalled", anyStalled()},
							  {"first_stall_s", m_firstStall >= 0 ? json(m_firstStall) : json(nullptr)}};
		// Every path planned, the first one included (planning.path stays the first, as before).
		if (numRobots == 1) metrics["planning"]["paths"] = m_plannedPaths;
		metrics["planning"]["replan"] = {{"enabled", replanningEnabled()},
										 {"stall_time_s", m_scene.m_planner.m_replan.m_stallTime},
										 {"stall_distance_m", follower.getSettings().m_stallDistance > 0 ? follower.getSettings().m_stallDistance
																										  : 0.5 * double(follower.getMaxDistance())},
										 {"max_replans", m_scene.m_planner.m_replan.m_maxReplans}};
		if (numRobots > 1 && m_scene.m_planner.m_replan.m_enabled)
			metrics["planning"]["replan"]["note"] = "several robots: not re-planned (their paths share one reservation table)";
	}

	/// outcome.robots.NAME (issue 17).
	json robotOutcomes(const std::vector<double>& timeToGoal, const std::vector<double>& peakForce, const std::vector<double>& peakStrain)
	{
		json out = json::object();
		for (size_t k = 0; k < m_followers.size(); ++k)
		{
			const btFemPathFollower& f = *m_followers[k];
			const int i = m_world.robotIndices()[k];
			const btVector3 c = f.getRobot()->getNodePosition(f.getControlNode());
			out[m_world.bodyDescription(i).m_name] = {{"goal_reached", f.goalReached()},
													   {"time_to_goal_s", timeToGoal[k] >= 0 ? json(timeToGoal[k]) : json(nullptr)},
													   {"final_distance_m", double((c - m_scene.goalOf(i)).length())},
													   {"peak_force_N", peakForce[k]},
													   {"peak_rms_strain", peakStrain[k]},
													   {"stalled", f.isStalled()}};
		}
		return out;
	}

	void simulate(json& metrics)
	{
		btFemDynamicsWorld& world = m_world.world();
		const size_t numRobots = m_followers.size();
		std::vector<double> robotTimeToGoal(numRobots, -1), peakForce(numRobots, 0), peakStrain(numRobots, 0);
		double robotPenetration = 0;  // robots in robots only (max_penetration_m covers them too)
		const double h = m_scene.m_timeStep, duration = m_options.m_duration > 0 ? m_options.m_duration : m_scene.m_duration;
		const long maxSteps = long(std::ceil(duration / h - 1e-9));
		const double framePeriod = 1.0 / m_scene.m_render.m_fps;
		const int numBodies = m_world.getNumBodies();
		std::vector<double> peakElastic(size_t(numBodies), 0), maxVolumeChange(size_t(numBodies), 0);
		double maxPenetration = 0, physicsSeconds = 0, femSeconds = 0, contactSeconds = 0, timeToGoal = -1;
		int maxContacts = 0;
		std::string deepest;
		int maxCg = 0, cgNotConverged = 0;
		bool nan = false;
		std::string nanMessage;
		long steps = 0;
		double nextFrame = 0;
		if (!m_options.m_outDir.empty() && m_options.m_render) startRenderer();
		if (!m_options.m_outDir.empty() && m_options.m_writeVtk) m_vtk.reset(new SceneVtkOutput(m_options.m_outDir + "/vtk"));
		recordFrame(0);
		nextFrame += framePeriod;
		// Issue 34: warnings (a body that leaves the bounds, a robot that never moves).
		std::vector<double> leftBoundsAt(size_t(numBodies), -1), robotTravel(numRobots, 0);
		std::vector<btVector3> robotStart;
		// Outside by more than its own half-size: a planning box is often only a sheet thick (2-D
		// scenes), and a body's centre may wobble out of it by a little.
		std::vector<double> boundsMargin;
		for (int i = 0; i < numBodies; ++i)
		{
			btVector3 lo, hi;
			m_world.body(i).getAabb(lo, hi);
			boundsMargin.push_back(0.5 * double((hi - lo).length()));
		}
		for (size_t k = 0; k < numRobots; ++k) robotStart.push_back(m_followers[k]->getRobot()->getNodePosition(m_followers[k]->getControlNode()));
		world.resetProfile();
		long ownCgIterations = 0;
		for (; steps < maxSteps; ++steps)
		{
			applyHolds();
			const auto start = Clock::now();
			m_world.moveKinematicBodies(double(steps + 1) * h);
			try
			{
				world.stepSimulation(btScalar(h), 1, btScalar(h));
			}
			catch (const btFemError& e)
			{
				nan = true;
				nanMessage = e.what();
				break;
			}
			physicsSeconds += std::chrono::duration<double>(Clock::now() - start).count();
			femSeconds += world.getLastFemSolveSeconds();
			contactSeconds += world.getContactStats().m_seconds;
			maxContacts = std::max(maxContacts, world.getContactStats().m_numContacts);
			if (std::getenv("BULLETFEM_TRACE_CONTACT"))
			{
				const btFemContactStats& cs = world.getContactStats();
				std::fprintf(stderr, "step %ld contacts %d vf %d rigid %d bodies %d newton %d cg %d cuts %d rounds %d conv %d dmin/dhat %.3g ms %.3g | cg", steps,
							 cs.m_numContacts, cs.m_numVertexFace, cs.m_numRigid, cs.m_numBodiesInContact, cs.m_newtonIterations, cs.m_cgIterations,
							 cs.m_lineSearchCuts, cs.m_rounds, int(cs.m_converged), cs.m_minDistanceRatio, 1e3 * cs.m_seconds);
				for (int i = 0; i < numBodies; ++i)
				{
					const btFemStepStats& bs = m_world.body(i).getLastStepStats();
					double vmax = 0;
					for (int n = 0; n < m_world.body(i).getNumNodes(); ++n) vmax = std::max(vmax, double(m_world.body(i).getNodeVelocity(n).length()));
					std::fprintf(stderr, " %d [vmax %.3g]", bs.m_cgIterations, vmax);
				}
				std::fprintf(stderr, "\n");
			}
			const double t = double(steps + 1) * h;
			for (int i = 0; i < numBodies; ++i)
			{
				btFemBody& b = m_world.body(i);
				if (leftBoundsAt[size_t(i)] < 0 && !insideBounds(b.getCenterOfMass(), boundsMargin[size_t(i)])) leftBoundsAt[size_t(i)] = t;
				maxCg = std::max(maxCg, b.getLastStepStats().m_cgIterations);
				ownCgIterations += b.getLastStepStats().m_cgIterations;
				cgNotConverged += b.getLastStepStats().m_cgConverged ? 0 : 1;
				maxVolumeChange[size_t(i)] = std::max(maxVolumeChange[size_t(i)], std::abs(bodyVolumeRatio(b) - 1));
			}
			const btFemPenetrationResult penetration = btFemMeasurePenetration(world);
			if (numRobots > 1) robotPenetration = std::max(robotPenetration, btFemMeasurePenetration(robotBodies()).m_depth);
			if (penetration.m_depth > maxPenetration) deepest = penetrationPair(penetration);
			maxPenetration = std::max(maxPenetration, penetration.m_depth);
			for (size_t k = 0; k < numRobots; ++k)
			{
				peakForce[k] = std::max(peakForce[k], m_followers[k]->getLastForce());
				const btFemPathFollower& f = *m_followers[k];
				robotTravel[k] = std::max(robotTravel[k], double((f.getRobot()->getNodePosition(f.getControlNode()) - robotStart[k]).length()));
				peakStrain[k] = std::max(peakStrain[k], rmsStrain(m_world.robotIndices()[k]));
				if (robotTimeToGoal[k] < 0 && m_followers[k]->goalReached()) robotTimeToGoal[k] = t;
				if (m_firstStall < 0 && m_followers[k]->isStalled()) m_firstStall = t;
			}
			if (numRobots == 1) checkStall(t);
			if (numRobots == 1) checkTopology(t);
			if (t + 1e-9 >= nextFrame)
			{
				recordFrame(t);
				for (int i = 0; i < numBodies; ++i) peakElastic[size_t(i)] = std::max(peakElastic[size_t(i)], m_records.back().m_elastic[size_t(i)]);
				nextFrame += framePeriod;
			}
			progress(t, duration);
			if (numRobots > 0 && allArrived())
			{
				timeToGoal = t;
				++steps;
				break;
			}
		}
		if (m_records.back().m_time < double(steps) * h - 1e-9) recordFrame(double(steps) * h);
		for (int i = 0; i < numBodies; ++i) peakElastic[size_t(i)] = std::max(peakElastic[size_t(i)], m_records.back().m_elastic[size_t(i)]);
		if (m_options.m_progress && !m_options.m_quiet && isatty(STDOUT_FILENO)) std::printf("\n");

		const double simTime = double(steps) * h;
		metrics["simulation"] = {{"dt_s", h},
								 {"steps", steps},
								 {"sim_time_s", simTime},
								 {"wall_s", physicsSeconds},
								 {"steps_per_s", physicsSeconds > 0 ? double(steps) / physicsSeconds : 0.0},
								 {"frames_per_s", physicsSeconds > 0 ? simTime * 30.0 / physicsSeconds : 0.0},
								 {"realtime_factor", physicsSeconds > 0 ? simTime / physicsSeconds : 0.0},
								 {"fem_solve_s", femSeconds},
								 {"contact_s", contactSeconds},
								 {"threads", numBodies > 0 ? m_world.body(0).getSolverSettings().m_numThreads : 1}};
		if (m_options.m_profile) metrics["simulation"]["stages"] = sceneStageProfile(world, physicsSeconds, ownCgIterations);
		if (numRobots > 0) robotMetrics(metrics, timeToGoal, robotTimeToGoal, peakForce, peakStrain);
		metrics["contact"] = {{"max_penetration_m", maxPenetration}, {"max_contacts", maxContacts}, {"deepest", deepest}};
		if (numRobots > 1) metrics["contact"]["robot_robot_max_penetration_m"] = robotPenetration;
		metrics["rigid_bodies"] = rigidBodyMetrics();
		metrics["fracture"] = fractureMetrics();
		// Issue 34: whether the bodies came to rest (the fastest node of each at the end).
		json finalSpeed = json::object();
		for (int i = 0; i < numBodies; ++i)
		{
			double fastest = 0;
			for (int n = 0; n < m_world.body(i).getNumNodes(); ++n) fastest = std::max(fastest, double(m_world.body(i).getNodeVelocity(n).length()));
			finalSpeed[m_world.bodyDescription(i).m_name] = fastest;
		}
		metrics["motion"] = {{"final_max_node_speed_m_s", finalSpeed}};
		json volume = json::object(), energy = json::object(), strain = json::object();
		for (int i = 0; i < numBodies; ++i)
		{
			const std::string& name = m_world.bodyDescription(i).m_name;
			volume[name] = maxVolumeChange[size_t(i)];
			energy[name] = peakElastic[size_t(i)];
			// How much a body deforms, independent of its stiffness: the RMS strain whose
			// energy E eps^2 V / 2 equals the peak elastic energy.
			strain[name] = std::sqrt(2 * peakElastic[size_t(i)] / (double(m_world.bodyDescription(i).m_material.m_youngsModulus) * m_world.body(i).getRestVolume()));
		}
		metrics["volume"] = {{"max_relative_change", volume}};
		metrics["energy"] = {{"peak_elastic_J", energy}};
		// Issue 14: the work the followers' control forces did on the robots (btFemPathFollower::getTotalWork).
		double totalWork = 0;
		json work = json::object();
		for (size_t k = 0; k < m_followers.size(); ++k)
		{
			work[m_world.bodyDescription(m_world.robotIndices()[k]).m_name] = m_followers[k]->getTotalWork();
			totalWork += m_followers[k]->getTotalWork();
		}
		metrics["energy"]["total_work_J"] = totalWork;
		metrics["energy"]["work_J"] = work;
		metrics["deformation"] = {{"peak_rms_strain", strain}};
		metrics["stability"] = {{"nan", nan}, {"max_cg_iterations", maxCg}, {"cg_not_converged_steps", cgNotConverged}};
		if (nan) metrics["stability"]["error"] = nanMessage;

		// Acceptance checks (issue: goal, penetration < 1e-3 robot size, volume < 1 %, no NaN).
		json failures = json::array();
		if (numRobots == 1 && !m_followers.front()->goalReached()) failures.push_back("goal not reached within " + std::to_string(duration) + " s");
		for (size_t k = 0; numRobots > 1 && k < numRobots; ++k)
			if (!m_followers[k]->goalReached())
				failures.push_back("robot '" + m_followers[k]->getRobot()->getName() + "' did not reach its goal within " + std::to_string(duration) + " s");
		const double penetrationLimit = m_penetrationLimit;
		if (maxPenetration > penetrationLimit)
			failures.push_back("max penetration " + std::to_string(maxPenetration) + " m above " + std::to_string(penetrationLimit) + " m");
		for (int i = 0; i < numBodies; ++i)
			if (m_world.bodyDescription(i).m_volumeConstraint && maxVolumeChange[size_t(i)] > 0.01)
				failures.push_back("volume of '" + m_world.bodyDescription(i).m_name + "' changed by " + std::to_string(maxVolumeChange[size_t(i)] * 100) + " %");
		if (nan) failures.push_back("non-finite state: " + nanMessage);
		metrics["checks"] = {{"penetration_limit_m", penetrationLimit}, {"volume_limit", 0.01}};
		metrics["failures"] = failures;
		metrics["passed"] = failures.empty();
		metrics["warnings"] = runWarnings(leftBoundsAt, robotTravel, cgNotConverged);
		if (!m_options.m_quiet && !metrics["warnings"].empty())
		{
			std::string line;
			for (const json& w : metrics["warnings"]) line += (line.empty() ? "" : "; ") + w.get<std::string>();
			std::fprintf(stderr, "warnings: %s\n", line.c_str());
		}
		writeOutputs(metrics);
	}

	void recordFrame(double t)
	{
		btFemDynamicsWorld& world = m_world.world();
		FrameRecord r;
		r.m_time = t;
		r.m_controlPoint = btVector3(0, 0, 0);
		r.m_distanceToGoal = std::nan("");  // no robot: simulation only
		if (!m_followers.empty())
		{
			const btFemPathFollower& follower = *m_followers.front();
			r.m_controlPoint = m_world.robot().getNodePosition(follower.getControlNode());
			r.m_distanceToGoal = double((r.m_controlPoint - m_scene.goalOf(m_world.robotIndex())).length());
		}
		for (size_t k = 0; k < m_followers.size(); ++k)
		{
			const btFemPathFollower& f = *m_followers[k];
			const int i = m_world.robotIndices()[k];
			r.m_robotDistance.push_back(double((f.getRobot()->getNodePosition(f.getControlNode()) - m_scene.goalOf(i)).length()));
			r.m_arrived.push_back(f.goalReached());
		}
		for (int i = 0; i < m_world.getNumBodies(); ++i)
		{
			r.m_elastic.push_back(double(m_world.body(i).getElasticEnergy()));
			r.m_volumeRatio.push_back(bodyVolumeRatio(m_world.body(i)));
		}
		r.m_penetration = btFemMeasurePenetration(world).m_depth;
		r.m_cgIterations = 0;
		for (int i = 0; i < m_world.getNumBodies(); ++i) r.m_cgIterations = std::max(r.m_cgIterations, m_world.body(i).getLastStepStats().m_cgIterations);
		r.m_contacts = world.getContactStats().m_numContacts;
		m_records.push_back(r);
		if (m_renderer)
		{
			const int index = int(m_records.size()) - 1;
			char name[64];
			std::snprintf(name, sizeof name, "/frames/frame_%04d.png", index);
			m_renderer->renderFrame({r.m_time, index, r.m_distanceToGoal, r.m_elastic, r.m_arrived}, m_options.m_outDir + name);
		}
		if (m_vtk) m_vtk->writeFrame(t, m_world, m_path);
	}

	/// "A in B": which bodies the deepest penetrating node (or rigid surface point) belongs to and is in.
	std::string penetrationPair(const btFemPenetrationResult& r)
	{
		if (r.m_rigidInside) return objectName(r.m_rigidInside) + " in " + objectName(r.m_other);
		return (r.m_body ? r.m_body->getName() : std::string("?")) + " in " + objectName(r.m_other);
	}

	std::string objectName(const btCollisionObject* object)
	{
		if (const btFemBody* fem = btFemBody::upcast(object)) return fem->getName();
		for (int i = 0; i < m_world.getNumRigidBodies(); ++i)
			if (&m_world.rigidBody(i) == object) return m_world.rigidDescription(i).m_name;
		return "?";
	}

	json rigidBodyMetrics()
	{
		json out = json::object();
		for (int i = 0; i < m_world.getNumRigidBodies(); ++i)
		{
			const SceneRigidBody& d = m_world.rigidDescription(i);
			const btVector3 p = m_world.rigidBody(i).getWorldTransform().getOrigin();
			const double speed = double(m_world.rigidBody(i).getLinearVelocity().length());
			out[d.m_name] = {{"shape", d.m_shape.m_type},
							 {"motion", d.m_kinematic ? "kinematic" : d.m_mass > 0 ? "dynamic" : "static"},
							 {"final_position", {p.x(), p.y(), p.z()}},
							 {"moved_m", double((p - d.m_position).length())},
							 {"final_speed_m_s", speed}};
		}
		return out;
	}

	void progress(double t, double duration)
	{
		if (m_options.m_quiet || !m_options.m_progress) return;
		const int percent = int(100 * t / duration);
		if (percent == m_lastPercent) return;
		m_lastPercent = percent;
		if (isatty(STDOUT_FILENO))
		{
			const int width = 40, filled = width * percent / 100;
			std::printf("\r%s [%s%s] %3d%%  t = %.2f s", m_scene.m_name.c_str(), std::string(size_t(filled), '#').c_str(),
						std::string(size_t(width - filled), '.').c_str(), percent, t);
			std::fflush(stdout);
		}
		else if (percent % 10 == 0)
			std::printf("%s: %d%% (t = %.2f s)\n", m_scene.m_name.c_str(), percent, t);
	}

	void startRenderer()
	{
		makeDirectory(m_options.m_outDir + "/frames");
		m_renderer.reset(new SceneFrameRenderer(m_scene, m_world, m_paths, m_shrunk));
		if (!m_options.m_quiet) std::printf("rendering with %s\n", m_renderer->getRenderer().c_str());
	}

	void writeOutputs(json& metrics)
	{
		if (m_options.m_outDir.empty()) return;
		makeDirectory(m_options.m_outDir);
		writeSeries();
		writePlots();
		if (m_renderer && std::system("command -v ffmpeg > /dev/null 2>&1") == 0)
		{
			char command[1024];
			std::snprintf(command, sizeof command,
						  "ffmpeg -loglevel error -y -framerate %d -i '%s/frames/frame_%%04d.png' -c:v libx264 -pix_fmt yuv420p '%s/video.mp4'",
						  int(std::lround(m_scene.m_render.m_fps)), m_options.m_outDir.c_str(), m_options.m_outDir.c_str());
			metrics["video"] = std::system(command) == 0 ? m_options.m_outDir + "/video.mp4" : "ffmpeg failed";
		}
		writeMetrics(metrics);
	}

	void writeMetrics(const json& metrics) const
	{
		if (!m_options.m_outDir.empty()) writeSceneMetrics(m_options.m_outDir, metrics);
	}

	void writeSeries() const
	{
		std::ofstream out(m_options.m_outDir + "/series.csv");
		const bool robot = !m_followers.empty();  // simulation only: no control point columns
		out << (robot ? "time_s,control_x,control_y,control_z,distance_to_goal_m" : "time_s");
		for (int i = 0; i < m_world.getNumBodies(); ++i) out << ",elastic_J_" << m_world.bodyDescription(i).m_name;
		for (int i = 0; i < m_world.getNumBodies(); ++i) out << ",volume_ratio_" << m_world.bodyDescription(i).m_name;
		out << ",penetration_m,cg_iterations,contacts";
		if (m_followers.size() > 1)  // several robots: each one's distance to its goal
			for (int i : m_world.robotIndices()) out << ",distance_to_goal_m_" << m_world.bodyDescription(i).m_name;
		out << "\n";
		char buffer[64];
		for (const FrameRecord& r : m_records)
		{
			std::snprintf(buffer, sizeof buffer, "%.6f", r.m_time);
			out << buffer;
			if (robot) out << "," << r.m_controlPoint.x() << "," << r.m_controlPoint.y() << "," << r.m_controlPoint.z() << "," << r.m_distanceToGoal;
			for (double e : r.m_elastic) out << "," << e;
			// The constraint holds volumes to ~1e-7: six digits would print "1" throughout.
			for (double v : r.m_volumeRatio)
			{
				std::snprintf(buffer, sizeof buffer, "%.12f", v);
				out << "," << buffer;
			}
			out << "," << r.m_penetration << "," << r.m_cgIterations << "," << r.m_contacts;
			for (size_t k = 0; m_followers.size() > 1 && k < r.m_robotDistance.size(); ++k) out << "," << r.m_robotDistance[k];
			out << "\n";
		}
	}

	void writePlots() const
	{
		PlotPanel distance{"Distance of the control point to the goal", "time (s)", "m", {}, {}, false};
		PlotPanel energy{"Elastic energy", "time (s)", "J", {}, {}, false};
		PlotPanel volume{"Volume change V / V0 - 1", "time (s)", "", {}, {}, false};
		PlotPanel penetration{"Penetration (solver-independent)", "time (s)", "m", {}, {}, false};
		PlotSeries d{"control point", {}, plotColor(0)};
		PlotSeries p{"deepest node", {}, plotColor(1)};
		std::vector<PlotSeries> energies, volumes;
		for (int i = 0; i < m_world.getNumBodies(); ++i)
		{
			energies.push_back({m_world.bodyDescription(i).m_name, {}, toRgb(m_world.bodyDescription(i).m_color)});
			volumes.push_back({m_world.bodyDescription(i).m_name, {}, toRgb(m_world.bodyDescription(i).m_color)});
		}
		for (const FrameRecord& r : m_records)
		{
			for (PlotPanel* panel : {&distance, &energy, &volume, &penetration}) panel->m_x.push_back(r.m_time);
			d.m_y.push_back(r.m_distanceToGoal);
			p.m_y.push_back(r.m_penetration);
			for (size_t i = 0; i < energies.size(); ++i)
			{
				energies[i].m_y.push_back(r.m_elastic[i]);
				volumes[i].m_y.push_back(r.m_volumeRatio[i] - 1);  // the deviation itself: ticks near 1 cannot show 1e-7
			}
		}
		distance.m_series = {d};
		energy.m_series = energies;
		volume.m_series = volumes;
		penetration.m_series = {p};
		Image image(1400, 900);
		if (m_followers.empty()) drawPlots(image, {energy, volume, penetration}, 2);  // simulation only
		else drawPlots(image, {distance, energy, volume, penetration}, 2);
		image.writePng(m_options.m_outDir + "/plots.png");
	}

	const SceneDescription& m_scene;
	SceneRunOptions m_options;
	SceneWorld m_world;
	std::vector<btVector3> m_path;                  ///< the first robot's guide path (ParaView output)
	std::vector<std::vector<btVector3>> m_paths;    ///< every robot's, SceneWorld::robotIndices order
	std::vector<std::unique_ptr<btFemPathFollower>> m_followers; ///< one per robot, same order
	std::vector<std::vector<btFemRobotStartGate>> m_startGates;  ///< per robot (several robots only)
	std::set<size_t> m_started;                                  ///< robots whose start gates have opened
	std::vector<btFemRobotPlan> m_plans;                         ///< per robot (several robots only)
	std::set<size_t> m_leftParking;                              ///< parked robots whose hold gates have opened
	std::set<size_t> m_released;                                 ///< helpers whose helped robot is through
	std::vector<std::vector<Eigen::Vector3d>> m_shrunk;
	std::unique_ptr<btFemGuidePathPlanner> m_planner;            ///< one robot: kept for re-planning
	json m_plannedPaths = json::array();                         ///< planning.paths: every plan, in order
	int m_replans = 0;                                           ///< re-plans after stalls (found or not)
	static constexpr double kTopologyReplanGap = 0.25;           ///< s between re-plans after fractures
	size_t m_seenFractures = 0;                                  ///< world fracture events looked at
	std::set<std::string> m_topologyChanged;                     ///< obstacles split since the last plan
	int m_pendingFractures = 0;                                  ///< their separations
	int m_topologyReplans = 0;                                   ///< re-plans after fractures
	double m_lastTopologyReplan = 0;                             ///< sim time of the last one (s)
	double m_lastReplan = 0;                                     ///< sim time of the last re-plan (s)
	double m_firstStall = -1;                                    ///< sim time of the first stall (s), -1: none
	double m_robotRadius = 0;                                    ///< one robot: farthest node from its control node at the start (m)
	double m_penetrationLimit;  ///< 1e-3 of the robot's rest size (m)
	std::unique_ptr<SceneFrameRenderer> m_renderer;
	std::unique_ptr<SceneVtkOutput> m_vtk;
	std::vector<FrameRecord> m_records;
	int m_lastPercent = -1;
};
}  // namespace

json runScene(const SceneDescription& scene, const SceneRunOptions& options)
{
	if (!options.m_outDir.empty()) prepareSceneOutputFolder(options.m_outDir);
	Runner runner(scene, options);
	return runner.run();
}

// femplan run: guide path -> simulation with the follower -> metrics, series, frames, plots.
#include "SceneRunner.h"
#include "SceneBodyVolume.h"
#include "SceneOutputFolder.h"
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

btFemGuidePathSettings plannerSettings(const ScenePlanner& p)
{
	btFemGuidePathSettings s;
	s.m_plannerName = p.m_name;
	s.m_seed = p.m_seed;
	s.m_timeLimit = p.m_timeLimit;
	s.m_simplify = p.m_simplify;
	s.m_interpolationStep = p.m_interpolationStep;
	s.m_shrink.m_maxShrink = p.m_maxShrink;
	s.m_shrink.m_extentExponent = p.m_extentExponent;
	s.m_shrink.m_halfShrinkStiffnessRatio = p.m_halfShrinkStiffnessRatio;
	s.m_shrink.m_rigidStiffnessRatio = p.m_rigidStiffnessRatio;
	return s;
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
};

class Runner
{
public:
	Runner(const SceneDescription& scene, const SceneRunOptions& options)
		: m_scene(scene), m_options(options), m_world(scene), m_penetrationLimit(1e-3 * robotRestSize(m_world.robot()))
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
		btFemBody& robot = m_world.robot();
		checkRobotStartsFree(m_world, m_penetrationLimit);
		btFemGuidePathPlanner planner(&robot, m_world.obstacles(), m_scene.m_boundsMin, m_scene.m_boundsMax, plannerSettings(m_scene.m_planner));
		// Rigid bodies are solid for the guide path: never shrunk.
		for (int i = 0; i < m_world.getNumRigidBodies(); ++i) planner.addRigidObstacle(&m_world.rigidBody(i), m_world.rigidDescription(i).m_name);
		const btFemGuidePathResult plan = planner.plan(m_scene.m_goal);
		json path = json::array();
		for (const btVector3& p : plan.path) path.push_back({p.x(), p.y(), p.z()});
		metrics["planning"] = {{"found", plan.found}, {"time_s", plan.planningTime}, {"length_m", plan.length}, {"path", path}, {"error", plan.error}};
		if (!plan.found)
		{
			metrics["passed"] = false;
			metrics["failures"] = json::array({"planning: " + plan.error});
			writeMetrics(metrics);  // the failure, in place of any earlier run's metrics
			return metrics;
		}
		m_path = plan.path;
		if (m_scene.m_render.m_showShrunk)
			for (int i = 0; i < planner.getNumObstacles(); ++i) m_shrunk.push_back(planner.getShrunkObstacle(i).getNodes());

		btFemPathFollowerSettings followerSettings;
		followerSettings.m_goalTolerance = m_scene.m_follower.m_goalTolerance;
		btFemPathFollower follower(&robot, plan.path, btScalar(m_scene.m_follower.m_maxDistance), btScalar(m_scene.m_follower.m_acceleration),
								   btScalar(m_scene.m_follower.m_maxSpeed), followerSettings);
		m_world.world().addAction(&follower);
		simulate(follower, metrics);
		m_world.world().removeAction(&follower);
		return metrics;
	}

private:
	void simulate(btFemPathFollower& follower, json& metrics)
	{
		btFemDynamicsWorld& world = m_world.world();
		btFemBody& robot = m_world.robot();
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
		recordFrame(0, follower);
		nextFrame += framePeriod;
		for (; steps < maxSteps; ++steps)
		{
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
				maxCg = std::max(maxCg, b.getLastStepStats().m_cgIterations);
				cgNotConverged += b.getLastStepStats().m_cgConverged ? 0 : 1;
				maxVolumeChange[size_t(i)] = std::max(maxVolumeChange[size_t(i)], std::abs(bodyVolumeRatio(b) - 1));
			}
			const btFemPenetrationResult penetration = btFemMeasurePenetration(world);
			if (penetration.m_depth > maxPenetration) deepest = penetrationPair(penetration);
			maxPenetration = std::max(maxPenetration, penetration.m_depth);
			if (t + 1e-9 >= nextFrame)
			{
				recordFrame(t, follower);
				for (int i = 0; i < numBodies; ++i) peakElastic[size_t(i)] = std::max(peakElastic[size_t(i)], m_records.back().m_elastic[size_t(i)]);
				nextFrame += framePeriod;
			}
			progress(t, duration);
			if (follower.goalReached())
			{
				timeToGoal = t;
				++steps;
				break;
			}
		}
		if (m_records.back().m_time < double(steps) * h - 1e-9) recordFrame(double(steps) * h, follower);
		for (int i = 0; i < numBodies; ++i) peakElastic[size_t(i)] = std::max(peakElastic[size_t(i)], m_records.back().m_elastic[size_t(i)]);
		if (m_options.m_progress && !m_options.m_quiet && isatty(STDOUT_FILENO)) std::printf("\n");

		const double simTime = double(steps) * h;
		const btVector3 controlPoint = robot.getNodePosition(follower.getControlNode());
		metrics["simulation"] = {{"dt_s", h},
								 {"steps", steps},
								 {"sim_time_s", simTime},
								 {"wall_s", physicsSeconds},
								 {"steps_per_s", physicsSeconds > 0 ? double(steps) / physicsSeconds : 0.0},
								 {"frames_per_s", physicsSeconds > 0 ? simTime * 30.0 / physicsSeconds : 0.0},
								 {"realtime_factor", physicsSeconds > 0 ? simTime / physicsSeconds : 0.0},
								 {"fem_solve_s", femSeconds},
								 {"contact_s", contactSeconds}};
		metrics["outcome"] = {{"goal_reached", follower.goalReached()},
							  {"time_to_goal_s", timeToGoal >= 0 ? json(timeToGoal) : json(nullptr)},
							  {"final_distance_m", double((controlPoint - m_scene.m_goal).length())}};
		metrics["contact"] = {{"max_penetration_m", maxPenetration}, {"max_contacts", maxContacts}, {"deepest", deepest}};
		metrics["rigid_bodies"] = rigidBodyMetrics();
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
		metrics["deformation"] = {{"peak_rms_strain", strain}};
		metrics["stability"] = {{"nan", nan}, {"max_cg_iterations", maxCg}, {"cg_not_converged_steps", cgNotConverged}};
		if (nan) metrics["stability"]["error"] = nanMessage;

		// Acceptance checks (issue: goal, penetration < 1e-3 robot size, volume < 1 %, no NaN).
		json failures = json::array();
		if (!follower.goalReached()) failures.push_back("goal not reached within " + std::to_string(duration) + " s");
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
		writeOutputs(metrics);
	}

	void recordFrame(double t, const btFemPathFollower& follower)
	{
		btFemDynamicsWorld& world = m_world.world();
		FrameRecord r;
		r.m_time = t;
		r.m_controlPoint = m_world.robot().getNodePosition(follower.getControlNode());
		r.m_distanceToGoal = double((r.m_controlPoint - m_scene.m_goal).length());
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
			m_renderer->renderFrame({r.m_time, index, r.m_distanceToGoal, r.m_elastic}, m_options.m_outDir + name);
		}
		if (m_vtk) m_vtk->writeFrame(t, m_world, m_path);
	}

	/// "A in B": which bodies the deepest penetrating node belongs to and is in.
	std::string penetrationPair(const btFemPenetrationResult& r)
	{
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
			out[d.m_name] = {{"shape", d.m_shape.m_type},
							 {"motion", d.m_kinematic ? "kinematic" : d.m_mass > 0 ? "dynamic" : "static"},
							 {"final_position", {p.x(), p.y(), p.z()}},
							 {"moved_m", double((p - d.m_position).length())}};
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
		m_renderer.reset(new SceneFrameRenderer(m_scene, m_world, m_path, m_shrunk));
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
		if (m_options.m_outDir.empty()) return;
		std::ofstream out(m_options.m_outDir + "/metrics.json");
		out << metrics.dump(2) << "\n";
		if (!out.flush()) throw btFemError("cannot write " + m_options.m_outDir + "/metrics.json");
	}

	void writeSeries() const
	{
		std::ofstream out(m_options.m_outDir + "/series.csv");
		out << "time_s,control_x,control_y,control_z,distance_to_goal_m";
		for (int i = 0; i < m_world.getNumBodies(); ++i) out << ",elastic_J_" << m_world.bodyDescription(i).m_name;
		for (int i = 0; i < m_world.getNumBodies(); ++i) out << ",volume_ratio_" << m_world.bodyDescription(i).m_name;
		out << ",penetration_m,cg_iterations,contacts\n";
		char buffer[64];
		for (const FrameRecord& r : m_records)
		{
			std::snprintf(buffer, sizeof buffer, "%.6f", r.m_time);
			out << buffer << "," << r.m_controlPoint.x() << "," << r.m_controlPoint.y() << "," << r.m_controlPoint.z() << "," << r.m_distanceToGoal;
			for (double e : r.m_elastic) out << "," << e;
			// The constraint holds volumes to ~1e-7: six digits would print "1" throughout.
			for (double v : r.m_volumeRatio)
			{
				std::snprintf(buffer, sizeof buffer, "%.12f", v);
				out << "," << buffer;
			}
			out << "," << r.m_penetration << "," << r.m_cgIterations << "," << r.m_contacts << "\n";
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
		drawPlots(image, {distance, energy, volume, penetration}, 2);
		image.writePng(m_options.m_outDir + "/plots.png");
	}

	const SceneDescription& m_scene;
	SceneRunOptions m_options;
	SceneWorld m_world;
	std::vector<btVector3> m_path;
	std::vector<std::vector<Eigen::Vector3d>> m_shrunk;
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

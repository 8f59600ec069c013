// Scene JSON -> SceneDescription (schema: docs/scene-format.md).
#include "JsonReader.h"
#include "SceneDescription.h"
#include "SceneRigidBodyLoader.h"

#include <fstream>
#include <set>
#include <sstream>

namespace
{
SceneMesh readMesh(JsonReader r)
{
	SceneMesh m;
	if (r.has("file"))
	{
		m.m_file = r.string("file");
		m.m_scale = r.positive("scale", 1.0);
	}
	else
	{
		m.m_generator = r.string("generator");
		if (m.m_generator == "box")
		{
			m.m_halfExtents = r.vector3("half_extents");
			if (!(m.m_halfExtents.x() > 0 && m.m_halfExtents.y() > 0 && m.m_halfExtents.z() > 0)) r.fail("half_extents", "must all be > 0");
			const nlohmann::json& cells = r.array("cells");
			if (cells.size() != 3) r.fail("cells", "expected 3 integers");
			for (size_t k = 0; k < 3; ++k)
			{
				if (!cells[k].is_number_integer() || cells[k].get<int>() < 1 || cells[k].get<int>() > 400) r.fail("cells", "expected 3 integers in [1, 400]");
				m.m_cells[k] = cells[k].get<int>();
			}
		}
		else if (m.m_generator == "sphere")
		{
			m.m_radius = r.positive("radius");
			m.m_resolution = r.integer("resolution", 2, 300);
		}
		else if (m.m_generator == "ring")
		{
			m.m_innerRadius = r.positive("inner_radius");
			m.m_outerRadius = r.positive("outer_radius");
			if (!(m.m_outerRadius > m.m_innerRadius)) r.fail("outer_radius", "must be > inner_radius");
			m.m_halfThickness = r.positive("half_thickness");
			const nlohmann::json& cells = r.array("cells");
			if (cells.size() != 3) r.fail("cells", "expected 3 integers (around, radial, axial)");
			for (size_t k = 0; k < 3; ++k)
			{
				const int low = k == 0 ? 3 : 1;
				if (!cells[k].is_number_integer() || cells[k].get<int>() < low || cells[k].get<int>() > 400)
					r.fail("cells", "expected 3 integers (around >= 3, radial >= 1, axial >= 1, each <= 400)");
				m.m_cells[k] = cells[k].get<int>();
			}
		}
		else
			r.fail("generator", "unknown generator '" + m.m_generator + "' (expected \"box\", \"sphere\" or \"ring\")");
	}
	r.finish();
	return m;
}

/// Checks one field of a material with btFemMaterial's own rule, so that the message names the
/// key ("bodies[0].material.poisson_ratio: Poisson ratio = 0.5 is invalid ...").
template <class Field>
void validateMaterialKey(const JsonReader& r, const std::string& key, Field field, btScalar value)
{
	btFemMaterial probe;  // the defaults are valid: only `field` can fail
	probe.*field = value;
	probe.validate(r.file() + ": " + r.keyPath(key));
}

btFemMaterial readMaterial(JsonReader r)
{
	btFemMaterial m;
	m.m_youngsModulus = btScalar(r.positive("youngs_modulus"));
	validateMaterialKey(r, "youngs_modulus", &btFemMaterial::m_youngsModulus, m.m_youngsModulus);
	m.m_poissonRatio = btScalar(r.number("poisson_ratio"));
	validateMaterialKey(r, "poisson_ratio", &btFemMaterial::m_poissonRatio, m.m_poissonRatio);
	m.m_density = btScalar(r.positive("density"));
	validateMaterialKey(r, "density", &btFemMaterial::m_density, m.m_density);
	m.m_massDamping = btScalar(r.nonNegative("mass_damping", 0));
	validateMaterialKey(r, "mass_damping", &btFemMaterial::m_massDamping, m.m_massDamping);
	m.m_stiffnessDamping = btScalar(r.nonNegative("stiffness_damping", 0));
	validateMaterialKey(r, "stiffness_damping", &btFemMaterial::m_stiffnessDamping, m.m_stiffnessDamping);
	m.m_toughness = btScalar(r.nonNegative("toughness", 0));
	validateMaterialKey(r, "toughness", &btFemMaterial::m_toughness, m.m_toughness);
	const std::string model = r.string("model", btFemMaterialModelName(m.m_model));
	if (!btFemMaterialModelFromName(model, m.m_model)) r.fail("model", "\"" + model + "\" is not a material model (expected one of " + btFemMaterialModelNames() + ")");
	r.finish();
	m.validate(r.file() + ": " + r.path());  // and together (nothing today depends on two fields)
	return m;
}

SceneFollower readFollower(JsonReader r)
{
	SceneFollower f;
	f.m_maxDistance = r.positive("max_distance", f.m_maxDistance);
	f.m_acceleration = r.positive("acceleration", f.m_acceleration);
	f.m_maxSpeed = r.positive("max_speed", f.m_maxSpeed);
	f.m_goalTolerance = r.positive("goal_tolerance", f.m_goalTolerance);
	r.finish();
	return f;
}

SceneRobotLimits readLimits(JsonReader r)
{
	SceneRobotLimits l;
	l.m_maxForce = r.positive("max_force", l.m_maxForce);
	l.m_maxStrain = r.positive("max_strain", l.m_maxStrain);
	r.finish();
	return l;
}

/// The keys only a robot has: its goal, follower and limits (issue 17).
void readRobotKeys(JsonReader& r, SceneBody& b)
{
	for (const char* key : {"goal", "follower", "limits"})
		if (!b.m_robot && r.has(key)) r.fail(key, "only a body with \"robot\": true has a " + std::string(key));
	if (!b.m_robot) return;
	b.m_hasGoal = r.has("goal");
	if (b.m_hasGoal) b.m_goal = r.vector3("goal");
	b.m_hasFollower = r.has("follower");
	if (b.m_hasFollower) b.m_follower = readFollower(r.child("follower"));
	if (r.has("limits")) b.m_limits = readLimits(r.child("limits"));
}

SceneBody readBody(JsonReader r)
{
	SceneBody b;
	b.m_name = r.string("name");
	if (b.m_name.empty()) r.fail("name", "must not be empty");
	b.m_robot = r.boolean("robot", false);
	b.m_mesh = readMesh(r.child("mesh"));
	b.m_position = r.vector3("position", btVector3(0, 0, 0));
	b.m_rotationDegrees = r.vector3("rotation_deg", btVector3(0, 0, 0));
	b.m_material = readMaterial(r.child("material"));
	if (r.has("fixed"))
	{
		const nlohmann::json& fixed = r.array("fixed");
		for (size_t i = 0; i < fixed.size(); ++i)
		{
			JsonReader f = r.element(fixed, i, "fixed");
			SceneFixedRegion region{f.vector3("min"), f.vector3("max")};
			f.finish();
			b.m_fixed.push_back(region);
		}
	}
	if (r.has("attach"))
	{
		const nlohmann::json& attach = r.array("attach");
		for (size_t i = 0; i < attach.size(); ++i)
		{
			JsonReader a = r.element(attach, i, "attach");
			SceneAttachment at;
			at.m_rigidBody = a.string("rigid_body");
			at.m_min = a.vector3("min");
			at.m_max = a.vector3("max");
			a.finish();
			b.m_attach.push_back(at);
		}
	}
	b.m_restitution = r.nonNegative("restitution", 0);
	if (b.m_restitution > 1) r.fail("restitution", "must be in [0, 1]");
	b.m_friction = r.nonNegative("friction", 0.3);
	b.m_volumeConstraint = r.boolean("volume_constraint", true);
	b.m_volumeRegions = r.integer("volume_regions", 1, 10000, 1);
	b.m_color = r.vector3("color", btVector3(0.7f, 0.7f, 0.7f));
	readRobotKeys(r, b);
	r.finish();
	return b;
}

SceneReplan readReplan(JsonReader r)
{
	SceneReplan p;
	p.m_enabled = r.boolean("enabled", p.m_enabled);
	p.m_stallTime = r.positive("stall_time", p.m_stallTime);
	p.m_stallDistance = r.nonNegative("stall_distance", p.m_stallDistance);
	p.m_maxReplans = r.integer("max_replans", 0, 1000, p.m_maxReplans);
	r.finish();
	return p;
}

ScenePlanner readPlanner(JsonReader r)
{
	ScenePlanner p;
	p.m_name = r.string("name", p.m_name);
	p.m_timeLimit = r.positive("time_limit", p.m_timeLimit);
	p.m_seed = unsigned(r.integer("seed", 0, 2147483647, int(p.m_seed)));
	p.m_simplify = r.boolean("simplify", p.m_simplify);
	p.m_interpolationStep = r.number("interpolation_step", p.m_interpolationStep);
	p.m_objective = r.string("objective", p.m_objective);
	if (p.m_objective != "length" && p.m_objective != "energy")
		r.fail("objective", "unknown objective '" + p.m_objective + "' (expected \"length\" or \"energy\")");
	p.m_energyWeight = r.nonNegative("energy_weight", p.m_energyWeight);
	p.m_energyMilestones = r.integer("energy_milestones", 1, 100000000, p.m_energyMilestones);
	p.m_clearance = r.nonNegative("clearance", p.m_clearance);
	if (r.has("shrink"))
	{
		JsonReader shrink = r.child("shrink");
		p.m_maxShrink = shrink.nonNegative("max_shrink", p.m_maxShrink);
		if (p.m_maxShrink >= 1) shrink.fail("max_shrink", "must be < 1");
		p.m_extentExponent = shrink.nonNegative("extent_exponent", p.m_extentExponent);
		p.m_halfShrinkStiffnessRatio = shrink.positive("half_shrink_stiffness_ratio", p.m_halfShrinkStiffnessRatio);
		p.m_rigidStiffnessRatio = shrink.positive("rigid_stiffness_ratio", p.m_rigidStiffnessRatio);
		p.m_shrinkMethod = shrink.string("method", p.m_shrinkMethod);
		if (p.m_shrinkMethod != "heuristic" && p.m_shrinkMethod != "physical")
			shrink.fail("method", "unknown shrink method '" + p.m_shrinkMethod + "' (expected \"heuristic\" or \"physical\")");
		p.m_maxStrain = shrink.positive("max_strain", p.m_maxStrain);
		p.m_maxVolumeChange = shrink.positive("max_volume_change", p.m_maxVolumeChange);
		if (shrink.has("probe_radius"))
		{
			p.m_probeRadius = shrink.number("probe_radius");
			if (!(p.m_probeRadius > 0)) shrink.fail("probe_radius", "must be > 0 (leave it out for the robot's bounding radius)");
		}
		if (shrink.has("max_force"))
		{
			p.m_maxForce = shrink.number("max_force");
			if (!(p.m_maxForce > 0)) shrink.fail("max_force", "must be > 0 (leave it out for the robot's mass x follower.acceleration, capped by its limits.max_force)");
		}
		if (shrink.has("probe_spacing"))
		{
			p.m_probeSpacing = shrink.number("probe_spacing");
			if (!(p.m_probeSpacing > 0)) shrink.fail("probe_spacing", "must be > 0 (leave it out for half the probe radius)");
		}
		p.m_supportDistance = shrink.number("support_distance", p.m_supportDistance);
		shrink.finish();
	}
	if (r.has("replan")) p.m_replan = readReplan(r.child("replan"));
	r.finish();
	return p;
}

SceneRender readRender(JsonReader r)
{
	SceneRender s;
	s.m_width = r.integer("width", 16, 8192, s.m_width);
	s.m_height = r.integer("height", 16, 8192, s.m_height);
	s.m_fps = r.positive("fps", s.m_fps);
	if (r.has("camera"))
	{
		JsonReader c = r.child("camera");
		s.m_eye = c.vector3("eye", s.m_eye);
		s.m_target = c.vector3("target", s.m_target);
		s.m_up = c.vector3("up", s.m_up);
		s.m_fovDegrees = c.positive("fov_deg", s.m_fovDegrees);
		c.finish();
	}
	s.m_toLight = r.vector3("to_light", s.m_toLight);
	s.m_colorByStrain = r.boolean("color_by_strain", s.m_colorByStrain);
	s.m_showShrunk = r.boolean("show_shrunk", s.m_showShrunk);
	s.m_msaa = r.integer("msaa", 0, 16, s.m_msaa);
	r.finish();
	return s;
}
}  // namespace

const SceneBody& SceneDescription::robot() const
{
	for (const SceneBody& b : m_bodies)
		if (b.m_robot) return b;
	throw btFemError(m_file + ": no body has \"robot\": true");
}

std::vector<int> SceneDescription::robotIndices() const
{
	std::vector<int> out;
	for (size_t i = 0; i < m_bodies.size(); ++i)
		if (m_bodies[i].m_robot) out.push_back(int(i));
	return out;
}

btVector3 SceneDescription::goalOf(int i) const { return m_bodies[size_t(i)].m_hasGoal ? m_bodies[size_t(i)].m_goal : m_goal; }

const SceneFollower& SceneDescription::followerOf(int i) const
{
	return m_bodies[size_t(i)].m_hasFollower ? m_bodies[size_t(i)].m_follower : m_follower;
}

namespace
{
/// Several robots: each needs its own goal (a shared one would put them on one spot).
void checkRobotGoals(const SceneDescription& s, int robots)
{
	for (int i : s.robotIndices())
		if (!s.m_bodies[size_t(i)].m_hasGoal && (robots > 1 || !s.m_hasGoal))
			throw btFemError(s.m_file + ": bodies[" + std::to_string(i) + "].goal: missing required key (robot '" + s.m_bodies[size_t(i)].m_name +
							 "'" + (robots > 1 ? ": a scene with several robots needs a goal on every robot)" : ")"));
}
}  // namespace

SceneDescription parseScene(const std::string& text, const std::string& file)
{
	nlohmann::json json;
	try
	{
		json = nlohmann::json::parse(text);
	}
	catch (const nlohmann::json::exception& e)  // parse_error, and out_of_range for numbers like 1e999
	{
		throw btFemError(file + ": not valid JSON: " + e.what());
	}
	JsonReader r(json, file, "");
	SceneDescription s;
	s.m_file = file;
	s.m_name = r.string("name");
	s.m_description = r.string("description", "");
	JsonReader bounds = r.child("bounds");
	s.m_boundsMin = bounds.vector3("min");
	s.m_boundsMax = bounds.vector3("max");
	bounds.finish();
	if (!(s.m_boundsMin.x() < s.m_boundsMax.x() && s.m_boundsMin.y() < s.m_boundsMax.y() && s.m_boundsMin.z() < s.m_boundsMax.z()))
		r.fail("bounds", "min must be below max on every axis");
	s.m_gravity = r.vector3("gravity", s.m_gravity);
	s.m_timeStep = r.positive("time_step", s.m_timeStep);
	if (s.m_timeStep > 0.1) r.fail("time_step", "must be <= 0.1 s");
	s.m_duration = r.positive("duration", s.m_duration);
	if (r.has("solver"))
	{
		JsonReader solver = r.child("solver");
		s.m_cgTolerance = solver.positive("cg_tolerance", s.m_cgTolerance);
		s.m_maxCgIterations = solver.integer("max_cg_iterations", 1, 100000, s.m_maxCgIterations);
		solver.finish();
	}
	const nlohmann::json& bodies = r.array("bodies");
	if (bodies.empty()) r.fail("bodies", "must list at least one body");
	std::set<std::string> names, robotNames;
	int robots = 0;
	for (size_t i = 0; i < bodies.size(); ++i)
	{
		s.m_bodies.push_back(readBody(r.element(bodies, i, "bodies")));
		const SceneBody& b = s.m_bodies.back();
		if (!names.insert(b.m_name).second)
			throw btFemError(file + ": bodies[" + std::to_string(i) + "].name: duplicate " + (b.m_robot && robotNames.count(b.m_name) ? "robot" : "body") +
							 " name '" + b.m_name + "'");
		if (b.m_robot) robotNames.insert(b.m_name);
		robots += b.m_robot ? 1 : 0;
	}
	// No robot (issue 34): a simulation-only scene, run for its duration with no planner and no
	// follower.
	if (r.has("rigid_bodies"))
	{
		const nlohmann::json& rigid = r.array("rigid_bodies");
		for (size_t i = 0; i < rigid.size(); ++i)
		{
			s.m_rigidBodies.push_back(readRigidBody(r.element(rigid, i, "rigid_bodies")));
			if (!names.insert(s.m_rigidBodies.back().m_name).second)
				throw btFemError(file + ": rigid_bodies[" + std::to_string(i) + "].name: duplicate body name '" + s.m_rigidBodies.back().m_name + "'");
		}
	}
	s.m_hasGoal = r.has("goal") || robots == 1;  // one robot: the top-level goal, as before issue 17
	if (robots == 1 && s.robot().m_hasGoal) s.m_hasGoal = r.has("goal");
	if (s.m_hasGoal) s.m_goal = r.vector3("goal");
	checkRobotGoals(s, robots);
	if (r.has("planner")) s.m_planner = readPlanner(r.child("planner"));
	if (r.has("follower")) s.m_follower = readFollower(r.child("follower"));
	if (r.has("render")) s.m_render = readRender(r.child("render"));
	r.finish();
	return s;
}

SceneDescription loadSceneFile(const std::string& path)
{
	std::ifstream in(path);
	if (!in) throw btFemError(path + ": cannot open scene file");
	std::ostringstream text;
	text << in.rdbuf();
	return parseScene(text.str(), path);
}

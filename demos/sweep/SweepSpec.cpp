#include "SweepSpec.h"

#include "SweepKeyPath.h"

#include "scene/SceneDescription.h"

#include <BulletFEM/btFemError.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace
{
using ordered_json = nlohmann::ordered_json;

const char* const kDistributions[] = {"values", "linspace", "logspace", "uniform", "normal"};

class SpecError
{
public:
	explicit SpecError(std::string file) : m_file(std::move(file)) {}
	[[noreturn]] void operator()(const std::string& keyPath, const std::string& what) const { throw btFemError(m_file + ": " + keyPath + ": " + what); }

private:
	std::string m_file;
};

bool isIgnored(const std::string& key) { return key.rfind("_comment", 0) == 0; }

double finiteNumber(const ordered_json& v, const std::string& keyPath, const SpecError& fail)
{
	if (!v.is_number()) fail(keyPath, "expected a number, got " + v.dump());
	const double d = v.get<double>();
	if (!std::isfinite(d)) fail(keyPath, "expected a finite number");
	return d;
}

/// [a, b, ...] of `count` numbers.
std::vector<double> numbers(const ordered_json& v, size_t count, const std::string& keyPath, const std::string& form, const SpecError& fail)
{
	if (!v.is_array() || v.size() != count) fail(keyPath, "expected " + form + ", got " + v.dump());
	std::vector<double> out;
	for (size_t i = 0; i < count; ++i) out.push_back(finiteNumber(v[i], keyPath + "[" + std::to_string(i) + "]", fail));
	return out;
}

int pointCount(double n, const std::string& keyPath, const SpecError& fail)
{
	if (n < 1 || n != std::floor(n) || n > 1e6) fail(keyPath + "[2]", "n must be a whole number >= 1, got " + std::to_string(n));
	return int(n);
}

std::vector<double> linspace(double a, double b, int n)
{
	std::vector<double> out;
	for (int i = 0; i < n; ++i) out.push_back(n == 1 ? a : i == n - 1 ? b : a + (b - a) * i / (n - 1));
	return out;
}

/// Geometric spacing from a to b (numpy's geomspace: the endpoints themselves, not exponents).
std::vector<double> logspace(double a, double b, int n)
{
	std::vector<double> out;
	for (int i = 0; i < n; ++i) out.push_back(n == 1 ? a : i == n - 1 ? b : a * std::pow(b / a, double(i) / (n - 1)));
	return out;
}

/// One value specification: a list, or {"linspace"|"logspace"|"uniform"|"normal"|"values": ...}.
SweepValues readValues(const std::string& kind, const ordered_json& v, const std::string& keyPath, const SpecError& fail)
{
	SweepValues values;
	const std::string path = keyPath + (kind == "list" ? "" : "." + kind);
	if (kind == "list" || kind == "values")
	{
		if (!v.is_array() || v.empty()) fail(path, "expected a non-empty list of numbers, got " + v.dump());
		for (size_t i = 0; i < v.size(); ++i) values.m_list.push_back(finiteNumber(v[i], path + "[" + std::to_string(i) + "]", fail));
	}
	else if (kind == "linspace" || kind == "logspace")
	{
		const std::vector<double> a = numbers(v, 3, path, "[a, b, n]", fail);
		const int n = pointCount(a[2], path, fail);
		if (kind == "logspace" && !(a[0] > 0 && a[1] > 0)) fail(path, "logspace needs a > 0 and b > 0 (the endpoints, not exponents)");
		values.m_list = kind == "linspace" ? linspace(a[0], a[1], n) : logspace(a[0], a[1], n);
	}
	else if (kind == "uniform")
	{
		const std::vector<double> a = numbers(v, 2, path, "[a, b]", fail);
		if (!(a[0] <= a[1])) fail(path, "uniform needs a <= b");
		values = {SweepValues::Uniform, {}, a[0], a[1]};
	}
	else
	{
		const std::vector<double> a = numbers(v, 2, path, "[mean, sd]", fail);
		if (!(a[1] >= 0)) fail(path + "[1]", "sd must be >= 0, got " + std::to_string(a[1]));
		values = {SweepValues::Normal, {}, a[0], a[1]};
	}
	return values;
}

/// The one value key of an object entry ("linspace", ...), failing on none or several.
std::string valueKind(const ordered_json& entry, const std::string& keyPath, const SpecError& fail)
{
	std::string kind;
	for (const char* k : kDistributions)
		if (entry.contains(k))
		{
			if (!kind.empty()) fail(keyPath, "give one of values, linspace, logspace, uniform, normal; got both " + kind + " and " + k);
			kind = k;
		}
	if (kind.empty()) fail(keyPath, "expected a list, or an object with one of values, linspace, logspace, uniform, normal");
	for (auto it = entry.begin(); it != entry.end(); ++it)
		if (it.key() != kind && it.key() != "sets" && !isIgnored(it.key())) fail(keyPath + "." + it.key(), "unknown key");
	return kind;
}

/// "sets": {KEY_PATH: {"scale": s, "offset": o}} (or a bare number: the scale).
std::vector<SweepTarget> readTargets(const ordered_json& sets, const std::string& keyPath, const SpecError& fail)
{
	if (!sets.is_object() || sets.empty()) fail(keyPath, "expected an object {KEY_PATH: {\"scale\": s, \"offset\": o}, ...}");
	std::vector<SweepTarget> targets;
	for (auto it = sets.begin(); it != sets.end(); ++it)
	{
		const std::string path = keyPath + "." + it.key();
		SweepTarget target{it.key(), 1, 0};
		if (it->is_number()) target.m_scale = finiteNumber(*it, path, fail);
		else if (it->is_object())
		{
			for (auto k = it->begin(); k != it->end(); ++k)
				if (k.key() == "scale") target.m_scale = finiteNumber(*k, path + ".scale", fail);
				else if (k.key() == "offset") target.m_offset = finiteNumber(*k, path + ".offset", fail);
				else if (!isIgnored(k.key())) fail(path + "." + k.key(), "unknown key (expected scale, offset)");
		}
		else fail(path, "expected {\"scale\": s, \"offset\": o}");
		targets.push_back(target);
	}
	return targets;
}

SweepParameter readParameter(const std::string& name, const ordered_json& entry, const SpecError& fail)
{
	const std::string keyPath = "vary." + name;
	SweepParameter p;
	p.m_name = name;
	if (entry.is_array())
	{
		p.m_values = readValues("list", entry, keyPath, fail);
		p.m_targets = {{name, 1, 0}};
		return p;
	}
	if (!entry.is_object()) fail(keyPath, "expected a list of values or an object, got " + entry.dump());
	const std::string kind = valueKind(entry, keyPath, fail);
	p.m_values = readValues(kind, entry.at(kind), keyPath, fail);
	p.m_targets = entry.contains("sets") ? readTargets(entry["sets"], keyPath + ".sets", fail) : std::vector<SweepTarget>{{name, 1, 0}};
	return p;
}

/// A value the parameter takes (its first, or its distribution's centre), for trying a key.
double representative(const SweepValues& v) { return v.m_kind == SweepValues::List ? v.m_list.front() : v.m_kind == SweepValues::Uniform ? 0.5 * (v.m_a + v.m_b) : v.m_a; }

/// A key absent from the scene (left at its default) must be one the loader knows: a typo at the
/// end of a path would otherwise only fail every variant.
void checkAbsentKeyIsKnown(const nlohmann::json& scene, const nlohmann::json::json_pointer& pointer, const SweepParameter& p, const SweepTarget& t,
						   const std::string& where, const SpecError& fail)
{
	if (scene.contains(pointer)) return;
	nlohmann::json trial = scene;
	trial[pointer] = t.m_scale * representative(p.m_values) + t.m_offset;
	try
	{
		parseScene(trial.dump(), "scene");
	}
	catch (const btFemError& e)
	{
		const std::string message = e.what();
		if (message.find("unknown key") != std::string::npos) fail(where, "not in the scene, and not a key the scene loader knows (" + message + ")");
	}
}

/// Every target exists in the scene as a number, and no number is set by two parameters.
void checkTargets(const std::vector<SweepParameter>& parameters, const nlohmann::json& scene, const SpecError& fail)
{
	std::set<std::string> pointers;
	for (const SweepParameter& p : parameters)
		for (const SweepTarget& t : p.m_targets)
		{
			const std::string where = "vary." + p.m_name + (t.m_keyPath == p.m_name ? "" : ".sets." + t.m_keyPath);
			nlohmann::json::json_pointer pointer;
			try
			{
				pointer = resolveSweepKeyPath(scene, t.m_keyPath);
			}
			catch (const btFemError& e)
			{
				fail(where, std::string("not in the scene: ") + e.what());
			}
			checkAbsentKeyIsKnown(scene, pointer, p, t, where, fail);
			if (!pointers.insert(pointer.to_string()).second) fail(where, "this scene number (" + pointer.to_string() + ") is already set by another parameter");
		}
}

void readTopLevel(const ordered_json& sweep, SweepSpec& spec, const SpecError& fail)
{
	for (auto it = sweep.begin(); it != sweep.end(); ++it)
	{
		const std::string& key = it.key();
		if (key == "scene" || key == "vary" || key == "description" || isIgnored(key)) continue;
		if (key == "mode")
		{
			if (!it->is_string() || (*it != "grid" && *it != "random")) fail("mode", "expected \"grid\" or \"random\", got " + it->dump());
			spec.m_random = *it == "random";
		}
		else if (key == "samples")
		{
			const double n = finiteNumber(*it, "samples", fail);
			if (n < 1 || n != std::floor(n) || n > 1e6) fail("samples", "expected a whole number >= 1, got " + it->dump());
			spec.m_samples = int(n);
		}
		else if (key == "seed")
		{
			if (!it->is_number_integer() || it->get<long long>() < 0) fail("seed", "expected a whole number >= 0, got " + it->dump());
			spec.m_seed = it->get<uint64_t>();
		}
		else if (key == "timeout_s")
		{
			spec.m_timeoutS = finiteNumber(*it, "timeout_s", fail);
			if (!(spec.m_timeoutS > 0)) fail("timeout_s", "must be > 0");
		}
		else if (key == "run_args")
		{
			if (!it->is_array()) fail("run_args", "expected a list of femplan run options, e.g. [\"--no-render\", \"--quiet\", \"--duration\", \"2\"]");
			spec.m_runArgs.clear();
			for (size_t i = 0; i < it->size(); ++i)
			{
				if (!(*it)[i].is_string()) fail("run_args[" + std::to_string(i) + "]", "expected a string");
				const std::string arg = (*it)[i];
				if (arg == "--out" || arg.rfind("--out=", 0) == 0) fail("run_args[" + std::to_string(i) + "]", "--out is set by the sweep (DIR/runs/NAME)");
				spec.m_runArgs.push_back(arg);
			}
		}
		else fail(key, "unknown key (expected scene, vary, mode, samples, seed, run_args, timeout_s, description)");
	}
}

void checkMode(const SweepSpec& spec, const SpecError& fail)
{
	if (spec.m_random && spec.m_samples < 1) fail("samples", "mode random needs \"samples\": n");
	if (spec.m_random) return;
	if (spec.m_samples > 0) fail("samples", "only for mode random (a grid runs every combination)");
	for (const SweepParameter& p : spec.m_parameters)
		if (p.m_values.m_kind != SweepValues::List)
			fail("vary." + p.m_name, std::string("a grid needs a list of values (a list, linspace or logspace), not a ") +
										 (p.m_values.m_kind == SweepValues::Uniform ? "uniform" : "normal") + " distribution: use \"mode\": \"random\"");
}
}  // namespace

SweepSpec readSweepSpec(const ordered_json& sweep, const std::string& file, const nlohmann::json& scene, const std::string& sceneFile)
{
	const SpecError fail(file);
	if (!sweep.is_object()) fail("top level", "expected a JSON object");
	SweepSpec spec;
	spec.m_file = file;
	spec.m_sceneFile = sceneFile;
	spec.m_scene = scene;
	readTopLevel(sweep, spec, fail);
	if (!sweep.contains("vary")) fail("vary", "missing required key");
	const ordered_json& vary = sweep["vary"];
	if (!vary.is_object() || vary.empty()) fail("vary", "expected an object {KEY_PATH: values, ...} with at least one parameter");
	for (auto it = vary.begin(); it != vary.end(); ++it)
		if (!isIgnored(it.key())) spec.m_parameters.push_back(readParameter(it.key(), *it, fail));
	checkTargets(spec.m_parameters, scene, fail);
	checkMode(spec, fail);
	return spec;
}

SweepSpec parseSweepSpec(const std::string& text, const std::string& file, const SweepSceneFinder& findScene)
{
	const SpecError fail(file);
	ordered_json sweep;
	try
	{
		sweep = ordered_json::parse(text);
	}
	catch (const nlohmann::json::parse_error& e)
	{
		throw btFemError(file + ": not valid JSON: " + e.what());
	}
	if (!sweep.is_object()) fail("top level", "expected a JSON object");
	if (!sweep.contains("scene") || !sweep["scene"].is_string()) fail("scene", "missing required key (a scene file, relative to this file, or a shipped scene's name)");
	const std::string folder = std::filesystem::path(file).parent_path().string();
	std::string sceneFile;
	try
	{
		sceneFile = findScene(sweep["scene"].get<std::string>(), folder);
	}
	catch (const btFemError& e)
	{
		fail("scene", e.what());
	}
	std::ifstream in(sceneFile);
	std::stringstream text2;
	text2 << in.rdbuf();
	nlohmann::json scene;
	try
	{
		scene = nlohmann::json::parse(text2.str());
	}
	catch (const nlohmann::json::parse_error& e)
	{
		fail("scene", sceneFile + " is not valid JSON: " + e.what());
	}
	return readSweepSpec(sweep, file, scene, std::filesystem::absolute(sceneFile).lexically_normal().string());
}

#ifndef BULLETFEM_DEMOS_SWEEP_SPEC_H
#define BULLETFEM_DEMOS_SWEEP_SPEC_H

// SWEEP.json (docs/sweeps.md): a scene, the parameters to vary and how, read and checked against
// the scene before anything is written, every error naming the file and the key path.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

/// Where a parameter's values come from: a list (given, linspace, logspace) or a distribution.
struct SweepValues
{
	enum Kind
	{
		List,
		Uniform, ///< [m_a, m_b]
		Normal   ///< mean m_a, standard deviation m_b
	};
	Kind m_kind = List;
	std::vector<double> m_list;
	double m_a = 0, m_b = 0;
};

/// One number of the scene a parameter sets: key = scale * value + offset.
struct SweepTarget
{
	std::string m_keyPath;
	double m_scale = 1, m_offset = 0;
};

/// A varied parameter: a KEY_PATH (one target, itself), or a derived one ("gap") with "sets".
struct SweepParameter
{
	std::string m_name;
	SweepValues m_values;
	std::vector<SweepTarget> m_targets;
};

struct SweepSpec
{
	std::string m_file;      ///< SWEEP.json, for messages
	std::string m_sceneFile; ///< the scene, resolved
	nlohmann::json m_scene;  ///< its JSON
	std::vector<SweepParameter> m_parameters; ///< in the file's order (the grid's first is outermost)
	bool m_random = false;   ///< mode "random" (else "grid")
	int m_samples = 0;       ///< random mode
	uint64_t m_seed = 1;     ///< random mode
	std::vector<std::string> m_runArgs{"--no-render", "--quiet"}; ///< femplan run options of every job
	double m_timeoutS = 600; ///< a job running longer is killed and recorded as a timeout
};

/// Finds the scene a sweep names (relative to SWEEP.json's folder first, then as femplan run does).
using SweepSceneFinder = std::function<std::string(const std::string& name, const std::string& sweepFolder)>;

/// Reads and checks SWEEP.json's text. Throws btFemError("FILE: KEY_PATH: what") on any error.
SweepSpec parseSweepSpec(const std::string& text, const std::string& file, const SweepSceneFinder& findScene);

/// The same from JSON already read, with the scene given (tests).
SweepSpec readSweepSpec(const nlohmann::ordered_json& sweep, const std::string& file, const nlohmann::json& scene, const std::string& sceneFile);

#endif

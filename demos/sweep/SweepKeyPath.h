#ifndef BULLETFEM_DEMOS_SWEEP_KEY_PATH_H
#define BULLETFEM_DEMOS_SWEEP_KEY_PATH_H

// KEY_PATH: where a sweep parameter goes in a scene, in the loader's own notation
// (docs/scene-format.md), with array elements addressed by index or, for arrays of named
// objects (bodies, rigid_bodies), by name:
//   follower.acceleration
//   bodies[left_plate].material.youngs_modulus
//   bodies[right_plate].position[0]
//   bodies[1].fixed[0].min[0]
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

/// One step of a key path: an object member, an array index, or an array element by name.
struct SweepKeyStep
{
	enum Kind
	{
		Member,
		Index,
		Named
	};
	Kind m_kind;
	std::string m_key; ///< member name, or the element's "name"
	size_t m_index = 0;
};

/// Parses "a.b[2].c[name]"; throws btFemError("KEY_PATH: what is wrong") on a malformed path.
std::vector<SweepKeyStep> parseSweepKeyPath(const std::string& keyPath);

/// The number at keyPath in scene, resolved as the loader would: every step must exist, except
/// that the last member may be absent from an existing object (a key left at its default).
/// Throws btFemError naming the key path: unknown body name, missing key, index out of range,
/// not a number. Returns the JSON pointer of the number (created on patching if absent).
nlohmann::json::json_pointer resolveSweepKeyPath(const nlohmann::json& scene, const std::string& keyPath);

/// Sets the number at keyPath (resolved as above) to value.
void setSweepKeyPath(nlohmann::json& scene, const std::string& keyPath, double value);

#endif

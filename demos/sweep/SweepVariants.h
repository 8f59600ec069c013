#ifndef BULLETFEM_DEMOS_SWEEP_VARIANTS_H
#define BULLETFEM_DEMOS_SWEEP_VARIANTS_H

// The variants of a sweep: every combination of the parameters' values (grid), or `samples`
// seeded random draws (random), and each variant's scene.
#include "SweepSpec.h"

#include <cstdint>
#include <random>
#include <string>
#include <vector>

/// Uniform and normal draws on mt19937_64's raw output. The transforms are ours, not
/// std::uniform_real_distribution / std::normal_distribution, whose algorithms differ between
/// standard libraries: the same seed gives the same variants with libstdc++, libc++ and MSVC.
class SweepRandom
{
public:
	explicit SweepRandom(uint64_t seed) : m_engine(seed) {}
	/// [0, 1): the top 53 bits of one 64-bit draw.
	double uniform01();
	/// Standard normal by Box-Muller, two uniforms per draw (the second value is not kept, so
	/// each draw uses the same number of engine outputs).
	double normal();

private:
	std::mt19937_64 m_engine;
};

struct SweepVariant
{
	std::string m_name;           ///< v0001, ...: DIR/variants/NAME.json, DIR/runs/NAME/
	std::vector<double> m_values; ///< one per parameter, in the spec's order
};

/// Grid: the Cartesian product, first parameter outermost. Random: spec.m_samples draws, each
/// parameter in order (a list parameter picks one of its values uniformly).
std::vector<SweepVariant> makeSweepVariants(const SweepSpec& spec);

/// The scene with every target of every parameter set (key = scale * value + offset), and
/// relative mesh file paths made absolute, since the variant lives in another folder.
nlohmann::json variantScene(const SweepSpec& spec, const SweepVariant& variant);

#endif

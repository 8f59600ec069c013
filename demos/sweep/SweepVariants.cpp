#include "SweepVariants.h"

#include "SweepKeyPath.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

double SweepRandom::uniform01() { return double(m_engine() >> 11) * 0x1.0p-53; }

double SweepRandom::normal()
{
	const double u1 = 1.0 - uniform01(); // (0, 1]: log(u1) is finite
	const double u2 = uniform01();
	return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

namespace
{
std::string variantName(size_t index, size_t count)
{
	const int width = count < 10000 ? 4 : int(std::to_string(count).size());
	char name[32];
	std::snprintf(name, sizeof name, "v%0*zu", width, index + 1);
	return name;
}

double drawValue(const SweepValues& values, SweepRandom& random)
{
	switch (values.m_kind)
	{
	case SweepValues::Uniform: return values.m_a + (values.m_b - values.m_a) * random.uniform01();
	case SweepValues::Normal: return values.m_a + values.m_b * random.normal();
	case SweepValues::List: break;
	}
	const size_t index = std::min(values.m_list.size() - 1, size_t(random.uniform01() * values.m_list.size()));
	return values.m_list[index];
}

std::vector<std::vector<double>> gridCombinations(const SweepSpec& spec)
{
	std::vector<std::vector<double>> combinations{{}};
	for (const SweepParameter& p : spec.m_parameters)
	{
		std::vector<std::vector<double>> longer;
		for (const std::vector<double>& prefix : combinations)
			for (double v : p.m_values.m_list)
			{
				longer.push_back(prefix);
				longer.back().push_back(v);
			}
		combinations.swap(longer);
	}
	return combinations;
}

std::vector<std::vector<double>> randomDraws(const SweepSpec& spec)
{
	SweepRandom random(spec.m_seed);
	std::vector<std::vector<double>> draws(spec.m_samples);
	for (std::vector<double>& draw : draws)
		for (const SweepParameter& p : spec.m_parameters) draw.push_back(drawValue(p.m_values, random));
	return draws;
}

void absoluteFile(nlohmann::json& object, const std::filesystem::path& folder)
{
	if (!object.is_object() || !object.contains("file") || !object["file"].is_string()) return;
	const std::filesystem::path file = object["file"].get<std::string>();
	if (file.is_relative()) object["file"] = (folder / file).lexically_normal().string();
}
}  // namespace

std::vector<SweepVariant> makeSweepVariants(const SweepSpec& spec)
{
	const std::vector<std::vector<double>> values = spec.m_random ? randomDraws(spec) : gridCombinations(spec);
	std::vector<SweepVariant> variants;
	for (size_t i = 0; i < values.size(); ++i) variants.push_back({variantName(i, values.size()), values[i]});
	return variants;
}

nlohmann::json variantScene(const SweepSpec& spec, const SweepVariant& variant)
{
	nlohmann::json scene = spec.m_scene;
	for (size_t i = 0; i < spec.m_parameters.size(); ++i)
		for (const SweepTarget& t : spec.m_parameters[i].m_targets) setSweepKeyPath(scene, t.m_keyPath, t.m_scale * variant.m_values[i] + t.m_offset);
	const std::filesystem::path folder = std::filesystem::path(spec.m_sceneFile).parent_path();
	for (const char* list : {"bodies", "rigid_bodies"})
		if (scene.contains(list) && scene[list].is_array())
			for (nlohmann::json& body : scene[list])
			{
				if (body.is_object() && body.contains("mesh")) absoluteFile(body["mesh"], folder);
				if (body.is_object() && body.contains("shape")) absoluteFile(body["shape"], folder);
			}
	return scene;
}

#include "JsonReader.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace
{
/// Every number of a scene ends up in a btScalar: one beyond its range would become inf there,
/// far from the key that held it.
bool fitsScalar(double d) { return std::isfinite(d) && std::abs(d) <= double(std::numeric_limits<btScalar>::max()); }

std::string scalarRange()
{
	std::ostringstream out;
	out << "must be finite and within +-" << double(std::numeric_limits<btScalar>::max()) << " (btScalar)";
	return out.str();
}
}  // namespace

JsonReader::JsonReader(const nlohmann::json& object, std::string file, std::string path)
	: m_object(object), m_file(std::move(file)), m_path(std::move(path))
{
	if (!m_object.is_object()) throw btFemError(m_file + ": " + (m_path.empty() ? std::string("top level") : m_path) + ": expected a JSON object");
}

void JsonReader::fail(const std::string& key, const std::string& what) const { throw btFemError(m_file + ": " + keyPath(key) + ": " + what); }

const nlohmann::json& JsonReader::value(const std::string& key)
{
	if (!m_object.contains(key)) fail(key, "missing required key");
	m_read.insert(key);
	return m_object.at(key);
}

JsonReader JsonReader::child(const std::string& key)
{
	const nlohmann::json& v = value(key);
	if (!v.is_object()) fail(key, "expected an object");
	return JsonReader(v, m_file, keyPath(key));
}

const nlohmann::json& JsonReader::array(const std::string& key)
{
	const nlohmann::json& v = value(key);
	if (!v.is_array()) fail(key, "expected an array");
	return v;
}

JsonReader JsonReader::element(const nlohmann::json& array, size_t index, const std::string& key) const
{
	std::ostringstream path;
	path << keyPath(key) << "[" << index << "]";
	if (!array.at(index).is_object()) throw btFemError(m_file + ": " + path.str() + ": expected an object");
	return JsonReader(array.at(index), m_file, path.str());
}

double JsonReader::number(const std::string& key)
{
	const nlohmann::json& v = value(key);
	if (!v.is_number()) fail(key, "expected a number");
	const double d = v.get<double>();
	if (!fitsScalar(d)) fail(key, scalarRange() + " (got " + v.dump() + ")");
	return d;
}

double JsonReader::number(const std::string& key, double fallback) { return has(key) ? number(key) : fallback; }

double JsonReader::positive(const std::string& key)
{
	const double d = number(key);
	if (!(d > 0)) fail(key, "must be > 0 (got " + std::to_string(d) + ")");
	return d;
}

double JsonReader::positive(const std::string& key, double fallback) { return has(key) ? positive(key) : fallback; }

double JsonReader::nonNegative(const std::string& key, double fallback)
{
	if (!has(key)) return fallback;
	const double d = number(key);
	if (d < 0) fail(key, "must be >= 0 (got " + std::to_string(d) + ")");
	return d;
}

int JsonReader::integer(const std::string& key, int lo, int hi)
{
	const nlohmann::json& v = value(key);
	if (!v.is_number_integer()) fail(key, "expected an integer");
	const long long i = v.get<long long>();
	if (i < lo || i > hi) fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " + std::to_string(i) + ")");
	return int(i);
}

int JsonReader::integer(const std::string& key, int lo, int hi, int fallback) { return has(key) ? integer(key, lo, hi) : fallback; }

bool JsonReader::boolean(const std::string& key, bool fallback)
{
	if (!has(key)) return fallback;
	const nlohmann::json& v = value(key);
	if (!v.is_boolean()) fail(key, "expected true or false");
	return v.get<bool>();
}

std::string JsonReader::string(const std::string& key)
{
	const nlohmann::json& v = value(key);
	if (!v.is_string()) fail(key, "expected a string");
	return v.get<std::string>();
}

std::string JsonReader::string(const std::string& key, const std::string& fallback) { return has(key) ? string(key) : fallback; }

btVector3 JsonReader::vector3(const std::string& key)
{
	const nlohmann::json& v = value(key);
	if (!v.is_array() || v.size() != 3) fail(key, "expected an array of 3 numbers");
	double c[3];
	for (size_t i = 0; i < 3; ++i)
	{
		if (!v[i].is_number()) fail(key, "expected an array of 3 finite numbers");
		if (!fitsScalar(v[i].get<double>())) fail(key, "component " + std::to_string(i) + " " + scalarRange() + " (got " + v[i].dump() + ")");
		c[i] = v[i].get<double>();
	}
	return btVector3(btScalar(c[0]), btScalar(c[1]), btScalar(c[2]));
}

btVector3 JsonReader::vector3(const std::string& key, const btVector3& fallback) { return has(key) ? vector3(key) : fallback; }

void JsonReader::finish() const
{
	for (auto it = m_object.begin(); it != m_object.end(); ++it)
		if (!m_read.count(it.key()) && it.key().rfind("_comment", 0) != 0) fail(it.key(), "unknown key");
}

#include "SweepKeyPath.h"

#include <BulletFEM/btFemError.h>

#include <cctype>
#include <cmath>
#include <cstdint>

namespace
{
[[noreturn]] void keyPathError(const std::string& keyPath, const std::string& what) { throw btFemError(keyPath + ": " + what); }

bool isIdentifierChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; }

/// The bracketed part after position i ("[...]"), advancing i past it.
std::string bracketContent(const std::string& keyPath, size_t& i)
{
	const size_t close = keyPath.find(']', i);
	if (close == std::string::npos) keyPathError(keyPath, "'[' without ']'");
	const std::string content = keyPath.substr(i + 1, close - i - 1);
	if (content.empty()) keyPathError(keyPath, "empty '[]'");
	i = close + 1;
	return content;
}

SweepKeyStep bracketStep(const std::string& keyPath, const std::string& content)
{
	bool digits = true;
	for (char c : content) digits = digits && std::isdigit(static_cast<unsigned char>(c));
	if (digits && content.size() > 9) keyPathError(keyPath, "index " + content + " out of range");
	if (digits) return {SweepKeyStep::Index, "", std::stoul(content)};
	return {SweepKeyStep::Named, content, 0};
}

/// "bodies[left_plate]" for the messages, from the steps taken so far.
std::string prefixText(const std::vector<SweepKeyStep>& steps, size_t count)
{
	std::string text;
	for (size_t i = 0; i < count; ++i)
	{
		const SweepKeyStep& s = steps[i];
		if (s.m_kind == SweepKeyStep::Member) text += (text.empty() ? "" : ".") + s.m_key;
		else if (s.m_kind == SweepKeyStep::Index) text += "[" + std::to_string(s.m_index) + "]";
		else text += "[" + s.m_key + "]";
	}
	return text;
}

/// Index of the element whose "name" is name, listing the names there when there is none.
size_t namedElement(const nlohmann::json& array, const std::string& name, const std::string& keyPath, const std::string& where)
{
	std::string names;
	for (size_t i = 0; i < array.size(); ++i)
	{
		const nlohmann::json& e = array[i];
		if (!e.is_object() || !e.contains("name") || !e["name"].is_string()) continue;
		if (e["name"].get<std::string>() == name) return i;
		names += (names.empty() ? "" : ", ") + e["name"].get<std::string>();
	}
	keyPathError(keyPath, "no element named '" + name + "' in " + where + " (names: " + (names.empty() ? "none" : names) + ")");
}
}  // namespace

std::vector<SweepKeyStep> parseSweepKeyPath(const std::string& keyPath)
{
	if (keyPath.empty()) keyPathError("\"\"", "empty key path");
	std::vector<SweepKeyStep> steps;
	size_t i = 0;
	while (i < keyPath.size())
	{
		if (keyPath[i] == '[')
		{
			if (steps.empty()) keyPathError(keyPath, "starts with '[': expected a key first");
			steps.push_back(bracketStep(keyPath, bracketContent(keyPath, i)));
			continue;
		}
		if (keyPath[i] == '.')
		{
			if (steps.empty() || i + 1 >= keyPath.size()) keyPathError(keyPath, "misplaced '.'");
			++i;
		}
		const size_t start = i;
		while (i < keyPath.size() && isIdentifierChar(keyPath[i])) ++i;
		if (i == start) keyPathError(keyPath, std::string("unexpected character '") + keyPath[i] + "'");
		steps.push_back({SweepKeyStep::Member, keyPath.substr(start, i - start), 0});
		if (i < keyPath.size() && keyPath[i] != '.' && keyPath[i] != '[') keyPathError(keyPath, std::string("unexpected character '") + keyPath[i] + "'");
	}
	return steps;
}

nlohmann::json::json_pointer resolveSweepKeyPath(const nlohmann::json& scene, const std::string& keyPath)
{
	const std::vector<SweepKeyStep> steps = parseSweepKeyPath(keyPath);
	nlohmann::json::json_pointer pointer;
	const nlohmann::json* node = &scene;
	for (size_t i = 0; i < steps.size(); ++i)
	{
		const SweepKeyStep& step = steps[i];
		const std::string where = i == 0 ? std::string("the scene") : prefixText(steps, i);
		const bool last = i + 1 == steps.size();
		if (step.m_kind == SweepKeyStep::Member)
		{
			if (!node->is_object()) keyPathError(keyPath, where + " is not an object");
			pointer /= step.m_key;
			if (!node->contains(step.m_key))
			{
				// A key left at its default may be set; the loader checks that it is a real key.
				if (last) return pointer;
				keyPathError(keyPath, "no key '" + step.m_key + "' in " + where);
			}
			node = &(*node)[step.m_key];
			continue;
		}
		if (!node->is_array()) keyPathError(keyPath, where + " is not an array");
		const size_t index = step.m_kind == SweepKeyStep::Index ? step.m_index : namedElement(*node, step.m_key, keyPath, where);
		if (index >= node->size())
			keyPathError(keyPath, "index " + std::to_string(index) + " out of range: " + where + " has " + std::to_string(node->size()) + " elements");
		pointer /= index;
		node = &(*node)[index];
	}
	if (!node->is_number()) keyPathError(keyPath, "expected a number there, the scene has " + node->dump());
	return pointer;
}

void setSweepKeyPath(nlohmann::json& scene, const std::string& keyPath, double value)
{
	nlohmann::json& node = scene[resolveSweepKeyPath(scene, keyPath)];
	// An integer key (a seed, a count), or one left at its default, gets an integer when the swept
	// value is whole: the loader refuses 3.0 where it reads an integer ("planner.seed: expected an
	// integer"), and reads an integer wherever it reads a number.
	if ((node.is_number_integer() || node.is_null()) && std::floor(value) == value && std::abs(value) < 9.0e15)
		node = static_cast<std::int64_t>(value);
	else
		node = value;
}

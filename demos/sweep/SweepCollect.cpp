#include "SweepCollect.h"

#include "SweepPlot.h"

#include <BulletFEM/btFemError.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using json = nlohmann::json;
using ordered_json = nlohmann::ordered_json;

std::pair<double, double> wilsonInterval(int successes, int n, double z)
{
	if (n <= 0) return {0.0, 1.0};
	const double p = double(successes) / n, z2 = z * z;
	const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
	const double half = z / (1 + z2 / n) * std::sqrt(p * (1 - p) / n + z2 / (4.0 * n * n));
	return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

namespace
{
std::string lastLine(const std::string& file)
{
	std::ifstream in(file);
	std::string line, last;
	while (std::getline(in, line))
		if (!line.empty()) last = line;
	return last;
}

std::string signalReason(int signal)
{
	const char* name = sigabbrev_np(signal);
	return "signal " + std::to_string(signal) + (name ? std::string(" (SIG") + name + ")" : std::string());
}

/// Exitval and Signal of the variant's line in DIR/joblog.txt, when parallel ran it.
bool joblogEntry(const SweepLayout& layout, const std::string& name, int& exitValue, int& signal)
{
	std::ifstream in(layout.joblogFile());
	const std::string key = "/variants/" + name + ".json";
	for (std::string line; std::getline(in, line);)
	{
		if (line.find(key) == std::string::npos) continue;
		std::vector<std::string> f;
		std::stringstream fields(line);
		for (std::string s; std::getline(fields, s, '\t');) f.push_back(s);
		if (f.size() < 9) continue;
		exitValue = std::atoi(f[6].c_str());
		signal = std::atoi(f[7].c_str());
		return true;
	}
	return false;
}

void readMetrics(const SweepLayout& layout, SweepOutcome& o)
{
	std::ifstream in(layout.metricsFile(o.m_name));
	if (!in) return;
	json m;
	try
	{
		m = json::parse(in);
	}
	catch (const json::exception&)
	{
		return; // a run killed while writing it: no verdict
	}
	o.m_hasMetrics = true;
	o.m_passed = m.value("passed", false);
	const json outcome = m.value("outcome", json::object());
	o.m_goalReached = outcome.value("goal_reached", false);
	if (outcome.contains("time_to_goal_s") && outcome["time_to_goal_s"].is_number()) o.m_timeToGoal = outcome["time_to_goal_s"];
	if (m.contains("contact")) o.m_maxPenetration = m["contact"].value("max_penetration_m", -1.0);
	if (m.contains("simulation")) o.m_framesPerS = m["simulation"].value("frames_per_s", -1.0);
	if (o.m_passed) o.m_reason = "passed";
	else if (m.contains("failures") && m["failures"].is_array() && !m["failures"].empty()) o.m_reason = "failed checks: " + m["failures"][0].get<std::string>();
	else o.m_reason = "failed checks";
}

/// Why a variant without a verdict has none, from its exit status (124: timeout's).
std::string exitReason(int exitCode, double timeoutS, const std::string& log)
{
	char text[64];
	if (exitCode == 124)
	{
		std::snprintf(text, sizeof text, "timeout after %g s", timeoutS);
		return text;
	}
	if (exitCode > 128) return signalReason(exitCode - 128);
	const std::string last = lastLine(log);
	return "exit " + std::to_string(exitCode) + (last.empty() ? std::string() : ": " + last);
}
}  // namespace

SweepOutcome readSweepOutcome(const SweepLayout& layout, const std::string& name, double timeoutS)
{
	SweepOutcome o;
	o.m_name = name;
	std::ifstream code(layout.exitCodeFile(name));
	if (!(code >> o.m_exitCode)) o.m_exitCode = -1;
	readMetrics(layout, o);
	if (o.m_hasMetrics) return o;
	if (o.m_exitCode >= 0)
	{
		o.m_reason = exitReason(o.m_exitCode, timeoutS, layout.logFile(name));
		return o;
	}
	int exitValue = 0, signal = 0;
	if (joblogEntry(layout, name, exitValue, signal))
		o.m_reason = signal ? signalReason(signal) + " (killed by parallel, e.g. its --timeout)" : "exit " + std::to_string(exitValue) + " without exit_code";
	else o.m_reason = "not run (no exit_code, no metrics.json)";
	return o;
}

namespace
{
/// Values of a parameter grouped for success rates: one group a distinct value when there are
/// at most kMaxDistinct, else kQuantileBins bins of equal counts (random draws).
const size_t kMaxDistinct = 10, kQuantileBins = 5;

std::vector<SweepGroup> parameterGroups(const std::vector<SweepOutcome>& outcomes, size_t parameter)
{
	std::vector<double> values;
	for (const SweepOutcome& o : outcomes) values.push_back(o.m_values[parameter]);
	std::sort(values.begin(), values.end());
	std::vector<double> distinct = values;
	distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
	std::vector<SweepGroup> groups;
	if (distinct.size() <= kMaxDistinct)
		for (double v : distinct) groups.push_back({v, v, false});
	else
		for (size_t b = 0; b < kQuantileBins; ++b)
		{
			const size_t first = b * values.size() / kQuantileBins, last = (b + 1) * values.size() / kQuantileBins - 1;
			groups.push_back({values[first], values[last], true});
		}
	return groups;
}

ordered_json rateJson(int successes, int n)
{
	const auto [lo, hi] = wilsonInterval(successes, n);
	return {{"n", n}, {"successes", successes}, {"rate", n ? double(successes) / n : 0.0}, {"wilson95", {lo, hi}}};
}

/// Rounds the way the CSV prints, so a summary does not depend on the last bits of a sum.
double tidy(double v) { return std::stod(sweepNumber(v)); }
}  // namespace

std::string sweepNumber(double v)
{
	char text[40];
	std::snprintf(text, sizeof text, "%.10g", v);
	return text;
}

size_t SweepGroup::find(const std::vector<SweepGroup>& groups, double v)
{
	for (size_t i = 0; i < groups.size(); ++i)
		if (v >= groups[i].m_lo && v <= groups[i].m_hi) return i;
	return groups.size();
}

std::vector<std::vector<SweepGroup>> sweepGroups(const std::vector<std::string>& parameters, const std::vector<SweepOutcome>& outcomes)
{
	std::vector<std::vector<SweepGroup>> groups;
	for (size_t p = 0; p < parameters.size(); ++p) groups.push_back(parameterGroups(outcomes, p));
	return groups;
}

ordered_json sweepSummary(const std::vector<std::string>& parameters, const std::vector<SweepOutcome>& outcomes)
{
	ordered_json summary;
	int successes = 0, verdicts = 0;
	for (const SweepOutcome& o : outcomes)
	{
		successes += o.success();
		verdicts += o.m_hasMetrics;
	}
	summary["success"] = "passed: femplan run's own verdict (goal reached and every check of the scene held, exit 0); a variant that crashed, timed out or was not run counts as a failure";
	summary["variants"] = outcomes.size();
	summary["with_verdict"] = verdicts;
	summary["without_verdict"] = int(outcomes.size()) - verdicts;
	summary["overall"] = rateJson(successes, int(outcomes.size()));
	ordered_json perParameter = ordered_json::object();
	const std::vector<std::vector<SweepGroup>> groups = sweepGroups(parameters, outcomes);
	for (size_t p = 0; p < parameters.size(); ++p)
	{
		ordered_json list = ordered_json::array();
		for (const SweepGroup& g : groups[p])
		{
			int s = 0, n = 0;
			for (const SweepOutcome& o : outcomes)
				if (SweepGroup::find(groups[p], o.m_values[p]) == size_t(&g - groups[p].data()))
				{
					++n;
					s += o.success();
				}
			ordered_json entry = g.m_bin ? ordered_json{{"range", {tidy(g.m_lo), tidy(g.m_hi)}}} : ordered_json{{"value", tidy(g.m_lo)}};
			entry.update(rateJson(s, n));
			list.push_back(entry);
		}
		perParameter[parameters[p]] = {{"grouping", groups[p].empty() || !groups[p][0].m_bin ? "per value" : "quantile bins (5 of equal counts)"}, {"groups", list}};
	}
	summary["per_parameter"] = perParameter;
	return summary;
}

namespace
{
std::string csvField(const std::string& s)
{
	if (s.find_first_of(",\"\n") == std::string::npos) return s;
	std::string out = "\"";
	for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
	return out + "\"";
}

std::string optionalNumber(double v) { return v < 0 ? std::string() : sweepNumber(v); }

void writeSummaryCsv(const std::string& path, const std::vector<std::string>& parameters, const std::vector<SweepOutcome>& outcomes)
{
	std::ofstream out(path);
	out << "name";
	for (const std::string& p : parameters) out << "," << csvField(p);
	out << ",goal_reached,time_to_goal_s,max_penetration_m,frames_per_s,passed,exit_code,reason\n";
	for (const SweepOutcome& o : outcomes)
	{
		out << o.m_name;
		for (double v : o.m_values) out << "," << sweepNumber(v);
		out << "," << (o.m_hasMetrics ? (o.m_goalReached ? "true" : "false") : "") << "," << optionalNumber(o.m_timeToGoal) << ","
			<< optionalNumber(o.m_maxPenetration) << "," << optionalNumber(o.m_framesPerS) << "," << (o.m_hasMetrics ? (o.m_passed ? "true" : "false") : "false")
			<< "," << (o.m_exitCode >= 0 ? std::to_string(o.m_exitCode) : std::string()) << "," << csvField(o.m_reason) << "\n";
	}
	if (!out.flush()) throw btFemError("cannot write " + path);
}
}  // namespace

ordered_json collectSweep(const std::string& dir)
{
	SweepLayout layout{fs::absolute(dir).lexically_normal().string()};
	if (!layout.m_dir.empty() && layout.m_dir.back() == '/') layout.m_dir.pop_back();
	std::ifstream in(layout.manifestFile());
	if (!in) throw btFemError(dir + ": no manifest.json (not a sweep folder: femplan sweep SWEEP.json --out " + dir + " writes one)");
	const ordered_json manifest = ordered_json::parse(in);
	std::vector<std::string> parameters;
	for (const auto& p : manifest["parameters"]) parameters.push_back(p["name"]);
	const double timeoutS = manifest.value("timeout_s", 600.0);
	std::vector<SweepOutcome> outcomes;
	for (const auto& v : manifest["variants"])
	{
		outcomes.push_back(readSweepOutcome(layout, v["name"], timeoutS));
		outcomes.back().m_values = v["values"].get<std::vector<double>>();
	}
	writeSummaryCsv(layout.m_dir + "/summary.csv", parameters, outcomes);
	const ordered_json summary = sweepSummary(parameters, outcomes);
	ordered_json file;
	file["sweep_file"] = manifest.value("sweep_file", "");
	file["scene"] = manifest.value("scene", "");
	file["mode"] = manifest.value("mode", "grid");
	file["parameters"] = parameters;
	file.update(summary);
	std::ofstream out(layout.m_dir + "/summary.json");
	out << file.dump(2) << "\n";
	if (!out.flush()) throw btFemError("cannot write " + layout.m_dir + "/summary.json");
	writeSweepPlot(layout.m_dir + "/summary.png", parameters, outcomes);
	return file;
}

#ifndef BULLETFEM_DEMOS_SWEEP_COLLECT_H
#define BULLETFEM_DEMOS_SWEEP_COLLECT_H

// The results of a sweep folder, whichever engine ran it: each variant's outcome from
// runs/NAME/metrics.json and runs/NAME/exit_code (written by its job line), the joblog as a
// fallback; DIR/summary.csv, DIR/summary.json (success rates, 95 % Wilson intervals), DIR/summary.png.
#include "SweepJobs.h"

#include <nlohmann/json.hpp>

#include <string>
#include <utility>
#include <vector>

/// What happened to one variant.
struct SweepOutcome
{
	std::string m_name;
	std::vector<double> m_values; ///< its parameters
	bool m_hasMetrics = false;    ///< the run gave a verdict (metrics.json)
	int m_exitCode = -1;          ///< of its job line; -1 unknown (not run, or killed by the engine)
	bool m_passed = false, m_goalReached = false;
	double m_timeToGoal = -1, m_maxPenetration = -1, m_framesPerS = -1; ///< < 0: absent
	std::string m_reason;         ///< "passed", "failed checks: ...", "timeout after 600 s", "signal 11 (SIGSEGV)", ...
	/// Success of the variant: the scene's own verdict (passed: goal reached and every check held).
	bool success() const { return m_passed && m_goalReached; }
};

/// The outcome of a variant from its run folder (and the joblog's exit value and signal, when
/// the job line itself was killed before it could write exit_code).
SweepOutcome readSweepOutcome(const SweepLayout& layout, const std::string& name, double timeoutS);

/// 95 % Wilson score interval (z = 1.96) of successes out of n; [0, 1] when n = 0.
std::pair<double, double> wilsonInterval(int successes, int n, double z = 1.96);

/// How a parameter's values are grouped for success rates: a single value (lo = hi), or a
/// quantile bin [lo, hi] of random draws (docs/sweeps.md).
struct SweepGroup
{
	double m_lo, m_hi;
	bool m_bin;
	/// The group holding v, or groups.size().
	static size_t find(const std::vector<SweepGroup>& groups, double v);
};

/// Per parameter: one group a distinct value when it has at most 10, else 5 quantile bins.
std::vector<std::vector<SweepGroup>> sweepGroups(const std::vector<std::string>& parameters, const std::vector<SweepOutcome>& outcomes);

/// A number as summary.csv prints it (%.10g).
std::string sweepNumber(double v);

/// Reads DIR/manifest.json and every variant's outcome; writes summary.csv, summary.json and
/// summary.png; returns summary.json's content.
nlohmann::ordered_json collectSweep(const std::string& dir);

/// summary.json's rates from outcomes (parameters' names in manifest order).
nlohmann::ordered_json sweepSummary(const std::vector<std::string>& parameters, const std::vector<SweepOutcome>& outcomes);

#endif

#ifndef BULLETFEM_DEMOS_SWEEP_JOBS_H
#define BULLETFEM_DEMOS_SWEEP_JOBS_H

// A sweep on disk (docs/sweeps.md): DIR/variants/NAME.json, DIR/runs/NAME/, DIR/jobs.txt with one
// `femplan run` line a variant, DIR/manifest.json (what sweep-collect reads), DIR/sweep.sbatch.
// The jobs are run by an existing engine, GNU parallel or Slurm: nothing here schedules.
#include "SweepVariants.h"

#include <string>
#include <vector>

struct SweepLayout
{
	std::string m_dir; ///< absolute
	std::string variantFile(const std::string& name) const { return m_dir + "/variants/" + name + ".json"; }
	std::string runDir(const std::string& name) const { return m_dir + "/runs/" + name; }
	std::string metricsFile(const std::string& name) const { return runDir(name) + "/metrics.json"; }
	std::string exitCodeFile(const std::string& name) const { return runDir(name) + "/exit_code"; }
	std::string logFile(const std::string& name) const { return runDir(name) + "/log.txt"; }
	std::string jobsFile() const { return m_dir + "/jobs.txt"; }
	std::string todoFile() const { return m_dir + "/jobs.todo.txt"; }
	std::string joblogFile() const { return m_dir + "/joblog.txt"; }
	std::string manifestFile() const { return m_dir + "/manifest.json"; }
	std::string sbatchFile() const { return m_dir + "/sweep.sbatch"; }
};

/// Shell-quotes s ('...', with ' as '\'').
std::string shellQuote(const std::string& s);

/// The job line of one variant: `timeout` around `femplan run` (so that parallel and Slurm kill
/// a hung run alike), its output in runs/NAME/log.txt, its exit status in runs/NAME/exit_code.
std::string sweepJobLine(const SweepSpec& spec, const SweepLayout& layout, const std::string& femplan, const std::string& name);

/// Writes variants/, runs/NAME/ folders, jobs.txt and manifest.json. With resume, a manifest
/// already there must describe the same variants (else a btFemError: another sweep's folder).
void writeSweepJobs(const SweepSpec& spec, const std::vector<SweepVariant>& variants, const SweepLayout& layout, const std::string& femplan, bool resume);

/// 1-based lines of jobs.txt still to run: all, or with resume those without a complete
/// metrics.json (one that parses: a run killed while writing it is run again).
std::vector<int> sweepJobsToRun(const std::vector<SweepVariant>& variants, const SweepLayout& layout, bool resume);

/// DIR/sweep.sbatch: a job array over the given jobs.txt lines ("1-K", or "3,5-7" on resume).
void writeSweepSbatch(const SweepSpec& spec, const SweepLayout& layout, const std::vector<int>& lines, const std::string& femplan);

/// Runs the given jobs.txt lines with GNU parallel (--jobs slots, joblog DIR/joblog.txt),
/// printing "[k/K] NAME passed" or "[k/K] NAME failed (reason)" as each finishes (from the
/// joblog). Returns parallel's exit status; a failed variant never stops the others.
int runSweepWithParallel(const SweepSpec& spec, const std::vector<SweepVariant>& variants, const SweepLayout& layout, const std::vector<int>& lines, int jobs, bool quiet);

#endif

// femplan sweep and femplan sweep-collect (issue 16, docs/sweeps.md): many scene variants as a
// list of independent `femplan run` jobs, run by GNU parallel (--jobs N) or emitted as a Slurm
// job array (--emit slurm), then aggregated into success rates with Wilson intervals.
#include "FemplanCommands.h"
#include "FemplanSceneSearch.h"

#include "scene/SceneDescription.h"
#include "sweep/SweepCollect.h"
#include "sweep/SweepJobs.h"
#include "sweep/SweepSpec.h"
#include "sweep/SweepVariants.h"

#include <BulletFEM/btFemError.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;

namespace
{
struct SweepArguments
{
	std::string m_sweep, m_out, m_emit;
	int m_jobs = int(std::max(1u, std::thread::hardware_concurrency()));
	bool m_resume = false, m_quiet = false;
};

std::string readText(const std::string& path)
{
	std::ifstream in(path);
	if (!in) throw btFemError("cannot read " + path);
	std::stringstream text;
	text << in.rdbuf();
	return text.str();
}

/// A sweep's "scene": relative to SWEEP.json's folder, else found as femplan run finds scenes.
std::string findSweepScene(const std::string& name, const std::string& folder)
{
	const fs::path beside = fs::path(folder) / name;
	if (!fs::path(name).is_absolute() && fs::is_regular_file(beside)) return beside.string();
	return femplanFindScene(name);
}

std::string thisExecutable() { return fs::read_symlink("/proc/self/exe").string(); }

/// A variant the loader rejects (a drawn modulus <= 0, ...) still runs and fails with the
/// loader's message, recorded as its reason; say so now rather than only in the summary.
void warnAboutInvalidVariants(const SweepSpec& spec, const std::vector<SweepVariant>& variants, const SweepLayout& layout)
{
	for (const SweepVariant& v : variants)
		try
		{
			parseScene(variantScene(spec, v).dump(), layout.variantFile(v.m_name));
		}
		catch (const btFemError& e)
		{
			std::fprintf(stderr, "femplan sweep: warning: variant %s will fail: %s\n", v.m_name.c_str(), e.what());
		}
}

void printRate(const nlohmann::ordered_json& summary, const std::string& dir, double wallS)
{
	const auto& overall = summary["overall"];
	std::printf("sweep: %d of %d variants succeeded: rate %.3f, 95 %% Wilson [%.3f, %.3f]; %d without a verdict; wall %.1f s\n",
				overall["successes"].get<int>(), overall["n"].get<int>(), overall["rate"].get<double>(), overall["wilson95"][0].get<double>(),
				overall["wilson95"][1].get<double>(), summary["without_verdict"].get<int>(), wallS);
	std::printf("summary in %s/summary.csv, summary.json, summary.png\n", dir.c_str());
}

int runSweepCommand(const SweepArguments& a)
{
	const auto start = std::chrono::steady_clock::now();
	const SweepSpec spec = parseSweepSpec(readText(a.m_sweep), a.m_sweep, findSweepScene);
	const std::vector<SweepVariant> variants = makeSweepVariants(spec);
	SweepLayout layout{fs::absolute(a.m_out).lexically_normal().string()};
	if (layout.m_dir.size() > 1 && layout.m_dir.back() == '/') layout.m_dir.pop_back();
	const std::string femplan = thisExecutable();
	writeSweepJobs(spec, variants, layout, femplan, a.m_resume);
	warnAboutInvalidVariants(spec, variants, layout);
	const std::vector<int> lines = sweepJobsToRun(variants, layout, a.m_resume);
	if (!a.m_quiet)
		std::printf("sweep: %zu variants of %s in %s; %zu to run%s\n", variants.size(), spec.m_sceneFile.c_str(), layout.m_dir.c_str(), lines.size(),
					a.m_resume ? (" (" + std::to_string(variants.size() - lines.size()) + " already have a metrics.json)").c_str() : "");
	if (a.m_emit == "slurm" && lines.empty())
	{
		std::printf("every variant has a metrics.json: nothing to submit; %s sweep-collect %s writes the summary\n", femplan.c_str(), layout.m_dir.c_str());
		return 0;
	}
	if (a.m_emit == "slurm")
	{
		writeSweepSbatch(spec, layout, lines, femplan);
		std::printf("wrote %s (array of %zu tasks): sbatch %s, then %s sweep-collect %s\n", layout.sbatchFile().c_str(), lines.size(), layout.sbatchFile().c_str(),
					femplan.c_str(), layout.m_dir.c_str());
		return 0;
	}
	const int status = runSweepWithParallel(spec, variants, layout, lines, a.m_jobs, a.m_quiet);
	const nlohmann::ordered_json summary = collectSweep(layout.m_dir);
	const double wallS = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
	if (!a.m_quiet) printRate(summary, layout.m_dir, wallS);
	// parallel's status counts failed jobs (at most 101); failed variants are results, not errors.
	if (status > 101) throw btFemError("GNU parallel failed (exit status " + std::to_string(status) + ")");
	return 0;
}
}  // namespace

FemplanCommand addSweepCommand(CLI::App& app)
{
	auto arguments = std::make_shared<SweepArguments>();
	CLI::App* command = app.add_subcommand("sweep", "run scene variants (SWEEP.json, docs/sweeps.md) with GNU parallel, or emit a Slurm job array; success rates with 95 % Wilson intervals");
	command->add_option("SWEEP", arguments->m_sweep, "the sweep file (docs/sweeps.md)")->required()->check(CLI::ExistingFile);
	command->add_option("--out", arguments->m_out, "sweep folder: jobs.txt, variants/, runs/NAME/, summary.csv, summary.json, summary.png")->required();
	command->add_option("--jobs", arguments->m_jobs, "parallel slots (default: the number of cores)")->check(CLI::Range(1, 4096));
	command->add_flag("--resume", arguments->m_resume, "skip the variants that already have a metrics.json");
	command->add_option("--emit", arguments->m_emit, "slurm: write DIR/sweep.sbatch (a job array over jobs.txt) instead of running")->check(CLI::IsMember({"slurm"}));
	command->add_flag("--quiet", arguments->m_quiet, "no progress and no summary line");
	return {command, [arguments] { return runSweepCommand(*arguments); }};
}

FemplanCommand addSweepCollectCommand(CLI::App& app)
{
	auto dir = std::make_shared<std::string>();
	CLI::App* command = app.add_subcommand("sweep-collect", "aggregate a sweep folder (after a Slurm array): summary.csv, summary.json, summary.png");
	command->add_option("DIR", *dir, "the sweep folder (femplan sweep --out DIR)")->required()->check(CLI::ExistingDirectory);
	return {command, [dir] {
				const auto start = std::chrono::steady_clock::now();
				const nlohmann::ordered_json summary = collectSweep(*dir);
				printRate(summary, *dir, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
				return 0;
			}};
}

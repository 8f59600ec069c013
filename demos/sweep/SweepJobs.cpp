#include "SweepJobs.h"

#include "SweepCollect.h"

#include <BulletFEM/btFemError.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;

std::string shellQuote(const std::string& s)
{
	std::string out = "'";
	for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
	return out + "'";
}

std::string sweepJobLine(const SweepSpec& spec, const SweepLayout& layout, const std::string& femplan, const std::string& name)
{
	std::ostringstream line;
	char timeout[32];
	std::snprintf(timeout, sizeof timeout, "%g", spec.m_timeoutS);
	// timeout -k: a run that ignores SIGTERM is killed 10 s later. Exit status 124: timed out.
	line << "timeout -k 10 " << timeout << " " << shellQuote(femplan) << " run " << shellQuote(layout.variantFile(name)) << " --out " << shellQuote(layout.runDir(name));
	for (const std::string& arg : spec.m_runArgs) line << " " << shellQuote(arg);
	line << " > " << shellQuote(layout.logFile(name)) << " 2>&1; rc=$?; echo $rc > " << shellQuote(layout.exitCodeFile(name)) << "; exit $rc";
	return line.str();
}

namespace
{
void writeFile(const std::string& path, const std::string& text)
{
	std::ofstream out(path);
	out << text;
	if (!out.flush()) throw btFemError("cannot write " + path);
}

nlohmann::ordered_json manifest(const SweepSpec& spec, const std::vector<SweepVariant>& variants)
{
	nlohmann::ordered_json m;
	m["sweep_file"] = fs::absolute(spec.m_file).lexically_normal().string();
	m["scene"] = spec.m_sceneFile;
	m["mode"] = spec.m_random ? "random" : "grid";
	if (spec.m_random) m["seed"] = spec.m_seed;
	m["timeout_s"] = spec.m_timeoutS;
	m["run_args"] = spec.m_runArgs;
	nlohmann::ordered_json parameters = nlohmann::ordered_json::array();
	for (const SweepParameter& p : spec.m_parameters)
	{
		nlohmann::ordered_json sets = nlohmann::ordered_json::object();
		for (const SweepTarget& t : p.m_targets) sets[t.m_keyPath] = {{"scale", t.m_scale}, {"offset", t.m_offset}};
		parameters.push_back({{"name", p.m_name}, {"sets", sets}});
	}
	m["parameters"] = parameters;
	nlohmann::ordered_json list = nlohmann::ordered_json::array();
	for (const SweepVariant& v : variants) list.push_back({{"name", v.m_name}, {"values", v.m_values}});
	m["variants"] = list;
	return m;
}

/// With --resume, DIR must hold this sweep: same parameters and variants.
void checkSameSweep(const SweepLayout& layout, const nlohmann::ordered_json& now)
{
	std::ifstream in(layout.manifestFile());
	if (!in) return;
	nlohmann::ordered_json before;
	try
	{
		before = nlohmann::ordered_json::parse(in);
	}
	catch (const nlohmann::json::exception&)
	{
		return; // unreadable: written anew
	}
	if (before.value("parameters", nlohmann::ordered_json()) != now["parameters"] || before.value("variants", nlohmann::ordered_json()) != now["variants"])
		throw btFemError("--resume: " + layout.m_dir + " holds another sweep (its manifest.json lists other parameters or variants); use another --out or drop --resume");
}
}  // namespace

void writeSweepJobs(const SweepSpec& spec, const std::vector<SweepVariant>& variants, const SweepLayout& layout, const std::string& femplan, bool resume)
{
	const nlohmann::ordered_json m = manifest(spec, variants);
	if (resume) checkSameSweep(layout, m);
	fs::create_directories(layout.m_dir + "/variants");
	std::ostringstream jobs;
	for (const SweepVariant& v : variants)
	{
		fs::create_directories(layout.runDir(v.m_name));
		writeFile(layout.variantFile(v.m_name), variantScene(spec, v).dump(2) + "\n");
		jobs << sweepJobLine(spec, layout, femplan, v.m_name) << "\n";
	}
	writeFile(layout.jobsFile(), jobs.str());
	writeFile(layout.manifestFile(), m.dump(2) + "\n");
}

namespace
{
/// A run's metrics.json that is complete: a run killed while writing it leaves a file that
/// exists but does not parse, and is run again.
bool hasCompleteMetrics(const std::string& file)
{
	std::ifstream in(file);
	if (!in) return false;
	try
	{
		return nlohmann::json::parse(in).contains("passed");
	}
	catch (const nlohmann::json::exception&)
	{
		return false;
	}
}
}  // namespace

std::vector<int> sweepJobsToRun(const std::vector<SweepVariant>& variants, const SweepLayout& layout, bool resume)
{
	std::vector<int> lines;
	for (size_t i = 0; i < variants.size(); ++i)
	{
		if (resume && hasCompleteMetrics(layout.metricsFile(variants[i].m_name))) continue;
		// A stale exit_code of an interrupted earlier try must not stand for this run.
		fs::remove(layout.exitCodeFile(variants[i].m_name));
		lines.push_back(int(i) + 1);
	}
	return lines;
}

namespace
{
/// "1-3,5,7-9" for Slurm's --array.
std::string arrayRanges(const std::vector<int>& lines)
{
	std::string out;
	for (size_t i = 0; i < lines.size();)
	{
		size_t j = i;
		while (j + 1 < lines.size() && lines[j + 1] == lines[j] + 1) ++j;
		out += (out.empty() ? "" : ",") + std::to_string(lines[i]) + (j > i ? "-" + std::to_string(lines[j]) : "");
		i = j + 1;
	}
	return out;
}
}  // namespace

void writeSweepSbatch(const SweepSpec& spec, const SweepLayout& layout, const std::vector<int>& lines, const std::string& femplan)
{
	fs::create_directories(layout.m_dir + "/slurm");
	const int minutes = int(std::ceil(spec.m_timeoutS / 60.0)) + 1; // the job line's own timeout fires first
	std::ostringstream s;
	s << "#!/bin/bash\n"
	  << "# Written by femplan sweep --emit slurm: array task i runs line i of jobs.txt (one femplan run).\n"
	  << "# Submit: sbatch " << layout.sbatchFile() << "\n"
	  << "# Then:   " << femplan << " sweep-collect " << layout.m_dir << "\n"
	  << "#SBATCH --job-name=femplan-sweep\n"
	  << "#SBATCH --array=" << arrayRanges(lines) << "\n"
	  << "#SBATCH --ntasks=1\n"
	  << "#SBATCH --cpus-per-task=1\n"
	  << "#SBATCH --time=" << minutes << "\n"
	  << "#SBATCH --output=" << layout.m_dir << "/slurm/%A_%a.out\n"
	  << "line=$(sed -n \"${SLURM_ARRAY_TASK_ID}p\" " << shellQuote(layout.jobsFile()) << ")\n"
	  << "exec bash -c \"$line\"\n";
	writeFile(layout.sbatchFile(), s.str());
	fs::permissions(layout.sbatchFile(), fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
}

namespace
{
std::vector<std::string> splitTabs(const std::string& line)
{
	std::vector<std::string> fields;
	std::stringstream in(line);
	std::string field;
	while (std::getline(in, field, '\t')) fields.push_back(field);
	return fields;
}

/// Prints one line a job newly finished in the joblog (parallel appends a line as each ends).
class JoblogProgress
{
public:
	JoblogProgress(const SweepSpec& spec, const std::vector<SweepVariant>& variants, const SweepLayout& layout, const std::vector<int>& lines, bool quiet)
		: m_spec(spec), m_variants(variants), m_layout(layout), m_lines(lines), m_quiet(quiet)
	{
	}

	void poll()
	{
		std::ifstream in(m_layout.joblogFile());
		if (!in) return;
		std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
		size_t start = 0;
		for (size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1) finished(text.substr(start, end - start));
	}

private:
	void finished(const std::string& line)
	{
		const std::vector<std::string> f = splitTabs(line);
		if (f.size() < 9 || f[0] == "Seq") return;
		const int seq = std::atoi(f[0].c_str());
		if (seq < 1 || seq > int(m_lines.size()) || !m_seen.insert(seq).second) return;
		const std::string& name = m_variants[m_lines[seq - 1] - 1].m_name;
		const SweepOutcome o = readSweepOutcome(m_layout, name, m_spec.m_timeoutS);
		if (m_quiet) return;
		std::printf("[%zu/%zu] %s %s\n", m_seen.size(), m_lines.size(), name.c_str(), o.success() ? "passed" : ("failed (" + o.m_reason + ")").c_str());
	}

	const SweepSpec& m_spec;
	const std::vector<SweepVariant>& m_variants;
	const SweepLayout& m_layout;
	const std::vector<int>& m_lines;
	bool m_quiet;
	std::set<int> m_seen;
};
}  // namespace

int runSweepWithParallel(const SweepSpec& spec, const std::vector<SweepVariant>& variants, const SweepLayout& layout, const std::vector<int>& lines, int jobs, bool quiet)
{
	std::ifstream all(layout.jobsFile());
	std::vector<std::string> jobLines;
	for (std::string line; std::getline(all, line);) jobLines.push_back(line);
	std::ostringstream todo;
	for (int line : lines) todo << jobLines.at(line - 1) << "\n";
	writeFile(layout.todoFile(), todo.str());
	fs::remove(layout.joblogFile());
	if (lines.empty()) return 0;

	const std::string slots = std::to_string(jobs);
	const std::string backstop = std::to_string(int(std::ceil(spec.m_timeoutS)) + 60); // the line's own timeout fires first
	std::fflush(stdout);
	const pid_t pid = ::fork();
	if (pid < 0) throw btFemError(std::string("fork: ") + std::strerror(errno));
	if (pid == 0)
	{
		const int in = ::open(layout.todoFile().c_str(), O_RDONLY);
		if (in < 0 || ::dup2(in, 0) < 0) ::_exit(126);
		// The job lines are POSIX sh; parallel would otherwise use the user's login shell (csh, fish, ...).
		::setenv("PARALLEL_SHELL", "/bin/sh", 1);
		::execlp("parallel", "parallel", "--will-cite", "--jobs", slots.c_str(), "--joblog", layout.joblogFile().c_str(), "--timeout", backstop.c_str(), (char*)nullptr);
		std::fprintf(stderr, "femplan sweep: cannot run GNU parallel (%s): install it (Debian: apt-get install parallel), or use --emit slurm\n", std::strerror(errno));
		::_exit(127);
	}
	JoblogProgress progress(spec, variants, layout, lines, quiet);
	int status = 0;
	while (::waitpid(pid, &status, WNOHANG) == 0)
	{
		progress.poll();
		std::this_thread::sleep_for(std::chrono::milliseconds(50)); // the lag of a progress line, and of the end of the sweep
	}
	progress.poll();
	if (WIFEXITED(status) && WEXITSTATUS(status) == 127) throw btFemError("GNU parallel is not installed (Debian: apt-get install parallel); or use --emit slurm");
	return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

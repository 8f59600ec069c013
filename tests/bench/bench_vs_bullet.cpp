// BulletFEM vs Bullet 3.24's btDeformableMultiBodyDynamicsWorld (issue 7), and the cost curve
// up to 100k tets. Every (case, world, threads) runs in its own child process, so peak memory
// is measured per run and one world's allocations never distort the other's timing.
//
//   bench_vs_bullet [--out DIR] [--quick] [--steps N] [--bullet-large-steps N] [--max-tets N]
//                   [--bullet-max-tets N] [--threads 1,2] [--cases a,b,...] [--bullet-tol T]
//
// writes DIR/bench_vs_bullet.json (every step of every run), DIR/bench_vs_bullet.md (the
// table for docs/results.md) and DIR/scaling.png (log-log step time vs tets).
#include "BenchPlot.h"
#include "BenchRun.h"
#include "BenchTriad.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

using nlohmann::json;

namespace
{
struct Options
{
	std::string m_out = "bench-out";
	int m_steps = 180;             ///< cantilever: 3 s at h = 1/60, long enough to settle (mass damping 2 /s)
	int m_groundSteps = 120;       ///< free body: 2 s
	int m_bulletLargeSteps = 10;   ///< steps of Bullet's world above 50k tets (each takes seconds)
	long m_maxTets = 200000;
	long m_bulletMaxTets = 200000;
	std::vector<int> m_threads{1, 2};
	std::vector<std::string> m_cases;
	double m_bulletTolerance = 0;
	bool m_quick = false;
};

std::vector<std::string> split(const std::string& s, char sep)
{
	std::vector<std::string> out;
	std::stringstream ss(s);
	std::string item;
	while (std::getline(ss, item, sep))
		if (!item.empty()) out.push_back(item);
	return out;
}

std::string readLine(const char* path, const char* key = nullptr)
{
	std::ifstream in(path);
	std::string line;
	while (std::getline(in, line))
		if (!key || line.rfind(key, 0) == 0) return key ? line.substr(line.find(':') + 2) : line;
	return "";
}

std::string sharedMeshDir()
{
	for (const char* c : {BULLETFEM_SOURCE_DIR "/../shared/meshes/bullet3", BULLETFEM_SOURCE_DIR "/data/meshes/bullet3"})
	{
		struct stat st;
		if (stat(c, &st) == 0) return c;
	}
	return "";
}

std::vector<std::string> defaultCases(const Options& o)
{
	if (o.m_quick) return {"cantilever:17x2x2", "cantilever:18x4x4", "ground:4x4x4"};
	std::vector<std::string> cases = {"cantilever:17x2x2", "cantilever:18x4x4", "cantilever:46x6x6", "cantilever:116x12x12",
									  "ground:4x4x4",      "ground:7x6x7",      "ground:12x12x12",   "ground:26x25x26"};
	const std::string dir = sharedMeshDir();
	if (!dir.empty())
		for (const char* file : {"cube.node", "bunny.node", "ball.vtk"}) cases.push_back("mesh:" + dir + "/" + file);
	return cases;
}

long estimatedTets(const std::string& name)
{
	int a = 0, b = 0, c = 0;
	const size_t colon = name.find(':');
	if (colon != std::string::npos && std::sscanf(name.c_str() + colon + 1, "%dx%dx%d", &a, &b, &c) == 3) return 6L * a * b * c;
	return 5000;  // the shared file meshes are a few thousand tets
}

/// Runs one (case, world, threads) in a child process and returns its JSON.
json runChild(const std::string& self, const std::string& name, const std::string& world, int threads, int steps, double bulletTol)
{
	std::ostringstream cmd;
	cmd << "'" << self << "' --child '" << name << "' " << world << " " << threads << " " << steps << " " << bulletTol;
	std::fprintf(stderr, "  %-40s %-9s threads %d, %d steps ...", name.c_str(), world.c_str(), threads, steps);
	FILE* pipe = popen(cmd.str().c_str(), "r");
	if (!pipe) throw std::runtime_error("popen failed");
	std::string output;
	char buf[1 << 16];
	size_t n;
	while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) output.append(buf, n);
	const int status = pclose(pipe);
	const size_t at = output.rfind("RESULT ");
	if (status != 0 || at == std::string::npos)
	{
		std::fprintf(stderr, " failed (status %d)\n", status);
		return json{{"case", name}, {"world", world}, {"threads", threads}, {"note", "child failed, status " + std::to_string(status)}};
	}
	std::fprintf(stderr, " done\n");
	return json::parse(output.substr(at + 7));
}

double median(std::vector<double> v)
{
	if (v.empty()) return 0;
	std::sort(v.begin(), v.end());
	const size_t m = v.size() / 2;
	return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

/// Values of a per-step array, skipping the first `skip` steps (first-touch allocation, caches).
std::vector<double> values(const json& run, const char* key, size_t skip)
{
	std::vector<double> v;
	if (!run.contains(key)) return v;
	const json& a = run[key];
	if (a.size() <= skip) skip = 0;
	for (size_t i = skip; i < a.size(); ++i)
		if (a[i].is_number()) v.push_back(a[i].get<double>());
	return v;
}

double medianOf(const json& run, const char* key, size_t skip = 5) { return median(values(run, key, skip)); }

double meanOf(const json& run, const char* key, size_t skip = 5)
{
	const std::vector<double> v = values(run, key, skip);
	double sum = 0;
	for (double x : v) sum += x;
	return v.empty() ? 0 : sum / double(v.size());
}

/// Median over steps of (solve - setup) / iterations: the time of one CG iteration.
double cgIterationSeconds(const json& run)
{
	const std::vector<double> solve = values(run, "solve_seconds", 5), setup = values(run, "cg_setup_seconds", 5), its = values(run, "cg_iterations", 5);
	std::vector<double> v;
	for (size_t i = 0; i < std::min({solve.size(), setup.size(), its.size()}); ++i)
		if (its[i] > 0) v.push_back((solve[i] - setup[i]) / its[i]);
	return median(v);
}

/// Bytes one CG iteration streams (docs/benchmarks.md): each 3x3 double block and its column
/// index once, the row starts, and per node 632 bytes of vector traffic (matrix product, two
/// axpys, block-Jacobi and coarse restriction / prolongation, three dot products, direction update).
double cgBytesPerIteration(const json& run)
{
	const double blocks = run.value("matrix_blocks", 0.0), nodes = run.value("nodes", 0.0);
	return blocks * (72 + 4) + nodes * (4 + 632);
}

std::string fmt(const char* f, double v)
{
	char buf[64];
	std::snprintf(buf, sizeof buf, f, v);
	return buf;
}

std::string shortName(const std::string& name)
{
	const size_t slash = name.rfind('/');
	return slash == std::string::npos ? name : "mesh:" + name.substr(slash + 1);
}

int childMain(int argc, char** argv)
{
	const std::string name = argv[2], world = argv[3];
	BenchRunOptions o;
	o.m_threads = std::atoi(argv[4]);
	o.m_steps = std::atoi(argv[5]);
	o.m_bulletCgTolerance = argc > 6 ? std::atof(argv[6]) : 0;
	const BenchScene scene = makeBenchScene(name);
	BenchRunResult run;
	if (world == "bulletfem")
		run = runBulletFem(scene, o);
	else if (world == "bullet")
		run = runBullet(scene, o);
	else if (world == "static")
		run = runStaticReference(scene, o);
	else
		throw std::runtime_error("unknown world " + world);
	std::cout << "RESULT " << toJson(scene, run) << std::endl;
	return 0;
}

/// One row of the summary (medians over the steps) from the runs of a case.
json summarise(const std::string& name, std::map<std::string, json>& c, const std::string& t1, const std::string& tN)
{
	const json& a = c[t1];
	const json& b = c[tN];
	const bool haveBullet = c.count("bullet") && c["bullet"].contains("step_seconds");
	const json bullet = haveBullet ? c["bullet"] : json::object();
	json s;
	s["case"] = shortName(name);
	s["tets"] = a.value("tets", 0);
	s["bulletfem_ms"] = 1e3 * medianOf(a, "step_seconds");
	s["bulletfem_ms_mean"] = 1e3 * meanOf(a, "step_seconds");
	s["bulletfem_ms_threads"] = 1e3 * medianOf(b, "step_seconds");
	s["bulletfem_cpu_ms"] = 1e3 * medianOf(a, "step_cpu_seconds");          // process CPU time of a step
	s["bulletfem_cpu_ms_threads"] = 1e3 * medianOf(b, "step_cpu_seconds");  // (all threads together)
	s["bulletfem_cg_setup_ms_mean"] = 1e3 * meanOf(a, "cg_setup_seconds");  // the coarse level is rebuilt every few steps
	s["bulletfem_cg_iterations"] = medianOf(a, "cg_iterations");
	const std::vector<double> iterations = values(a, "cg_iterations", 0);
	s["bulletfem_cg_iterations_max"] = iterations.empty() ? 0.0 : *std::max_element(iterations.begin(), iterations.end());
	s["bulletfem_cg_residual"] = medianOf(a, "cg_residual");
	s["bulletfem_coarse_dofs"] = a.value("coarse_dofs", 0);
	s["bulletfem_bytes_per_tet"] = a.value("memory_bytes", 0.0) / std::max(1, a.value("tets", 1));
	s["bulletfem_cg_iteration_ms"] = 1e3 * cgIterationSeconds(a);
	s["bulletfem_cg_iteration_ms_threads"] = 1e3 * cgIterationSeconds(b);
	s["cg_bytes_per_iteration"] = cgBytesPerIteration(a);
	for (const char* k : {"rotation_seconds", "assembly_seconds", "cg_setup_seconds", "solve_seconds", "contact_seconds", "constraint_seconds"})
		s[std::string("bulletfem_") + k] = medianOf(a, k);
	if (haveBullet)
	{
		s["bullet_ms"] = 1e3 * medianOf(bullet, "step_seconds");
		s["bullet_ms_mean"] = 1e3 * meanOf(bullet, "step_seconds");
		s["bullet_cg_iterations"] = medianOf(bullet, "cg_iterations");
		s["bullet_cg_residual"] = medianOf(bullet, "cg_residual");
		s["bullet_bytes_per_tet"] = bullet.value("memory_bytes", 0.0) / std::max(1, bullet.value("tets", 1));
		s["bullet_steps"] = bullet["step_seconds"].size();
		s["ratio"] = s["bullet_ms"].get<double>() / s["bulletfem_ms"].get<double>();
	}
	const auto finite = [](const json& j, const char* k) { return j.contains(k) && j[k].is_number(); };
	if (name.rfind("cantilever:", 0) == 0 && c.count("static"))
	{
		const double ref = c["static"].value("tip_deflection", 0.0);
		s["static_tip_deflection"] = ref;
		s["static_note"] = c["static"].value("note", "");
		if (finite(a, "tip_deflection"))
		{
			s["bulletfem_tip_deflection"] = a["tip_deflection"];
			s["bulletfem_tip_error"] = std::abs(a["tip_deflection"].get<double>() - ref) / std::abs(ref);
		}
		if (haveBullet && finite(bullet, "tip_deflection"))
		{
			s["bullet_tip_deflection"] = bullet["tip_deflection"];
			s["bullet_tip_error"] = std::abs(bullet["tip_deflection"].get<double>() - ref) / std::abs(ref);
		}
	}
	else
	{
		if (finite(a, "lowest_node_above_ground")) s["bulletfem_lowest_node_above_ground"] = a["lowest_node_above_ground"];
		if (haveBullet && finite(bullet, "lowest_node_above_ground")) s["bullet_lowest_node_above_ground"] = bullet["lowest_node_above_ground"];
	}
	return s;
}

std::string markdownRow(const json& s)
{
	auto num = [](const json& j, const char* k, const char* f) { return j.contains(k) && j[k].is_number() ? fmt(f, j[k].get<double>()) : std::string("n/a"); };
	auto pct = [&](const json& j, const char* k) { return j.contains(k) ? fmt("%.2f %%", 100 * j[k].get<double>()) : std::string("n/a"); };
	std::ostringstream md;
	const bool cantilever = s["case"].get<std::string>().rfind("cantilever:", 0) == 0;
	md << "| " << s["case"].get<std::string>() << " | " << s["tets"] << " | " << num(s, "bulletfem_ms", "%.2f") << " | " << num(s, "bulletfem_ms_threads", "%.2f")
	   << " | " << num(s, "bullet_ms", "%.1f") << " | " << num(s, "ratio", "%.1fx") << " | " << num(s, "bulletfem_cg_iterations", "%.0f") << " / "
	   << num(s, "bullet_cg_iterations", "%.0f") << " | " << num(s, "bulletfem_cg_residual", "%.1e") << " / " << num(s, "bullet_cg_residual", "%.1e") << " | ";
	if (cantilever)
		md << pct(s, "bulletfem_tip_error") << " / " << pct(s, "bullet_tip_error");
	else
		md << "gap " << num(s, "bulletfem_lowest_node_above_ground", "%.4f") << " / " << num(s, "bullet_lowest_node_above_ground", "%.4f") << " m";
	md << " | " << num(s, "bulletfem_bytes_per_tet", "%.0f") << " / " << num(s, "bullet_bytes_per_tet", "%.0f") << " | "
	   << fmt("%.2f", 1e3 * s["bulletfem_rotation_seconds"].get<double>()) << " / " << fmt("%.2f", 1e3 * s["bulletfem_assembly_seconds"].get<double>())
	   << " / " << fmt("%.2f", 1e3 * s["bulletfem_cg_setup_seconds"].get<double>()) << " / "
	   << fmt("%.2f", 1e3 * (s["bulletfem_solve_seconds"].get<double>() - s["bulletfem_cg_setup_seconds"].get<double>())) << " / "
	   << fmt("%.2f", 1e3 * s["bulletfem_contact_seconds"].get<double>()) << " |\n";
	return md.str();
}
}  // namespace

int main(int argc, char** argv)
{
	if (argc >= 6 && std::string(argv[1]) == "--child") return childMain(argc, argv);
	Options o;
	for (int i = 1; i < argc; ++i)
	{
		const std::string a = argv[i];
		auto next = [&]() -> std::string {
			if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
			return argv[++i];
		};
		if (a == "--out") o.m_out = next();
		else if (a == "--steps") o.m_steps = o.m_groundSteps = std::atoi(next().c_str());
		else if (a == "--bullet-large-steps") o.m_bulletLargeSteps = std::atoi(next().c_str());
		else if (a == "--max-tets") o.m_maxTets = std::atol(next().c_str());
		else if (a == "--bullet-max-tets") o.m_bulletMaxTets = std::atol(next().c_str());
		else if (a == "--bullet-tol") o.m_bulletTolerance = std::atof(next().c_str());
		else if (a == "--quick") o.m_quick = true;
		else if (a == "--threads")
		{
			o.m_threads.clear();
			for (const std::string& t : split(next(), ',')) o.m_threads.push_back(std::atoi(t.c_str()));
		}
		else if (a == "--cases") o.m_cases = split(next(), ',');
		else
		{
			std::fprintf(stderr, "unknown option %s (see the comment at the top of bench_vs_bullet.cpp)\n", a.c_str());
			return 2;
		}
	}
	if (o.m_quick) o.m_steps = o.m_groundSteps = std::min(o.m_steps, 40);
	if (o.m_cases.empty()) o.m_cases = defaultCases(o);
	mkdir(o.m_out.c_str(), 0755);
	char selfPath[4096];
	const ssize_t len = readlink("/proc/self/exe", selfPath, sizeof selfPath - 1);
	if (len <= 0) return 1;
	selfPath[len] = 0;

	json report;
	report["machine"] = readLine("/proc/cpuinfo", "model name");
	report["cores"] = sysconf(_SC_NPROCESSORS_ONLN);
	report["loadavg_start"] = readLine("/proc/loadavg");
	std::fprintf(stderr, "triad bandwidth ...\n");
	for (int t : o.m_threads) report["triad_bytes_per_second"][std::to_string(t)] = measureTriadBandwidth(t);

	json runs = json::array();
	std::map<std::string, std::map<std::string, json>> byCase;  // case -> "bulletfem/T", "bullet", "static" -> run
	for (const std::string& name : o.m_cases)
	{
		const long tets = estimatedTets(name);
		if (tets > o.m_maxTets) continue;
		const bool cantilever = name.rfind("cantilever:", 0) == 0;
		const int steps = cantilever ? o.m_steps : o.m_groundSteps;
		auto keep = [&](const std::string& key, json run) {
			std::ofstream(o.m_out + "/runs.jsonl", std::ios::app) << run.dump() << "\n";  // kept even if a later run fails
			byCase[name][key] = std::move(run);
		};
		if (cantilever) keep("static", runChild(selfPath, name, "static", o.m_threads.back(), 1, 0));
		for (int t : o.m_threads) keep("bulletfem/" + std::to_string(t), runChild(selfPath, name, "bulletfem", t, steps, 0));
		if (tets <= o.m_bulletMaxTets)
			keep("bullet", runChild(selfPath, name, "bullet", 1, tets > 50000 ? std::min(steps, o.m_bulletLargeSteps) : steps, o.m_bulletTolerance));
		for (auto& kv : byCase[name]) runs.push_back(kv.second);
	}
	report["loadavg_end"] = readLine("/proc/loadavg");
	report["runs"] = runs;

	const std::string t1 = "bulletfem/" + std::to_string(o.m_threads.front()), tN = "bulletfem/" + std::to_string(o.m_threads.back());
	std::ostringstream md;
	md << "| case | tets | BulletFEM ms (" << o.m_threads.front() << " thr) | BulletFEM ms (" << o.m_threads.back()
	   << " thr) | Bullet ms | Bullet / BulletFEM | CG its (ours / Bullet) | rel. residual (ours / Bullet) | tip error vs static (ours / Bullet) | "
		  "bytes/tet (ours / Bullet) | ours split ms: rot / asm / CG setup / CG / contact |\n";
	md << "|---|---|---|---|---|---|---|---|---|---|---|\n";
	json summary = json::array();
	std::map<std::string, BenchCurve> curveMap;
	for (const std::string& name : o.m_cases)
	{
		if (!byCase.count(name)) continue;
		const json s = summarise(name, byCase[name], t1, tN);
		summary.push_back(s);
		md << markdownRow(s);
		if (name.rfind("mesh:", 0) == 0) continue;
		const bool cantilever = name.rfind("cantilever:", 0) == 0;
		const std::string scene = cantilever ? "cantilever" : "free body";
		auto add = [&](const std::string& key, double ms, float r, float g, float bl) {
			BenchCurve& cv = curveMap[key];
			cv.m_label = key;
			cv.m_r = r, cv.m_g = g, cv.m_b = bl, cv.m_dashed = !cantilever;
			cv.m_x.push_back(s["tets"].get<double>());
			cv.m_y.push_back(ms);
		};
		add("BulletFEM " + scene + ", " + std::to_string(o.m_threads.front()) + " thread", s["bulletfem_ms"], 0.1f, 0.35f, 0.85f);
		if (o.m_threads.size() > 1) add("BulletFEM " + scene + ", " + std::to_string(o.m_threads.back()) + " threads", s["bulletfem_ms_threads"], 0.1f, 0.7f, 0.3f);
		if (s.contains("bullet_ms")) add("Bullet deformable world, " + scene, s["bullet_ms"], 0.85f, 0.2f, 0.15f);
	}
	report["summary"] = summary;
	std::vector<BenchCurve> curves;
	for (auto& kv : curveMap)
	{
		BenchCurve cv = kv.second;
		const double k = fitExponent(cv.m_x, cv.m_y);
		cv.m_label += fmt(" (exponent %.2f)", k);
		report["fitted_exponents"][kv.first] = k;
		curves.push_back(cv);
	}
	const bool plotted = !curves.empty() && writeLogLogPlot(o.m_out + "/scaling.png", "Median step time vs tet count (h = 1/60 s, E = 1e7 Pa)",
															 "tets", "ms per step", curves);

	md << "\nMachine: " << report["machine"].get<std::string>() << ", " << report["cores"] << " cores; /proc/loadavg at start "
	   << report["loadavg_start"].get<std::string>() << ", at end " << report["loadavg_end"].get<std::string>() << ".\n";
	md << "Triad bandwidth:";
	for (auto& kv : report["triad_bytes_per_second"].items()) md << " " << kv.key() << " thread(s) " << fmt("%.1f GB/s", kv.value().get<double>() / 1e9) << ";";
	md << "\nFitted exponents (step time ~ tets^k):";
	for (auto& kv : report["fitted_exponents"].items()) md << " " << kv.key() << " " << fmt("%.2f", kv.value().get<double>()) << ";";
	md << "\n";
	for (const json& s : summary)
		if (s["tets"].get<double>() > 50000)
		{
			md << "CG iteration at " << s["tets"] << " tets (" << s["case"].get<std::string>() << "): " << fmt("%.3f ms", s["bulletfem_cg_iteration_ms"].get<double>())
			   << " (" << o.m_threads.front() << " thread), " << fmt("%.3f ms", s["bulletfem_cg_iteration_ms_threads"].get<double>()) << " ("
			   << o.m_threads.back() << "); it streams " << fmt("%.1f MB", s["cg_bytes_per_iteration"].get<double>() / 1e6) << ", triad bound";
			for (auto& kv : report["triad_bytes_per_second"].items())
				md << " " << fmt("%.3f ms", 1e3 * s["cg_bytes_per_iteration"].get<double>() / kv.value().get<double>()) << " (" << kv.key() << " thr)";
			md << "\n";
		}
	std::ofstream(o.m_out + "/bench_vs_bullet.json") << report.dump(1) << "\n";
	std::ofstream(o.m_out + "/bench_vs_bullet.md") << md.str();
	std::cout << md.str() << (plotted ? "plot: " + o.m_out + "/scaling.png\n" : "plot: not written (no libpng/FreeType)\n");
	return 0;
}

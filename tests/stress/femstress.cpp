// femstress: randomized robustness cases (issue 8, docs/robustness.md).
//   femstress --seed S --cases N [--mesh-dir DIR] [--known FILE] [--energy-tol X] [--penetration X] [--trend-start] [--max-relinearisations N] [--rigid-mix] [--model-mix] [--toughness-mix] [--no-fracture] [--verbose]
// Case i uses seed S + i, so a failing case is reproduced alone with --seed (S + i) --cases 1.
// Seeds listed in --known FILE (one per line, '#' comments) are skipped and counted.
// Exit status: 0 when every case that ran kept every invariant.
#include "StressMonitor.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace
{
std::set<uint64_t> readKnown(const std::string& path)
{
	std::set<uint64_t> seeds;
	std::ifstream in(path);
	if (!in) throw btFemError("femstress: cannot open known-failures file " + path);
	std::string line;
	while (std::getline(in, line))
	{
		line = line.substr(0, line.find('#'));
		std::istringstream words(line);
		uint64_t seed;
		if (words >> seed) seeds.insert(seed);
	}
	return seeds;
}

[[noreturn]] void usage(const char* argv0)
{
	std::fprintf(stderr, "usage: %s --seed S --cases N [--mesh-dir DIR] [--known FILE] [--energy-tol X] [--penetration X] [--trend-start] [--max-relinearisations N] [--rigid-mix] [--model-mix] [--toughness-mix] [--no-fracture] [--verbose]\n", argv0);
	std::exit(2);
}
}  // namespace

int main(int argc, char** argv)
{
	uint64_t seed = 1;
	long cases = 200;
	std::string meshDir = BULLETFEM_SOURCE_DIR "/data/meshes/bullet3", knownFile;
	StressLimits limits;
	bool verbose = false;
	bool trendStart = false;  // btFemContactSettings::m_startFromTrend (on by default since session 14): kept for old command lines
	bool modelMix = false;    // issue 35: each FEM body's material model drawn from the three
	bool toughnessMix = false; // issue 36: half the FEM bodies can fracture
	bool noFracture = false;   // the same cases with fracture off (m_maxFracturesPerSubstep = 0), to tell its part in a failure
	bool rigidMix = false;    // issue 32: rigid shapes of every kind, stacks, kinematic tools and hinged attachments in every case
	int maxRelinearisations = -1;  // btFemSolverSettings::m_maxRelinearisations for every FEM body, to measure it (-1: the default)
	for (int i = 1; i < argc; ++i)
	{
		auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : (usage(argv[0]), nullptr); };
		if (!std::strcmp(argv[i], "--seed")) seed = std::strtoull(value(), nullptr, 10);
		else if (!std::strcmp(argv[i], "--cases")) cases = std::atol(value());
		else if (!std::strcmp(argv[i], "--mesh-dir")) meshDir = value();
		else if (!std::strcmp(argv[i], "--known")) knownFile = value();
		else if (!std::strcmp(argv[i], "--energy-tol")) limits.m_energyTolerance = std::atof(value());
		else if (!std::strcmp(argv[i], "--penetration")) limits.m_penetrationFraction = std::atof(value());
		else if (!std::strcmp(argv[i], "--verbose")) verbose = true;
		else if (!std::strcmp(argv[i], "--trend-start")) trendStart = true;
		else if (!std::strcmp(argv[i], "--rigid-mix")) rigidMix = true;
		else if (!std::strcmp(argv[i], "--model-mix")) modelMix = true;
		else if (!std::strcmp(argv[i], "--toughness-mix")) toughnessMix = true;
		else if (!std::strcmp(argv[i], "--no-fracture")) noFracture = true;
		else if (!std::strcmp(argv[i], "--max-relinearisations")) maxRelinearisations = std::atoi(value());
		else usage(argv[0]);
	}
	const std::set<uint64_t> known = knownFile.empty() ? std::set<uint64_t>() : readKnown(knownFile);
	const auto start = std::chrono::steady_clock::now();
	StressWorst worst;
	long failed = 0, skipped = 0;
	long separations = 0, fracturedCases = 0;  // fracture events (the toughness mix)
	for (long c = 0; c < cases; ++c)
	{
		const uint64_t s = seed + uint64_t(c);
		if (known.count(s))
		{
			++skipped;
			continue;
		}
		std::string description, failure;
		StressWorst caseWorst;
		const auto caseStart = std::chrono::steady_clock::now();
		try
		{
			StressScenario scenario(s, meshDir, rigidMix, modelMix, toughnessMix);
			description = scenario.description();
			if (trendStart) scenario.world().getContactSettings().m_startFromTrend = true;
			if (noFracture)
				for (const auto& body : scenario.femBodies()) body->getSolverSettings().m_maxFracturesPerSubstep = 0;
			if (maxRelinearisations >= 0)
				for (const auto& body : scenario.femBodies()) body->getSolverSettings().m_maxRelinearisations = maxRelinearisations;
			StressMonitor monitor(scenario, limits);
			failure = monitor.run();
			caseWorst = monitor.worst();
			const long made = long(scenario.world().getFractureEvents().size());
			separations += made;
			fracturedCases += made > 0;
		}
		catch (const std::exception& e)
		{
			failure = std::string("exception: ") + e.what();
		}
		worst.merge(caseWorst);
		if (verbose)
			std::printf("seed %llu: %s | energy %.3g%s pen %.3g vol %.3g cg %d | %.2f s%s\n", (unsigned long long)s, description.c_str(), caseWorst.m_energyExcess,
						caseWorst.m_impossibleStarts ? (caseWorst.m_energyJudgedFrom > 0 ? " (start off its constraints: judged from step " + std::to_string(caseWorst.m_energyJudgedFrom) + ")" : std::string(" (start off its constraints to the end: not judged)")).c_str() : "",
						caseWorst.m_penetration, caseWorst.m_volumeError, caseWorst.m_maxCgIterations,
						std::chrono::duration<double>(std::chrono::steady_clock::now() - caseStart).count(), failure.empty() ? "" : " FAIL");
		if (!failure.empty())
		{
			++failed;
			std::printf("FAIL seed %llu:%s\n  %s\n  reproduce: %s --seed %llu --cases 1 --mesh-dir %s%s%s%s --verbose\n", (unsigned long long)s, description.c_str(),
						failure.c_str(), argv[0], (unsigned long long)s, meshDir.c_str(), rigidMix ? " --rigid-mix" : "", modelMix ? " --model-mix" : "",
						toughnessMix ? " --toughness-mix" : "");
		}
		std::fflush(stdout);
	}
	const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
	std::printf("femstress: seeds %llu..%llu: %ld cases, %ld failed, %ld known skipped, %ld steps, %.1f s\n", (unsigned long long)seed,
				(unsigned long long)(seed + uint64_t(cases) - 1), cases - skipped, failed, skipped, worst.m_steps, seconds);
	std::printf("femstress: worst energy excess %.3g of the energy in play (limit %.3g), penetration %.3g of the smallest body size (limit %.3g), "
				"volume error %.3g, max CG iterations %d, CG-capped solves %ld; %ld cases started off their constraints (energy judged from the first possible state)\n",
				worst.m_energyExcess, limits.m_energyTolerance, worst.m_penetration, limits.m_penetrationFraction, worst.m_volumeError, worst.m_maxCgIterations,
				worst.m_cgNotConverged, worst.m_impossibleStarts);
	if (toughnessMix) std::printf("femstress: %ld separations (fracture) in %ld of the cases\n", separations, fracturedCases);
	return failed == 0 ? 0 : 1;
}

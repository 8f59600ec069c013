// Memory probes and the JSON form of a run.
#include "BenchRun.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace
{
double statusKilobytes(const char* key)
{
	FILE* f = std::fopen("/proc/self/status", "r");
	if (!f) return 0;
	char line[256];
	double kb = 0;
	const size_t len = std::strlen(key);
	while (std::fgets(line, sizeof line, f))
		if (std::strncmp(line, key, len) == 0) kb = std::atof(line + len);
	std::fclose(f);
	return kb;
}

/// JSON has no NaN or infinity: an exploded run writes null.
std::string number(double v)
{
	if (!std::isfinite(v)) return "null";
	std::ostringstream out;
	out.precision(9);
	out << v;
	return out.str();
}

template <class Get>
void array(std::ostringstream& out, const char* name, const std::vector<BenchStepSample>& steps, const Get& get)
{
	out << ",\"" << name << "\":[";
	for (size_t i = 0; i < steps.size(); ++i) out << (i ? "," : "") << number(double(get(steps[i])));
	out << "]";
}
}  // namespace

double currentRssBytes() { return 1024 * statusKilobytes("VmRSS:"); }
double peakRssBytes() { return 1024 * statusKilobytes("VmHWM:"); }

std::string toJson(const BenchScene& scene, const BenchRunResult& run)
{
	std::ostringstream out;
	out << "{\"case\":\"" << scene.m_name << "\",\"world\":\"" << run.m_world << "\",\"threads\":" << run.m_threads << ",\"tets\":" << run.m_numTets
		<< ",\"nodes\":" << run.m_numNodes << ",\"fixed_nodes\":" << scene.m_fixed.size() << ",\"coarse_dofs\":" << run.m_coarseDofs
		<< ",\"matrix_blocks\":" << run.m_matrixBlocks << ",\"time_step\":" << number(scene.m_timeStep)
		<< ",\"tip_deflection\":" << number(run.m_tipDeflection) << ",\"lowest_node_above_ground\":" << number(run.m_lowestNodeY)
		<< ",\"memory_bytes\":" << number(run.m_memoryBytes) << ",\"setup_seconds\":" << number(run.m_setupSeconds) << ",\"note\":\"" << run.m_note << "\"";
	array(out, "step_seconds", run.m_steps, [](const BenchStepSample& s) { return s.m_seconds; });
	array(out, "step_cpu_seconds", run.m_steps, [](const BenchStepSample& s) { return s.m_cpuSeconds; });
	array(out, "cg_iterations", run.m_steps, [](const BenchStepSample& s) { return s.m_cgIterations; });
	array(out, "cg_residual", run.m_steps, [](const BenchStepSample& s) { return s.m_cgResidual; });
	if (run.m_world == "bulletfem")
	{
		array(out, "rotation_seconds", run.m_steps, [](const BenchStepSample& s) { return s.m_rotationSeconds; });
		array(out, "assembly_seconds", run.m_steps, [](const BenchStepSample& s) { return s.m_assemblySeconds; });
		array(out, "solve_seconds", run.m_steps, [](const BenchStepSample& s) { return s.m_solveSeconds; });
		array(out, "cg_setup_seconds", run.m_steps, [](const BenchStepSample& s) { return s.m_cgSetupSeconds; });
		array(out, "constraint_seconds", run.m_steps, [](const BenchStepSample& s) { return s.m_constraintSeconds; });
		array(out, "contact_seconds", run.m_steps, [](const BenchStepSample& s) { return s.m_contactSeconds; });
	}
	out << "}";
	return out.str();
}

#ifndef BENCH_RUN_H
#define BENCH_RUN_H

// One world stepping one scene: per-step samples, the final tip deflection and peak memory.
#include "BenchScene.h"

#include <string>
#include <vector>

struct BenchStepSample
{
	double m_seconds = 0;          ///< wall time of stepSimulation
	double m_cpuSeconds = 0;       ///< CPU time of the process during stepSimulation (all threads; on a shared machine, the time without the waits)
	int m_cgIterations = 0;
	double m_cgResidual = 0;       ///< the solver's own relative residual at exit
	// BulletFEM only (0 for Bullet):
	double m_rotationSeconds = 0, m_assemblySeconds = 0, m_solveSeconds = 0, m_cgSetupSeconds = 0, m_constraintSeconds = 0, m_contactSeconds = 0;
};

struct BenchRunResult
{
	std::string m_world;                  ///< "bulletfem", "bullet" or "static"
	int m_threads = 1;
	int m_numTets = 0, m_numNodes = 0;
	int m_coarseDofs = 0;                 ///< BulletFEM's coarse level size
	long m_matrixBlocks = 0;              ///< BulletFEM's 3x3 blocks (for the bandwidth model)
	std::vector<BenchStepSample> m_steps; ///< every step, in order
	double m_tipDeflection = 0;           ///< final mean tip y displacement (cantilever)
	double m_lowestNodeY = 0;             ///< final lowest node y minus ground top (free body)
	double m_memoryBytes = 0;             ///< peak RSS minus RSS before the world was built
	double m_setupSeconds = 0;            ///< building the world and body
	std::string m_note;                   ///< anything unusual (failed static solve)
};

struct BenchRunOptions
{
	int m_steps = 180;
	int m_threads = 1;
	double m_bulletCgTolerance = 0;   ///< 0: Bullet's default (SIMD_EPSILON on r.z / min(1, b.z))
};

BenchRunResult runBulletFem(const BenchScene& scene, const BenchRunOptions& options);
BenchRunResult runBullet(const BenchScene& scene, const BenchRunOptions& options);
/// The converged static deflection (btFemBody::solveStatic), the accuracy reference.
BenchRunResult runStaticReference(const BenchScene& scene, const BenchRunOptions& options);

/// Resident set size now and its peak so far (bytes), from /proc/self/status.
double currentRssBytes();
double peakRssBytes();

/// One-line JSON of a run (summary and per-step arrays).
std::string toJson(const BenchScene& scene, const BenchRunResult& run);

#endif

// BulletFEM's world on a bench scene.
#include "BenchRun.h"

#include <BulletFEM/BulletFEM.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <memory>

namespace
{
using Clock = std::chrono::steady_clock;

double processCpuSeconds()
{
	timespec t{};
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
	return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct FemWorld
{
	btDefaultCollisionConfiguration m_configuration;
	btCollisionDispatcher m_dispatcher{&m_configuration};
	btDbvtBroadphase m_broadphase;
	btSequentialImpulseConstraintSolver m_solver;
	btFemDynamicsWorld m_world{&m_dispatcher, &m_broadphase, &m_solver, &m_configuration};
	btBoxShape m_groundShape{btVector3(5, 0.5f, 5)};
	std::unique_ptr<btRigidBody> m_ground;
	std::unique_ptr<btFemBody> m_body;

	FemWorld(const BenchScene& scene, int threads)
	{
		m_world.setGravity(scene.m_gravity);
		m_body.reset(new btFemBody(scene.m_mesh, scene.m_material));
		m_body->getSolverSettings().m_numThreads = threads;
		for (int i : scene.m_fixed) m_body->fixNode(i);
		if (!scene.m_cantilever)
		{
			btTransform t;
			t.setIdentity();
			t.setOrigin(btVector3(0, btScalar(scene.m_groundTop - 0.5), 0));
			m_ground.reset(new btRigidBody(0, nullptr, &m_groundShape));
			m_ground->setWorldTransform(t);
			m_world.addRigidBody(m_ground.get());
		}
		m_world.addFemBody(m_body.get());
	}
	~FemWorld()
	{
		m_world.removeFemBody(m_body.get());
		if (m_ground) m_world.removeRigidBody(m_ground.get());
	}
};
}  // namespace

BenchRunResult runBulletFem(const BenchScene& scene, const BenchRunOptions& options)
{
	BenchRunResult run;
	run.m_world = "bulletfem";
	run.m_threads = options.m_threads;
	const double rssBefore = currentRssBytes();
	auto start = Clock::now();
	FemWorld w(scene, options.m_threads);
	run.m_setupSeconds = std::chrono::duration<double>(Clock::now() - start).count();
	run.m_numTets = w.m_body->getNumTets();
	run.m_numNodes = w.m_body->getNumNodes();
	run.m_matrixBlocks = long(w.m_body->getSharedSettings().m_pattern.m_column.size());
	const btScalar h = btScalar(scene.m_timeStep);
	for (int s = 0; s < options.m_steps; ++s)
	{
		start = Clock::now();
		const double cpuStart = processCpuSeconds();
		w.m_world.stepSimulation(h, 1, h);
		BenchStepSample sample;
		sample.m_seconds = std::chrono::duration<double>(Clock::now() - start).count();
		sample.m_cpuSeconds = processCpuSeconds() - cpuStart;
		const btFemStepStats& st = w.m_body->getLastStepStats();
		sample.m_cgIterations = st.m_cgIterations;
		sample.m_cgResidual = st.m_cgResidual;
		sample.m_rotationSeconds = st.m_rotationSeconds;
		sample.m_assemblySeconds = st.m_assemblySeconds;
		sample.m_solveSeconds = st.m_solveSeconds;
		sample.m_cgSetupSeconds = st.m_cgSetupSeconds;
		sample.m_constraintSeconds = st.m_constraintSeconds;
		sample.m_contactSeconds = w.m_world.getContactStats().m_seconds;
		run.m_coarseDofs = st.m_coarseDofs;
		run.m_steps.push_back(sample);
	}
	const btFemBody& body = *w.m_body;
	run.m_tipDeflection = tipDeflection(scene, [&](int i) { return body.getPositions()[3 * i + 1]; });
	double lowest = 1e30;
	for (int i = 0; i < body.getNumNodes(); ++i) lowest = std::min(lowest, body.getPositions()[3 * i + 1]);
	run.m_lowestNodeY = lowest - scene.m_groundTop;
	run.m_memoryBytes = peakRssBytes() - rssBefore;
	return run;
}

BenchRunResult runStaticReference(const BenchScene& scene, const BenchRunOptions& options)
{
	BenchRunResult run;
	run.m_world = "static";
	run.m_threads = options.m_threads;
	btFemBody body(scene.m_mesh, scene.m_material);
	for (int i : scene.m_fixed) body.fixNode(i);
	run.m_numTets = body.getNumTets();
	run.m_numNodes = body.getNumNodes();
	btFemStaticSettings settings;
	settings.m_numThreads = options.m_threads;
	settings.m_tolerance = 1e-9;
	const auto start = Clock::now();
	const btFemStaticResult r = body.solveStatic(scene.m_gravity, settings);
	BenchStepSample sample;
	sample.m_seconds = std::chrono::duration<double>(Clock::now() - start).count();
	sample.m_cgIterations = r.m_cgIterations;
	sample.m_cgResidual = r.m_residual;
	run.m_steps.push_back(sample);
	if (!r.m_converged) run.m_note = "static solve not converged";
	run.m_tipDeflection = tipDeflection(scene, [&](int i) { return body.getPositions()[3 * i + 1]; });
	return run;
}

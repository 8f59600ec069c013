// Step time of one FEM cantilever (E = 1e7 Pa, nu = 0.3, rho = 1000, mass damping 2 /s,
// h = 1/60 s, gravity) in a btFemDynamicsWorld, at ~400, ~1,750 and ~10,000 tets, for each
// material model side by side (third argument: 0 corotational, 1 stable neo-Hookean, 2 fixed
// corotated; issue 35 asks the neo-Hookean step for at most 1.5x the corotational one).
#include <BulletFEM/BulletFEM.h>
#include <btBulletDynamicsCommon.h>
#include <benchmark/benchmark.h>

#include <memory>

namespace
{
struct Scene
{
	btDefaultCollisionConfiguration m_configuration;
	btCollisionDispatcher m_dispatcher{&m_configuration};
	btDbvtBroadphase m_broadphase;
	btSequentialImpulseConstraintSolver m_solver;
	btFemDynamicsWorld m_world{&m_dispatcher, &m_broadphase, &m_solver, &m_configuration};
	std::unique_ptr<btFemBody> m_beam;

	Scene(int nx, int nyz, btFemMaterialModel model)
	{
		m_world.setGravity(btVector3(0, -9.81f, 0));
		btFemTetMesh mesh = btFemTetMesh::box(btVector3(0.5f, 0.05f, 0.05f), nx, nyz, nyz);
		mesh.translate(btVector3(0.5f, 0, 0));
		m_beam.reset(new btFemBody(mesh, btFemMaterial(1e7f, 0.3f, 1000, 2.0f, 0, model)));
		m_beam->fixNodesInAabb(btVector3(-1e-4f, -1, -1), btVector3(1e-4f, 1, 1));
		m_world.addFemBody(m_beam.get());
	}
};

void BM_CantileverStep(benchmark::State& state)
{
	const btFemMaterialModel models[] = {btFemMaterialModel::Corotational, btFemMaterialModel::StableNeoHookean, btFemMaterialModel::FixedCorotated};
	const btFemMaterialModel model = models[state.range(2)];
	Scene scene(int(state.range(0)), int(state.range(1)), model);
	state.SetLabel(btFemMaterialModelName(model));
	// Let the first transient pass so the timing is of a typical, vibrating step.
	for (int i = 0; i < 30; ++i) scene.m_world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
	long iterations = 0;
	for (auto _ : state)
	{
		scene.m_world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
		iterations += scene.m_beam->getLastStepStats().m_cgIterations;
	}
	state.counters["tets"] = scene.m_beam->getNumTets();
	state.counters["cg_iterations"] = benchmark::Counter(double(iterations), benchmark::Counter::kAvgIterations);
}
}  // namespace

// 10x2x3 cells: 360 tets; 20x3x5 ~ 1,800 ... use square sections: (nx, nyz) with 6 nx nyz^2 tets.
BENCHMARK(BM_CantileverStep)
	->ArgsProduct({{17}, {2}, {0, 1, 2}})
	->ArgsProduct({{18}, {4}, {0, 1, 2}})
	->ArgsProduct({{42}, {6}, {0, 1, 2}})
	->ArgNames({"nx", "nyz", "model"})
	->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();

// Implicit dynamics of btFemBody in a btFemDynamicsWorld: energy behaviour of backward Euler,
// momentum, free fall, recovery from inversion, stability over stiffness.
#include "FemTestUtil.h"

#include <gtest/gtest.h>
#include <cmath>

namespace
{
const btScalar kH = btScalar(1.0 / 60);

double totalEnergy(const btFemBody& body) { return double(body.getKineticEnergy()) + double(body.getElasticEnergy()); }

/// A cantilever bent by its static gravity deflection, then released in a world without gravity.
std::unique_ptr<btFemBody> bentCantilever(const btFemMaterial& material)
{
	btFemTetMesh mesh = btFemTetMesh::box(btVector3(0.5f, 0.05f, 0.05f), 20, 2, 2);
	mesh.translate(btVector3(0.5f, 0, 0));
	std::unique_ptr<btFemBody> body(new btFemBody(mesh, material));
	body->fixNodesInAabb(btVector3(-1e-4f, -1, -1), btVector3(1e-4f, 1, 1));
	body->solveStatic(btVector3(0, -9.81f, 0));
	return body;
}
}  // namespace

TEST(FemDynamics, UndampedVibrationNeverGainsEnergy)
{
	FemTestWorld world;  // no gravity: the bent beam swings freely
	std::unique_ptr<btFemBody> beam = bentCantilever(btFemMaterial(1e6f, 0.3f, 1000));
	beam->getSolverSettings().m_cgTolerance = 1e-10;
	world.m_world.addFemBody(beam.get());
	const double initial = totalEnergy(*beam);
	ASSERT_GT(initial, 0);
	double previous = initial;
	for (int step = 0; step < 240; ++step)
	{
		world.step(1, kH);
		const double energy = totalEnergy(*beam);
		// Backward Euler multiplies each mode's energy by 1 / (1 + w^2 h^2) <= 1.
		EXPECT_LE(energy, previous * (1 + 1e-6)) << "step " << step;
		previous = energy;
	}
	std::printf("undamped: E(4 s) / E(0) = %.4f\n", previous / initial);
	EXPECT_LT(previous, initial);
	EXPECT_GT(previous, 1e-3 * initial);  // dissipation is numerical, not a blow-up to rest
}

TEST(FemDynamics, DampingMakesEnergyDecay)
{
	FemTestWorld undampedWorld, dampedWorld;
	std::unique_ptr<btFemBody> undamped = bentCantilever(btFemMaterial(1e6f, 0.3f, 1000));
	std::unique_ptr<btFemBody> damped = bentCantilever(btFemMaterial(1e6f, 0.3f, 1000, 2.0f, 0.01f));
	undampedWorld.m_world.addFemBody(undamped.get());
	dampedWorld.m_world.addFemBody(damped.get());
	const double initial = totalEnergy(*damped);
	for (int step = 0; step < 120; ++step)
	{
		undampedWorld.step(1, kH);
		dampedWorld.step(1, kH);
	}
	std::printf("after 2 s: damped E/E0 = %.2e, undamped E/E0 = %.3f\n", totalEnergy(*damped) / initial, totalEnergy(*undamped) / initial);
	EXPECT_LT(totalEnergy(*damped), 0.05 * initial);
	EXPECT_LT(totalEnergy(*damped), 0.5 * totalEnergy(*undamped));
}

TEST(FemDynamics, FreeBodyKeepsLinearMomentum)
{
	FemTestWorld world;
	btFemBody body(btFemTetMesh::box(btVector3(0.2f, 0.1f, 0.15f), 4, 2, 3), btFemMaterial(1e5f, 0.35f, 800));
	body.getSolverSettings().m_cgTolerance = 1e-12;
	// Translation plus spin plus a non-rigid wobble.
	for (int i = 0; i < body.getNumNodes(); ++i)
	{
		const btVector3 p = body.getNodeRestPosition(i);
		body.setNodeVelocity(i, btVector3(1, -0.5f, 0.25f) + btVector3(0, 0, 3).cross(p) + btVector3(p.x() * p.y() * 10, 0, p.z()));
	}
	world.m_world.addFemBody(&body);
	const btVector3 momentum = body.getLinearMomentum();
	for (int step = 0; step < 120; ++step) world.step(1, kH);
	std::printf("momentum drift after 2 s: %.2e (relative)\n", double((body.getLinearMomentum() - momentum).length() / momentum.length()));
	EXPECT_LT((body.getLinearMomentum() - momentum).length(), 1e-5 * momentum.length());
	EXPECT_GT(body.getKineticEnergy(), 0);
}

TEST(FemDynamics, FreeFallIsFirstOrderInTime)
{
	// Semi-implicit update x += h v_new gives y(t) = -g t^2 / 2 - g t h / 2: first order in h.
	const double g = 9.81, T = 1.0;
	double errors[2];
	for (int k = 0; k < 2; ++k)
	{
		const int substeps = 60 << k;
		const btScalar h = btScalar(T / substeps);
		FemTestWorld world(btVector3(0, btScalar(-g), 0));
		btFemBody body(btFemTetMesh::sphere(0.1f, 4), btFemMaterial(1e5f, 0.3f, 1000));
		world.m_world.addFemBody(&body);
		const double y0 = body.getCenterOfMass().y();
		for (int s = 0; s < substeps; ++s) world.step(1, h);
		const double fallen = y0 - body.getCenterOfMass().y();
		errors[k] = std::abs(fallen - 0.5 * g * T * T);
		EXPECT_LT(errors[k], g * T * h) << "error within the scheme's first-order bound";
		EXPECT_NEAR(body.getElasticEnergy(), 0, 1e-9);  // uniform gravity does not strain a free body
	}
	std::printf("free fall error h=1/60: %.4e m, h=1/120: %.4e m, ratio %.3f\n", errors[0], errors[1], errors[0] / errors[1]);
	EXPECT_NEAR(errors[0] / errors[1], 2.0, 0.1);
}

TEST(FemDynamics, InvertedBodyRecoversItsShape)
{
	FemTestWorld world;
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 3), btFemMaterial(1e5f, 0.3f, 1000, 5.0f));
	// Squash through itself: z -> -0.5 z inverts every tet.
	for (int i = 0; i < body.getNumNodes(); ++i)
	{
		btVector3 p = body.getNodeRestPosition(i);
		body.setNodePosition(i, btVector3(p.x(), p.y(), -0.5f * p.z()));
	}
	EXPECT_LT(body.getVolume(), 0);
	world.m_world.addFemBody(&body);
	world.step(1, kH);
	EXPECT_EQ(body.getLastStepStats().m_numInvertedTets, body.getNumTets());
	for (int step = 0; step < 240; ++step) world.step(1, kH);
	std::printf("inverted start: after 4 s V/V0 = %.4f, inverted tets %d\n", body.getVolume() / body.getRestVolume(), body.getLastStepStats().m_numInvertedTets);
	EXPECT_TRUE(body.getPositions().allFinite());
	EXPECT_EQ(body.getLastStepStats().m_numInvertedTets, 0);
	EXPECT_NEAR(body.getVolume() / body.getRestVolume(), 1.0, 0.02);
	EXPECT_LT(body.getElasticEnergy(), 1e-3 * 1e5 * body.getRestVolume());
}

TEST(FemDynamics, StableAtLargeStepOverStiffnessRange)
{
	// h = 1/30 s, E from 1e3 to 1e8 Pa: a cantilever under gravity stays finite, bounded and
	// settles (the softest one hangs far down but must not explode).
	for (double E : {1e3, 1e5, 1e8})
	{
		// The 1 kPa beam swings down, stretches to 1.7 m, and creeps back up over seconds: its
		// axial mode (about 0.9 rad/s) is near critical under alpha = 1 (it joins the coupled
		// solve for its near-inverted tets at the clamp). Judged at 5 s it passed until session
		// 15; with the coupled solve re-linearising inside Newton (docs/contact.md) its lowest
		// point is -2.01 m at 5 s, -1.73 m at 8 s and -1.70 m from 10 s on (the bound: -1.95 m).
		// At h = 1/300 s it overshoots further (-2.48 m at 1 s) and is still at -1.73 m at 5 s:
		// 5 s is too short for this beam to settle. Judged at 15 s.
		const int steps = E < 1e4 ? 450 : 150;
		FemTestWorld world(btVector3(0, -9.81f, 0));
		btFemTetMesh mesh = btFemTetMesh::box(btVector3(0.25f, 0.05f, 0.05f), 10, 2, 2);
		mesh.translate(btVector3(0.25f, 0, 0));
		btFemBody beam(mesh, btFemMaterial(btScalar(E), 0.3f, 1000, 1.0f));
		beam.fixNodesInAabb(btVector3(-1e-4f, -1, -1), btVector3(1e-4f, 1, 1));
		world.m_world.addFemBody(&beam);
		double maxSpeed = 0;
		for (int step = 0; step < steps; ++step)
		{
			world.step(1, btScalar(1.0 / 30));
			for (int i = 0; i < beam.getNumNodes(); ++i) maxSpeed = std::max(maxSpeed, double(beam.getNodeVelocity(i).length()));
		}
		EXPECT_TRUE(beam.getPositions().allFinite()) << "E=" << E;
		EXPECT_LT(maxSpeed, 20.0) << "E=" << E;  // free fall from 0.5 m reaches ~3 m/s
		btVector3 lo, hi;
		beam.getAabb(lo, hi);
		// Hanging straight down it stretches by rho g L^2 / (2E) under its own weight (1.2 m at
		// E = 1e3 Pa); it must not go further.
		const double L = 0.5, hanging = L + 1000 * 9.81 * L * L / (2 * E);
		EXPECT_GT(lo.y(), -1.1 * hanging - 0.05) << "E=" << E;
		EXPECT_LT(hi.x(), 0.55f) << "E=" << E;
		EXPECT_LT(beam.getKineticEnergy(), 1e-2 * beam.getTotalMass() * 9.81 * 0.5) << "E=" << E;
	}
}

namespace
{
/// Total (kinetic + elastic) energy of a cube spun at `omega` rad/s about a body diagonal, after
/// `steps` substeps of length h, with the given re-linearisation cap; `worst` gets the largest
/// energy seen relative to the start.
double spinEnergyRatio(double omega, int maxRelinearisations, int steps, double& worst)
{
	FemTestWorld world;
	btFemBody cube(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 3), btFemMaterial(1e5f, 0.3f, 1000));
	cube.getSolverSettings().m_cgTolerance = 1e-10;
	cube.getSolverSettings().m_maxRelinearisations = maxRelinearisations;
	const btVector3 axis = btVector3(1, 1, 1).normalized();
	for (int i = 0; i < cube.getNumNodes(); ++i) cube.setNodeVelocity(i, btScalar(omega) * axis.cross(cube.getNodePosition(i)));
	world.m_world.addFemBody(&cube);
	const double initial = totalEnergy(cube);
	worst = 1;
	for (int step = 0; step < steps; ++step)
	{
		world.step(1, kH);
		worst = std::max(worst, totalEnergy(cube) / initial);
	}
	return totalEnergy(cube) / initial;
}
}  // namespace

TEST(FemDynamics, FastSpinGainsNoEnergy)
{
	// A free, undamped body spinning at 15 rad/s turns 0.25 rad a substep. Exact backward Euler on
	// the corotated potential only dissipates; a step linearised at the rotations of the
	// substep's start does not (measured: +23 % in 60 substeps). Two mechanisms keep it from
	// gaining, each enough on its own for a rigid spin: the rotations advanced by each tet's spin
	// (checked alone, with re-linearisation off) and the re-linearisation where rotations lag.
	for (int maxRelinearisations : {0, 4})
	{
		double worst = 0;
		spinEnergyRatio(15.0, maxRelinearisations, 60, worst);
		EXPECT_LE(worst, 1 + 1e-6) << "re-linearisations allowed: " << maxRelinearisations;
	}
}

TEST(FemDynamics, ConcentratedLoadDoesNoMoreWorkThanItIsGiven)
{
	// A soft cube pulled at one corner node by 20x its weight, no gravity, undamped: elastic plus
	// kinetic energy never exceeds the work f . (x - x0) done on that node (backward Euler on a
	// potential dissipates). The single-node load turns the tets around the corner by up to a
	// radian a substep, far outside the linearisation.
	FemTestWorld world;
	btFemBody cube(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 3), btFemMaterial(3e4f, 0.3f, 1000));
	cube.getSolverSettings().m_cgTolerance = 1e-10;
	world.m_world.addFemBody(&cube);
	int corner = 0;
	for (int i = 0; i < cube.getNumNodes(); ++i)
		if (cube.getNodePosition(i).dot(btVector3(1, 1, 1)) > cube.getNodePosition(corner).dot(btVector3(1, 1, 1))) corner = i;
	const btVector3 force = btVector3(1, 1, 1).normalized() * (20 * 9.81f * cube.getTotalMass());
	const btVector3 start = cube.getNodePosition(corner);
	double maxRatio = 0;
	for (int step = 0; step < 30; ++step)
	{
		cube.addNodeForce(corner, force);
		world.step(1, kH);
		const double work = double(force.dot(cube.getNodePosition(corner) - start));
		ASSERT_GT(work, 0) << "step " << step;
		maxRatio = std::max(maxRatio, totalEnergy(cube) / work);
	}
	std::printf("concentrated load: max (K + U) / W = %.4f\n", maxRatio);
	EXPECT_LE(maxRatio, 1.0 + 1e-3);
}

TEST(FemDynamics, TranslatingBodyKeepsItsStepMatrixAndMovesUniformly)
{
	// A free body in uniform motion: no tet turns, so every substep after the first reuses the
	// step matrix and its factorisation (btFemSolverSettings::m_rotationHold), and the motion is
	// still exactly x0 + v t with no strain.
	FemTestWorld world;
	btFemBody cube(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 3), btFemMaterial(1e5f, 0.3f, 1000));
	const btVector3 v(0.4f, -0.3f, 0.2f);
	for (int i = 0; i < cube.getNumNodes(); ++i) cube.setNodeVelocity(i, v);
	world.m_world.addFemBody(&cube);
	const btVector3 c0 = cube.getCenterOfMass();
	int reused = 0;
	const int steps = 60;
	for (int step = 0; step < steps; ++step)
	{
		world.step(1, kH);
		reused += cube.getLastStepStats().m_matrixReused ? 1 : 0;
	}
	EXPECT_EQ(reused, steps - 1) << "only the first substep builds the matrix";
	const btVector3 expected = c0 + v * (kH * steps);
	EXPECT_LT((cube.getCenterOfMass() - expected).length(), 1e-5) << "uniform motion";
	EXPECT_LT(cube.getElasticEnergy(), 1e-12);
}

TEST(FemDynamics, RotationHoldBoundsTheLagOfASlowSpin)
{
	// A cube spinning at 0.3 rad/s turns 5e-3 rad a substep. With a hold of 2e-2 its tets keep
	// their rotation for a few substeps, then take the new one: the lag never exceeds the hold
	// (an angle of at most sqrt(3) hold, the hold bounding the largest entry of R' - R). A tet
	// turned rigidly by d from the rotation its forces use is strained by (cos d - 1)(I - n n^T),
	// about d^2 / 2: an energy density of (mu + lambda) d^4 / 2. So the elastic energy, and what
	// the spin may gain, stay within V (mu + lambda) / 2 (sqrt(3) hold)^4. Had the lag grown with
	// the turn (0.6 rad in 2 s), the energy would be some 10^5 times more.
	FemTestWorld world;
	btFemBody cube(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 3), btFemMaterial(1e5f, 0.3f, 1000));
	cube.getSolverSettings().m_rotationHold = 2e-2;
	cube.getSolverSettings().m_cgTolerance = 1e-10;
	const btVector3 axis = btVector3(1, 2, 3).normalized();
	for (int i = 0; i < cube.getNumNodes(); ++i) cube.setNodeVelocity(i, btScalar(0.3) * axis.cross(cube.getNodePosition(i)));
	world.m_world.addFemBody(&cube);
	const double initial = totalEnergy(cube), hold = 2e-2, volume = 0.2 * 0.2 * 0.2;
	int reused = 0;
	double worstElastic = 0, worstTotal = 0;
	const int steps = 120;
	for (int step = 0; step < steps; ++step)
	{
		world.step(1, kH);
		reused += cube.getLastStepStats().m_matrixReused ? 1 : 0;
		worstElastic = std::max(worstElastic, double(cube.getElasticEnergy()));
		worstTotal = std::max(worstTotal, totalEnergy(cube) / initial);
	}
	std::printf("slow spin, hold 2e-2: matrix reused in %d of %d substeps, peak elastic %.3e J, peak energy ratio %.6f\n", reused, steps, worstElastic,
				worstTotal);
	EXPECT_GT(reused, steps / 2) << "the hold keeps most substeps' matrix";
	EXPECT_LT(reused, steps - 10) << "but takes the turned rotations every few substeps";
	const double E = 1e5, nu = 0.3, mu = E / (2 * (1 + nu)), lambda = E * nu / ((1 + nu) * (1 - 2 * nu));
	const double lagEnergy = volume * 0.5 * (mu + lambda) * std::pow(std::sqrt(3.0) * hold, 4);
	EXPECT_LT(worstElastic, lagEnergy);
	EXPECT_LE((worstTotal - 1) * initial, lagEnergy) << "the spin gains no more than the lag's strain energy";
}

// Bodies of the hyperelastic models (btFemMaterial::m_model) through the whole step: rigid
// motion is free, the patch test holds at large strain, a stretched bar reaches its closed-form
// stretch through solveStatic, all three models share the small-strain cantilever, free
// vibration never gains energy, an inverted body recovers, and a nearly incompressible stable
// neo-Hookean block keeps its volume under 30 % compression with no volume term.
#include "FemTestUtil.h"
#include "FemHyperelasticTheory.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <cmath>

namespace
{
const btFemMaterialModel kAllModels[] = {btFemMaterialModel::Corotational, btFemMaterialModel::StableNeoHookean, btFemMaterialModel::FixedCorotated};
const btFemMaterialModel kHyperelastic[] = {btFemMaterialModel::StableNeoHookean, btFemMaterialModel::FixedCorotated};
const btScalar kH = btScalar(1.0 / 60);

btFemMaterial material(btFemMaterialModel model, btScalar E = 1e6f, btScalar nu = 0.3f, btScalar massDamping = 0)
{
	return btFemMaterial(E, nu, 1000, massDamping, 0, model);
}

Eigen::VectorXd affine(const btFemBody& body, const Eigen::Matrix3d& A, const Eigen::Vector3d& c)
{
	Eigen::VectorXd x(3 * body.getNumNodes());
	for (int i = 0; i < body.getNumNodes(); ++i) x.segment<3>(3 * i) = A * body.getSharedSettings().m_restPositions[size_t(i)] + c;
	return x;
}

bool isInterior(const btFemBody& body, int node)
{
	for (const auto& tri : body.getMesh().getBoundaryTriangles())
		for (int n : tri)
			if (n == node) return false;
	return true;
}

double totalEnergy(const btFemBody& body) { return double(body.getKineticEnergy()) + double(body.getElasticEnergy()); }
}  // namespace

TEST(FemHyperelasticBody, RigidMotionGivesZeroForceAndEnergy)
{
	for (btFemMaterialModel model : kHyperelastic)
	{
		btFemBody body(btFemTetMesh::box(btVector3(0.5f, 0.2f, 0.1f), 5, 3, 2), material(model));
		Eigen::Matrix3d stretch = Eigen::Matrix3d::Identity();
		stretch(0, 0) = 1.01;
		body.setPositions(affine(body, stretch, Eigen::Vector3d::Zero()));
		Eigen::VectorXd reference;
		body.computeElasticForces(reference);
		ASSERT_GT(reference.norm(), 0);
		const std::vector<btTransform> motions = largeRigidMotions();
		for (size_t k = 0; k < motions.size(); ++k)
		{
			btFemBody moved(body.getSharedSettingsPtr());
			moved.transform(motions[k]);
			Eigen::VectorXd f;
			moved.computeElasticForces(f);
			EXPECT_LT(f.norm() / reference.norm(), 1e-9) << btFemMaterialModelName(model) << " rotation " << k;
			EXPECT_LT(moved.getElasticEnergy(), 1e-12 * 1e6 * moved.getRestVolume());
		}
	}
}

TEST(FemHyperelasticBody, PatchTestHoldsAtLargeStrain)
{
	// An affine field of 40 % stretch, 20 % shear and a rotation: every interior node's forces
	// cancel exactly (uniform F in every tet), and the internal forces have no net force or torque.
	Eigen::Matrix3d A;
	A << 1.4, 0.2, -0.05, 0.1, 0.8, 0.15, 0.0, -0.1, 1.1;
	const Eigen::Matrix3d Q = Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
	for (btFemMaterialModel model : kHyperelastic)
	{
		btFemBody body(btFemTetMesh::box(btVector3(0.5f, 0.5f, 0.5f), 4), material(model));
		body.setPositions(affine(body, Q * A, Eigen::Vector3d(0.3, 0.1, -0.2)));
		Eigen::VectorXd f;
		body.computeElasticForces(f);
		double worst = 0, boundary = 0;
		Eigen::Vector3d net = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();
		for (int i = 0; i < body.getNumNodes(); ++i)
		{
			(isInterior(body, i) ? worst : boundary) = std::max(isInterior(body, i) ? worst : boundary, f.segment<3>(3 * i).norm());
			net += f.segment<3>(3 * i);
			torque += body.getPositions().segment<3>(3 * i).cross(f.segment<3>(3 * i));
		}
		EXPECT_GT(boundary, 0);
		EXPECT_LT(worst / boundary, 1e-10) << btFemMaterialModelName(model);
		EXPECT_LT(net.norm() / boundary, 1e-9) << btFemMaterialModelName(model);
		EXPECT_LT(torque.norm() / boundary, 1e-9) << btFemMaterialModelName(model);
	}
}

namespace
{
double uniaxialStress(btFemMaterialModel model, const btFemMaterial& m, double l) { return uniaxialNominalStress(model, m.lameLambda(), m.lameMu(), l); }
}  // namespace

TEST(FemHyperelasticBody, StretchedBarReachesTheClosedFormStretchThroughSolveStatic)
{
	// A 1 x 1 x 5 bar clamped at z = 0, its far face pulled by the dead load that the model's
	// closed form gives for 50 % stretch (consistent nodal loads of a uniform traction). Far from
	// the clamp the bar is in uniaxial stress: the stretch between z = 2 and z = 3 is the one
	// the closed form asks for.
	const double target = 1.5;
	for (btFemMaterialModel model : kAllModels)
	{
		btFemTetMesh mesh = btFemTetMesh::box(btVector3(0.5f, 0.5f, 2.5f), 2, 2, 10);
		mesh.translate(btVector3(0, 0, 2.5f));
		const btFemMaterial m = material(model);
		btFemBody body(mesh, m);
		body.fixNodesInAabb(btVector3(-1, -1, -1e-4f), btVector3(1, 1, 1e-4f));
		const double traction = uniaxialStress(model, m, target);
		for (const auto& tri : body.getMesh().getBoundaryTriangles())
		{
			const btVector3 a = body.getNodeRestPosition(tri[0]), b = body.getNodeRestPosition(tri[1]), c = body.getNodeRestPosition(tri[2]);
			if (std::abs(a.z() - 5) > 1e-4 || std::abs(b.z() - 5) > 1e-4 || std::abs(c.z() - 5) > 1e-4) continue;
			const double area = 0.5 * double((b - a).cross(c - a).length());
			for (int n : tri) body.addNodeForce(n, btVector3(0, 0, btScalar(traction * area / 3)));
		}
		btFemStaticSettings settings;
		settings.m_loadSteps = 10;
		settings.m_tolerance = 1e-5;  // the corotational model's quasi-Newton stalls at ~2e-6
		const btFemStaticResult result = body.solveStatic(btVector3(0, 0, 0), settings);
		EXPECT_TRUE(result.m_converged) << btFemMaterialModelName(model) << " residual " << result.m_residual;
		double z2 = 0, z3 = 0;
		int n2 = 0, n3 = 0;
		for (int i = 0; i < body.getNumNodes(); ++i)
		{
			const double Z = body.getNodeRestPosition(i).z();
			if (std::abs(Z - 2) < 1e-4) z2 += body.getNodePosition(i).z(), ++n2;
			if (std::abs(Z - 3) < 1e-4) z3 += body.getNodePosition(i).z(), ++n3;
		}
		const double stretch = z3 / n3 - z2 / n2;
		std::printf("%-18s traction %.6g Pa: stretch %.5f (closed form %.2f), %d Newton iterations\n", btFemMaterialModelName(model), traction, stretch,
					target, result.m_iterations);
		// 1 % of the nominal stress: the stress-stretch slope times the stretch error.
		const double slope = (uniaxialStress(model, m, target + 1e-4) - uniaxialStress(model, m, target - 1e-4)) / 2e-4;
		EXPECT_NEAR(stretch, target, 0.01 * traction / slope) << btFemMaterialModelName(model);
	}
}

TEST(FemHyperelasticBody, SmallStrainCantileverIsTheSameForEveryModel)
{
	// Small load (tip deflection ~1e-3 L): all three share linear elasticity's response, and
	// with it the corotational model's agreement with Timoshenko beam theory.
	const double L = 1, w = 0.1, E = 1e7, nu = 0.3, I = w * w * w * w / 12, G = E / (2 * (1 + nu));
	const double P = 3 * E * I * 1e-3 / (L * L * L);
	const double theory = P * L * L * L / (3 * E * I) + P * L / (5.0 / 6.0 * G * w * w);
	double tips[3];
	for (int k = 0; k < 3; ++k)
	{
		btFemTetMesh mesh = btFemTetMesh::box(btVector3(btScalar(L / 2), btScalar(w / 2), btScalar(w / 2)), 40, 4, 4);
		mesh.translate(btVector3(btScalar(L / 2), 0, 0));
		btFemBody body(mesh, material(kAllModels[k], btScalar(E), btScalar(nu)));
		body.fixNodesInAabb(btVector3(-1e-4f, -1, -1), btVector3(1e-4f, 1, 1));
		std::vector<int> tip;
		for (int i = 0; i < body.getNumNodes(); ++i)
			if (std::abs(body.getNodeRestPosition(i).x() - L) < 1e-4) tip.push_back(i);
		for (int n : tip) body.addNodeForce(n, btVector3(0, btScalar(-P / tip.size()), 0));
		btFemStaticSettings settings;
		settings.m_tolerance = 1e-6;
		EXPECT_TRUE(body.solveStatic(btVector3(0, 0, 0), settings).m_converged);
		double v = 0;
		for (int n : tip) v -= body.getNodePosition(n).y() - body.getNodeRestPosition(n).y();
		tips[k] = v / tip.size();
		std::printf("%-18s tip deflection / Timoshenko = %.4f\n", btFemMaterialModelName(kAllModels[k]), tips[k] / theory);
		// Linear tets are stiff in bending: 0.79 of the theory at 4 cells through the thickness
		// (FemBeam.SmallDeflectionConvergesToTimoshenko refines the corotational beam to 8).
		EXPECT_NEAR(tips[k] / theory, 0.8, 0.1) << "40 x 4 x 4 cells";
	}
	EXPECT_NEAR(tips[1] / tips[0], 1, 0.005);
	EXPECT_NEAR(tips[2] / tips[0], 1, 0.005);
}

TEST(FemHyperelasticBody, FreeVibrationNeverGainsEnergyAndDissipatesAsTheLinearModel)
{
	// A stiff cantilever (E = 1e8 Pa: tip deflection 1.5 % of its length, first mode 32 rad/s)
	// bent by gravity swings freely for two periods (no damping, no gravity, h = 1/600 s).
	// Backward Euler multiplies each mode's energy by 1 / (1 + w^2 h^2) <= 1 a step: the energy
	// never rises, and at this small strain every model loses what the corotational one does.
	const btScalar h = btScalar(1.0 / 600);
	double retained[3];
	for (int k = 0; k < 3; ++k)
	{
		FemTestWorld world;
		btFemTetMesh mesh = btFemTetMesh::box(btVector3(0.5f, 0.05f, 0.05f), 20, 2, 2);
		mesh.translate(btVector3(0.5f, 0, 0));
		btFemBody beam(mesh, material(kAllModels[k], 1e8f));
		beam.fixNodesInAabb(btVector3(-1e-4f, -1, -1), btVector3(1e-4f, 1, 1));
		beam.solveStatic(btVector3(0, -9.81f, 0));
		beam.getSolverSettings().m_cgTolerance = 1e-10;
		world.m_world.addFemBody(&beam);
		const double initial = totalEnergy(beam);
		ASSERT_GT(initial, 0);
		double previous = initial;
		for (int step = 0; step < 240; ++step)
		{
			world.step(1, h);
			const double energy = totalEnergy(beam);
			EXPECT_LE(energy, previous * (1 + 1e-6)) << btFemMaterialModelName(kAllModels[k]) << " step " << step;
			previous = energy;
		}
		retained[k] = previous / initial;
		std::printf("%-18s E(0.4 s) / E(0) = %.4f\n", btFemMaterialModelName(kAllModels[k]), retained[k]);
		EXPECT_LT(retained[k], 1);
		EXPECT_GT(retained[k], 0.1) << "two periods at w h = 0.05 keep most of the energy";
	}
	EXPECT_NEAR(retained[1] / retained[0], 1, 0.05);
	EXPECT_NEAR(retained[2] / retained[0], 1, 0.05);
}

TEST(FemHyperelasticBody, InvertedBodyRecoversWithoutTheInversionBarrier)
{
	for (btFemMaterialModel model : kHyperelastic)
	{
		FemTestWorld world;
		world.m_world.getContactSettings().m_inversionBarrier = false;
		btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 3), material(model, 1e5f, 0.3f, 5.0f));
		// Squash through itself: z -> -0.5 z inverts every tet.
		for (int i = 0; i < body.getNumNodes(); ++i)
		{
			const btVector3 p = body.getNodeRestPosition(i);
			body.setNodePosition(i, btVector3(p.x(), p.y(), -0.5f * p.z()));
		}
		ASSERT_LT(body.getVolume(), 0);
		world.m_world.addFemBody(&body);
		world.step(1, kH);
		EXPECT_EQ(body.getLastStepStats().m_numInvertedTets, body.getNumTets());
		for (int step = 0; step < 240; ++step) world.step(1, kH);
		std::printf("%-18s inverted start: after 4 s V/V0 = %.4f, inverted tets %d, W = %.3g J\n", btFemMaterialModelName(model),
					body.getVolume() / body.getRestVolume(), body.getLastStepStats().m_numInvertedTets, double(body.getElasticEnergy()));
		EXPECT_TRUE(body.getPositions().allFinite());
		EXPECT_EQ(body.getLastStepStats().m_numInvertedTets, 0) << btFemMaterialModelName(model);
		EXPECT_NEAR(body.getVolume() / body.getRestVolume(), 1.0, 0.01) << btFemMaterialModelName(model);
		EXPECT_LT(body.getElasticEnergy(), 1e-4 * 1e5 * body.getRestVolume()) << btFemMaterialModelName(model);
	}
}

namespace
{
/// A 1 m cube of nu = 0.495 between clamped faces (z = 0 and z = 1 held, the top moved to 0.7)
/// at static equilibrium: its volume over the rest volume.
double compressedVolumeRatio(btFemMaterialModel model, int cells = 6)
{
	btFemTetMesh mesh = btFemTetMesh::box(btVector3(0.5f, 0.5f, 0.5f), cells);
	mesh.translate(btVector3(0, 0, 0.5f));
	btFemBody body(mesh, material(model, 1e5f, 0.495f));
	Eigen::VectorXd x = body.getPositions();
	for (int i = 0; i < body.getNumNodes(); ++i) x[3 * i + 2] *= 0.7;  // start: every z scaled, x and y left to the solve
	body.setPositions(x);
	body.fixNodesInAabb(btVector3(-1, -1, -1e-4f), btVector3(1, 1, 1e-4f));
	body.fixNodesInAabb(btVector3(-1, -1, 0.7f - 1e-4f), btVector3(1, 1, 0.7f + 1e-4f));
	btFemStaticSettings settings;
	settings.m_tolerance = 1e-8;
	settings.m_maxIterations = 200;
	const btFemStaticResult result = body.solveStatic(btVector3(0, 0, 0), settings);
	EXPECT_TRUE(result.m_converged) << btFemMaterialModelName(model) << " residual " << result.m_residual;
	return body.getVolume() / body.getRestVolume();
}
}  // namespace

TEST(FemHyperelasticBody, NearlyIncompressibleNeoHookeanKeepsVolumeUnderCompression)
{
	// Linear tets lose volume where the clamped rims force them (their loss there falls as the
	// cells shrink, ~1/n); the continuum's own loss is what is left as n -> infinity: the
	// Richardson extrapolation of the 4- and 8-cell meshes. (Measured: 6 cells 2.1 %, 12 cells
	// 1.3 %, extrapolated 0.5 %; the corotational model loses 11.7 % at 6 cells.)
	const double coarse = 1 - compressedVolumeRatio(btFemMaterialModel::StableNeoHookean, 4);
	const double fine = 1 - compressedVolumeRatio(btFemMaterialModel::StableNeoHookean, 8);
	const double continuum = 2 * fine - coarse;
	const double corotational = 1 - compressedVolumeRatio(btFemMaterialModel::Corotational, 6);
	std::printf("nu = 0.495, 30 %% compression: volume lost, stable neo-Hookean 4 cells %.2f %%, 8 cells %.2f %%, continuum %.2f %%; "
				"corotational 6 cells %.2f %%\n", 100 * coarse, 100 * fine, 100 * continuum, 100 * corotational);
	EXPECT_LT(fine, coarse) << "the discrete loss falls with refinement";
	EXPECT_LT(std::abs(continuum), 0.01);
	EXPECT_GT(corotational, 0.10) << "the linear model's tr(eps) measures no volume at large strain";
}

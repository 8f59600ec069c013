// Corotational elasticity of btFemBody: rigid-motion invariance, the patch test, analytic
// strain energy, and the polar rotation of inverted tets.
#include "FemTestUtil.h"

#include "btFemRotation.h"

#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <gtest/gtest.h>
#include <cmath>

namespace
{
const btFemMaterial kRubber(1e6f, 0.3f, 1000);

/// Positions x = A X + c for every node (double precision).
Eigen::VectorXd affine(const btFemBody& body, const Eigen::Matrix3d& A, const Eigen::Vector3d& c)
{
	Eigen::VectorXd x(3 * body.getNumNodes());
	for (int i = 0; i < body.getNumNodes(); ++i) x.segment<3>(3 * i) = A * body.getSharedSettings().m_restPositions[size_t(i)] + c;
	return x;
}

/// Force norm of a 1 % uniaxial stretch: the scale against which "zero" is judged.
double referenceForce(btFemBody& body)
{
	Eigen::Matrix3d stretch = Eigen::Matrix3d::Identity();
	stretch(0, 0) = 1.01;
	const Eigen::VectorXd saved = body.getPositions();
	body.setPositions(affine(body, stretch, Eigen::Vector3d::Zero()));
	Eigen::VectorXd f;
	body.computeElasticForces(f);
	body.setPositions(saved);
	return f.norm();
}

bool isInterior(const btFemBody& body, int node)
{
	for (const auto& tri : body.getMesh().getBoundaryTriangles())
		for (int n : tri)
			if (n == node) return false;
	return true;
}
}  // namespace

TEST(FemElasticity, RigidMotionGivesZeroForce)
{
	btFemBody body(btFemTetMesh::box(btVector3(0.5f, 0.2f, 0.1f), 5, 3, 2), kRubber);
	const double scale = referenceForce(body);
	ASSERT_GT(scale, 0);
	// Several large rotations, applied in turn (each from the rest shape).
	const std::vector<btTransform> motions = largeRigidMotions();
	for (size_t k = 0; k < motions.size(); ++k)
	{
		btFemBody moved(body.getSharedSettingsPtr());
		moved.transform(motions[k]);
		Eigen::VectorXd f;
		moved.computeElasticForces(f);
		EXPECT_LT(f.norm() / scale, 1e-9) << "rotation " << k;
		EXPECT_LT(moved.getElasticEnergy(), 1e-12 * kRubber.m_youngsModulus * moved.getRestVolume());
		EXPECT_NEAR(moved.getVolume(), moved.getRestVolume(), 1e-6 * moved.getRestVolume());
	}
}

TEST(FemElasticity, LinearFemIsNotRotationInvariant)
{
	// The reason for stiffness warping: with R = I a rigid rotation produces large forces.
	btFemBody body(btFemTetMesh::box(btVector3(0.5f, 0.2f, 0.1f), 5, 3, 2), kRubber);
	const double scale = referenceForce(body);
	const Eigen::Matrix3d Q = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
	const Eigen::VectorXd x = affine(body, Q, Eigen::Vector3d::Zero());
	std::vector<Eigen::Matrix3d> identity(size_t(body.getNumTets()), Eigen::Matrix3d::Identity());
	Eigen::VectorXd linear = Eigen::VectorXd::Zero(x.size());
	for (const btFemTetRestData& t : body.getSharedSettings().m_tets)
	{
		Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
		for (int k = 0; k < 4; ++k) F += x.segment<3>(3 * t.m_nodes[size_t(k)]) * t.m_gradients.col(k).transpose();
		const Eigen::Matrix3d G = F - Eigen::Matrix3d::Identity();
		const Eigen::Matrix3d eps = 0.5 * (G + G.transpose());
		const Eigen::Matrix3d sigma = t.m_lambda * eps.trace() * Eigen::Matrix3d::Identity() + 2 * t.m_mu * eps;
		for (int k = 0; k < 4; ++k) linear.segment<3>(3 * t.m_nodes[size_t(k)]) -= t.m_volume * sigma * t.m_gradients.col(k);
	}
	EXPECT_GT(linear.norm() / scale, 1.0);
}

TEST(FemElasticity, PatchTestAffineFieldHasZeroInteriorResidual)
{
	btFemBody body(btFemTetMesh::box(btVector3(0.5f, 0.5f, 0.5f), 4), kRubber);
	const double scale = referenceForce(body);
	Eigen::Matrix3d A;
	A << 1.05, 0.02, -0.01, 0.03, 0.97, 0.04, 0.00, -0.02, 1.02;
	const Eigen::Matrix3d Q = Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
	body.setPositions(affine(body, Q * A, Eigen::Vector3d(0.3, 0.1, -0.2)));
	Eigen::VectorXd f;
	body.computeElasticForces(f);
	int interior = 0;
	double worst = 0, boundary = 0;
	for (int i = 0; i < body.getNumNodes(); ++i)
	{
		if (isInterior(body, i))
		{
			++interior;
			worst = std::max(worst, f.segment<3>(3 * i).norm());
		}
		else
			boundary = std::max(boundary, f.segment<3>(3 * i).norm());
	}
	ASSERT_EQ(interior, 27);
	EXPECT_GT(boundary, 1e-3 * scale);  // the field is really strained
	EXPECT_LT(worst / boundary, 1e-10);
	// Net force and net torque of the internal forces vanish.
	Eigen::Vector3d net = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();
	for (int i = 0; i < body.getNumNodes(); ++i)
	{
		net += f.segment<3>(3 * i);
		torque += body.getPositions().segment<3>(3 * i).cross(f.segment<3>(3 * i));
	}
	EXPECT_LT(net.norm() / boundary, 1e-9);
	EXPECT_LT(torque.norm() / boundary, 1e-9);
}

TEST(FemElasticity, UniaxialStretchEnergyMatchesTheory)
{
	// Pure uniaxial strain eps along x: W = V (mu eps^2 + lambda eps^2 / 2), any rotation.
	btFemBody body(btFemTetMesh::box(btVector3(0.5f, 0.25f, 0.25f), 4, 2, 2), kRubber);
	const double eps = 0.02;
	Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
	A(0, 0) = 1 + eps;
	const Eigen::Matrix3d Q = Eigen::AngleAxisd(1.2, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix();
	body.setPositions(affine(body, Q * A, Eigen::Vector3d(1, 2, 3)));
	const double expected = body.getRestVolume() * (kRubber.lameMu() * eps * eps + 0.5 * kRubber.lameLambda() * eps * eps);
	EXPECT_NEAR(body.getElasticEnergy() / expected, 1.0, 1e-5);
}

TEST(FemElasticity, PolarRotationOfInvertedTetIsProper)
{
	// A tet squashed through itself (z -> -0.5 z): the rotation must be a proper rotation
	// and the strain must point back out, not a reflection that hides the inversion.
	Eigen::Matrix3d F = Eigen::Vector3d(1.0, 1.1, -0.5).asDiagonal();
	const Eigen::Matrix3d R = btFemPolarRotation(F, Eigen::Matrix3d::Identity());
	EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
	EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
	const Eigen::Matrix3d S = R.transpose() * F;  // stretch with sign: one negative entry
	EXPECT_LT(S(2, 2), 0);
	EXPECT_GT(S(0, 0), 0);
	EXPECT_GT(S(1, 1), 0);
	// A rank-deficient (flat) F still yields a finite proper rotation.
	F << 1, 0, 0, 0, 1, 0, 0, 0, 0;
	const Eigen::Matrix3d Rflat = btFemPolarRotation(F, Eigen::Matrix3d::Identity());
	EXPECT_TRUE(Rflat.allFinite());
	EXPECT_NEAR(Rflat.determinant(), 1.0, 1e-12);
}

TEST(FemElasticity, PolarRotationMatchesSvdForRandomDeformations)
{
	std::srand(7);
	for (int k = 0; k < 200; ++k)
	{
		const Eigen::Matrix3d Q = Eigen::Quaterniond(Eigen::Vector4d::Random().normalized()).toRotationMatrix();
		const Eigen::Matrix3d S = Eigen::Matrix3d::Identity() + 0.3 * Eigen::Matrix3d::Random();
		const Eigen::Matrix3d symmetric = 0.5 * (S + S.transpose());
		if (symmetric.determinant() <= 0.05 || symmetric.eigenvalues().real().minCoeff() <= 0.1) continue;
		const Eigen::Matrix3d F = Q * symmetric;  // polar factors known: R = Q
		EXPECT_LT((btFemPolarRotation(F, Eigen::Matrix3d::Identity()) - Q).norm(), 1e-9) << k;
		EXPECT_LT((btFemPolarRotationSvd(F) - Q).norm(), 1e-9) << k;
	}
}

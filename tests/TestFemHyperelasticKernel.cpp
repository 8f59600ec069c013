// The hyperelastic kernels (stable neo-Hookean, fixed corotated) one tet at a time: the stress
// is the energy's gradient, the eigensystem's derivative is the stress's gradient, the projected
// stiffness is positive semi-definite, the rest response is linear elasticity's, and a bar in
// uniaxial stretch and compression to 50 % carries each model's closed-form nominal stress.
#include "FemTestUtil.h"
#include "FemHyperelasticTheory.h"

#include "material/btFemHyperelasticKernel.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <cmath>
#include <random>

namespace
{
const btFemMaterialModel kModels[] = {btFemMaterialModel::StableNeoHookean, btFemMaterialModel::FixedCorotated};
const double kLambda = 5.77e5, kMu = 3.85e5;  // E = 1e6 Pa, nu = 0.3

/// Deformation gradients to test at: stretched, sheared, rotated, nearly flat and inverted.
std::vector<Eigen::Matrix3d> sampleDeformations()
{
	std::mt19937 rng(7);
	std::uniform_real_distribution<double> u(-0.4, 0.4);
	std::vector<Eigen::Matrix3d> out;
	for (int k = 0; k < 40; ++k)
	{
		Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
		for (int i = 0; i < 9; ++i) F.data()[i] += u(rng);
		if (k % 4 == 3) F.col(2) *= -0.3;   // inverted
		if (k % 7 == 5) F.col(1) *= 0.05;   // nearly flat
		out.push_back(F);
	}
	return out;
}

double numericalDerivative(btFemMaterialModel model, const Eigen::Matrix3d& F, int entry)
{
	const double step = 1e-6;
	Eigen::Matrix3d plus = F, minus = F;
	plus.data()[entry] += step;
	minus.data()[entry] -= step;
	return (btFemHyperelastic::energyDensity(model, kLambda, kMu, plus) - btFemHyperelastic::energyDensity(model, kLambda, kMu, minus)) / (2 * step);
}
}  // namespace

TEST(FemHyperelasticKernel, StressIsTheEnergyGradient)
{
	for (btFemMaterialModel model : kModels)
		for (const Eigen::Matrix3d& F : sampleDeformations())
		{
			const Eigen::Matrix3d P = btFemHyperelastic::firstPiolaStress(model, kLambda, kMu, F);
			for (int entry = 0; entry < 9; ++entry)
				EXPECT_NEAR(P.data()[entry], numericalDerivative(model, F, entry), 1e-6 * (P.norm() + kMu))
					<< btFemMaterialModelName(model) << " entry " << entry << "\nF =\n" << F;
		}
}

TEST(FemHyperelasticKernel, EigensystemIsTheStressGradient)
{
	const double step = 1e-6;
	for (btFemMaterialModel model : kModels)
		for (const Eigen::Matrix3d& F : sampleDeformations())
		{
			const Eigen::Matrix<double, 9, 9> H = btFemHyperelastic::stressDerivative(model, kLambda, kMu, F, false);
			for (int entry = 0; entry < 9; ++entry)
			{
				Eigen::Matrix3d plus = F, minus = F;
				plus.data()[entry] += step;
				minus.data()[entry] -= step;
				const Eigen::Matrix3d dP = (btFemHyperelastic::firstPiolaStress(model, kLambda, kMu, plus) -
											btFemHyperelastic::firstPiolaStress(model, kLambda, kMu, minus)) / (2 * step);
				const Eigen::Map<const Eigen::Matrix<double, 9, 1>> column(dP.data());
				EXPECT_LT((H.col(entry) - column).norm(), 1e-5 * (H.norm() + kMu)) << btFemMaterialModelName(model) << " entry " << entry << "\nF =\n" << F;
			}
		}
}

TEST(FemHyperelasticKernel, ProjectedStiffnessIsPositiveSemiDefinite)
{
	btFemTetMesh mesh = btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1);
	const std::shared_ptr<const btFemSharedSettings> shared = btFemSharedSettings::create(mesh, btFemMaterial(1e6f, 0.3f, 1000));
	const btFemTetRestData& t = shared->m_tets[0];
	int indefinite = 0;
	for (btFemMaterialModel model : kModels)
		for (const Eigen::Matrix3d& F : sampleDeformations())
		{
			btFemHyperelastic::Linearisation lin;
			btFemHyperelastic::linearise(model, kLambda, kMu, F, t.m_gradients, t.m_volume, lin);
			EXPECT_LT((lin.m_stiffness - lin.m_stiffness.transpose()).norm(), 1e-12 * lin.m_stiffness.norm());
			const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>> es(lin.m_stiffness);
			EXPECT_GT(es.eigenvalues().minCoeff(), -1e-10 * es.eigenvalues().maxCoeff()) << btFemMaterialModelName(model) << "\nF =\n" << F;
			const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> raw(btFemHyperelastic::stressDerivative(model, kLambda, kMu, F, false));
			indefinite += raw.eigenvalues().minCoeff() < 0;
		}
	EXPECT_GT(indefinite, 10) << "the samples include deformations whose own Hessian is indefinite";
}

TEST(FemHyperelasticKernel, RestResponseIsLinearElasticity)
{
	// dP/dF at F = I is the isotropic elasticity tensor lambda I (x) I + mu (I + transpose).
	Eigen::Matrix<double, 9, 9> C = Eigen::Matrix<double, 9, 9>::Zero();
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j < 3; ++j)
		{
			C(i + 3 * i, j + 3 * j) += kLambda;
			C(i + 3 * j, i + 3 * j) += kMu;
			C(i + 3 * j, j + 3 * i) += kMu;
		}
	for (btFemMaterialModel model : kModels)
	{
		const Eigen::Matrix<double, 9, 9> H = btFemHyperelastic::stressDerivative(model, kLambda, kMu, Eigen::Matrix3d::Identity(), true);
		EXPECT_LT((H - C).norm(), 1e-9 * C.norm()) << btFemMaterialModelName(model) << "\n" << H;
		EXPECT_LT(btFemHyperelastic::firstPiolaStress(model, kLambda, kMu, Eigen::Matrix3d::Identity()).norm(), 1e-9 * kMu);
		EXPECT_NEAR(btFemHyperelastic::energyDensity(model, kLambda, kMu, Eigen::Matrix3d::Identity()), 0, 1e-9 * kMu);
	}
}

namespace
{
/// A 1 x 1 x 5 bar along z between rollers: the end faces' nodes held in z at 0 and 5 l, free
/// in x and y (two nodes of the z = 0 face pinned laterally against rigid motion). Newton on
/// the kernels' forces and exact (unprojected) derivatives, in 10 increments of l. Returns the
/// nominal stress: the axial reaction on the far face over the rest area 1 m^2.
double barNominalStress(btFemMaterialModel model, double l, double& lateralStretch)
{
	btFemTetMesh mesh = btFemTetMesh::box(btVector3(0.5f, 0.5f, 2.5f), 2, 2, 10);
	mesh.translate(btVector3(0, 0, 2.5f));
	btFemMaterial material(1e6f, 0.3f, 1000);
	const std::shared_ptr<const btFemSharedSettings> owner = btFemSharedSettings::create(mesh, material);
	const btFemSharedSettings& shared = *owner;
	const int n = mesh.getNumNodes();
	std::vector<unsigned char> held(size_t(3 * n), 0);
	std::vector<int> farFace;
	for (int i = 0; i < n; ++i)
	{
		const Eigen::Vector3d X = shared.m_restPositions[size_t(i)];
		if (std::abs(X.z()) < 1e-6) held[size_t(3 * i + 2)] = 1;
		if (std::abs(X.z() - 5) < 1e-6)
		{
			held[size_t(3 * i + 2)] = 1;
			farFace.push_back(i);
		}
		if (std::abs(X.z()) < 1e-6 && std::abs(X.x()) < 1e-6 && std::abs(X.y()) < 1e-6) held[size_t(3 * i)] = held[size_t(3 * i + 1)] = 1;
		if (std::abs(X.z()) < 1e-6 && std::abs(X.x()) < 1e-6 && std::abs(X.y() - 0.5) < 1e-6) held[size_t(3 * i)] = 1;
	}
	Eigen::VectorXd x(3 * n);
	for (int i = 0; i < n; ++i) x.segment<3>(3 * i) = shared.m_restPositions[size_t(i)];
	Eigen::VectorXd f(3 * n);
	Eigen::MatrixXd K(3 * n, 3 * n);
	auto evaluate = [&]() {
		f.setZero();
		K.setZero();
		for (const btFemTetRestData& t : shared.m_tets)
		{
			Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
			for (int a = 0; a < 4; ++a) F += x.segment<3>(3 * t.m_nodes[size_t(a)]) * t.m_gradients.col(a).transpose();
			const Eigen::Matrix3d P = btFemHyperelastic::firstPiolaStress(model, t.m_lambda, t.m_mu, F);
			const Eigen::Matrix<double, 9, 9> H = btFemHyperelastic::stressDerivative(model, t.m_lambda, t.m_mu, F, false);
			for (int a = 0; a < 4; ++a)
			{
				f.segment<3>(3 * t.m_nodes[size_t(a)]) -= t.m_volume * P * t.m_gradients.col(a);
				for (int b = 0; b < 4; ++b)
					for (int i = 0; i < 3; ++i)
						for (int j = 0; j < 3; ++j)
						{
							double k = 0;
							for (int p = 0; p < 3; ++p)
								for (int q = 0; q < 3; ++q) k += H(i + 3 * p, j + 3 * q) * t.m_gradients(p, a) * t.m_gradients(q, b);
							K(3 * t.m_nodes[size_t(a)] + i, 3 * t.m_nodes[size_t(b)] + j) += t.m_volume * k;
						}
			}
		}
	};
	for (int increment = 1; increment <= 10; ++increment)
	{
		const double stretch = 1 + (l - 1) * increment / 10.0;
		for (int i = 0; i < n; ++i) x[3 * i + 2] = shared.m_restPositions[size_t(i)].z() * stretch;  // start from the axial stretch
		for (int iteration = 0; iteration < 30; ++iteration)
		{
			evaluate();
			Eigen::VectorXd r = f;
			for (int d = 0; d < 3 * n; ++d)
				if (held[size_t(d)]) r[d] = 0;
			if (r.norm() < 1e-9 * kMu) break;
			Eigen::MatrixXd A = K;
			for (int d = 0; d < 3 * n; ++d)
				if (held[size_t(d)])
				{
					A.row(d).setZero();
					A.col(d).setZero();
					A(d, d) = 1;
				}
			x += A.partialPivLu().solve(r);
		}
	}
	evaluate();
	Eigen::VectorXd r = f;
	for (int d = 0; d < 3 * n; ++d)
		if (held[size_t(d)]) r[d] = 0;
	EXPECT_LT(r.norm(), 1e-6 * kMu) << "Newton converged";
	double reaction = 0, width = 0;
	for (int i : farFace) reaction -= f[3 * i + 2];
	for (int i : farFace) width = std::max(width, 2 * std::abs(x[3 * i]));
	lateralStretch = width;
	return reaction;  // the far face's nodes are pulled with -f: the load that holds them
}
}  // namespace

TEST(FemHyperelasticKernel, UniaxialBarCarriesTheClosedFormNominalStress)
{
	const btFemMaterial material(1e6f, 0.3f, 1000);
	for (btFemMaterialModel model : kModels)
		for (double l : {0.5, 0.75, 0.99, 1.01, 1.25, 1.5})
		{
			double lateral = 0;
			const double measured = barNominalStress(model, l, lateral);
			const double theory = uniaxialNominalStress(model, material.lameLambda(), material.lameMu(), l);
			std::printf("%-18s stretch %.2f: nominal stress %.6g Pa, closed form %.6g Pa, lateral stretch %.4f\n", btFemMaterialModelName(model), l,
						measured, theory, lateral);
			EXPECT_NEAR(measured, theory, 0.01 * std::abs(theory)) << btFemMaterialModelName(model) << " at stretch " << l;
			if (std::abs(l - 1) < 0.02)
				EXPECT_NEAR(measured, material.m_youngsModulus * (l - 1), 0.02 * material.m_youngsModulus * std::abs(l - 1)) << "small-strain limit E eps";
		}
}

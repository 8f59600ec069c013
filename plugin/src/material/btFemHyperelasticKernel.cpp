#include "btFemHyperelasticKernel.h"

#include "btFemIsotropicEnergy.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

namespace btFemHyperelastic
{
void signedSvd(const Eigen::Matrix3d& F, Eigen::Matrix3d& U, Eigen::Vector3d& s, Eigen::Matrix3d& V)
{
	if (!F.allFinite())
	{
		// No decomposition of a non-finite F: NaN through, for the step's finiteness checks to name.
		U.setIdentity();
		V.setIdentity();
		s.setConstant(std::numeric_limits<double>::quiet_NaN());
		return;
	}
	Eigen::JacobiSVD<Eigen::Matrix3d> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
	U = svd.matrixU();
	V = svd.matrixV();
	// diag(U^T F V) rather than svd.singularValues(): the same numbers to rounding, and g++ 12
	// cannot see that the latter is set (-Wmaybe-uninitialized inside Eigen).
	s = (U.transpose() * F * V).diagonal();
	// A reflection in U or V goes into the smallest singular value: the rotations stay proper
	// and the sign of det F shows in s_2 (Irving et al. 2004's invertible elements).
	if (U.determinant() < 0)
	{
		U.col(2) *= -1;
		s[2] *= -1;
	}
	if (V.determinant() < 0)
	{
		V.col(2) *= -1;
		s[2] *= -1;
	}
}

namespace
{
/// One eigenpair of dP/dF: the mode U M V^T (M in the singular frame, |M| = 1) and its eigenvalue.
struct Mode
{
	Eigen::Matrix3d m_frame;  ///< M
	double m_value;           ///< eigenvalue
};

/// The nine modes of an isotropic energy at singular values s: three scaling modes diag(z) from
/// the eigenvectors z of d2Psi/ds2, and the twist and flip of each singular pair.
template <class Energy>
void modes(const Energy& energy, const Eigen::Vector3d& s, Mode out[9])
{
	Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> scaling;
	scaling.computeDirect(energy.hessian(s));
	for (int k = 0; k < 3; ++k)
	{
		out[k].m_frame = scaling.eigenvectors().col(k).asDiagonal();
		out[k].m_value = scaling.eigenvalues()[k];
	}
	static const int kPairs[3][3] = {{0, 1, 2}, {0, 2, 1}, {1, 2, 0}};
	const double r = std::sqrt(0.5);
	for (int p = 0; p < 3; ++p)
	{
		const int i = kPairs[p][0], j = kPairs[p][1], k = kPairs[p][2];
		Mode& twist = out[3 + 2 * p];
		Mode& flip = out[4 + 2 * p];
		twist.m_frame.setZero();
		twist.m_frame(i, j) = r;
		twist.m_frame(j, i) = -r;
		twist.m_value = energy.twist(s, i, j, k);
		flip.m_frame.setZero();
		flip.m_frame(i, j) = r;
		flip.m_frame(j, i) = r;
		flip.m_value = energy.flip(s, i, j, k);
	}
}

template <class Energy>
void lineariseWith(const Energy& energy, const Eigen::Matrix3d& F, const Eigen::Matrix<double, 3, 4>& gradients, double volume, Linearisation& out)
{
	Eigen::Matrix3d U, V;
	Eigen::Vector3d s;
	signedSvd(F, U, s, V);
	out.m_energyDensity = energy.energy(s);
	out.m_stress = U * energy.gradient(s).asDiagonal() * V.transpose();
	// K = V sum_m max(value_m, 0) w_m w_m^T, w_m's corner a = (U M_m V^T) b_a: the tet's part of
	// the Hessian, mode by mode, with the modes that would make it indefinite left out.
	Mode all[9];
	modes(energy, s, all);
	const Eigen::Matrix<double, 3, 4> c = V.transpose() * gradients;
	out.m_stiffness.setZero();
	for (const Mode& m : all)
	{
		if (!(m.m_value > 0)) continue;
		Eigen::Matrix<double, 3, 4> w = U * (m.m_frame * c);
		const Eigen::Map<const Eigen::Matrix<double, 12, 1>> column(w.data());
		out.m_stiffness.selfadjointView<Eigen::Lower>().rankUpdate(column, volume * m.m_value);
	}
	out.m_stiffness.triangularView<Eigen::StrictlyUpper>() = out.m_stiffness.transpose();
}

template <class Energy>
Eigen::Matrix<double, 9, 9> derivativeWith(const Energy& energy, const Eigen::Matrix3d& F, bool project)
{
	Eigen::Matrix3d U, V;
	Eigen::Vector3d s;
	signedSvd(F, U, s, V);
	Mode all[9];
	modes(energy, s, all);
	Eigen::Matrix<double, 9, 9> H = Eigen::Matrix<double, 9, 9>::Zero();
	for (const Mode& m : all)
	{
		const double value = project ? std::max(m.m_value, 0.0) : m.m_value;
		Eigen::Matrix3d Q = U * m.m_frame * V.transpose();
		const Eigen::Map<const Eigen::Matrix<double, 9, 1>> q(Q.data());
		H += value * q * q.transpose();
	}
	return H;
}

template <class Result, class Call>
Result withEnergy(btFemMaterialModel model, double lambda, double mu, Call call)
{
	if (model == btFemMaterialModel::FixedCorotated) return call(btFemFixedCorotatedEnergy(lambda, mu));
	return call(btFemStableNeoHookeanEnergy(lambda, mu));
}
}  // namespace

double energyDensity(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F)
{
	if (model == btFemMaterialModel::StableNeoHookean) return btFemStableNeoHookeanEnergy(lambda, mu).energyOfF(F);
	Eigen::Matrix3d U, V;
	Eigen::Vector3d s;
	signedSvd(F, U, s, V);
	return btFemFixedCorotatedEnergy(lambda, mu).energy(s);
}

Eigen::Matrix3d firstPiolaStress(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F)
{
	Eigen::Matrix3d U, V;
	Eigen::Vector3d s;
	signedSvd(F, U, s, V);
	return withEnergy<Eigen::Matrix3d>(model, lambda, mu, [&](const auto& energy) -> Eigen::Matrix3d {
		return U * energy.gradient(s).asDiagonal() * V.transpose();
	});
}

void linearise(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F, const Eigen::Matrix<double, 3, 4>& gradients,
			   double volume, Linearisation& out)
{
	withEnergy<int>(model, lambda, mu, [&](const auto& energy) {
		lineariseWith(energy, F, gradients, volume, out);
		return 0;
	});
}

Eigen::Matrix<double, 9, 9> stressDerivative(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F, bool project)
{
	return withEnergy<Eigen::Matrix<double, 9, 9>>(model, lambda, mu, [&](const auto& energy) { return derivativeWith(energy, F, project); });
}
}  // namespace btFemHyperelastic

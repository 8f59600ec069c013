#include "btFemHyperelasticKernel.h"

#include "btFemIsotropicEnergy.h"
#include "btFemCofactor.h"
#include "btFemRotation.h"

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
/// Cyclic Jacobi on the symmetric A (in the frame V), rotating V along: V^T C V -> diagonal.
/// Converged when the off-diagonal part is below 1e-12 of A's norm: the singular values then
/// carry a relative error of about 1e-12 and U's columns are orthogonal to that.
bool jacobiDiagonalise(Eigen::Matrix3d& A, Eigen::Matrix3d& V)
{
	static const int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
	for (int sweep = 0; sweep < 8; ++sweep)
	{
		const double off = A(0, 1) * A(0, 1) + A(0, 2) * A(0, 2) + A(1, 2) * A(1, 2);
		if (off <= 1e-24 * A.squaredNorm()) return true;
		for (const auto& pair : kPairs)
		{
			const int p = pair[0], q = pair[1];
			if (A(p, q) == 0) continue;
			// Numerical Recipes' rotation: theta = (a_qq - a_pp) / (2 a_pq), the smaller root t.
			const double theta = (A(q, q) - A(p, p)) / (2 * A(p, q));
			const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
			const double c = 1 / std::sqrt(t * t + 1), sn = t * c;
			// A <- J^T A J and V <- V J for the rotation J (J_pp = J_qq = c, J_pq = -J_qp = sn),
			// touching only rows and columns p and q.
			const int r = 3 - p - q;
			const double arp = A(r, p), arq = A(r, q);
			A(p, p) -= t * A(p, q);
			A(q, q) += t * A(p, q);
			A(p, q) = A(q, p) = 0;
			A(r, p) = A(p, r) = c * arp - sn * arq;
			A(r, q) = A(q, r) = sn * arp + c * arq;
			for (int k = 0; k < 3; ++k)
			{
				const double vp = V(k, p), vq = V(k, q);
				V(k, p) = c * vp - sn * vq;
				V(k, q) = sn * vp + c * vq;
			}
		}
	}
	return false;
}

/// Gram-Schmidt on V's columns, the third the cross product of the first two: a proper rotation
/// again after the rounding of many warm starts.
void orthonormalise(Eigen::Matrix3d& V)
{
	V.col(0).normalize();
	V.col(1) -= V.col(0).dot(V.col(1)) * V.col(0);
	V.col(1).normalize();
	V.col(2) = V.col(0).cross(V.col(1));
}
}  // namespace

void warmStartedSvd(const Eigen::Matrix3d& F, Eigen::Matrix3d& U, Eigen::Vector3d& s, Eigen::Matrix3d& V)
{
	const double det = F.determinant(), scale = F.squaredNorm();
	// det F against |F|^3: a flat or inverted tet (or a non-finite F) takes the full SVD.
	if (!(det > 1e-3 * scale * std::sqrt(scale)) || !std::isfinite(scale))
	{
		signedSvd(F, U, s, V);
		return;
	}
	if (!(std::abs(V.determinant() - 1) < 1e-6)) V.setIdentity();
	Eigen::Matrix3d A = V.transpose() * (F.transpose() * F) * V;
	if (!jacobiDiagonalise(A, V))
	{
		signedSvd(F, U, s, V);
		return;
	}
	orthonormalise(V);
	for (int k = 0; k < 3; ++k) s[k] = std::sqrt(std::max(A(k, k), 0.0));
	// U = F V diag(1/s): orthonormal to the Jacobi tolerance (F v_i . F v_j is A's off-diagonal
	// entry), a proper rotation since det F > 0; orthonormalised against rounding.
	U = F * V;
	for (int k = 0; k < 3; ++k) U.col(k) /= s[k];
	orthonormalise(U);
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
void stiffnessWith(const Energy& energy, const Eigen::Matrix3d& F, const Eigen::Matrix<double, 3, 4>& gradients, double volume,
				   Eigen::Matrix<double, 12, 12>& stiffness, Eigen::Matrix3d* frame)
{
	Eigen::Matrix3d U, V;
	Eigen::Vector3d s;
	if (frame)
	{
		V = *frame;
		warmStartedSvd(F, U, s, V);
		*frame = V;
	}
	else
		signedSvd(F, U, s, V);
	// K = V sum_m max(value_m, 0) w_m w_m^T, w_m's corner a = (U M_m V^T) b_a: the tet's part of
	// the Hessian, mode by mode, with the modes that would make it indefinite left out; as one
	// product W W^T of the columns sqrt(V value_m) w_m.
	Mode all[9];
	modes(energy, s, all);
	const Eigen::Matrix<double, 3, 4> c = V.transpose() * gradients;
	Eigen::Matrix<double, 12, 9> W;
	for (int k = 0; k < 9; ++k)
	{
		const Mode& m = all[k];
		if (!(m.m_value > 0))
		{
			W.col(k).setZero();
			continue;
		}
		const Eigen::Matrix<double, 3, 4> w = std::sqrt(volume * m.m_value) * (U * (m.m_frame * c));
		W.col(k) = Eigen::Map<const Eigen::Matrix<double, 12, 1>>(w.data());
	}
	stiffness.noalias() = W.lazyProduct(W.transpose());  // coefficient-wise: fixed 12x9, not a GEMM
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
	// mu sum (s_i - 1)^2 = mu |F - R|^2 with R the proper rotation nearest F (the signed SVD's U V^T).
	const double J = F.determinant();
	return mu * (F - btFemPolarRotation(F, Eigen::Matrix3d::Identity())).squaredNorm() + 0.5 * lambda * (J - 1) * (J - 1);
}

Eigen::Matrix3d firstPiolaStress(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F)
{
	const double J = F.determinant();
	if (model == btFemMaterialModel::StableNeoHookean)
	{
		const btFemStableNeoHookeanEnergy e(lambda, mu);
		return e.m_mu * (1 - 1 / (F.squaredNorm() + 1)) * F + e.m_lambda * (J - e.m_alpha) * btFemCofactor(F);
	}
	return 2 * mu * (F - btFemPolarRotation(F, Eigen::Matrix3d::Identity())) + lambda * (J - 1) * btFemCofactor(F);
}

void projectedStiffness(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F, const Eigen::Matrix<double, 3, 4>& gradients,
						double volume, Eigen::Matrix<double, 12, 12>& stiffness, Eigen::Matrix3d* frame)
{
	withEnergy<int>(model, lambda, mu, [&](const auto& energy) {
		stiffnessWith(energy, F, gradients, volume, stiffness, frame);
		return 0;
	});
}

void linearise(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F, const Eigen::Matrix<double, 3, 4>& gradients,
			   double volume, Linearisation& out, Eigen::Matrix3d* frame)
{
	out.m_energyDensity = energyDensity(model, lambda, mu, F);
	out.m_stress = firstPiolaStress(model, lambda, mu, F);
	projectedStiffness(model, lambda, mu, F, gradients, volume, out.m_stiffness, frame);
}

Eigen::Matrix<double, 9, 9> stressDerivative(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F, bool project)
{
	return withEnergy<Eigen::Matrix<double, 9, 9>>(model, lambda, mu, [&](const auto& energy) { return derivativeWith(energy, F, project); });
}
}  // namespace btFemHyperelastic

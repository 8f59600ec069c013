#ifndef BT_FEM_ISOTROPIC_ENERGY_H
#define BT_FEM_ISOTROPIC_ENERGY_H

// Isotropic strain energy densities Psi as functions of the signed singular values s of the
// deformation gradient F = U diag(s) V^T (U, V rotations; s_2 < 0 for an inverted tet). Each
// energy gives, in closed form, what the projected Hessian needs (Smith, de Goes and Kim 2019,
// "Analytic eigensystems for isotropic distortion energies"): the gradient dPsi/ds, the 3x3
// Hessian d2Psi/ds2 of the scaling modes, and the eigenvalues of the twist and flip modes of
// each singular pair (i, j), (Psi_i + Psi_j) / (s_i + s_j) and (Psi_i - Psi_j) / (s_i - s_j),
// written without those divisions where the energy allows it.
//
// Both are parametrised by the small-strain Lame parameters (lambda, mu) of btFemMaterial: at
// F = I their Hessian is linear elasticity's, so every model has the same small-strain response.

#include <Eigen/Core>
#include <cmath>

/// H_ij += p d2J/ds_i ds_j (= p s_k for i != j, 0 on the diagonal): the second-derivative part of
/// a volume term f(J) with f'(J) = p, J = s_0 s_1 s_2.
inline void btFemAddVolumeCurvature(Eigen::Matrix3d& H, double p, const Eigen::Vector3d& s)
{
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j < 3; ++j)
			if (i != j) H(i, j) += p * s[3 - i - j];
}

/// Stable neo-Hookean (Smith, de Goes and Kim 2018, eq. 14):
///   Psi = mu'/2 (I_C - 3) + lambda'/2 (J - alpha)^2 - mu'/2 log(I_C + 1) - Psi(I),
/// I_C = |F|^2, J = det F, with mu' = 4/3 mu, lambda' = lambda + 5/6 mu (its rest Hessian is
/// then linear elasticity's) and alpha = 1 + 3/4 mu'/lambda' (P(I) = 0). Finite and smooth for
/// every F, inverted or flat: J enters as a polynomial, never as log J.
struct btFemStableNeoHookeanEnergy
{
	double m_mu;          ///< mu' (Pa)
	double m_lambda;      ///< lambda' (Pa)
	double m_alpha;       ///< the rest volume ratio's shift that makes the rest state stress-free
	double m_restEnergy;  ///< the energy's value at F = I, taken off so that Psi(I) = 0

	btFemStableNeoHookeanEnergy(double lameLambda, double lameMu)
		: m_mu(4.0 / 3.0 * lameMu), m_lambda(lameLambda + 5.0 / 6.0 * lameMu), m_alpha(1 + 0.75 * m_mu / m_lambda),
		  m_restEnergy(0.5 * m_lambda * (1 - m_alpha) * (1 - m_alpha) - 0.5 * m_mu * std::log(4.0))
	{
	}

	/// From F directly (no SVD): what a line search evaluates.
	double energyOfF(const Eigen::Matrix3d& F) const { return energyOf(F.squaredNorm(), F.determinant()); }
	double energy(const Eigen::Vector3d& s) const { return energyOf(s.squaredNorm(), s.prod()); }
	Eigen::Vector3d gradient(const Eigen::Vector3d& s) const
	{
		const double ic = s.squaredNorm(), J = s.prod();
		const double c = m_mu * (1 - 1 / (ic + 1)), p = m_lambda * (J - m_alpha);
		return Eigen::Vector3d(c * s[0] + p * s[1] * s[2], c * s[1] + p * s[0] * s[2], c * s[2] + p * s[0] * s[1]);
	}
	Eigen::Matrix3d hessian(const Eigen::Vector3d& s) const
	{
		const double ic = s.squaredNorm(), J = s.prod(), q = ic + 1;
		const Eigen::Vector3d dJ(s[1] * s[2], s[0] * s[2], s[0] * s[1]);
		Eigen::Matrix3d H = (2 * m_mu / (q * q)) * s * s.transpose() + m_lambda * dJ * dJ.transpose();
		H.diagonal().array() += m_mu * (1 - 1 / q);
		const double p = m_lambda * (J - m_alpha);
		btFemAddVolumeCurvature(H, p, s);
		return H;
	}
	/// Pair (i, j) with k the third index.
	double twist(const Eigen::Vector3d& s, int, int, int k) const { return shear(s) + m_lambda * (s.prod() - m_alpha) * s[k]; }
	double flip(const Eigen::Vector3d& s, int, int, int k) const { return shear(s) - m_lambda * (s.prod() - m_alpha) * s[k]; }

private:
	double energyOf(double ic, double J) const
	{
		return 0.5 * m_mu * (ic - 3) + 0.5 * m_lambda * (J - m_alpha) * (J - m_alpha) - 0.5 * m_mu * std::log(ic + 1) - m_restEnergy;
	}
	double shear(const Eigen::Vector3d& s) const { return m_mu * (1 - 1 / (s.squaredNorm() + 1)); }
};

/// Fixed corotated (Stomakhin et al. 2012): Psi = mu sum_i (s_i - 1)^2 + lambda/2 (J - 1)^2, i.e.
/// mu |F - R|^2 with R F's rotation: the corotational model's distortion with a volume term in
/// J itself, so it resists collapse and inversion where the linear model's tr(eps) does not.
struct btFemFixedCorotatedEnergy
{
	double m_mu;      ///< mu (Pa)
	double m_lambda;  ///< lambda (Pa)

	btFemFixedCorotatedEnergy(double lameLambda, double lameMu) : m_mu(lameMu), m_lambda(lameLambda) {}

	double energy(const Eigen::Vector3d& s) const
	{
		const double J = s.prod();
		return m_mu * (s.array() - 1).square().sum() + 0.5 * m_lambda * (J - 1) * (J - 1);
	}
	Eigen::Vector3d gradient(const Eigen::Vector3d& s) const
	{
		const double p = m_lambda * (s.prod() - 1);
		return Eigen::Vector3d(2 * m_mu * (s[0] - 1) + p * s[1] * s[2], 2 * m_mu * (s[1] - 1) + p * s[0] * s[2], 2 * m_mu * (s[2] - 1) + p * s[0] * s[1]);
	}
	Eigen::Matrix3d hessian(const Eigen::Vector3d& s) const
	{
		const Eigen::Vector3d dJ(s[1] * s[2], s[0] * s[2], s[0] * s[1]);
		Eigen::Matrix3d H = m_lambda * dJ * dJ.transpose();
		H.diagonal().array() += 2 * m_mu;
		const double p = m_lambda * (s.prod() - 1);
		btFemAddVolumeCurvature(H, p, s);
		return H;
	}
	/// 2 mu (1 - 2 / (s_i + s_j)) + lambda (J - 1) s_k: unbounded below as s_i + s_j -> 0 (a
	/// tet folding through a pair of axes); the projection clamps it to 0 there.
	double twist(const Eigen::Vector3d& s, int i, int j, int k) const
	{
		const double sum = std::max(s[i] + s[j], 1e-12);
		return 2 * m_mu * (1 - 2 / sum) + m_lambda * (s.prod() - 1) * s[k];
	}
	double flip(const Eigen::Vector3d& s, int, int, int k) const { return 2 * m_mu - m_lambda * (s.prod() - 1) * s[k]; }
};

#endif

#ifndef FEM_HYPERELASTIC_THEORY_H
#define FEM_HYPERELASTIC_THEORY_H

// Closed-form uniaxial response of each material model, written out from its energy here (not
// taken from the kernels): the reference the hyperelastic tests compare against.
#include <BulletFEM/btFemMaterial.h>

/// Nominal (first Piola-Kirchhoff) axial stress of uniaxial stretch l, lateral faces free, for
/// small-strain Lame parameters lambda, mu: P_zz at F = diag(a, a, l), with the lateral stretch a
/// the root of P_xx(a) = 0 (bisection). The corotational model's is E (l - 1) (linear in its strain).
inline double uniaxialNominalStress(btFemMaterialModel model, double lambda, double mu, double l)
{
	if (model == btFemMaterialModel::Corotational) return mu * (3 * lambda + 2 * mu) / (lambda + mu) * (l - 1);
	auto stresses = [&](double a, double& pxx, double& pzz) {
		const double J = a * a * l;
		if (model == btFemMaterialModel::StableNeoHookean)
		{
			// mu'/2 (I_C - 3) + lambda'/2 (J - alpha)^2 - mu'/2 log(I_C + 1)
			const double m = 4.0 / 3.0 * mu, L = lambda + 5.0 / 6.0 * mu, alpha = 1 + 0.75 * m / L, ic = 2 * a * a + l * l;
			const double shear = m * (1 - 1 / (ic + 1));
			pxx = shear * a + L * (J - alpha) * a * l;
			pzz = shear * l + L * (J - alpha) * a * a;
		}
		else
		{
			// mu sum (s_i - 1)^2 + lambda/2 (J - 1)^2
			pxx = 2 * mu * (a - 1) + lambda * (J - 1) * a * l;
			pzz = 2 * mu * (l - 1) + lambda * (J - 1) * a * a;
		}
	};
	double lo = 0.2, hi = 2.0, pxx = 0, pzz = 0;
	for (int k = 0; k < 200; ++k)
	{
		const double mid = 0.5 * (lo + hi);
		stresses(mid, pxx, pzz);
		(pxx > 0 ? hi : lo) = mid;
	}
	stresses(0.5 * (lo + hi), pxx, pzz);
	return pzz;
}

#endif

#include "btFemRotation.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

Eigen::Matrix3d btFemPolarRotationSvd(const Eigen::Matrix3d& F)
{
	if (!F.allFinite()) return Eigen::Matrix3d::Identity();
	Eigen::JacobiSVD<Eigen::Matrix3d> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
	Eigen::Matrix3d U = svd.matrixU();
	Eigen::Matrix3d V = svd.matrixV();
	// Singular values are sorted descending: column 2 is the smallest. Flipping it in U or V
	// (and so the sign of sigma_3) turns a reflection into the nearest proper rotation.
	if (U.determinant() < 0) U.col(2) *= -1;
	if (V.determinant() < 0) V.col(2) *= -1;
	return U * V.transpose();
}

namespace
{
/// X^-T from cofactors (det > 0 on every path that calls it).
inline Eigen::Matrix3d inverseTranspose(const Eigen::Matrix3d& X, double& det)
{
	Eigen::Matrix3d C;
	C.col(0) = X.col(1).cross(X.col(2));
	C.col(1) = X.col(2).cross(X.col(0));
	C.col(2) = X.col(0).cross(X.col(1));
	det = X.col(0).dot(C.col(0));
	return C * (1 / det);
}
}  // namespace

Eigen::Matrix3d btFemPolarRotation(const Eigen::Matrix3d& F, const Eigen::Matrix3d& guess)
{
	const double scale2 = F.squaredNorm();
	if (!(scale2 > 0) || !std::isfinite(scale2)) return guess.allFinite() ? guess : Eigen::Matrix3d::Identity();
	const double scale = std::sqrt(scale2);
	// det relative to the size of F: a tet flattened to under ~1 % of its volume (or inverted)
	// has an ill-conditioned polar decomposition; take the SVD path.
	const double relativeDet = F.determinant() / (scale2 * scale / (3.0 * std::sqrt(3.0)));
	if (relativeDet < 1e-2) return btFemPolarRotationSvd(F);

	// Newton's polar iteration X <- (g X + (g X)^-T) / 2 converges quadratically to the rotation
	// for any well-conditioned F (3-5 steps at the strains of a simulation, each a handful of
	// cross products), independent of how far F is rotated, so it needs no warm start. The
	// Frobenius scaling g (Higham 1986) speeds up the first steps at large stretch. Norms are
	// compared squared (no square roots in the loop).
	Eigen::Matrix3d X = F * (std::sqrt(3.0) / scale);
	for (int iteration = 0; iteration < 30; ++iteration)
	{
		double det = 0;
		const Eigen::Matrix3d Y = inverseTranspose(X, det);
		if (!(det > 0)) break;
		const double change2 = (X - Y).squaredNorm();
		double step2;
		if (change2 > 1e-4)
		{
			const double gamma = std::sqrt(std::sqrt(Y.squaredNorm() / X.squaredNorm()));
			const Eigen::Matrix3d next = 0.5 * (gamma * X + Y / gamma);
			step2 = (next - X).squaredNorm();
			X = next;
		}
		else
		{
			// gamma = 1: the step is half the change.
			X = 0.5 * (X + Y);
			step2 = 0.25 * change2;
		}
		// Quadratic convergence: a step s leaves an error of about s^2 / 2, so once s < 1e-5
		// one more step lands at round-off (about s^4 / 8).
		if (step2 < 1e-10)
		{
			X = 0.5 * (X + inverseTranspose(X, det));
			return X;
		}
	}
	return btFemPolarRotationSvd(F);
}

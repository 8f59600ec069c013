#ifndef BT_FEM_CONJUGATE_GRADIENT_H
#define BT_FEM_CONJUGATE_GRADIENT_H

#include "btFemBlockMatrix.h"
#include "btFemTwoLevelPreconditioner.h"

#include <Eigen/Core>
#include <vector>

/// Outcome of one conjugate-gradient solve.
struct btFemCgResult
{
	int m_iterations = 0;       ///< iterations used
	double m_residual = 0;      ///< |r| / max(|b|, referenceNorm) at exit (0 when b = 0)
	bool m_converged = true;    ///< tolerance reached
	int m_coarseDofs = 0;       ///< unknowns of the coarse level (0: block Jacobi only)
	double m_setupSeconds = 0;  ///< time building the preconditioner
};

/// What to solve to and how.
struct btFemCgOptions
{
	int m_maxIterations = 400;
	double m_tolerance = 1e-6;
	/// The residual is measured against max(|b|, referenceNorm): near equilibrium b itself tends
	/// to 0 and a purely relative test would chase round-off.
	double m_referenceNorm = 0;
	/// Absolute floor of the residual norm: a body at rest has forces of round-off size, and
	/// chasing a relative tolerance of those costs the iteration cap for nothing.
	double m_absoluteTolerance = 0;
	/// Target nodes per aggregate of the two-level preconditioner; <= 1: block Jacobi only.
	int m_aggregateSize = 0;
	/// Node positions for the rotation modes of the coarse level (required when m_aggregateSize > 1).
	const Eigen::VectorXd* m_positions = nullptr;
	int m_threads = 1;          ///< 0: all hardware threads
	/// Solves after the one that built it for which the coarse level (P^T A P, its factorisation
	/// and the rotation modes) may be kept instead of rebuilt from A: it stays a valid SPD
	/// preconditioner when A drifts, only a weaker one, so it is rebuilt earlier as soon as a solve
	/// needs clearly more iterations (> 5/4 + 2) than the first one with it. 0: rebuild every solve.
	int m_coarseReuse = 0;
};

/// Scratch of the CG solver, kept between solves to avoid allocation (and the coarse level's
/// aggregates and symbolic factorisation, which only change with the fixed set).
struct btFemCgWorkspace
{
	Eigen::VectorXd m_b, m_r, m_z, m_p, m_q;        ///< filtered rhs, residual, preconditioned residual, direction, A p
	std::vector<Eigen::Matrix3d> m_inverseDiagonal; ///< block-Jacobi part
	btFemTwoLevelPreconditioner m_twoLevel;         ///< coarse level
	bool m_coarseReusable = false;                  ///< m_twoLevel holds a coarse level a later solve may keep
	int m_coarseAge = 0;                            ///< solves it served since it was built
	int m_coarseFirstIterations = -1;               ///< iterations of the first solve with it
	int m_lastIterations = 0;                       ///< iterations of the last solve

	size_t memoryBytes() const;
};

/// Solves A x = b by preconditioned conjugate gradient from the initial x until
/// |r| <= tolerance * max(|b|, referenceNorm). Nodes with fixed[i] != 0 are filtered out (their
/// unknowns are held at 0), which keeps the system symmetric positive definite without penalty
/// terms. Results are bit-identical for any thread count.
btFemCgResult btFemSolveCg(const btFemBlockMatrix& A, const Eigen::VectorXd& b, Eigen::VectorXd& x, const std::vector<unsigned char>& fixed,
						   const btFemCgOptions& options, btFemCgWorkspace& work);

#endif

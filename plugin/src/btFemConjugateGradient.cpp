#include "btFemConjugateGradient.h"

#include "btFemParallel.h"

#include <Eigen/LU>
#include <chrono>
#include <cmath>

namespace
{
void filter(Eigen::VectorXd& v, const std::vector<unsigned char>& fixed)
{
	for (size_t i = 0; i < fixed.size(); ++i)
		if (fixed[i]) v.segment<3>(3 * Eigen::Index(i)).setZero();
}

void buildJacobi(const btFemBlockMatrix& A, const std::vector<unsigned char>& fixed, std::vector<Eigen::Matrix3d>& inverse, int threads)
{
	const int n = A.numRows();
	inverse.resize(size_t(n));
	btFemParallel::forRange(threads, n, [&](Eigen::Index first, Eigen::Index last) {
		for (Eigen::Index i = first; i < last; ++i)
		{
			const Eigen::Matrix3d& d = A.block(A.pattern().m_diagonal[size_t(i)]);
			bool invertible = false;
			Eigen::Matrix3d inv;
			double det = 0;
			d.computeInverseAndDetWithCheck(inv, det, invertible, 1e-300);
			if (fixed[size_t(i)] || !invertible || !inv.allFinite())
				inverse[size_t(i)].setZero();
			else
				inverse[size_t(i)] = inv;
		}
	});
}

/// z = D^-1 r; returns r . z (summed over fixed node chunks).
double applyJacobiDot(const std::vector<Eigen::Matrix3d>& inverse, const Eigen::VectorXd& r, Eigen::VectorXd& z, int threads)
{
	const Eigen::Index n = Eigen::Index(inverse.size());
	z.resize(r.size());
	return btFemParallel::sumOverNodeChunks(threads, n, [&](Eigen::Index first, Eigen::Index last) {
		double dot = 0;
		for (Eigen::Index i = first; i < last; ++i)
		{
			const Eigen::Vector3d zi = inverse[size_t(i)] * r.segment<3>(3 * i);
			z.segment<3>(3 * i) = zi;
			dot += r.segment<3>(3 * i).dot(zi);
		}
		return dot;
	});
}

/// x += alpha p, r -= alpha q in one pass; returns r . r (summed over fixed node chunks).
double updateSolutionAndResidual(int threads, double alpha, const Eigen::VectorXd& p, const Eigen::VectorXd& q, Eigen::VectorXd& x,
								 Eigen::VectorXd& r)
{
	return btFemParallel::sumOverNodeChunks(threads, r.size() / 3, [&](Eigen::Index first, Eigen::Index last) {
		double dot = 0;
		for (Eigen::Index i = first; i < last; ++i)
		{
			x.segment<3>(3 * i) += alpha * p.segment<3>(3 * i);
			const Eigen::Vector3d ri = r.segment<3>(3 * i) - alpha * q.segment<3>(3 * i);
			r.segment<3>(3 * i) = ri;
			dot += ri.squaredNorm();
		}
		return dot;
	});
}
}  // namespace

size_t btFemCgWorkspace::memoryBytes() const
{
	return size_t(m_b.size() + m_r.size() + m_z.size() + m_p.size() + m_q.size()) * sizeof(double) + m_inverseDiagonal.size() * sizeof(Eigen::Matrix3d) +
		   m_twoLevel.memoryBytes();
}

btFemCgResult btFemSolveCg(const btFemBlockMatrix& A, const Eigen::VectorXd& b, Eigen::VectorXd& x, const std::vector<unsigned char>& fixed,
						   const btFemCgOptions& options, btFemCgWorkspace& work)
{
	btFemCgResult result;
	const int threads = btFemParallel::threadsFor(options.m_threads, A.numRows());
	Eigen::VectorXd& r = work.m_r;
	Eigen::VectorXd& z = work.m_z;
	Eigen::VectorXd& p = work.m_p;
	Eigen::VectorXd& q = work.m_q;
	if (x.size() != b.size() || !x.allFinite()) x.setZero(b.size());
	filter(x, fixed);
	work.m_b = b;
	filter(work.m_b, fixed);
	const double bfNorm = std::sqrt(btFemParallel::dot(threads, work.m_b, work.m_b));
	const double bNorm = std::max(bfNorm, options.m_referenceNorm);
	if (!(bfNorm > 0))
	{
		x.setZero();
		return result;
	}
	const auto setupStart = std::chrono::steady_clock::now();
	buildJacobi(A, fixed, work.m_inverseDiagonal, threads);
	// A body of fewer than two aggregates gets only its 6 global rigid modes as coarse space, which
	// block Jacobi resolves in a few iterations anyway: keep such small bodies on plain Jacobi.
	const bool wantTwoLevel = options.m_aggregateSize > 1 && options.m_positions && A.numRows() >= 2 * options.m_aggregateSize;
	const bool reuse = wantTwoLevel && work.m_coarseReusable && work.m_coarseAge < options.m_coarseReuse &&
					   work.m_lastIterations <= work.m_coarseFirstIterations * 5 / 4 + 2 &&
					   work.m_twoLevel.builtFor(A.pattern(), fixed, options.m_aggregateSize);
	bool twoLevel = false;
	if (reuse)
	{
		++work.m_coarseAge;
		twoLevel = true;
	}
	else
	{
		twoLevel = wantTwoLevel && work.m_twoLevel.update(A, *options.m_positions, fixed, options.m_aggregateSize, threads);
		work.m_coarseReusable = twoLevel && options.m_coarseReuse > 0;  // a level built without reuse (solveStatic) stays private
		work.m_coarseAge = 0;
		work.m_coarseFirstIterations = -1;
	}
	if (twoLevel) result.m_coarseDofs = work.m_twoLevel.numCoarseDofs();
	result.m_setupSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - setupStart).count();
	// z = M^-1 r, returning r . z.
	auto precondition = [&](const Eigen::VectorXd& in, Eigen::VectorXd& out) {
		return twoLevel ? work.m_twoLevel.applyDot(work.m_inverseDiagonal, in, out, threads) : applyJacobiDot(work.m_inverseDiagonal, in, out, threads);
	};

	// Fused passes: q = A p with its fixed rows zeroed and p . q; x and r updated with r . r; the
	// preconditioner with r . z. Converged residuals stop before the preconditioner runs again.
	A.multiplyDot(x, q, fixed, threads);
	r = work.m_b - q;  // zero at fixed nodes: b is filtered and q's fixed rows are 0
	double rz = precondition(r, z);
	p = z;
	double rNorm = std::sqrt(btFemParallel::dot(threads, r, r));
	const double stopNorm = std::max(options.m_tolerance * bNorm, options.m_absoluteTolerance);
	while (rNorm > stopNorm && result.m_iterations < options.m_maxIterations)
	{
		const double pq = A.multiplyDot(p, q, fixed, threads);
		if (!(pq > 0)) break;  // lost positive definiteness (or round-off at convergence)
		const double alpha = rz / pq;
		rNorm = std::sqrt(updateSolutionAndResidual(threads, alpha, p, q, x, r));
		++result.m_iterations;
		if (rNorm <= stopNorm || result.m_iterations >= options.m_maxIterations) break;
		const double rzNew = precondition(r, z);
		const double beta = rzNew / rz;
		btFemParallel::forRange(threads, p.size(), [&](Eigen::Index first, Eigen::Index last) {
			p.segment(first, last - first) = z.segment(first, last - first) + beta * p.segment(first, last - first);
		});
		rz = rzNew;
	}
	result.m_residual = rNorm / bNorm;
	result.m_converged = rNorm <= stopNorm;
	if (twoLevel && work.m_coarseFirstIterations < 0) work.m_coarseFirstIterations = result.m_iterations;
	work.m_lastIterations = result.m_iterations;
	if (!x.allFinite())
	{
		x.setZero();
		result.m_converged = false;
	}
	return result;
}

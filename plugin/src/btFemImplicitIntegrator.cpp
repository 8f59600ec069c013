#include "btFemImplicitIntegrator.h"

#include "btFemRotation.h"
#include "btFemTetKernels.h"
#include "material/btFemHyperelasticKernel.h"

#include "btFemParallel.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

namespace
{
using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

/// Steps after the one that built it for which the implicit step keeps CG's coarse level (its
/// rotations change little from one step to the next; see btFemCgOptions::m_coarseReuse).
const int kCoarseReuse = 3;
}  // namespace

btFemImplicitIntegrator::btFemImplicitIntegrator(const btFemSharedSettings& shared) : m_shared(shared), m_elements(shared)
{
	m_matrix.reset(shared.m_pattern);
}

size_t btFemImplicitIntegrator::memoryBytes() const
{
	const size_t vectors = size_t(m_rhs.size() + m_forces.size() + m_dampingForce.size() + m_deltaV.size() + m_previousDeltaV.size() + m_previousDeltaV2.size() + m_extrapolated.size());
	return m_matrix.memoryBytes() + vectors * sizeof(double) + m_cg.memoryBytes() + m_elements.memoryBytes();
}

int btFemImplicitIntegrator::updateRotations(const Eigen::VectorXd& x, std::vector<Eigen::Matrix3d>& rotations, int threads) const
{
	const Eigen::Index numTets = Eigen::Index(m_shared.m_tets.size());
	std::atomic<int> inverted{0};  // an integer count: the order of the additions does not matter
	const int numThreads = btFemParallel::threadsFor(threads, Eigen::Index(m_shared.m_nodeMass.size()));
	btFemParallel::forRange(numThreads, numTets, [&](Eigen::Index first, Eigen::Index last) {
		int count = 0;
		for (Eigen::Index e = first; e < last; ++e)
		{
			const Eigen::Matrix3d F = btFemTetKernels::deformationGradient(m_shared.m_tets[size_t(e)], x);
			if (F.determinant() <= 0) ++count;
			rotations[size_t(e)] = btFemPolarRotation(F, rotations[size_t(e)]);
		}
		inverted += count;
	});
	return inverted;
}

void btFemImplicitIntegrator::elasticForces(const Eigen::VectorXd& x, std::vector<Eigen::Matrix3d>& rotations, Eigen::VectorXd& forces, int threads)
{
	btFemElementPassInput in;
	in.m_positions = &x;
	in.m_threads = threads;
	m_elements.elementPass(in, rotations);
	m_elements.gatherRows(0.0, 0.0, nullptr, &forces, nullptr, threads);
}

void btFemImplicitIntegrator::assemble(const Eigen::VectorXd& x, std::vector<Eigen::Matrix3d>& rotations, double massCoeff, double massDampingCoeff,
									   double stiffCoeff, double stiffDampingCoeff, const Eigen::VectorXd* velocities, double h,
									   Eigen::VectorXd* dampingForce, int threads)
{
	btFemElementPassInput in;
	in.m_velocities = dampingForce ? velocities : nullptr;
	// Hyperelastic tets are linearised at x (their K depends on it); corotational ones read `rotations`.
	if (m_elements.hasHyperelasticTets())
	{
		in.m_linearisationPoint = &x;
		in.m_linearise = true;
	}
	in.m_stiffCoeff = stiffCoeff;
	in.m_stiffDampingCoeff = stiffDampingCoeff;
	in.m_h = h;
	in.m_threads = threads;
	const Eigen::VectorXd* v = in.m_velocities;
	m_elements.elementPass(in, rotations);
	m_elements.gatherRows(massCoeff, massDampingCoeff, &m_matrix, nullptr, v ? dampingForce : nullptr, threads);
	++m_matrixVersion;
	m_assembledStep = -1;
}

void btFemImplicitIntegrator::step(btFemBodyStateView state, double h, const Eigen::Vector3d& gravity, const btFemSolverSettings& settings,
								   btFemStepStats& stats)
{
	prepare(state, h, gravity, settings, stats);
	solveUnconstrained(state, h, settings, stats);
	commit(state, h, m_deltaV);
}

void btFemImplicitIntegrator::prepare(btFemBodyStateView state, double h, const Eigen::Vector3d& gravity, const btFemSolverSettings& settings,
									  btFemStepStats& stats, bool updateRotations, const Eigen::VectorXd* linearisationPoint)
{
	const Eigen::Index numNodes = Eigen::Index(m_shared.m_nodeMass.size());
	const Eigen::VectorXd& x = state.m_positions;
	const Eigen::VectorXd& v = state.m_velocities;
	const int threads = settings.m_numThreads;

	// One pass over the tets (rotations, corner forces and damping forces, rotated gradients),
	// then one over the nodes (matrix rows, summed forces). A = (M + h alpha M) + (h^2 + h beta) K'.
	auto start = Clock::now();
	// With updateRotations, each tet's rotation is advanced by its own spin over the substep: the
	// step is linearised about where the tets are turning to, so a spinning or swinging body's
	// rotations lag its solution by O(h^2) instead of O(h) (the forces stay those of x0 under
	// these rotations; the step system is exact for any R held fixed). Measured: the energy
	// excess of a fast-spinning sphere (stress seed 158) 20 % -> 0 at m_maxRotationLag = 0.05.
	// (The polar rotation of the predicted x0 + h v0 did the same for spins, but a body springing
	// back from a flattened start predicts inverted tets there: seeds 83 and 94 gained 8-21x.)
	btFemElementPassInput in;
	in.m_positions = &x;
	in.m_velocities = &v;
	in.m_updateRotations = updateRotations;
	// Hyperelastic tets: linearised at x at the start of a substep, at x1 when re-linearised
	// there; the system's forces are then the quadratic model's at x (see btFemElementAssembly).
	in.m_linearise = updateRotations || linearisationPoint;
	in.m_linearisationPoint = linearisationPoint;
	in.m_stiffCoeff = h * h;
	in.m_stiffDampingCoeff = h;
	in.m_h = h;
	in.m_threads = threads;
	in.m_spinAhead = h;
	in.m_hold = updateRotations ? settings.m_rotationHold : 0.0;
	in.m_stiffnessHold = settings.m_stiffnessHold;
	int turned = 0;
	const int inverted = m_elements.elementPass(in, state.m_rotations, &turned);
	if (updateRotations) stats.m_numInvertedTets = inverted;  // a re-linearisation keeps the start's count
	stats.m_rotationSeconds = secondsSince(start);

	// No tet turned (beyond m_rotationHold) since the matrix was built for this h: it is the same
	// matrix, and so is its factorisation. A re-linearisation has moved the rotations: built anew.
	const bool sameMatrix = updateRotations && turned == 0 && m_assembledStep == h && m_matrix.numRows() == int(numNodes);
	start = Clock::now();
	m_elements.gatherRows(1.0, h, sameMatrix ? nullptr : &m_matrix, &m_forces, &m_dampingForce, threads);
	if (!sameMatrix)
	{
		++m_matrixVersion;
		m_assembledStep = h;
	}
	if (updateRotations) stats.m_matrixReused = sameMatrix;
	const double elasticNorm = m_forces.norm();
	for (Eigen::Index i = 0; i < numNodes; ++i)
	{
		const double m = m_shared.m_nodeMass[size_t(i)];
		m_forces.segment<3>(3 * i) += m * gravity - m_shared.m_nodeMassDamping[size_t(i)] * v.segment<3>(3 * i);
	}
	m_forces += state.m_externalForces;
	m_forceScale = h * (elasticNorm + m_forces.norm());  // size of the forces, not of their (vanishing) sum
	m_rhs = h * (m_forces - m_dampingForce);
	stats.m_assemblySeconds = secondsSince(start);
}

void btFemImplicitIntegrator::solveUnconstrained(const btFemBodyStateView& state, double h, const btFemSolverSettings& settings, btFemStepStats& stats)
{
	startFromTrend(h, settings);
	solveFromStart(state, h, settings, stats);
}

void btFemImplicitIntegrator::startFromTrend(double, const btFemSolverSettings& settings)
{
	if (!settings.m_warmStart || m_deltaV.size() != m_rhs.size())
	{
		m_deltaV.setZero(m_rhs.size());
		m_lastSolvesConverged = 0;
	}
	else if (m_lastSolvesConverged >= 2)
	{
		// Polynomial extrapolation of the last solutions: dv changes smoothly from step to step
		// (it is ~h a), so 3 dv_{n-1} - 3 dv_{n-2} + dv_{n-3} (or 2 dv_{n-1} - dv_{n-2} with two)
		// starts CG closer than dv_{n-1}. Only from converged solves in a row: a capped one is no
		// trend, and extrapolating one compounds its error.
		if (m_lastSolvesConverged >= 3)
			m_extrapolated = 3 * (m_deltaV - m_previousDeltaV) + m_previousDeltaV2;
		else
			m_extrapolated = 2 * m_deltaV - m_previousDeltaV;
		m_previousDeltaV2.swap(m_previousDeltaV);
		m_previousDeltaV.swap(m_deltaV);
		m_deltaV.swap(m_extrapolated);
	}
	else
	{
		m_previousDeltaV2 = m_previousDeltaV;
		m_previousDeltaV = m_deltaV;
	}
	m_guess = m_deltaV;
}

void btFemImplicitIntegrator::solveFromStart(const btFemBodyStateView& state, double h, const btFemSolverSettings& settings, btFemStepStats& stats)
{
	const auto start = Clock::now();
	const btFemCgResult cg = solveLinear(state, h, settings, stats);
	m_lastSolvesConverged = cg.m_converged ? std::min(m_lastSolvesConverged + 1, 3) : 0;
	stats.m_solveSeconds = secondsSince(start);
}

btFemCgResult btFemImplicitIntegrator::solveLinear(const btFemBodyStateView& state, double h, const btFemSolverSettings& settings, btFemStepStats& stats)
{
	const Eigen::Index numNodes = Eigen::Index(m_shared.m_nodeMass.size());
	btFemCgOptions options;
	options.m_maxIterations = settings.m_maxCgIterations;
	options.m_tolerance = settings.m_cgTolerance;
	options.m_referenceNorm = m_forceScale;
	options.m_absoluteTolerance = minStepMass(h) * std::max(0.0, settings.m_cgVelocityFloor);
	options.m_aggregateSize = settings.m_coarseAggregateSize;
	options.m_positions = &state.m_positions;
	options.m_threads = settings.m_numThreads;
	options.m_coarseReuse = kCoarseReuse;
	const bool directAllowed = numNodes <= settings.m_directFallbackMaxNodes;
	stats.m_directFallback = false;
	btFemCgResult cg;
	// A body whose last solve needed the fallback goes straight to it (its conditioning does not
	// change from one step to the next); every kDirectRetry-th step gives CG another try.
	// A small body may be cheaper to solve exactly (m_directSolveMaxNodes); the choice is kept
	// until a periodic CG try measures again.
	const bool mayChoose = numNodes <= settings.m_directSolveMaxNodes;
	bool solved = false;
	if (mayChoose && m_preferDirect && ++m_directChoices % kProbeCgEvery != 0)
	{
		solved = solveDirect(state.m_fixed, m_forceScale, settings, cg);
		if (solved) m_directStreak = 0;  // the chosen method, not a fallback
	}
	if (!solved && directAllowed && m_directStreak > 0 && m_directStreak % kDirectRetry != 0 && solveDirect(state.m_fixed, m_forceScale, settings, cg))
		++m_directStreak;
	else if (!solved)
	{
		cg = btFemSolveCg(m_matrix, m_rhs, m_deltaV, state.m_fixed, options, m_cg);
		if (!cg.m_converged && directAllowed && solveDirect(state.m_fixed, m_forceScale, settings, cg))
			++m_directStreak;
		else
		{
			m_directStreak = 0;
			if (mayChoose && cg.m_converged) chooseSolver(cg.m_iterations, state.m_fixed);
		}
	}
	stats.m_directFallback = m_directStreak > 0;
	stats.m_cgIterations = cg.m_iterations;
	stats.m_cgResidual = cg.m_residual;
	stats.m_cgConverged = cg.m_converged;
	stats.m_coarseDofs = cg.m_coarseDofs;
	stats.m_cgSetupSeconds = cg.m_setupSeconds;
	return cg;
}

void btFemImplicitIntegrator::relinearise(btFemBodyStateView state, const Eigen::VectorXd& x1, double h, const Eigen::Vector3d& gravity,
										  const btFemSolverSettings& settings, btFemStepStats& stats)
{
	updateRotations(x1, state.m_rotations, settings.m_numThreads);
	prepare(state, h, gravity, settings, stats, false, &x1);
}

double btFemImplicitIntegrator::stepQuadratic(const Eigen::VectorXd& deltaV, const std::vector<unsigned char>& fixed)
{
	const double curvature = m_matrix.multiplyDot(deltaV, m_scratch, fixed);
	double linear = 0;
	for (Eigen::Index i = 0; i < deltaV.size() / 3; ++i)
		if (!fixed[size_t(i)]) linear += m_rhs.segment<3>(3 * i).dot(deltaV.segment<3>(3 * i));
	return 0.5 * curvature - linear;
}

int btFemImplicitIntegrator::refineNonlinear(btFemBodyStateView state, double h, const Eigen::Vector3d& gravity, const btFemSolverSettings& settings,
											 btFemStepStats& stats)
{
	const Eigen::VectorXd x0 = state.m_positions, v0 = state.m_velocities;
	auto positionsOf = [&](const Eigen::VectorXd& dv) {
		Eigen::VectorXd x = x0 + h * v0;
		for (Eigen::Index i = 0; i < x.size() / 3; ++i)
			if (!state.m_fixed[size_t(i)]) x.segment<3>(3 * i) += h * dv.segment<3>(3 * i);
		return x;
	};
	int made = 0;
	Eigen::VectorXd current = m_deltaV, x1 = positionsOf(current);
	const bool hyperelastic = m_elements.hasHyperelasticTets();
	if (hyperelastic && rotationLag(x1, state.m_rotations, settings.m_numThreads) > settings.m_maxRotationLag)
	{
		// The linear step is the energy's second-order model at the substep's start: where the
		// energy stiffens away from there (a hyperelastic body far from rest) it can overshoot
		// by far (stress seed 30019: a box at twice its volume sprang to 1,086 m/s where its
		// energy allows ~200, and the re-linearisations from there diverged). Backtrack it on
		// the true potential first.
		laggingTets(x1, state.m_rotations, kGapLagFraction * settings.m_maxRotationLag, m_gapTets);
		const Eigen::VectorXd zero = Eigen::VectorXd::Zero(current.size());
		double slope = 0;
		for (Eigen::Index i = 0; i < current.size() / 3; ++i)
			if (!state.m_fixed[size_t(i)]) slope -= m_rhs.segment<3>(3 * i).dot(current.segment<3>(3 * i));
		current = backtrack(state, zero, current, nonlinearEnergyGap(positionsOf(zero), state.m_rotations, &m_gapTets), slope, positionsOf);
		x1 = positionsOf(current);
	}
	for (; made < settings.m_maxRelinearisations; ++made)
	{
		if (rotationLag(x1, state.m_rotations, settings.m_numThreads) <= settings.m_maxRotationLag) break;
		// With the rotations of x1 the step system's gradient at `current` is the exact backward
		// Euler residual (the warped force is the corotated energy's gradient), and A stays SPD:
		// its solution is a descent direction of the incremental potential
		//   Phi(dv) = 1/2 dv^T A dv - b^T dv + Psi(x(dv)) - Psi_R(x(dv)),
		// whose exact minimiser is the nonlinear backward Euler step. (A hyperelastic tet's
		// model is re-centred at x1 the same way: its Psi - Psi_R is its energy less its model's.)
		laggingTets(x1, state.m_rotations, kGapLagFraction * settings.m_maxRotationLag, m_gapTets);
		relinearise(state, x1, h, gravity, settings, stats);
		const double phi0 = stepQuadratic(current, state.m_fixed) + nonlinearEnergyGap(x1, state.m_rotations, &m_gapTets);
		m_matrix.multiplyDot(current, m_scratch, state.m_fixed);
		const Eigen::VectorXd gradient = m_scratch - m_rhs;
		m_deltaV = current;
		solveLinear(state, h, settings, stats);
		Eigen::VectorXd direction = m_deltaV - current;
		for (Eigen::Index i = 0; i < direction.size() / 3; ++i)
			if (state.m_fixed[size_t(i)]) direction.segment<3>(3 * i).setZero();
		const double slope = gradient.dot(direction);
		if (!(slope < 0)) break;  // already at the minimiser (to the solver's tolerance)
		if (hyperelastic)
		{
			current = backtrack(state, current, current + direction, phi0, slope, positionsOf);
			x1 = positionsOf(current);
			continue;
		}
		double alpha = 1;
		Eigen::VectorXd trial;
		for (int halving = 0; halving < 20; ++halving, alpha *= 0.5)
		{
			trial = current + alpha * direction;
			x1 = positionsOf(trial);
			const double phi = stepQuadratic(trial, state.m_fixed) + nonlinearEnergyGap(x1, state.m_rotations, &m_gapTets);
			if (phi <= phi0 + 1e-4 * alpha * slope) break;
		}
		current = trial;
	}
	m_deltaV = current;
	stats.m_relinearisations += made;
	return made;
}

template <class PositionsOf>
Eigen::VectorXd btFemImplicitIntegrator::backtrack(const btFemBodyStateView& state, const Eigen::VectorXd& from, const Eigen::VectorXd& to, double phiFrom,
												   double slope, const PositionsOf& positionsOf)
{
	// Armijo on the step from `from` to `to`; where no halving passes (the model's slope is not the
	// potential's away from the linearisation), the lowest trial, or `from` if none is lower.
	Eigen::VectorXd best = from, trial;
	double bestPhi = phiFrom, alpha = 1;
	for (int halving = 0; halving < 20; ++halving, alpha *= 0.5)
	{
		trial = from + alpha * (to - from);
		const double phi = stepQuadratic(trial, state.m_fixed) + nonlinearEnergyGap(positionsOf(trial), state.m_rotations, &m_gapTets);
		if (phi <= phiFrom + 1e-4 * alpha * slope) return trial;
		if (phi < bestPhi)
		{
			bestPhi = phi;
			best = trial;
		}
	}
	return best;
}

namespace
{
/// |axial part of R^T F|: the sine of the rotation still to come for a small strain.
double tetRotationLag(const Eigen::Matrix3d& R, const Eigen::Matrix3d& F)
{
	const Eigen::Matrix3d M = R.transpose() * F;
	return 0.5 * Eigen::Vector3d(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1)).norm();
}
}  // namespace

double btFemImplicitIntegrator::tetLag(size_t e, const Eigen::VectorXd& x, const std::vector<Eigen::Matrix3d>& rotations) const
{
	const Eigen::Matrix3d F = btFemTetKernels::deformationGradient(m_shared.m_tets[e], x);
	return m_elements.isHyperelastic(e) ? m_elements.linearisationLag(e, F) : tetRotationLag(rotations[e], F);
}

double btFemImplicitIntegrator::rotationLag(const Eigen::VectorXd& x, const std::vector<Eigen::Matrix3d>& rotations, int threads) const
{
	const Eigen::Index numTets = Eigen::Index(m_shared.m_tets.size());
	const int numThreads = btFemParallel::threadsFor(threads, Eigen::Index(m_shared.m_nodeMass.size()));
	double lag = 0;  // a maximum: the same whatever order the chunks finish in
	std::mutex guard;
	btFemParallel::forRange(numThreads, numTets, [&](Eigen::Index first, Eigen::Index last) {
		double worst = 0;
		for (Eigen::Index e = first; e < last; ++e)
		{
			// R^T F is symmetric when R is F's polar rotation; its skew part is the rotation
			// still to come.
			worst = std::max(worst, tetLag(size_t(e), x, rotations));
		}
		std::lock_guard<std::mutex> lock(guard);
		lag = std::max(lag, worst);
	});
	return lag;
}

void btFemImplicitIntegrator::laggingTets(const Eigen::VectorXd& x, const std::vector<Eigen::Matrix3d>& rotations, double threshold, std::vector<int>& tets) const
{
	tets.clear();
	for (size_t e = 0; e < m_shared.m_tets.size(); ++e)
		if (m_elements.isHyperelastic(e) || tetLag(e, x, rotations) > threshold) tets.push_back(int(e));
}

double btFemImplicitIntegrator::nonlinearEnergyGap(const Eigen::VectorXd& x, const std::vector<Eigen::Matrix3d>& rotations, const std::vector<int>* tets) const
{
	double sum = 0;
	const size_t count = tets ? tets->size() : m_shared.m_tets.size();
	for (size_t k = 0; k < count; ++k)
	{
		const size_t e = tets ? size_t((*tets)[k]) : k;
		if (m_elements.isHyperelastic(e))
		{
			sum += m_elements.energyGap(e, x);
			continue;
		}
		const btFemTetRestData& t = m_shared.m_tets[e];
		const Eigen::Matrix3d F = btFemTetKernels::deformationGradient(t, x);
		const Eigen::Matrix3d own = btFemPolarRotation(F, rotations[e]);
		sum += btFemTetKernels::energy(t, btFemTetKernels::corotatedStrain(own, F)) - btFemTetKernels::energy(t, btFemTetKernels::corotatedStrain(rotations[e], F));
	}
	return sum;
}

void btFemImplicitIntegrator::chooseSolver(int iterations, const std::vector<unsigned char>& fixed)
{
	m_meanCgIterations = m_meanCgIterations < 0 ? iterations : 0.5 * (m_meanCgIterations + iterations);
	// One CG iteration: the block matrix-vector product (9 multiply-adds a stored block), the
	// block Jacobi preconditioner and a handful of vector updates (about 24 per node).
	const btFemSparsityPattern& pattern = m_matrix.pattern();
	const double perIteration = 9.0 * double(pattern.m_column.size()) + 24.0 * double(pattern.m_diagonal.size());
	const double direct = btFemDirectOperationCount(m_matrix, fixed, m_direct);
	m_preferDirect = direct > 0 && direct < m_meanCgIterations * perIteration;
}

void btFemImplicitIntegrator::commit(btFemBodyStateView state, double h, const Eigen::VectorXd& deltaV)
{
	const Eigen::Index numNodes = state.m_positions.size() / 3;
	for (Eigen::Index i = 0; i < numNodes; ++i)
	{
		if (!state.m_fixed[size_t(i)]) state.m_velocities.segment<3>(3 * i) += deltaV.segment<3>(3 * i);
		state.m_positions.segment<3>(3 * i) += h * state.m_velocities.segment<3>(3 * i);  // fixed nodes follow their prescribed velocity
	}
}

bool btFemImplicitIntegrator::solveDirect(const std::vector<unsigned char>& fixed, double referenceNorm, const btFemSolverSettings& settings, btFemCgResult& cg)
{
	double residual = 0;
	if (!btFemSolveDirect(m_matrix, m_rhs, m_deltaV, fixed, referenceNorm, m_direct, residual, m_factoredVersion != m_matrixVersion))
	{
		m_factoredVersion = -1;
		return false;
	}
	m_factoredVersion = m_matrixVersion;
	cg.m_residual = residual;
	cg.m_converged = residual <= settings.m_cgTolerance;
	return true;
}

double btFemImplicitIntegrator::minStepMass(double h) const
{
	double lowest = std::numeric_limits<double>::infinity();
	for (size_t i = 0; i < m_shared.m_nodeMass.size(); ++i) lowest = std::min(lowest, m_shared.m_nodeMass[i] + h * m_shared.m_nodeMassDamping[i]);
	return std::isfinite(lowest) ? lowest : 0.0;
}

double btFemImplicitIntegrator::elasticEnergy(const Eigen::VectorXd& x, const std::vector<Eigen::Matrix3d>& rotations) const
{
	double sum = 0;
	for (size_t e = 0; e < m_shared.m_tets.size(); ++e)
		sum += btFemTetKernels::tetEnergy(m_shared.m_tets[e], rotations[e], btFemTetKernels::deformationGradient(m_shared.m_tets[e], x));
	return sum;
}

btFemStaticResult btFemImplicitIntegrator::solveStatic(btFemBodyStateView state, const Eigen::Vector3d& gravity, const btFemStaticSettings& settings)
{
	btFemStaticResult result;
	const Eigen::Index numNodes = Eigen::Index(m_shared.m_nodeMass.size());
	Eigen::VectorXd fullLoad = state.m_externalForces;
	for (Eigen::Index i = 0; i < numNodes; ++i) fullLoad.segment<3>(3 * i) += m_shared.m_nodeMass[size_t(i)] * gravity;
	auto filter = [&](Eigen::VectorXd& v) {
		for (Eigen::Index i = 0; i < numNodes; ++i)
			if (state.m_fixed[size_t(i)]) v.segment<3>(3 * i).setZero();
	};
	Eigen::VectorXd filteredLoad = fullLoad;
	filter(filteredLoad);
	const double loadNorm = filteredLoad.norm() > 0 ? filteredLoad.norm() : 1.0;
	const int threads = settings.m_numThreads;
	auto prepare = [&](const Eigen::VectorXd& x, std::vector<Eigen::Matrix3d>& rotations) {
		if (settings.m_corotational)
			updateRotations(x, rotations, threads);
		else
			for (Eigen::Matrix3d& R : rotations) R.setIdentity();
	};
	// Total potential energy: its gradient is -(f_el + f_ext), so it guards the line search.
	auto potential = [&](const Eigen::VectorXd& x, const std::vector<Eigen::Matrix3d>& rotations, const Eigen::VectorXd& load) {
		return elasticEnergy(x, rotations) - load.dot(x);
	};

	const int loadSteps = std::max(1, settings.m_loadSteps);
	Eigen::VectorXd dx, trial;
	std::vector<Eigen::Matrix3d> trialRotations;
	for (int stepIndex = 1; stepIndex <= loadSteps; ++stepIndex)
	{
		const Eigen::VectorXd load = fullLoad * (double(stepIndex) / loadSteps);
		for (int iteration = 0;; ++iteration)
		{
			prepare(state.m_positions, state.m_rotations);
			elasticForces(state.m_positions, state.m_rotations, m_forces, threads);
			m_rhs = m_forces + load;
			filter(m_rhs);
			result.m_residual = m_rhs.norm() / loadNorm;
			if (result.m_residual <= settings.m_tolerance || iteration == settings.m_maxIterations) break;
			// Quasi-Newton direction from the warped stiffness (SPD, so a descent direction of the
			// potential), then backtracking: the warped stiffness omits the rotation's derivative,
			// so full steps can overshoot at large rotations.
			assemble(state.m_positions, state.m_rotations, 0.0, 0.0, 1.0, 0.0, nullptr, 0.0, nullptr, threads);
			dx.setZero(m_rhs.size());
			btFemCgOptions options;
			options.m_maxIterations = settings.m_maxCgIterations;
			options.m_tolerance = settings.m_cgTolerance;
			options.m_aggregateSize = settings.m_coarseAggregateSize;
			options.m_positions = &state.m_positions;
			options.m_threads = threads;
			const btFemCgResult cg = btFemSolveCg(m_matrix, m_rhs, dx, state.m_fixed, options, m_cg);
			result.m_cgIterations += cg.m_iterations;
			++result.m_iterations;
			const double slope = m_rhs.dot(dx);  // -dPi/ds at s = 0
			const double before = potential(state.m_positions, state.m_rotations, load);
			double s = 1;
			for (int halving = 0; halving < 12; ++halving, s *= 0.5)
			{
				trial = state.m_positions + s * dx;
				trialRotations = state.m_rotations;
				prepare(trial, trialRotations);
				const double after = potential(trial, trialRotations, load);
				if (after <= before - 1e-4 * s * slope + 1e-14 * std::abs(before)) break;
			}
			state.m_positions = trial;
		}
	}
	result.m_converged = result.m_residual <= settings.m_tolerance;
	return result;
}

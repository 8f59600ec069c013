#ifndef BT_FEM_IMPLICIT_INTEGRATOR_H
#define BT_FEM_IMPLICIT_INTEGRATOR_H

#include "BulletFEM/btFemSharedSettings.h"
#include "BulletFEM/btFemSolverSettings.h"
#include "btFemBlockMatrix.h"
#include "btFemDirectSolve.h"
#include "btFemConjugateGradient.h"
#include "btFemElementAssembly.h"

#include <Eigen/Core>
#include <vector>

/// The per-body state the integrator reads and writes (owned by btFemBody).
struct btFemBodyStateView
{
	Eigen::VectorXd& m_positions;               ///< x (3n)
	Eigen::VectorXd& m_velocities;              ///< v (3n)
	const Eigen::VectorXd& m_externalForces;    ///< user + controller forces of this substep (3n)
	const std::vector<unsigned char>& m_fixed;  ///< kinematic nodes
	std::vector<Eigen::Matrix3d>& m_rotations;  ///< per-tet R, warm start in and result out
};

/// Linearised backward Euler for stiffness-warped tets (Mueller et al. 2002):
///   (M + h C + h^2 K') dv = h (f_el + f_ext - C v - h K' v),  C = alpha M + beta K',
/// K' = R K R^T assembled into a block-sparse matrix, solved by block-Jacobi PCG with fixed
/// nodes filtered; then v += dv, x += h v. The stages run as flat passes over the tets.
class btFemImplicitIntegrator
{
public:
	explicit btFemImplicitIntegrator(const btFemSharedSettings& shared);

	/// Tets lagging by more than this fraction of m_maxRotationLag enter a line search's energy
	/// gap; the others' gap is below ~1e-2 of the lagging ones' (it goes with the lag squared).
	static constexpr double kGapLagFraction = 0.1;

	/// prepare + solveUnconstrained + commit: one substep of a body alone.
	void step(btFemBodyStateView state, double h, const Eigen::Vector3d& gravity, const btFemSolverSettings& settings, btFemStepStats& stats);

	/// Rotations, forces and the step system A dv = b of this substep at the current state
	/// (the contact solve reads getMatrix() and getRhs()).
	/// A re-linearisation passes updateRotations false and its point x1 (hyperelastic tets are
	/// linearised there; corotational ones keep the rotations set from x1).
	void prepare(btFemBodyStateView state, double h, const Eigen::Vector3d& gravity, const btFemSolverSettings& settings, btFemStepStats& stats,
				 bool updateRotations = true, const Eigen::VectorXd* linearisationPoint = nullptr);
	/// Solves A dv = b for the body alone (warm-started CG, direct fallback) into getDeltaV().
	void solveUnconstrained(const btFemBodyStateView& state, double h, const btFemSolverSettings& settings, btFemStepStats& stats);
	/// Its two parts: the warm start (the extrapolated trend of the last solutions) into
	/// getDeltaV() and getInitialGuess(), then the solve from there.
	void startFromTrend(double h, const btFemSolverSettings& settings);
	void solveFromStart(const btFemBodyStateView& state, double h, const btFemSolverSettings& settings, btFemStepStats& stats);
	/// Re-linearises the substep at the positions `x1` of a trial solution: every tet's rotation
	/// from x1, then the step system A dv = b of the substep's start state with those rotations.
	/// The system's gradient at x1's dv is then the exact backward Euler residual there.
	void relinearise(btFemBodyStateView state, const Eigen::VectorXd& x1, double h, const Eigen::Vector3d& gravity,
					 const btFemSolverSettings& settings, btFemStepStats& stats);
	/// Newton on the body's incremental potential from the solution in getDeltaV(), for a body
	/// alone: while a tet's rotation at the solution's positions lags the linearisation's by more
	/// than m_maxRotationLag, re-linearise there, solve, and backtrack on the nonlinear potential.
	/// Returns the number of re-linearisations.
	int refineNonlinear(btFemBodyStateView state, double h, const Eigen::Vector3d& gravity, const btFemSolverSettings& settings,
						btFemStepStats& stats);
	/// How far x is from where the step was linearised, the largest over the tets: for a
	/// corotational tet the angle (rad, as its sine) between its rotation in `rotations` and the
	/// rotation of its deformation at x, |axial part of R^T F|; for a hyperelastic tet the largest
	/// entry of F(x) - F at its linearisation. Zero when the linearisation is x's own.
	double rotationLag(const Eigen::VectorXd& x, const std::vector<Eigen::Matrix3d>& rotations, int threads = 1) const;
	/// Psi(x) - Psi_R(x): the corotated energy at x with x's own rotations, less the energy of the
	/// linearised model (rotations held at `rotations`); for a hyperelastic tet, its energy at x
	/// less its quadratic model's. The incremental potential of the substep is the step system's
	/// quadratic plus this (up to a constant); summed in tet order (deterministic).
	double nonlinearEnergyGap(const Eigen::VectorXd& x, const std::vector<Eigen::Matrix3d>& rotations, const std::vector<int>* tets = nullptr) const;
	/// The tets whose energy gap a line search needs: the corotational ones whose rotation lag (as
	/// in rotationLag) exceeds `threshold` (the others' gap is of the order of the threshold
	/// squared), and every hyperelastic tet (its model's error grows with the cube of its
	/// distance from the linearisation, which a line search may take far).
	void laggingTets(const Eigen::VectorXd& x, const std::vector<Eigen::Matrix3d>& rotations, double threshold, std::vector<int>& tets) const;
	/// 1/2 dv^T A dv - b^T dv over the free nodes (the step system's quadratic at dv).
	double stepQuadratic(const Eigen::VectorXd& deltaV, const std::vector<unsigned char>& fixed);
	/// v += dv, x += h v (fixed nodes keep their prescribed velocity).
	static void commit(btFemBodyStateView state, double h, const Eigen::VectorXd& deltaV);
	/// Replaces the stored solution (the warm start of the next substep) by the coupled one.
	void setDeltaV(const Eigen::VectorXd& deltaV) { m_deltaV = deltaV; }

	const btFemBlockMatrix& getMatrix() const { return m_matrix; }
	const Eigen::VectorXd& getRhs() const { return m_rhs; }
	const Eigen::VectorXd& getDeltaV() const { return m_deltaV; }
	/// The warm start of the last solveUnconstrained: the extrapolated trend of the last
	/// (coupled) solutions, the contact solve's best first guess.
	const Eigen::VectorXd& getInitialGuess() const { return m_guess; }
	/// An upper bound on |dv|_2 of the body's own solution A^-1 b: |b| / min_i m_i (1 + h alpha_i),
	/// A being at least that on the free nodes while no tet is inverted (K' is then PSD).
	double ownSolutionBound(double h) const { return m_rhs.norm() / minStepMass(h); }
	/// Whether the warm start extrapolates a trend (two or more converged solves in a row).
	bool hasTrend() const { return m_lastSolvesConverged >= 2; }
	/// Whether any tet has a hyperelastic model (btFemElementAssembly::hasHyperelasticTets).
	bool hasHyperelasticTets() const { return m_elements.hasHyperelasticTets(); }
	/// |b| scale of the last prepare: CG tolerances are relative to it.
	double getForceScale() const { return m_forceScale; }

	/// Static equilibrium f_el(x) + f_ext = 0: quasi-Newton on the warped stiffness with a
	/// backtracking line search on the total potential energy, in load increments.
	btFemStaticResult solveStatic(btFemBodyStateView state, const Eigen::Vector3d& gravity, const btFemStaticSettings& settings);

	/// Updates every tet's rotation from the positions; returns the number of inverted tets.
	int updateRotations(const Eigen::VectorXd& x, std::vector<Eigen::Matrix3d>& rotations, int threads = 1) const;
	/// f = -R K (R^T x - x0) summed over tets (3n), through the element pass and the row gather
	/// (the step's own force path). `rotations` are read, not changed; the element records are
	/// scratch, so this may run between steps.
	void elasticForces(const Eigen::VectorXd& x, std::vector<Eigen::Matrix3d>& rotations, Eigen::VectorXd& forces, int threads = 1);
	/// Total strain energy (each tet's own model; corotational tets with `rotations`).
	double elasticEnergy(const Eigen::VectorXd& x, const std::vector<Eigen::Matrix3d>& rotations) const;

	size_t memoryBytes() const;

private:
	/// Solves A dv = b from the current getDeltaV() (CG, or the direct solve when it is the choice
	/// or CG fails); the warm-start history is not touched.
	btFemCgResult solveLinear(const btFemBodyStateView& state, double h, const btFemSolverSettings& settings, btFemStepStats& stats);
	/// The direct fallback (btFemSolveDirect) into m_deltaV; false if it failed (cg untouched).
	bool solveDirect(const std::vector<unsigned char>& fixed, double referenceNorm, const btFemSolverSettings& settings, btFemCgResult& cg);
	/// After a converged CG solve of `iterations`: whether the direct solve would have cost less.
	void chooseSolver(int iterations, const std::vector<unsigned char>& fixed);
	/// The step from `from` towards `to` (dv values) that a backtracking line search on the
	/// potential (the quadratic plus the gap over m_gapTets) takes, `slope` its derivative at `from`.
	template <class PositionsOf>
	Eigen::VectorXd backtrack(const btFemBodyStateView& state, const Eigen::VectorXd& from, const Eigen::VectorXd& to, double phiFrom, double slope,
							  const PositionsOf& positionsOf);
	/// One tet's part of rotationLag.
	double tetLag(size_t tet, const Eigen::VectorXd& x, const std::vector<Eigen::Matrix3d>& rotations) const;
	/// Smallest diagonal mass entry of the step matrix, min_i m_i (1 + h alpha_i): bounds A from below.
	double minStepMass(double h) const;
	/// A = massCoeff * M + massDampingCoeff * alpha M + sum_t (stiffCoeff + dampCoeff beta_t) K'_t; also
	/// accumulates kv = sum_t (dampCoeffRhs beta_t + h) K'_t v when v is given.
	void assemble(const Eigen::VectorXd& x, std::vector<Eigen::Matrix3d>& rotations, double massCoeff, double massDampingCoeff, double stiffCoeff,
				  double stiffDampingCoeff, const Eigen::VectorXd* velocities, double h, Eigen::VectorXd* dampingForce, int threads);

	const btFemSharedSettings& m_shared;  ///< rest data
	btFemElementAssembly m_elements;      ///< element pass and row gather of forces and matrix
	btFemBlockMatrix m_matrix;            ///< system matrix of the current substep
	btFemCgWorkspace m_cg;                ///< CG scratch
	btFemDirectSolveWorkspace m_direct;   ///< direct fallback scratch
	int m_directStreak = 0;               ///< consecutive steps solved by the direct fallback
	static constexpr int kDirectRetry = 16; ///< after this many direct steps in a row, CG is tried again
	bool m_preferDirect = false;          ///< the direct solve costs less than CG on this body (m_directSolveMaxNodes)
	int m_directChoices = 0;              ///< steps solved directly by that choice (every kProbeCgEvery-th tries CG)
	static constexpr int kProbeCgEvery = 32;
	double m_meanCgIterations = -1;       ///< running mean of converged CG solves' iterations (-1: none yet)
	Eigen::VectorXd m_rhs;                ///< right-hand side
	Eigen::VectorXd m_forces;             ///< total force
	Eigen::VectorXd m_dampingForce;       ///< (beta + h) K' v
	Eigen::VectorXd m_deltaV;             ///< solution, kept as the next warm start
	Eigen::VectorXd m_previousDeltaV;     ///< the solutions of the two steps before (the warm start extrapolates them)
	Eigen::VectorXd m_previousDeltaV2;
	Eigen::VectorXd m_extrapolated;       ///< scratch of that extrapolation
	Eigen::VectorXd m_guess;              ///< the warm start the last solve started from
	Eigen::VectorXd m_scratch;            ///< A dv products of the nonlinear refinement
	std::vector<int> m_gapTets;           ///< tets whose energy gap the refinement's line search sums
	int m_lastSolvesConverged = 0;        ///< how many of the last solves converged in a row (0-3)
	double m_forceScale = 0;              ///< h (|f_el| + |f|) of the last prepare
	long m_matrixVersion = 0;             ///< counts the assemblies of m_matrix
	long m_factoredVersion = -1;          ///< the m_matrixVersion m_direct holds the factorisation of
	double m_assembledStep = -1;          ///< h of the last prepare's assembly (the matrix is built for it)
};

#endif

#ifndef BT_FEM_SOLVER_SETTINGS_H
#define BT_FEM_SOLVER_SETTINGS_H

#include <LinearMath/btScalar.h>

/// Settings of the implicit (linearised backward Euler + preconditioned CG) step.
struct btFemSolverSettings
{
	int m_maxCgIterations = 400;        ///< cap on CG iterations per substep
	double m_cgTolerance = 1e-6;        ///< stop when |r| <= tol * max(|b|, h (|f_el| + |f_total|)): relative to the forces' size
	bool m_warmStart = true;            ///< start CG from the previous substep's velocity change
	/// Absolute floor of CG's stop test, as a velocity (m/s): the residual r of A dv = b is small
	/// enough once |r| <= m_min (1 + h alpha) * this, which bounds the velocity error |A^-1 r| by it.
	/// Keeps a body at rest (forces of round-off size) from running to the iteration cap.
	double m_cgVelocityFloor = 1e-9;
	/// Preconditioner: target nodes per aggregate of the two-level preconditioner (block Jacobi
	/// plus an exact solve on the 6 rigid modes of each aggregate; see docs/benchmarks.md). Keeps
	/// the CG iteration count nearly independent of mesh size on long, stiff bodies. <= 1: block
	/// Jacobi alone (the iteration count then grows with length / element size). Bodies of fewer
	/// than 2 * m_coarseAggregateSize nodes always use block Jacobi.
	int m_coarseAggregateSize = 64;
	/// When CG hits m_maxCgIterations on a body with at most this many free nodes, the step's
	/// linear system is solved again exactly by a sparse LDL^T factorisation (Eigen's
	/// SimplicialLDLT). Meshes with slivers make the system too badly conditioned for CG's block
	/// preconditioners (the Bullet bunny: 400 iterations at residual 1e-4 every step); a direct
	/// solve of a few thousand nodes costs about what those iterations did. 0 disables it.
	int m_directFallbackMaxNodes = 5000;
	/// A body of at most this many nodes solves its step by whichever costs fewer operations:
	/// CG (its iterations as measured on this body, times the cost of one) or the block sparse
	/// LDL^T factorisation (its fill, from the symbolic analysis). A stiff small body needs tens
	/// of CG iterations, which cost more than factorising; a soft or large one few, or its
	/// factor fills in. Bodies solved directly give CG a try every so often, to re-measure.
	/// 0: always CG (the direct solve then only serves as its fallback).
	int m_directSolveMaxNodes = 2000;
	/// The step is linearised at fixed per-tet rotations (stiffness warping), taken at the inertial
	/// prediction x0 + h v0. When a tet's rotation at the step's solution differs from those by
	/// more than this (rad), the lag is no longer small: a large concentrated load then gained up
	/// to 7x the energy in play in one substep (stress seeds 126, 140). The step is then
	/// re-linearised at its own solution and solved again, with a backtracking line search on the
	/// nonlinear incremental potential (Newton on backward Euler's corotated potential), at most
	/// m_maxRelinearisations times; the contact solve does the same at convergence.
	double m_maxRotationLag = 0.05;
	/// Cap on those re-linearisations per substep (0: the plain linearised step). 30 since session
	/// 15: a step stopped short of the backward Euler minimiser can gain energy (stress seeds 335,
	/// 650, 759, 774, 782, 906 after inverted or folded starts pass from a cap of 10 up; 4 was the
	/// cap until the volume projection could no longer throw a body, btFemVolumeConstraint.cpp).
	int m_maxRelinearisations = 30;
	/// Fracture (btFemFracture.h): separations per substep at most, the most overstressed tets
	/// first, none next to another of the same substep (their stress was computed before it
	/// moved). 1: a crack runs one face a substep and the stress it sheds is felt before the
	/// next; a uniform bar then breaks in one place, not at every tet that reached the toughness.
	int m_maxFracturesPerSubstep = 1;
	/// Fracture: the least |cos| between an overstressed tet's principal direction and the normal
	/// of the interior face it would separate along. A tet none of whose interior faces is within
	/// that (45 degrees) waits for a neighbour to crack: the crack follows the principal plane
	/// instead of tearing slanted chips off (a pulled bar's end tets, whose faces across the bar
	/// are its loaded end, chipped off at 0.44 before this).
	double m_minFractureFaceAlignment = 0.7;
	/// Fracture: a separation that would leave a piece of fewer tets than this is not made (the tet
	/// waits for a neighbour). A piece of a tet or two is below what the mesh resolves, and its
	/// edges, loose among the crack faces, let a rigid edge through between its nodes (the cut
	/// scene's blade, before this: 13 to 30 chips and 6-10 mm of the blade inside them).
	int m_minFractureFragmentTets = 6;
	/// A tet whose rotation at the start of a substep differs from the one its step matrix was
	/// built with by no more than this (rad, largest entry of the difference) keeps that one.
	/// When no tet of a body turned further, its step matrix is the last substep's: neither
	/// assembled nor factorised again (a resting or translating body). A tet so held that has
	/// turned rigidly by d feels forces of order d^2 of its stiffness and strains by about d^2 / 2
	/// (energy (mu + lambda) V d^4 / 2: 1e-28 of its modulus times its volume by default,
	/// FemDynamics.RotationHoldBoundsTheLagOfASlowSpin checks the bound at 2e-2). 0 (the
	/// default): every substep takes the exact rotations, and only a body whose rotations came out
	/// bitwise equal reuses its matrix. 1e-7 saved another 3-4 % on the paper scenes, but stress
	/// seed 74 (a noisy start on the edge of the energy bound) then failed.
	double m_rotationHold = 0;
	/// A hyperelastic tet (btFemMaterialModel other than Corotational) keeps the stiffness of its
	/// last linearisation while its F stays within this of where it was taken (largest entry);
	/// its energy and forces are always its own. A modified Newton step: the stiffness is what
	/// costs (an SVD and the eigensystem a tet), and an unchanged matrix keeps its factorisation.
	double m_stiffnessHold = 5e-3;
	/// Threads of the solver stages (0: all hardware threads). Any count gives bit-identical
	/// results; meshes under ~2,000 nodes always run on one thread.
	int m_numThreads = 1;
};

/// What the last substep of one body did; read it for diagnostics and metrics.
struct btFemStepStats
{
	int m_cgIterations = 0;             ///< CG iterations used
	double m_cgResidual = 0;            ///< achieved relative residual |r| / |b|
	bool m_cgConverged = true;          ///< false when the linear solve did not reach its tolerance (CG capped and no direct fallback)
	bool m_directFallback = false;      ///< CG hit its cap and the direct factorisation solved the step (m_cgResidual is then its residual)
	int m_numInvertedTets = 0;          ///< tets with det(F) <= 0 at the start of the substep
	bool m_startedFromTrend = false;    ///< its own solve was skipped: the contact solve solved it from its trend (btFemContactSettings::m_startFromTrend)
	bool m_matrixReused = false;        ///< no tet turned beyond m_rotationHold: the last substep's step matrix (and factorisation) served
	double m_volumeError = 0;           ///< |V - V0| / V0 after the substep (constraint regions summed)
	double m_rotationSeconds = 0;       ///< time in polar decompositions and element forces
	double m_assemblySeconds = 0;       ///< time assembling the system matrix
	double m_solveSeconds = 0;          ///< time in CG (including the coarse-level setup)
	double m_cgSetupSeconds = 0;        ///< of which preconditioner setup (block Jacobi, coarse matrix and its factorisation)
	int m_coarseDofs = 0;               ///< unknowns of the two-level preconditioner's coarse level (0: block Jacobi)
	int m_relinearisations = 0;         ///< re-linearisations of the step at its own solution (m_maxRotationLag)
	double m_constraintSeconds = 0;     ///< time in the volume constraint projection
};

/// Settings of a static equilibrium solve (quasi-Newton on the warped stiffness).
struct btFemStaticSettings
{
	int m_loadSteps = 1;                ///< external load applied in this many equal increments
	int m_maxIterations = 100;          ///< Newton iterations per load step
	double m_tolerance = 1e-8;          ///< stop when |f_el + f_ext| <= tol * |f_ext| (free DOFs)
	int m_maxCgIterations = 20000;      ///< CG cap of each linear solve
	double m_cgTolerance = 1e-10;       ///< relative CG tolerance of each linear solve
	bool m_corotational = true;         ///< false: plain linear FEM (R = I), for comparison
	int m_coarseAggregateSize = 64;     ///< as btFemSolverSettings::m_coarseAggregateSize
	int m_numThreads = 1;               ///< as btFemSolverSettings::m_numThreads
};

/// Outcome of btFemBody::solveStatic.
struct btFemStaticResult
{
	bool m_converged = false;           ///< residual tolerance reached in the last load step
	int m_iterations = 0;               ///< total Newton iterations
	int m_cgIterations = 0;             ///< total CG iterations
	double m_residual = 0;              ///< final relative force residual
};

#endif

#include "btFemContactNewtonSolver.h"

namespace btFemContactNewtonDetail
{
void Newton::chooseFirstGuess()
{
	// Start from the substep's start positions (collision-free) and move along the straight line
	// to a target as far as CCD allows. Two targets: each body's own solution, and the
	// extrapolated trend of its last coupled solutions (in a lasting contact it is far closer);
	// the point with the lower Phi wins. Leaves the bodies at the start positions.
	const size_t numBodies = m_ctx.m_bodies.size();
	Vectors start(numBodies), targets[2];
	targets[0].resize(numBodies);
	targets[1].resize(numBodies);
	for (size_t b : m_group)
	{
		btFemStepBody& body = m_ctx.m_bodies[b];
		start[b] = -body.m_v0;
		const std::vector<unsigned char>& fixed = *body.m_fixed;
		for (size_t i = 0; i < fixed.size(); ++i)
			if (fixed[i]) start[b].segment<3>(3 * Eigen::Index(i)).setZero();
		targets[0][b] = body.m_deltaV;
		targets[1][b] = body.m_guess;
		body.m_deltaV = start[b];
		updatePositions(b);
	}
	m_inversion.begin(m_ctx, m_group);
	m_volume.begin(m_ctx, m_group);
	m_volume.evaluate(m_ctx);
	m_firstGuess = start;
	m_alpha0 = 0;
	m_freeReached = false;
	double bestPhi = std::numeric_limits<double>::infinity();
	resize(m_dir);
	resize(m_disp);
	resize(m_tmp, false);
	bool usable[2];
	for (int t = 0; t < 2; ++t)
	{
		usable[t] = true;
		for (size_t b : m_group) usable[t] = usable[t] && targets[t][b].size() == start[b].size() && targets[t][b].allFinite();
	}
	coverTargets(start, targets, usable);
	for (int t = 0; t < 2; ++t)
	{
		if (!usable[t]) continue;
		for (size_t b : m_group)
		{
			m_dir[b] = targets[t][b] - start[b];
			m_disp[b] = m_h * m_dir[b];
		}
		findCandidates(m_prims, m_cover);
		const double alpha = std::min(stepBound(m_prims, m_disp), m_inversion.stepBound(m_ctx, m_disp, m_s.m_ccdKeep));
		const double barrier = contactEnergy(m_prims, m_disp, alpha) + m_inversion.energy(m_ctx, &m_disp, alpha) + m_volume.energy(m_ctx, m_disp, alpha);
		double phi = barrier;
		for (size_t b : m_group)
		{
			const btFemStepBody& body = m_ctx.m_bodies[b];
			const Eigen::VectorXd dv = start[b] + alpha * m_dir[b];
			body.m_matrix->multiplyDot(dv, m_tmp[b], *body.m_fixed);
			phi += 0.5 * dv.dot(m_tmp[b]) - body.m_rhs->dot(dv);
		}
		if (!(phi < bestPhi)) continue;
		bestPhi = phi;
		for (size_t b : m_group) m_firstGuess[b] = start[b] + alpha * m_dir[b];
		m_alpha0 = alpha;
		m_startPrims = m_prims;
		m_startCover = m_cover;
		m_freeReached = t == 0 && alpha == 1;
		for (size_t b : m_group) m_freeReached = m_freeReached && m_ctx.m_bodies[b].m_ownSolved;  // a trend is no body's minimiser
		for (size_t k : m_rigidGroup) m_freeReached = m_freeReached && rigidOf(k).m_target.isZero();  // held short of its own pose
		// Every body's own solution, reached with no barrier active, minimises Phi (the barriers
		// are >= 0 and the quadratic part is smallest there): no other target can beat it.
		if (m_freeReached && barrier == 0) break;
	}
	if (!std::isfinite(bestPhi))
	{
		// Neither target could be evaluated: stay at the start, with its own candidates.
		for (size_t b : m_group) m_disp[b].setZero();
		btFemFindCandidates(m_ctx, m_disp, m_startPrims);
		m_startCover.m_valid = false;
	}
}

void Newton::coverTargets(const Vectors& start, const Vectors (&targets)[2], const bool (&usable)[2])
{
	// One search for the motions to both first-guess targets (and, through the margin, most of
	// the Newton steps after them): the union of their swept bounds.
	if (!m_rigidGroup.empty() || !(usable[0] || usable[1])) return;
	CandidateCover& cover = m_cover;
	bool first = true;
	for (int t = 0; t < 2; ++t)
	{
		if (!usable[t]) continue;
		for (size_t b : m_group) m_disp[b] = m_h * (targets[t][b] - start[b]);
		btFemCandidateBounds bounds;
		btFemSweptBounds(m_ctx, m_disp, m_coverMargin, bounds);
		if (first)
		{
			cover.m_bounds = bounds;
			first = false;
			continue;
		}
		for (size_t b : m_group)
		{
			cover.m_bounds.m_lo[b] = cover.m_bounds.m_lo[b].cwiseMin(bounds.m_lo[b]);
			cover.m_bounds.m_hi[b] = cover.m_bounds.m_hi[b].cwiseMax(bounds.m_hi[b]);
		}
	}
	searchCover(m_prims, cover, true);
}

void Newton::searchCover(std::vector<btFemContactPrimitive>& out, CandidateCover& cover, bool reusable)
{
	const auto begin = Clock::now();
	btFemFindCandidates(m_ctx, cover.m_bounds, m_disp, out);
	if (m_kappaScale != 1)
		for (btFemContactPrimitive& p : out) p.m_kappa *= m_kappaScale;
	cover.m_valid = reusable;
	++m_ctx.m_stats.m_candidateSearches;
	++m_ctx.m_stats.m_totalCandidateSearches;
	const double seconds = std::chrono::duration<double>(Clock::now() - begin).count();
	m_ctx.m_stats.m_detectSeconds += seconds;     // detection, with the broadphase pairs
	m_ctx.m_stats.m_candidateSeconds += seconds;  // the profile's Newton stage
}

void Newton::findCandidates(std::vector<btFemContactPrimitive>& out, CandidateCover& cover)
{
	// A Newton step after the first guess is most often a small correction: a set searched with
	// a margin around its motion still holds every pair the step can bring within dhat, and the
	// search (refitting every surface tree, then the tree queries) costs more than the step's
	// other work. A rigid body moving with the solve is searched afresh each time.
	if (cover.m_valid && btFemBoundsCover(m_ctx, cover.m_bounds, m_disp)) return;
	const bool reusable = m_rigidGroup.empty();
	btFemSweptBounds(m_ctx, m_disp, reusable ? m_coverMargin : 0.0, cover.m_bounds);
	searchCover(out, cover, reusable);
}

void Newton::solve()
{
	btFemContactStats& stats = m_ctx.m_stats;
	for (size_t b = 0; b < m_ctx.m_bodies.size(); ++b)
		if (m_ctx.m_bodies[b].m_inContact) m_group.push_back(b);
	if (m_group.empty()) return;
	setUpRigids();
	m_attach.begin(m_ctx, m_group, m_h);
	m_joints.begin(m_ctx, m_h);
	m_rigidRigid.begin(m_ctx, m_h, m_s.m_frictionVelocity, m_s.m_friction);
	const auto start = Clock::now();
	// A pair's dhat is the smaller of its bodies' (or its body's, against a rigid object), so the
	// smallest over the group's bodies is the smallest over the pairs; a body solved only for the
	// inversion barrier has no pair but its own band.
	double smallestDhat = std::numeric_limits<double>::infinity();
	for (size_t b : m_group) smallestDhat = std::min(smallestDhat, m_s.m_distance > 0 ? m_s.m_distance : m_s.m_distanceRatio * m_ctx.m_bodies[b].m_meanEdge);
	const double tolerance = m_s.m_newtonTolerance * smallestDhat;

	// Half the smallest dhat: measured in instructions on the paper scenes, 0.5, 1, 2 and 4 dhat
	// cost 0.913, 0.917, 0.95 and 0.97 G on the plates (0.979 G searching every step), the
	// larger sets costing more to evaluate than the searches they save.
	m_coverMargin = 0.5 * smallestDhat;
	chooseFirstGuess();
	// Friction is lagged over the substep (IPC): normal forces and tangent planes of the contacts
	// at the substep's start, i.e. of the last substep's solution. Freezing them at a first
	// guess clipped by CCD instead took the barrier's force at a near miss, many times the real
	// load, and friction then held bodies that a push should slide.
	m_friction.clear();
	{
		btFemStageTimer timer(stats.m_evaluateSeconds);
		std::vector<int> startActive;
		evaluate(m_startPrims, startActive);
		freezeFriction(m_startPrims, startActive);
	}
	for (size_t b : m_group)
	{
		m_ctx.m_bodies[b].m_deltaV = m_firstGuess[b];
		updatePositions(b);
	}
	m_prims.swap(m_startPrims);
	std::swap(m_cover, m_startCover);
	stats.m_numCandidates = int(m_prims.size());

	resize(m_grad);
	resize(m_quad);
	// A hyperelastic body's quadratic model is its energy's expansion at the substep's start,
	// whose error grows with the cube of the distance from there: its line search takes the true
	// energy (the gap over every hyperelastic tet) from the first iteration on.
	for (size_t b : m_group)
	{
		const btFemImplicitIntegrator& integrator = btFemBodyAccess::integrator(*m_ctx.m_bodies[b].m_body);
		if (!integrator.hasHyperelasticTets()) continue;
		const btFemSolverSettings& settings = m_ctx.m_bodies[b].m_body->getSolverSettings();
		m_nonlinear.resize(m_ctx.m_bodies.size(), 0);
		m_gapTets.resize(m_ctx.m_bodies.size());
		integrator.laggingTets(m_ctx.m_bodies[b].m_x, m_ctx.m_bodies[b].m_body->getTetRotations(),
							   btFemImplicitIntegrator::kGapLagFraction * settings.m_maxRotationLag, m_gapTets[b]);
		m_nonlinear[b] = 1;
	}
	stats.m_converged = false;
	++stats.m_newtonSolves;
	for (int iteration = 0; iteration < m_s.m_maxNewtonIterations; ++iteration)
	{
		auto evaluateStart = Clock::now();
		evaluate(m_prims, m_active);
		m_inversion.evaluate(m_ctx);
		m_volume.evaluate(m_ctx);
		m_attach.evaluate(m_ctx);
		m_joints.evaluate(m_ctx, m_h);
		m_rigidRigid.evaluate(m_ctx);
		m_ctx.m_stats.m_numJointRows = std::max(m_ctx.m_stats.m_numJointRows, m_joints.numRows());
		// A region still off its volume after a few Newton steps is held by too soft a penalty
		// for this load (stiffenViolated(), and at convergence below): a solve that ends at its
		// iteration cap never reaches that check (seed 344 converged only at iteration 46).
		if (iteration >= kVolumeStiffenFrom) m_volume.stiffenViolated();  // C_r, g_r and the active set do not depend on k_r
		stiffenClosingBarriers();
		if (iteration == 0 && m_freeReached && m_active.empty() && !m_inversion.anyActive() && !m_volume.anyActive() && m_attach.empty() && m_joints.empty() && m_rigidRigid.numActive() == 0)
		{
			// Every body reached its own solution and no pair is within dhat there: the bodies'
			// own solves are already the minimiser, nothing to couple.
			stats.m_converged = true;
			stats.m_evaluateSeconds += std::chrono::duration<double>(Clock::now() - evaluateStart).count();
			break;
		}
		gradient(m_grad, m_quad);
		stats.m_evaluateSeconds += std::chrono::duration<double>(Clock::now() - evaluateStart).count();
		const int cap = buildPreconditioner();
		bool converged = true;
		m_lastCg = pcg(m_grad, m_dir, cap, &converged);
		stats.m_cgIterations += m_lastCg;
		stats.m_totalCgIterations += m_lastCg;
		if (!converged && cap >= 0)
		{
			rebuildPreconditioner();
			m_lastCg = pcg(m_grad, m_dir);
			stats.m_cgIterations += m_lastCg;
			stats.m_totalCgIterations += m_lastCg;
		}
		++stats.m_newtonIterations;
		++stats.m_totalNewtonIterations;
		const double stepSize = m_h * maxNorm(m_dir);
		if (stepSize > tolerance && predictSticking())
		{
			stats.m_cgIterations += m_lastCg;
			stats.m_totalCgIterations += m_lastCg;
		}
		for (size_t b : m_unknowns) m_disp[b] = m_h * m_dir[b];
		findCandidates(m_prims, m_cover);
		stats.m_numCandidates = std::max(stats.m_numCandidates, int(m_prims.size()));
		const auto lineSearchStart = Clock::now();
		stats.m_ccdTests += int(m_prims.size());
		double alpha = std::min({stepBound(m_prims, m_disp), m_inversion.stepBound(m_ctx, m_disp, m_s.m_ccdKeep), m_rigidRigid.stepBound(m_disp, m_s.m_ccdKeep)});
		// Phi along the direction: the quadratic part exactly, the contact part by evaluation.
		resize(m_tmp, false);
		for (size_t b : m_group) m_ctx.m_bodies[b].m_matrix->multiplyDot(m_dir[b], m_tmp[b], *m_ctx.m_bodies[b].m_fixed);
		for (size_t k : m_rigidGroup) m_tmp[k] = rigidMass(k) * m_dir[k];
		const double slopeQuad = dot(m_quad, m_dir), curvature = dot(m_dir, m_tmp), slope = dot(m_grad, m_dir);
		double contact0 = contactEnergy(m_prims, m_disp, 0) + frictionEnergy(m_dir, 0) + m_inversion.energy(m_ctx, &m_disp, 0) + m_volume.energy(m_ctx, m_disp, 0) +
						  m_attach.energy(m_ctx, m_disp, 0) + m_joints.energy(m_disp, 0) + m_rigidRigid.energy(m_ctx, m_disp, m_dir, 0);
		for (size_t b : m_group) contact0 += nonlinearGap(b, 0);
		bool descended = false;
		for (int halving = 0; halving < 40; ++halving, alpha *= 0.5)
		{
			double change = alpha * slopeQuad + 0.5 * alpha * alpha * curvature + contactEnergy(m_prims, m_disp, alpha) + frictionEnergy(m_dir, alpha) +
							m_inversion.energy(m_ctx, &m_disp, alpha) + m_volume.energy(m_ctx, m_disp, alpha) + m_attach.energy(m_ctx, m_disp, alpha) +
							m_joints.energy(m_disp, alpha) + m_rigidRigid.energy(m_ctx, m_disp, m_dir, alpha) - contact0;
			for (size_t b : m_group) change += nonlinearGap(b, alpha);
			++stats.m_lineSearchTrials;
			descended = change <= 1e-4 * alpha * slope || !(slope < 0);
			if (descended) break;
			++stats.m_lineSearchCuts;
		}
		stats.m_lineSearchSeconds += std::chrono::duration<double>(Clock::now() - lineSearchStart).count();
		if (!descended)
		{
			// No step along the direction lowers Phi: the iterate is as low as Newton's model
			// gets it here. Stop, rather than repeat the same failed search to the iteration cap
			// (seed 762, before the re-linearisation below, repeated one 20 times, each halving
			// the step 40 times to 1e-12).
			// The gradient is the quadratic model's at the last re-linearisation's rotations and
			// the line search adds the energy gap of the tets that lagged, whose gradient is zero
			// only at that point: away from it the two can disagree (measured: the gap's slope
			// +0.035 against -0.033 for the rest). Tried instead: re-linearising there failed one
			// of seeds 5001..6000 (5671, energy +53 %), and adding the gap's gradient to the
			// gradient failed 5671 too (+2600 %); both are solves that end at the iteration cap.
			break;
		}
		for (size_t b : m_group)
		{
			m_ctx.m_bodies[b].m_deltaV += alpha * m_dir[b];
			updatePositions(b);
		}
		for (size_t k : m_rigidGroup)
		{
			rigidOf(k).m_u += alpha * m_dir[k];
			updateRigidPose(k);
		}
		if (stepSize > tolerance)
		{
			// Not converged yet: where a tet has turned too far from the rotations its system was
			// linearised at, re-linearise now, not only at convergence. The quadratic model does
			// not bound such a tet's energy (a displacement skew in its frame costs nothing in it,
			// yet rotates the tet and stretches it): contact pushed a spinning bunny's iterates
			// along those free directions for nine steps, 1.6 -> 325 J (stress seed 762).
			relineariseLagging();
			continue;
		}
		// Converged on the model linearised at the iterate's rotations: where a tet has turned
		// too far since, re-linearise at this iterate and go on (Newton on the nonlinear
		// incremental potential; btFemSolverSettings::m_maxRotationLag).
		if (relineariseLagging()) continue;
		// The volume term is a penalty: against a load far beyond the body's modulus its
		// minimiser can lie well outside the dead zone (stress seed 344: a 5.8 kPa sphere under
		// a 61 MPa box, converged 6.8 % off, which the projection, holding 104 contact nodes,
		// could restore only to 2.4 %). Stiffen the regions still off and go on.
		if (m_volume.stiffenViolated()) continue;
		stats.m_converged = true;
		break;
	}
	// A reusable set covers the solution: the volume projection's CCD may use it.
	if (m_cover.m_valid) btFemKeepCandidates(m_ctx, m_prims, m_cover.m_bounds);
	else m_ctx.m_lastCandidates.reset();
	finish();
	stats.m_solveSeconds += std::chrono::duration<double>(Clock::now() - start).count();
}
}  // namespace btFemContactNewtonDetail


void btFemSolveContact(btFemStepContext& ctx)
{
	btFemContactNewtonDetail::Newton newton(ctx);
	newton.solve();
}

#include "btFemContactNewtonSolver.h"

namespace btFemContactNewtonDetail
{
/// Block index of (row, col) in a pattern, or -1.
static int findBlock(const btFemSparsityPattern& pattern, int row, int col)
{
	for (int k = pattern.m_rowStart[size_t(row)]; k < pattern.m_rowStart[size_t(row) + 1]; ++k)
		if (pattern.m_column[size_t(k)] == col) return k;
	return -1;
}

int Newton::buildPreconditioner()
{
	// The group's exact Newton matrix is refactorised when the last PCG needed more than a few
	// iterations with the one in hand, or when that one was built with predictSticking's stick
	// model (the exact direction's PCG then needed 70-95 iterations against it: refactorising
	// took the landing bunny -11 %). The barriers' curvature changes by orders of magnitude as
	// the gaps close, and a stale factorisation then stops being a good preconditioner. While it
	// still is, reusing it saves the factorisation (the dominant cost of a Newton step). Four:
	// measured in instructions on the plates scenes, 15 cost 10-16 % more, refactorising every
	// iteration 6-11 % more. A larger group's factorisation costs more PCG iterations than that
	// (fill-in grows faster than the matrix): it is refreshed only when the last PCG spent more
	// than a quarter of a factorisation in iterations (a ball of 2,536 tets resting on the
	// ground: one factorisation is some 40 iterations; refreshed after 4 it was half of its step;
	// swept, a quarter cost the fewest instructions, docs/results.md "Session 13"). A reused one
	// is first corrected for this iterate's contact terms where that is cheaper than
	// refactorising (btFemLowRankUpdate), so what PCG still sees is only the drift of the
	// bodies' own matrices since it was built.
	const double kRefreshAfterCgIterations = std::max(4.0, 0.25 * m_groupFactor.factorizationInIterations());
	if (!m_triedLastFactor)
	{
		m_triedLastFactor = true;
		m_lastCg = 0;
		m_useGroup = !twoLevelGroup() && m_groupFactor.bind(m_ctx.m_bodies, m_group, m_rigidGroup);  // an earlier substep's, for the same bodies
	}
	// Kept, its PCG stops after two factorisations' worth of iterations (at least 8): where the
	// matrix moved further than the last step said (the first Newton step of a substep, a gap
	// closing) the direction is then solved again with a fresh one, so a stale factorisation
	// costs at most about twice what refactorising at once would have. Measured in instructions
	// (callgrind): the landing bunny -11 % (70-80 iterations with the last substep's factorisation,
	// 1 with a fresh one), the paper scenes within 1 %; a cap of one factorisation or a floor of 4
	// cost the soft robot 2-5 % more.
	if (m_useGroup && m_groupFactor.valid() && m_lastCg <= kRefreshAfterCgIterations)
	{
		// Corrected for this iterate's contact terms where affordable; else reused as it is, as
		// long as it holds no stick model (which the exact direction's PCG then fights).
		const bool updated = updateGroupPreconditioner();
		if (updated || !m_factorHasStick) return int(std::max(8.0, std::ceil(2 * m_groupFactor.factorizationInIterations())));
	}
	rebuildPreconditioner();
	return -1;
}

void Newton::rebuildPreconditioner()
{
	m_factorHasStick = false;
	m_useGroup = buildGroupPreconditioner();
	if (!m_useGroup) buildBodyPreconditioners();
}

bool Newton::twoLevelBody(size_t b) const
{
	// A body too large for an exact factorisation would get block Jacobi, whose PCG needs
	// O(length / element size) iterations on a stiff body (the 100k-tet cube on the ground: 271 ms
	// a step, 134 ms with this). A body alone in its group with only static objects against it,
	// from kTwoLevelMinNodes nodes on: its exact factorisation costs more per PCG iteration than
	// the iterations it saves (a 2,197-node 1e7 Pa cube resting on the ground: 15.5 iterations a
	// substep at 1.5 ms against 43 at 0.1 ms; 12.6 -> 40.9 frames/s). Both get the two-level
	// preconditioner the body's own solve uses (block Jacobi plus an exact solve on the
	// aggregates' rigid modes), built on A plus the contact terms, so that the coarse level holds
	// the barrier's stiffness too. Several bodies, or a dynamic rigid body, keep the group's
	// exact factorisation: it alone resolves their coupling.
	const btFemStepBody& body = m_ctx.m_bodies[b];
	const int nodes = int(body.m_x.size() / 3);
	const btFemSolverSettings& settings = body.m_body->getSolverSettings();
	if (nodes < 2 * settings.m_coarseAggregateSize) return false;  // the own solve uses block Jacobi there too
	if (nodes > settings.m_directFallbackMaxNodes) return true;
	return twoLevelGroup();
}

bool Newton::twoLevelGroup() const
{
	if (m_group.size() != 1 || !m_rigidGroup.empty()) return false;
	return m_ctx.m_bodies[m_group[0]].m_x.size() / 3 >= kTwoLevelMinNodes;
}

bool Newton::buildGroupPreconditioner()
{
	btFemStageTimer timer(m_ctx.m_stats.m_preconditionerSeconds);
	if (twoLevelGroup()) return false;
	int maxNodes = 0;
	for (size_t b : m_group) maxNodes = std::max(maxNodes, m_ctx.m_bodies[b].m_body->getSolverSettings().m_directFallbackMaxNodes);
	if (!m_groupFactor.begin(m_ctx.m_bodies, m_group, m_rigidGroup, maxNodes)) return false;
	for (size_t b : m_group) m_groupFactor.addBody(b, *m_ctx.m_bodies[b].m_matrix);
	for (size_t k : m_rigidGroup) m_groupFactor.addRigid(k, rigidMass(k));
	m_groupFactor.beginTerms();
	addContactTerms();
	++m_ctx.m_stats.m_factorizations;
	return m_groupFactor.factorize();
}

bool Newton::updateGroupPreconditioner()
{
	btFemStageTimer timer(m_ctx.m_stats.m_preconditionerSeconds);
	m_groupFactor.beginUpdate();
	addContactTerms();
	const bool updated = m_groupFactor.update();
	m_ctx.m_stats.m_factorUpdates += updated ? 1 : 0;
	return updated;
}

void Newton::addContactTerms()
{
	for (int k : m_active)
	{
		const btFemContactPrimitive& c = m_prims[size_t(k)];
		m_groupFactor.addTerms(c.m_terms, c.m_numTerms, c.m_rigidTerm, m_h * m_h * c.m_kappa * btFemBarrier::second(c.m_d, c.m_dhat) * c.m_normal * c.m_normal.transpose());
	}
	for (const LaggedFriction& f : m_friction) m_groupFactor.addTerms(f.m_terms, f.m_numTerms, f.m_rigidTerm, frictionHessian(m_ctx, f));
	m_inversion.addToFactorization(m_h, m_groupFactor);
	m_attach.forEachTerm(m_h, [&](const std::array<btFemContactTerm, 4>& terms, int count, const btFemRigidTerm& rigid, const Eigen::Matrix3d& H) {
		m_groupFactor.addTerms(terms, count, rigid, H);
	});
	m_joints.forEachBlock(m_h, [&](size_t a, size_t b, const Matrix6& H) { m_groupFactor.addRigidBlock(a, b, H); });
	m_rigidRigid.forEachBlock(m_ctx, m_h, [&](size_t a, size_t b, const Matrix6& H) { m_groupFactor.addRigidBlock(a, b, H); });
}

void Newton::buildBodyPreconditioners()
{
	btFemStageTimer timer(m_ctx.m_stats.m_preconditionerSeconds);
	// Each body's own blocks of the Newton matrix: A plus the contact terms between its own
	// nodes (rigid contacts, the face side of a vertex-face pair). A body with contact terms (and
	// no more nodes than the direct fallback takes) is preconditioned by the exact factorisation
	// of those blocks, built once per substep at its first iteration with terms: PCG then only
	// resolves the coupling between bodies and how the terms changed since. The others (no
	// terms yet, or too large) by block Jacobi of the same blocks, rebuilt every iteration.
	const size_t numBodies = m_ctx.m_bodies.size();
	m_precond.assign(numBodies, {});
	m_direct.resize(numBodies, 0);
	m_twoLevel.assign(numBodies, 0);
	std::vector<unsigned char> hasTerms(numBodies, 0), factorNow(numBodies, 0);
	for (int k : m_active)
		for (int t = 0; t < m_prims[size_t(k)].m_numTerms; ++t) hasTerms[size_t(m_prims[size_t(k)].m_terms[size_t(t)].m_body)] = 1;
	m_inversion.forEachBlock(m_h, [&](int body, int, int, const Eigen::Matrix3d&) { hasTerms[size_t(body)] = 1; });
	m_attach.forEachNode([&](int body, int) { hasTerms[size_t(body)] = 1; });
	for (size_t b : m_group)
	{
		const btFemStepBody& body = m_ctx.m_bodies[b];
		m_twoLevel[b] = twoLevelBody(b) ? 1 : 0;
		if (!m_twoLevel[b] && (m_direct[b] || !hasTerms[b] || body.m_x.size() / 3 > body.m_body->getSolverSettings().m_directFallbackMaxNodes)) continue;
		btFemBlockMatrix& m = body.m_cache->m_matrix;
		if (body.m_cache->m_matrixPattern != &body.m_matrix->pattern())
		{
			m.reset(body.m_matrix->pattern());
			body.m_cache->m_matrixPattern = &body.m_matrix->pattern();
		}
		const int numBlocks = int(body.m_matrix->pattern().m_column.size());
		for (int k = 0; k < numBlocks; ++k) m.block(k) = body.m_matrix->block(k);
		factorNow[b] = 1;
	}
	auto addTerms = [&](const std::array<btFemContactTerm, 4>& terms, int count, const Eigen::Matrix3d& H) {
		for (int i = 0; i < count; ++i)
			for (int j = 0; j < count; ++j)
			{
				const btFemContactTerm& ti = terms[size_t(i)];
				const btFemContactTerm& tj = terms[size_t(j)];
				if (ti.m_body != tj.m_body || !factorNow[size_t(ti.m_body)]) continue;
				btFemBlockMatrix& m = m_ctx.m_bodies[size_t(ti.m_body)].m_cache->m_matrix;
				const int k = findBlock(m.pattern(), ti.m_node, tj.m_node);
				if (k >= 0) m.block(k) += ti.m_coeff * tj.m_coeff * H;
			}
	};
	std::vector<std::vector<Eigen::Matrix3d>> diag(numBodies);
	for (size_t b : m_group)
	{
		const btFemStepBody& body = m_ctx.m_bodies[b];
		const int n = body.m_matrix->numRows();
		diag[b].resize(size_t(n));
		for (int i = 0; i < n; ++i) diag[b][size_t(i)] = body.m_matrix->block(body.m_matrix->pattern().m_diagonal[size_t(i)]);
	}
	auto addDiagonal = [&](const std::array<btFemContactTerm, 4>& terms, int count, const Eigen::Matrix3d& H) {
		for (int t = 0; t < count; ++t) diag[size_t(terms[size_t(t)].m_body)][size_t(terms[size_t(t)].m_node)] += terms[size_t(t)].m_coeff * terms[size_t(t)].m_coeff * H;
	};
	std::vector<Matrix6> rigidBlock(m_ctx.m_rigids.size());
	for (size_t k : m_rigidGroup) rigidBlock[k - numBodies] = rigidMass(k);
	auto addRigid = [&](const btFemRigidTerm& rigid, const Eigen::Matrix3d& H) {
		if (rigid.m_unknown >= 0) rigidBlock[size_t(rigid.m_unknown) - numBodies] += rigid.jacobian().transpose() * H * rigid.jacobian();
	};
	for (int k : m_active)
	{
		const btFemContactPrimitive& c = m_prims[size_t(k)];
		const Eigen::Matrix3d nn = m_h * m_h * c.m_kappa * btFemBarrier::second(c.m_d, c.m_dhat) * c.m_normal * c.m_normal.transpose();
		addTerms(c.m_terms, c.m_numTerms, nn);
		addDiagonal(c.m_terms, c.m_numTerms, nn);
		addRigid(c.m_rigidTerm, nn);
	}
	for (const LaggedFriction& f : m_friction)
	{
		const Eigen::Matrix3d tt = frictionHessian(m_ctx, f);
		addTerms(f.m_terms, f.m_numTerms, tt);
		addDiagonal(f.m_terms, f.m_numTerms, tt);
		addRigid(f.m_rigidTerm, tt);
	}
	m_attach.forEachTerm(m_h, [&](const std::array<btFemContactTerm, 4>& terms, int count, const btFemRigidTerm& rigid, const Eigen::Matrix3d& H) {
		addTerms(terms, count, H);
		addDiagonal(terms, count, H);
		addRigid(rigid, H);
	});
	m_joints.forEachBlock(m_h, [&](size_t a, size_t b, const Matrix6& H) {
		if (a == b) rigidBlock[a - numBodies] += H;
	});
	m_rigidRigid.forEachBlock(m_ctx, m_h, [&](size_t a, size_t b, const Matrix6& H) {
		if (a == b) rigidBlock[a - numBodies] += H;
	});
	m_inversion.forEachBlock(m_h, [&](int body, int a, int b, const Eigen::Matrix3d& H) {
		if (a == b) diag[size_t(body)][size_t(a)] += H;
		if (!factorNow[size_t(body)]) return;
		btFemBlockMatrix& m = m_ctx.m_bodies[size_t(body)].m_cache->m_matrix;
		const int k = findBlock(m.pattern(), a, b);
		if (k >= 0) m.block(k) += H;
	});
	m_rigidPrecond.assign(m_ctx.m_rigids.size(), Matrix6::Zero());
	for (size_t k : m_rigidGroup) m_rigidPrecond[k - numBodies] = rigidBlock[k - numBodies].inverse();
	for (size_t b : m_group)
	{
		btFemStepBody& body = m_ctx.m_bodies[b];
		const std::vector<unsigned char>& fixed = *body.m_fixed;
		if (m_twoLevel[b])
		{
			// Rebuilt at every call: the coarse matrix P^T (A + terms) P is one pass over the
			// blocks and a small factorisation. A coarse factorisation that fails: block Jacobi.
			const btFemSolverSettings& settings = body.m_body->getSolverSettings();
			m_twoLevel[b] = body.m_cache->m_twoLevel.update(body.m_cache->m_matrix, body.m_x, fixed, settings.m_coarseAggregateSize, settings.m_numThreads) ? 1 : 0;
			m_direct[b] = 0;
		}
		// Not positive definite (inverted elements): block Jacobi.
		else if (factorNow[b])
			m_direct[b] = btFemFactorizeDirect(body.m_cache->m_matrix, fixed, body.m_cache->m_direct) ? 1 : 0;
		if (m_direct[b]) continue;
		m_precond[b].resize(diag[b].size());
		for (size_t i = 0; i < diag[b].size(); ++i) m_precond[b][i] = fixed[i] ? Eigen::Matrix3d::Zero() : Eigen::Matrix3d(diag[b][i].inverse());
	}
}

int Newton::pcg(const Vectors& g, Vectors& x, int cap, bool* converged)
{
	btFemStageTimer timer(m_ctx.m_stats.m_pcgSeconds);
	if (converged) *converged = true;
	const int maxIterations = cap >= 0 ? std::min(cap, m_s.m_maxCgIterations) : m_s.m_maxCgIterations;
	// Solves H x = -g from x = 0: with an SPD H every iterate is a descent direction of Phi.
	resize(x);
	resize(m_r, false);
	resize(m_z, false);
	resize(m_p, false);
	resize(m_q, false);
	for (size_t b : m_unknowns) m_r[b] = -g[b];
	auto precondition = [&](const Vectors& r, Vectors& z) {
		if (m_useGroup)
		{
			m_groupFactor.apply(r, z);
			return;
		}
		for (size_t b : m_group)
		{
			if (m_direct[b])
			{
				btFemApplyDirect(m_ctx.m_bodies[b].m_cache->m_direct, r[b], z[b]);
				continue;
			}
			if (m_twoLevel[b])
			{
				m_ctx.m_bodies[b].m_cache->m_twoLevel.apply(m_precond[b], r[b], z[b], m_ctx.m_bodies[b].m_body->getSolverSettings().m_numThreads);
				continue;
			}
			for (size_t i = 0; i < m_precond[b].size(); ++i) z[b].segment<3>(3 * Eigen::Index(i)) = m_precond[b][i] * r[b].segment<3>(3 * Eigen::Index(i));
		}
		for (size_t k : m_rigidGroup) z[k] = m_rigidPrecond[k - m_ctx.m_bodies.size()] * r[k];
	};
	// The volume term's rank-one Hessians (btFemVolumeTerm) are not in the factorisation: without
	// them PCG took more iterations, which made the cost rule refactorise more often, for nothing
	// (the plates: +39 % factorisation instructions). With U = P^-1 A, the Woodbury identity
	// (P + A W A^T)^-1 = P^-1 - U (W^-1 + A^T U)^-1 U^T corrects the preconditioner exactly for
	// them: one more application of P per active region and per PCG solve. Not btFemLowRankUpdate:
	// that one corrects a change on a few node blocks, and a region's gradient spans its whole
	// surface (g g^T would be dense there); this one also serves the per-body preconditioners.
	using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxVolumeCorrection, kMaxVolumeCorrection>;
	using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxVolumeCorrection, 1>;
	const int numVolume = m_volume.numActiveRegions() <= kMaxVolumeCorrection ? m_volume.numActiveRegions() : 0;
	Eigen::LLT<Small> capacitance;
	if (numVolume > 0)
	{
		m_volumeResponse.resize(size_t(numVolume));
		Small S(numVolume, numVolume);
		for (int k = 0; k < numVolume; ++k)
		{
			resize(m_q);
			m_volume.addActive(k, 1, m_q);
			resize(m_volumeResponse[size_t(k)], false);
			precondition(m_q, m_volumeResponse[size_t(k)]);
		}
		for (int k = 0; k < numVolume; ++k)
			for (int l = 0; l < numVolume; ++l) S(k, l) = m_volume.dotActive(k, m_volumeResponse[size_t(l)]) + (k == l ? 1 / m_volume.activeWeight(k, m_h) : 0);
		capacitance.compute(S);
	}
	const bool corrected = numVolume > 0 && capacitance.info() == Eigen::Success;
	auto preconditionAll = [&](const Vectors& r, Vectors& z) {
		precondition(r, z);
		if (!corrected) return;
		SmallVector t(numVolume);
		for (int k = 0; k < numVolume; ++k) t[k] = dot(m_volumeResponse[size_t(k)], r);
		const SmallVector y = capacitance.solve(t);
		for (int k = 0; k < numVolume; ++k)
			for (size_t b : m_unknowns) z[b] -= y[k] * m_volumeResponse[size_t(k)][b];
	};
	preconditionAll(m_r, m_z);
	for (size_t b : m_unknowns) m_p[b] = m_z[b];
	double rz = dot(m_r, m_z);
	const double r0 = std::sqrt(dot(m_r, m_r));
	if (!(r0 > 0)) return 0;
	int it = 0;
	for (; it < maxIterations; ++it)
	{
		applyHessian(m_p, m_q);
		const double pq = dot(m_p, m_q);
		if (!(pq > 0)) break;
		const double a = rz / pq;
		for (size_t b : m_unknowns)
		{
			x[b] += a * m_p[b];
			m_r[b] -= a * m_q[b];
		}
		if (std::sqrt(dot(m_r, m_r)) <= m_s.m_cgTolerance * r0) return it + 1;
		preconditionAll(m_r, m_z);
		const double rzNew = dot(m_r, m_z);
		const double beta = rzNew / rz;
		rz = rzNew;
		for (size_t b : m_unknowns) m_p[b] = m_z[b] + beta * m_p[b];
	}
	if (converged && it == maxIterations) *converged = false;
	return it + 1;
}
}  // namespace btFemContactNewtonDetail

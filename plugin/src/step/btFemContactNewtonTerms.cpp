#include "btFemContactNewtonSolver.h"

namespace btFemContactNewtonDetail
{
void Newton::evaluate(std::vector<btFemContactPrimitive>& prims, std::vector<int>& active)
{
	active.clear();
	btFemIterateView at{&m_ctx.m_bodies, nullptr, 0.0};
	for (size_t k = 0; k < prims.size(); ++k)
		if (btFemEvaluatePrimitive(m_ctx, at, prims[k]) && prims[k].m_d < prims[k].m_dhat && prims[k].m_d > 0) active.push_back(int(k));
}

void Newton::freezeFriction(const std::vector<btFemContactPrimitive>& prims, const std::vector<int>& active)
{
	m_friction.clear();
	if (!m_s.m_friction) return;
	for (int k : active)
	{
		const btFemContactPrimitive& p = prims[size_t(k)];
		if (!(p.m_friction > 0)) continue;
		const double lambda = p.m_kappa * std::abs(btFemBarrier::first(p.m_d, p.m_dhat));
		if (!(lambda > 0)) continue;
		LaggedFriction f;
		f.m_numTerms = p.m_numTerms;
		f.m_terms = p.m_terms;
		f.m_rigidTerm = p.m_rigidTerm;
		f.m_tangent = Eigen::Matrix3d::Identity() - p.m_normal * p.m_normal.transpose();
		// The relative velocity of the whole term set minus what the FEM nodes contribute.
		Eigen::Vector3d femPart = Eigen::Vector3d::Zero();
		for (int t = 0; t < p.m_numTerms; ++t)
		{
			const btFemContactTerm& term = p.m_terms[size_t(t)];
			const btFemStepBody& b = m_ctx.m_bodies[size_t(term.m_body)];
			femPart += term.m_coeff * (b.m_v0.segment<3>(3 * term.m_node) + b.m_deltaV.segment<3>(3 * term.m_node));
		}
		f.m_rigidVelocity = femPart - btFemPrimitiveRelativeVelocity(m_ctx, p);
		f.m_scale = m_h * p.m_friction * lambda;
		f.m_epsilon = std::max(1e-12, m_s.m_frictionVelocity);
		f.m_rigid = p.m_rigid;
		f.m_point = p.m_rigidPoint;
		f.m_cornerFace = btFemRigidIsPointSide(p.m_kind);
		m_friction.push_back(f);
	}
}

/// Relative tangential velocity of a lagged friction pair with dv + alpha dir.
Eigen::Vector3d tangentialVelocity(const btFemStepContext& ctx, const LaggedFriction& f, const Vectors* dir, double alpha)
{
	const std::vector<btFemStepBody>& bodies = ctx.m_bodies;
	Eigen::Vector3d v = -f.m_rigidVelocity;
	if (f.m_rigidTerm.m_unknown >= 0)
	{
		// The rigid side's velocity change from Bullet's (which m_rigidVelocity holds).
		const btFemStepRigid& r = ctx.m_rigids[size_t(f.m_rigidTerm.m_unknown) - bodies.size()];
		Vector6 du = r.m_u - r.m_target;
		if (dir && alpha != 0) du += alpha * (*dir)[size_t(f.m_rigidTerm.m_unknown)];
		v += f.m_rigidTerm.jacobian() * du;
	}
	for (int t = 0; t < f.m_numTerms; ++t)
	{
		const btFemContactTerm& term = f.m_terms[size_t(t)];
		const btFemStepBody& b = bodies[size_t(term.m_body)];
		Eigen::Vector3d vn = b.m_v0.segment<3>(3 * term.m_node) + b.m_deltaV.segment<3>(3 * term.m_node);
		if (dir && alpha != 0) vn += alpha * (*dir)[size_t(term.m_body)].segment<3>(3 * term.m_node);
		v += term.m_coeff * vn;
	}
	return f.m_tangent * v;
}

void Newton::gradient(Vectors& g, Vectors& quadPart)
{
	for (size_t b : m_group)
	{
		const btFemStepBody& body = m_ctx.m_bodies[b];
		body.m_matrix->multiplyDot(body.m_deltaV, quadPart[b], *body.m_fixed);
		quadPart[b] -= *body.m_rhs;
		g[b] = quadPart[b];
	}
	for (size_t k : m_rigidGroup)
	{
		const btFemStepRigid& r = rigidOf(k);
		quadPart[k] = rigidMass(k) * (r.m_u - r.m_target);
		g[k] = quadPart[k];
	}
	for (int k : m_active)
	{
		const btFemContactPrimitive& p = m_prims[size_t(k)];
		const double scale = m_h * p.m_kappa * btFemBarrier::first(p.m_d, p.m_dhat);
		for (int t = 0; t < p.m_numTerms; ++t) g[size_t(p.m_terms[size_t(t)].m_body)].segment<3>(3 * p.m_terms[size_t(t)].m_node) += scale * p.m_terms[size_t(t)].m_coeff * p.m_normal;
		if (p.m_rigidTerm.m_unknown >= 0) g[size_t(p.m_rigidTerm.m_unknown)] += p.m_rigidTerm.jacobian().transpose() * (scale * p.m_normal);
	}
	for (const LaggedFriction& f : m_friction)
	{
		const Eigen::Vector3d vt = tangentialVelocity(m_ctx, f, nullptr, 0);
		const double s = vt.norm();
		if (!(s > 0)) continue;
		const Eigen::Vector3d force = f.m_scale * f1(s, f.m_epsilon) / s * vt;
		for (int t = 0; t < f.m_numTerms; ++t) g[size_t(f.m_terms[size_t(t)].m_body)].segment<3>(3 * f.m_terms[size_t(t)].m_node) += f.m_terms[size_t(t)].m_coeff * force;
		if (f.m_rigidTerm.m_unknown >= 0) g[size_t(f.m_rigidTerm.m_unknown)] += f.m_rigidTerm.jacobian().transpose() * force;
	}
	m_inversion.addGradient(m_h, g);
	m_volume.addGradient(m_h, g);
	m_attach.addGradient(m_h, g);
	m_joints.addGradient(m_h, g);
	m_rigidRigid.addGradient(m_ctx, m_h, g);
	for (size_t b : m_group)
	{
		const std::vector<unsigned char>& fixed = *m_ctx.m_bodies[b].m_fixed;
		for (size_t i = 0; i < fixed.size(); ++i)
			if (fixed[i]) g[b].segment<3>(3 * Eigen::Index(i)).setZero();
	}
}

/// Hessian of a lagged friction pair's dissipation h mu lambda F0(|T v|) in the relative velocity
/// (IPC's, which is positive semi-definite as it stands): with s = |T v| and u its direction,
/// h mu lambda [f1(s)/s T + (f1'(s) - f1(s)/s) u u^T]. Sliding (s >= eps) that is (1/s)(T - u u^T):
/// no curvature along the slip. Approximating it by f1(s)/s T instead made Newton treat sliding
/// as stiff along the slip and converge linearly over tens of iterations.
Eigen::Matrix3d frictionHessian(const btFemStepContext& ctx, const LaggedFriction& f)
{
	const Eigen::Vector3d vt = tangentialVelocity(ctx, f, nullptr, 0);
	const double s = vt.norm(), eps = f.m_epsilon;
	if (!(s > 0) || f.m_stick) return f.m_scale * 2 / eps * f.m_tangent;
	const Eigen::Vector3d u = vt / s;
	const double along = s >= eps ? 1 / s : (2 - s / eps) / eps;  // f1(s)/s
	const double slip = s >= eps ? -1 / s : -s / (eps * eps);     // f1'(s) - f1(s)/s
	return f.m_scale * (along * f.m_tangent + slip * u * u.transpose());
}

void Newton::applyHessian(const Vectors& p, Vectors& out)
{
	for (size_t b : m_group)
	{
		const btFemStepBody& body = m_ctx.m_bodies[b];
		body.m_matrix->multiplyDot(p[b], out[b], *body.m_fixed);
	}
	for (size_t k : m_rigidGroup) out[k] = rigidMass(k) * p[k];
	for (int k : m_active)
	{
		const btFemContactPrimitive& c = m_prims[size_t(k)];
		const double stiffness = m_h * m_h * c.m_kappa * btFemBarrier::second(c.m_d, c.m_dhat);
		double s = 0;
		for (int t = 0; t < c.m_numTerms; ++t) s += c.m_terms[size_t(t)].m_coeff * c.m_normal.dot(p[size_t(c.m_terms[size_t(t)].m_body)].segment<3>(3 * c.m_terms[size_t(t)].m_node));
		const Eigen::Matrix<double, 3, 6> J = c.m_rigidTerm.jacobian();
		if (c.m_rigidTerm.m_unknown >= 0) s += c.m_normal.dot(J * p[size_t(c.m_rigidTerm.m_unknown)]);
		for (int t = 0; t < c.m_numTerms; ++t)
			out[size_t(c.m_terms[size_t(t)].m_body)].segment<3>(3 * c.m_terms[size_t(t)].m_node) += stiffness * s * c.m_terms[size_t(t)].m_coeff * c.m_normal;
		if (c.m_rigidTerm.m_unknown >= 0) out[size_t(c.m_rigidTerm.m_unknown)] += J.transpose() * (stiffness * s * c.m_normal);
	}
	for (const LaggedFriction& f : m_friction)
	{
		const Eigen::Matrix3d hessian = frictionHessian(m_ctx, f);
		Eigen::Vector3d u = Eigen::Vector3d::Zero();
		for (int t = 0; t < f.m_numTerms; ++t) u += f.m_terms[size_t(t)].m_coeff * p[size_t(f.m_terms[size_t(t)].m_body)].segment<3>(3 * f.m_terms[size_t(t)].m_node);
		if (f.m_rigidTerm.m_unknown >= 0) u += f.m_rigidTerm.jacobian() * p[size_t(f.m_rigidTerm.m_unknown)];
		u = hessian * u;
		for (int t = 0; t < f.m_numTerms; ++t) out[size_t(f.m_terms[size_t(t)].m_body)].segment<3>(3 * f.m_terms[size_t(t)].m_node) += f.m_terms[size_t(t)].m_coeff * u;
		if (f.m_rigidTerm.m_unknown >= 0) out[size_t(f.m_rigidTerm.m_unknown)] += f.m_rigidTerm.jacobian().transpose() * u;
	}
	m_inversion.applyHessian(m_h, p, out);
	m_volume.applyHessian(m_h, p, out);
	m_attach.applyHessian(m_h, p, out);
	m_joints.applyHessian(m_h, p, out);
	m_rigidRigid.applyHessian(m_ctx, m_h, p, out);
	for (size_t b : m_group)
	{
		const std::vector<unsigned char>& fixed = *m_ctx.m_bodies[b].m_fixed;
		for (size_t i = 0; i < fixed.size(); ++i)
			if (fixed[i]) out[b].segment<3>(3 * Eigen::Index(i)).setZero();
	}
}

double Newton::contactEnergy(const std::vector<btFemContactPrimitive>& prims, const Vectors& disp, double alpha)
{
	btFemIterateView at{&m_ctx.m_bodies, &disp, alpha};
	double sum = 0;
	for (btFemContactPrimitive p : prims)
	{
		if (!btFemEvaluatePrimitive(m_ctx, at, p)) continue;
		if (!(p.m_d > 0)) return std::numeric_limits<double>::infinity();
		sum += p.m_kappa * btFemBarrier::value(p.m_d, p.m_dhat);
	}
	return sum;
}

double Newton::frictionEnergy(const Vectors& dir, double alpha) const
{
	double sum = 0;
	for (const LaggedFriction& f : m_friction) sum += f.m_scale * f0(tangentialVelocity(m_ctx, f, &dir, alpha).norm(), f.m_epsilon);
	return sum;
}

double Newton::stepBound(const std::vector<btFemContactPrimitive>& prims, const Vectors& disp)
{
	btFemIterateView from{&m_ctx.m_bodies, &disp, 0.0};
	double alpha = 1;
	for (const btFemContactPrimitive& p : prims) alpha = std::min(alpha, btFemPrimitiveStepBound(m_ctx, from, p, m_s.m_ccdKeep));
	return alpha;
}

bool Newton::predictSticking()
{
	// Semi-smooth step for friction: a sliding contact's exact Hessian has no curvature along its
	// slip, so where friction would stop it within the substep the Newton step carries its slip
	// past zero, into the V of |s|, and the line search then cuts the whole step for that one
	// contact (contacts coming to rest one at a time, 15-30 iterations a substep). Such a contact
	// is predicted to stick: it is modelled on the sticking branch about zero slip, the quadratic
	// h mu lambda |T v|^2 / eps (F0 to second order there), gradient and Hessian, and the
	// direction is solved again. The line search and the stop still take the true potential
	// (Phi's gradient, the exact step), so the minimiser is the same; only the path changes.
	int stick = 0;
	for (LaggedFriction& f : m_friction)
	{
		f.m_stick = false;
		const Eigen::Vector3d vt = tangentialVelocity(m_ctx, f, nullptr, 0);
		const double s = vt.norm();
		if (s < f.m_epsilon) continue;  // already on the sticking branch: its curvature is there
		const Eigen::Vector3d full = tangentialVelocity(m_ctx, f, &m_dir, 1);
		f.m_stick = full.dot(vt) < f.m_epsilon * s;  // the full step ends its slip (reaches or passes zero)
		stick += f.m_stick;
	}
	if (stick == 0) return false;
	resize(m_exactDir, false);
	for (size_t i : m_unknowns) m_exactDir[i] = m_dir[i];
	stickGradient(m_stickGrad);
	// The stick model changes the matrix by rank 2 per predicted contact: PCG preconditioned by
	// the factorisation in hand converges in about twice their number of iterations more, cheaper
	// than a factorisation while that is less than half one (buildPreconditioner's rule). Measured
	// in instructions: always refactorising cost the ball 2 % more, never refactorising the bunny 5 %.
	// Where the factorisation in hand can be corrected for the stick model's terms exactly
	// (btFemLowRankUpdate), that is cheaper than either.
	const bool corrected = m_useGroup && updateGroupPreconditioner();
	if (!corrected && (!m_useGroup || 2.0 * stick + 1 > std::max(4.0, 0.5 * m_groupFactor.factorizationInIterations())))
	{
		m_useGroup = buildGroupPreconditioner();
		m_factorHasStick = m_useGroup;
		if (!m_useGroup) buildBodyPreconditioners();
	}
	m_lastCg = pcg(m_stickGrad, m_dir);
	for (LaggedFriction& f : m_friction) f.m_stick = false;
	// The stick model's direction solves another model than Phi's: kept only where it descends Phi.
	if (!(dot(m_grad, m_dir) < 0))
		for (size_t i : m_unknowns) m_dir[i] = m_exactDir[i];
	return true;
}

void Newton::stickGradient(Vectors& g) const
{
	// Phi's gradient with each predicted contact's friction force h mu lambda f1(s)/s T v replaced
	// by the stick model's 2 h mu lambda / eps T v.
	g.resize(m_grad.size());
	for (size_t i : m_unknowns) g[i] = m_grad[i];
	for (const LaggedFriction& f : m_friction)
	{
		if (!f.m_stick) continue;
		const Eigen::Vector3d vt = tangentialVelocity(m_ctx, f, nullptr, 0);
		const double s = vt.norm();
		const Eigen::Vector3d extra = f.m_scale * (2 / f.m_epsilon - f1(s, f.m_epsilon) / s) * vt;
		for (int t = 0; t < f.m_numTerms; ++t) g[size_t(f.m_terms[size_t(t)].m_body)].segment<3>(3 * f.m_terms[size_t(t)].m_node) += f.m_terms[size_t(t)].m_coeff * extra;
		if (f.m_rigidTerm.m_unknown >= 0) g[size_t(f.m_rigidTerm.m_unknown)] += f.m_rigidTerm.jacobian().transpose() * extra;
	}
	for (size_t b : m_group)
	{
		const std::vector<unsigned char>& fixed = *m_ctx.m_bodies[b].m_fixed;
		for (size_t i = 0; i < fixed.size(); ++i)
			if (fixed[i]) g[b].segment<3>(3 * Eigen::Index(i)).setZero();
	}
}

void Newton::stiffenClosingBarriers()
{
	// A barrier holds a pair pressed with force F at about d = kappa dhat^2 / F. Against the force
	// of a far-from-rest stiff body (a half-inverted 3.3e7 Pa bunny: the step's quadratic model
	// puts its minimiser metres away) that is below round-off, and a solve at its iteration cap
	// closes such a gap geometrically, one CCD-limited step after another, until round-off crosses
	// it (stress seeds 5 and 90, docs/contact.md). As in IPC (Li et al. 2020, its adaptive kappa):
	// while the closest active pair is nearer than kClose of its dhat and still closing, every
	// barrier of the solve doubles its stiffness, up to kMaxScale; the solve's minimiser then
	// keeps that pair some orders of magnitude further apart. Pairs at rest sit at a good fraction
	// of dhat and never come this close, so ordinary contact keeps the barrier it had.
	if (!m_s.m_adaptiveBarrierStiffness) return;
	const double kClose = 1e-4, kMaxScale = 1e12;
	double closeness = std::numeric_limits<double>::infinity();
	for (int k : m_active) closeness = std::min(closeness, m_prims[size_t(k)].m_d / m_prims[size_t(k)].m_dhat);
	const bool closing = closeness < kClose && closeness < m_lastCloseness;
	m_lastCloseness = closeness;
	if (!closing || m_kappaScale >= kMaxScale) return;
	m_kappaScale *= 2;
	for (btFemContactPrimitive& p : m_prims) p.m_kappa *= 2;
	++m_ctx.m_stats.m_barrierStiffenings;
}

bool Newton::relineariseLagging()
{
	btFemStageTimer timer(m_ctx.m_stats.m_relinearizeSeconds);
	bool any = false;
	m_nonlinear.resize(m_ctx.m_bodies.size(), 0);
	for (size_t b : m_group)
	{
		btFemStepBody& body = m_ctx.m_bodies[b];
		const btFemSolverSettings& settings = body.m_body->getSolverSettings();
		if (m_relinearisations >= settings.m_maxRelinearisations) continue;
		const btFemImplicitIntegrator& integrator = btFemBodyAccess::integrator(*body.m_body);
		if (integrator.rotationLag(body.m_x, body.m_body->getTetRotations(), settings.m_numThreads) <= settings.m_maxRotationLag) continue;
		// The line search sums the energy gap over the tets that lag (the union over this
		// solve's re-linearisations): summing it over every tet cost a quarter of a resting
		// bunny's step (one polar decomposition per tet per trial).
		std::vector<int> lagging;
		integrator.laggingTets(body.m_x, body.m_body->getTetRotations(), btFemImplicitIntegrator::kGapLagFraction * settings.m_maxRotationLag, lagging);
		m_gapTets.resize(m_ctx.m_bodies.size());
		std::vector<int>& set = m_gapTets[b];
		std::vector<int> merged;
		std::set_union(set.begin(), set.end(), lagging.begin(), lagging.end(), std::back_inserter(merged));
		set.swap(merged);
		btFemBodyAccess::relinearise(*body.m_body, m_h, body.m_x);
		++m_ctx.m_stats.m_relinearizations;
		m_nonlinear[b] = 1;
		any = true;
	}
	if (any) ++m_relinearisations;
	return any;
}

double Newton::nonlinearGap(size_t b, double alpha)
{
	if (b >= m_nonlinear.size() || !m_nonlinear[b]) return 0;
	const btFemStepBody& body = m_ctx.m_bodies[b];
	const Eigen::VectorXd x = body.m_x + alpha * m_disp[b];
	return btFemBodyAccess::integrator(*body.m_body).nonlinearEnergyGap(x, body.m_body->getTetRotations(), &m_gapTets[b]);
}
}  // namespace btFemContactNewtonDetail

#include "btFemInversionBarrier.h"
#include "btFemCofactor.h"
#include "btFemGroupFactorization.h"
#include "contact/btFemBarrier.h"
#include "contact/btFemContactGeometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace
{
using Matrix34 = Eigen::Matrix<double, 3, 4>;

/// F = sum_a x_a g_a^T of one tet at positions x (+ alpha d).
Eigen::Matrix3d deformationGradient(const btFemTetRestData& tet, const Eigen::VectorXd& x, const Eigen::VectorXd* d, double alpha)
{
	Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
	for (int a = 0; a < 4; ++a)
	{
		Eigen::Vector3d p = x.segment<3>(3 * tet.m_nodes[size_t(a)]);
		if (d && alpha != 0) p += alpha * d->segment<3>(3 * tet.m_nodes[size_t(a)]);
		F.noalias() += p * tet.m_gradients.col(a).transpose();
	}
	return F;
}

/// D = sum_a d_a g_a^T: F's change over a whole step.
Eigen::Matrix3d gradientChange(const btFemTetRestData& tet, const Eigen::VectorXd& d)
{
	Eigen::Matrix3d D = Eigen::Matrix3d::Zero();
	for (int a = 0; a < 4; ++a) D.noalias() += d.segment<3>(3 * tet.m_nodes[size_t(a)]) * tet.m_gradients.col(a).transpose();
	return D;
}

/// A bound on |det(F + t D) - det F| over t in [0, 1] from the Frobenius norms f = |F|, e = |D|:
/// f^2 e / sqrt 3 + f e^2 / sqrt 3 + e^3 / (3 sqrt 3) (the cofactor's singular values are products
/// of two of the matrix's, so |cof X| <= |X|^2 / sqrt 3, and |det X| <= |X|^3 / (3 sqrt 3)).
double determinantReach(double f, double e) { return e * (f * f + f * e + e * e / 3) / std::sqrt(3.0); }

/// det(F + alpha D) = c0 + c1 alpha + c2 alpha^2 + c3 alpha^3.
std::array<double, 4> determinantCubic(const Eigen::Matrix3d& F, const Eigen::Matrix3d& D)
{
	return {F.determinant(), btFemCofactor(F).cwiseProduct(D).sum(), btFemCofactor(D).cwiseProduct(F).sum(), D.determinant()};
}

double evalCubic(const std::array<double, 4>& c, double t) { return ((c[3] * t + c[2]) * t + c[1]) * t + c[0]; }

/// First t in (0, 1] where the cubic falls to `level` (< c0), or 2 when it stays above on [0, 1].
/// The cubic is monotone between its critical points: find the first piece that ends below
/// `level` and bisect it.
double firstCrossing(const std::array<double, 4>& c, double level)
{
	// The pieces are found on the cubic scaled to order 1 (J's coefficients are of the tet's
	// volume ratio, which may be 1e-4).
	const double scale = std::max({std::abs(c[0]), std::abs(c[1]), std::abs(c[2]), std::abs(c[3])});
	const double scaled[4] = {c[0] / scale, c[1] / scale, c[2] / scale, c[3] / scale};
	double knots[4];
	const int numKnots = btFemCubicMonotonePieces(scaled, knots);
	for (int k = 1; k < numKnots; ++k)
	{
		double lo = knots[k - 1], hi = knots[k];
		if (evalCubic(c, hi) > level) continue;
		// J(lo) > level >= J(hi), monotone in between.
		// Fixed iterations, no absolute tolerance: a tet at the edge of a thin band may cross
		// within 1e-17 of the step, and rounding that to 0 froze Newton (stress seed 35).
		for (int it = 0; it < 100; ++it)
		{
			const double mid = 0.5 * (lo + hi);
			(evalCubic(c, mid) > level ? lo : hi) = mid;
		}
		return lo;
	}
	return 2;
}

/// How far along the cubic J stays above `level` (< c0; 1 when all the way).
double tetStepBound(const std::array<double, 4>& c, double level)
{
	if (c[0] - (std::abs(c[1]) + std::abs(c[2]) + std::abs(c[3])) > level) return 1;
	return std::min(1.0, firstCrossing(c, level));
}

/// A tet's band (0, w) for the substep that starts it at volume ratio J0, from its band before
/// (0: not held): w = min(kActivation, the largest J0 since it was held), 0 (not held) below
/// kDegenerateRatio or inverted. A tet first held inside kActivation (a flattened start) starts at
/// its band's edge, so the barrier never pushes a start apart with energy it never stored; the
/// band only widens as the tet opens, at states where the barrier is zero in either band, so the
/// potential never jumps. A tet squeezed under the barrier keeps its band (and the barrier's
/// energy): it stiffens, as a potential must. (Starting every substep at the band's edge instead
/// dropped that energy each substep, and a steady load flattened a 2 kPa slab through zero
/// volume in a few substeps: FemContactInversion.StiffBlockPressedIntoSoftSlabInvertsNoTet.)
double nextBand(double band, double J0)
{
	if (!(J0 >= btFemInversionBarrier::kDegenerateRatio)) return 0.0;
	return std::max(band, std::min(btFemInversionBarrier::kActivation, J0));
}
}  // namespace

void btFemInversionBarrier::begin(const btFemStepContext& ctx, const std::vector<size_t>& group)
{
	m_guarded.clear();
	m_active.clear();
	m_mayEnter.clear();
	if (!ctx.m_settings->m_inversionBarrier) return;
	for (size_t b : group)
	{
		const btFemStepBody& body = ctx.m_bodies[b];
		const btFemSharedSettings& shared = body.m_body->getSharedSettings();
		std::vector<double>& band = body.m_cache->m_inversionBand;
		// The floor of flat tets is for bodies that touch another one this substep: an inverted tet
		// there lets the other body's node inside. A body alone (in the solve for its own tets)
		// keeps the behaviour before the floor: the floor, which no force backs, locked a soft beam
		// stretched at a long step (E = 1e3 Pa, h = 1/30 s) in place, at rest 0.3 m below where it
		// hangs (FemDynamics.StableAtLargeStepOverStiffnessRange at another round-off).
		bool touches = false;
		for (const btFemStepPair& pair : ctx.m_pairs) touches = touches || pair.m_a == int(b) || pair.m_b == int(b);
		band.resize(shared.m_tets.size(), 0.0);
		for (size_t t = 0; t < shared.m_tets.size(); ++t)
		{
			const btFemTetRestData& tet = shared.m_tets[t];
			const Eigen::Matrix3d F = deformationGradient(tet, body.m_x, nullptr, 0);
			band[t] = nextBand(band[t], F.determinant());
			// A tet too flat for the barrier (0 < J < kDegenerateRatio) is still kept from
			// inverting in the substep: the step bound alone holds it above half its start J (no
			// barrier force, no energy). Left out, a soft body pressed by a stiff one inverted such
			// a tet and the other body's node ended inside it (stress seeds 845, 857, 255).
			const bool degenerate = touches && !(band[t] > 0) && F.determinant() > 0;
			if (!(band[t] > 0) && !degenerate) continue;
			double gradientSum = 0;
			for (int a = 0; a < 4; ++a) gradientSum += tet.m_gradients.col(a).norm();
			m_guarded.push_back({int(b), int(t), (tet.m_lambda + 2 * tet.m_mu) * tet.m_volume, band[t], gradientSum, F, F.norm(), F.determinant(),
								 degenerate ? 0.5 * F.determinant() : 0.0});
		}
	}
}

int btFemInversionBarrier::evaluate(const btFemStepContext& ctx)
{
	m_active.clear();
	m_minRatio = 1;
	for (Guarded& g : m_guarded)
	{
		const btFemStepBody& body = ctx.m_bodies[size_t(g.m_body)];
		const btFemTetRestData& tet = body.m_body->getSharedSettings().m_tets[size_t(g.m_tet)];
		g.m_F = deformationGradient(tet, body.m_x, nullptr, 0);
		g.m_normF = g.m_F.norm();
		g.m_J = g.m_F.determinant();
		const double J = g.m_J;
		m_minRatio = std::min(m_minRatio, J);
		if (!(J < g.m_band)) continue;
		Active a;
		a.m_body = g.m_body;
		a.m_nodes = tet.m_nodes;
		a.m_slope = g.m_stiffness * btFemBarrier::first(J, g.m_band);
		a.m_curvature = g.m_stiffness * btFemBarrier::second(J, g.m_band);
		a.m_gradient = btFemCofactor(g.m_F) * tet.m_gradients;
		m_active.push_back(a);
	}
	return int(m_active.size());
}

double btFemInversionBarrier::energy(const btFemStepContext& ctx, const Vectors* disp, double alpha) const
{
	double sum = 0;
	for (int k : m_mayEnter)
	{
		const Guarded& g = m_guarded[size_t(k)];
		const btFemStepBody& body = ctx.m_bodies[size_t(g.m_body)];
		const btFemTetRestData& tet = body.m_body->getSharedSettings().m_tets[size_t(g.m_tet)];
		const Eigen::VectorXd* d = disp && (*disp)[size_t(g.m_body)].size() ? &(*disp)[size_t(g.m_body)] : nullptr;
		const double J = deformationGradient(tet, body.m_x, d, alpha).determinant();
		if (!(J > 0)) return std::numeric_limits<double>::infinity();
		sum += g.m_stiffness * btFemBarrier::value(J, g.m_band);
	}
	return sum;
}

double btFemInversionBarrier::stepBound(const btFemStepContext& ctx, const Vectors& disp, double keep)
{
	m_mayEnter.clear();
	// The largest node displacement of each body bounds every tet's |D| <= max |d| sum |grad N|,
	// so most tets are cleared without gathering their nodes.
	m_maxDisplacement.assign(disp.size(), 0.0);
	for (const Guarded& g : m_guarded)
	{
		const Eigen::VectorXd& d = disp[size_t(g.m_body)];
		double& m = m_maxDisplacement[size_t(g.m_body)];
		if (m > 0 || d.size() == 0) continue;
		for (Eigen::Index i = 0; i < d.size() / 3; ++i) m = std::max(m, d.segment<3>(3 * i).squaredNorm());
		m = std::sqrt(m) + std::numeric_limits<double>::min();  // > 0 marks it done
	}
	double alpha = 1;
	for (size_t k = 0; k < m_guarded.size(); ++k)
	{
		const Guarded& g = m_guarded[k];
		const btFemStepBody& body = ctx.m_bodies[size_t(g.m_body)];
		const Eigen::VectorXd& d = disp[size_t(g.m_body)];
		const double J0 = g.m_J;
		if (!(J0 > 0)) continue;  // only where a kinematic node moved it there: nothing to hold
		if (d.size() == 0)
		{
			if (J0 < g.m_band) m_mayEnter.push_back(int(k));
			continue;
		}
		// Most tets never come near the band (or a degenerate tet's floor) and need no cubic.
		const double hold = std::max(g.m_band, g.m_floor);
		if (J0 - determinantReach(g.m_normF, m_maxDisplacement[size_t(g.m_body)] * g.m_gradientSum) >= hold) continue;
		const Eigen::Matrix3d D = gradientChange(body.m_body->getSharedSettings().m_tets[size_t(g.m_tet)], d);
		if (J0 - determinantReach(g.m_normF, D.norm()) >= hold) continue;
		const std::array<double, 4> c = determinantCubic(g.m_F, D);
		if (c[0] - (std::abs(c[1]) + std::abs(c[2]) + std::abs(c[3])) >= hold) continue;
		m_mayEnter.push_back(int(k));
		// A barrier tet may lose a fraction of its J a step (the barrier's energy stops it); a
		// degenerate one has no barrier, so its floor is fixed for the substep: a fraction a step
		// closed J geometrically to round-off and through zero (seed 845: 5e-13, 5e-14, ... -5e-18).
		alpha = std::min(alpha, tetStepBound(c, g.m_floor > 0 ? std::min(g.m_floor, c[0]) : keep * c[0]));
	}
	return std::max(0.0, alpha);
}

double btFemInversionStepBound(const btFemSharedSettings& shared, const Eigen::VectorXd& x, const Eigen::VectorXd& disp, double floor,
							   std::vector<int>* limiting)
{
	double alpha = 1;
	if (limiting) limiting->clear();
	for (size_t t = 0; t < shared.m_tets.size(); ++t)
	{
		const btFemTetRestData& tet = shared.m_tets[t];
		const Eigen::Matrix3d F = deformationGradient(tet, x, nullptr, 0), D = gradientChange(tet, disp);
		const double J0 = F.determinant();
		const double level = std::min(floor, 0.1 * J0);
		if (!(J0 > 0) || J0 - determinantReach(F.norm(), D.norm()) > level) continue;
		const double bound = tetStepBound(determinantCubic(F, D), level);
		if (bound >= 1) continue;
		alpha = std::min(alpha, bound);
		if (limiting) limiting->push_back(int(t));
	}
	return alpha;
}

void btFemInversionBarrier::addGradient(double h, Vectors& g) const
{
	for (const Active& t : m_active)
		for (int a = 0; a < 4; ++a) g[size_t(t.m_body)].segment<3>(3 * t.m_nodes[size_t(a)]) += h * t.m_slope * t.m_gradient.col(a);
}

void btFemInversionBarrier::applyHessian(double h, const Vectors& p, Vectors& out) const
{
	for (const Active& t : m_active)
	{
		const Eigen::VectorXd& pb = p[size_t(t.m_body)];
		double s = 0;
		for (int a = 0; a < 4; ++a) s += t.m_gradient.col(a).dot(pb.segment<3>(3 * t.m_nodes[size_t(a)]));
		s *= h * h * t.m_curvature;
		for (int a = 0; a < 4; ++a) out[size_t(t.m_body)].segment<3>(3 * t.m_nodes[size_t(a)]) += s * t.m_gradient.col(a);
	}
}

void btFemInversionBarrier::addToFactorization(double h, btFemGroupFactorization& factor) const
{
	forEachBlock(h, [&](int body, int a, int b, const Eigen::Matrix3d& H) { factor.addNodeBlock(body, a, b, H); });
}

bool btFemNearInversion(const btFemSharedSettings& shared, const Eigen::VectorXd& x0, const Eigen::VectorXd& x)
{
	for (const btFemTetRestData& tet : shared.m_tets)
	{
		const double J = deformationGradient(tet, x, nullptr, 0).determinant();
		if (J >= btFemInversionBarrier::kActivation) continue;
		const double J0 = deformationGradient(tet, x0, nullptr, 0).determinant();
		if (J0 >= btFemInversionBarrier::kDegenerateRatio && J < std::min(btFemInversionBarrier::kActivation, J0)) return true;
	}
	return false;
}

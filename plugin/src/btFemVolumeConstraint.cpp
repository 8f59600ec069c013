#include "btFemVolumeConstraint.h"
#include "BulletFEM/btFemError.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

namespace
{
using Centroids = std::vector<Eigen::Vector3d>;

void bisect(std::vector<int>::iterator begin, std::vector<int>::iterator end, int parts, const Centroids& c, std::vector<std::vector<int>>& out)
{
	if (parts <= 1 || end - begin <= 1)
	{
		out.emplace_back(begin, end);
		return;
	}
	Eigen::Vector3d lo = c[size_t(*begin)], hi = lo;
	for (auto it = begin; it != end; ++it)
	{
		lo = lo.cwiseMin(c[size_t(*it)]);
		hi = hi.cwiseMax(c[size_t(*it)]);
	}
	int axis = 0;
	(hi - lo).maxCoeff(&axis);
	const int left = parts / 2;
	auto mid = begin + (end - begin) * left / parts;
	std::nth_element(begin, mid, end, [&](int a, int b) {
		const double ca = c[size_t(a)][axis], cb = c[size_t(b)][axis];
		return ca < cb || (ca == cb && a < b);  // deterministic tie-break
	});
	bisect(begin, mid, left, c, out);
	bisect(mid, end, parts - left, c, out);
}
}  // namespace

btFemVolumeConstraint::btFemVolumeConstraint(const btFemSharedSettings& shared, int numRegions, double tolerance)
	: m_shared(shared), m_tolerance(tolerance)
{
	const int numTets = int(shared.m_tets.size());
	if (numRegions < 1 || numRegions > numTets)
		throw btFemError("volume constraint: number of regions " + std::to_string(numRegions) + " must be in [1, " + std::to_string(numTets) + "]");
	if (!(tolerance > 0) || !std::isfinite(tolerance)) throw btFemError("volume constraint: tolerance must be finite and > 0");
	Centroids centroids(static_cast<size_t>(numTets));
	for (int e = 0; e < numTets; ++e)
	{
		Eigen::Vector3d sum = Eigen::Vector3d::Zero();
		for (int n : shared.m_tets[size_t(e)].m_nodes) sum += shared.m_restPositions[size_t(n)];
		centroids[size_t(e)] = sum / 4;
	}
	std::vector<int> order(static_cast<size_t>(numTets));
	std::iota(order.begin(), order.end(), 0);
	bisect(order.begin(), order.end(), numRegions, centroids, m_regionTets);
	for (const std::vector<int>& tets : m_regionTets)
	{
		double volume = 0;
		std::vector<int> nodes;
		for (int e : tets)
		{
			volume += shared.m_tets[size_t(e)].m_volume;
			for (int n : shared.m_tets[size_t(e)].m_nodes) nodes.push_back(n);
		}
		std::sort(nodes.begin(), nodes.end());
		nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
		m_restVolume.push_back(volume);
		m_regionNodes.push_back(std::move(nodes));
	}
	m_gradient.setZero(3 * Eigen::Index(shared.m_nodeMass.size()));
}

double btFemVolumeConstraint::regionVolume(int region, const Eigen::VectorXd& x) const
{
	double volume = 0;
	for (int e : m_regionTets[size_t(region)])
	{
		const std::array<int, 4>& t = m_shared.m_tets[size_t(e)].m_nodes;
		const Eigen::Vector3d p0 = x.segment<3>(3 * t[0]);
		volume += (x.segment<3>(3 * t[1]) - p0).dot((x.segment<3>(3 * t[2]) - p0).cross(x.segment<3>(3 * t[3]) - p0)) / 6;
	}
	return volume;
}

double btFemVolumeConstraint::regionVolumeAndGradient(int region, const Eigen::VectorXd& x, Eigen::VectorXd& gradient) const
{
	for (int n : m_regionNodes[size_t(region)]) gradient.segment<3>(3 * n).setZero();
	double volume = 0;
	for (int e : m_regionTets[size_t(region)])
	{
		const std::array<int, 4>& t = m_shared.m_tets[size_t(e)].m_nodes;
		const Eigen::Vector3d p0 = x.segment<3>(3 * t[0]);
		const Eigen::Vector3d e1 = x.segment<3>(3 * t[1]) - p0, e2 = x.segment<3>(3 * t[2]) - p0, e3 = x.segment<3>(3 * t[3]) - p0;
		volume += e1.dot(e2.cross(e3)) / 6;
		const Eigen::Vector3d g1 = e2.cross(e3) / 6, g2 = e3.cross(e1) / 6, g3 = e1.cross(e2) / 6;
		gradient.segment<3>(3 * t[1]) += g1;
		gradient.segment<3>(3 * t[2]) += g2;
		gradient.segment<3>(3 * t[3]) += g3;
		gradient.segment<3>(3 * t[0]) -= g1 + g2 + g3;
	}
	return volume;
}

double btFemVolumeConstraint::allGradients(const Eigen::VectorXd& x, Eigen::VectorXd& errors)
{
	const int numRegions = getNumRegions();
	m_gradients.resize(size_t(numRegions));
	errors.resize(numRegions);
	double worst = 0;
	for (int r = 0; r < numRegions; ++r)
	{
		errors[r] = regionVolumeAndGradient(r, x) - m_restVolume[size_t(r)];
		worst = std::max(worst, std::abs(errors[r]) / m_restVolume[size_t(r)]);
		Eigen::VectorXd& g = m_gradients[size_t(r)];
		g.setZero(m_gradient.size());
		for (int n : m_regionNodes[size_t(r)]) g.segment<3>(3 * n) = m_gradient.segment<3>(3 * n);
	}
	return worst;
}

bool btFemVolumeConstraint::projectInMetric(Eigen::VectorXd& x, const std::vector<unsigned char>& fixed, const btFemBlockMatrix& A, double& worst)
{
	const int numRegions = getNumRegions();
	Eigen::VectorXd errors;
	worst = allGradients(x, errors);
	if (worst <= m_tolerance) return true;
	// Y = A^-1 G, warm-started from the last substep's response (it changes slowly). The
	// direction only needs to be good, not exact: mu makes C = 0 along whatever Y is, so a loose
	// tolerance serves.
	m_response.resize(size_t(numRegions));
	btFemCgOptions options;
	options.m_tolerance = 1e-3;
	options.m_maxIterations = 200;
	for (int r = 0; r < numRegions; ++r)
	{
		Eigen::VectorXd& y = m_response[size_t(r)];
		if (y.size() != x.size()) y.setZero(x.size());
		for (size_t n = 0; n < fixed.size(); ++n)
			if (fixed[n]) m_gradients[size_t(r)].segment<3>(3 * Eigen::Index(n)).setZero(), y.segment<3>(3 * Eigen::Index(n)).setZero();
		btFemSolveCg(A, m_gradients[size_t(r)], y, fixed, options, m_cg);
		if (!y.allFinite() || !(m_gradients[size_t(r)].dot(y) > 0))
		{
			y.setZero();
			return false;
		}
	}
	// Newton on C(x + Y mu) = 0 with Y held. It must shrink the error every sweep; if it does not
	// (A indefinite where tets are inverted, or Y too far from the gradient), x is left as it came.
	const Eigen::VectorXd start = x;
	// A bounded-size matrix type on purpose: PartialPivLU<MatrixXd> instantiated here would
	// interpose OMPL's own copy (libompl's ProlateHyperspheroid), built with other Eigen settings
	// (AddressSanitizer: bad-free in TestPlannerGuidePath).
	using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxMetricRegions, kMaxMetricRegions>;
	Small S(numRegions, numRegions);
	for (int sweep = 0; sweep < 30 && worst > m_tolerance; ++sweep)
	{
		for (int r = 0; r < numRegions; ++r)
			for (int s = 0; s < numRegions; ++s) S(r, s) = m_gradients[size_t(r)].dot(m_response[size_t(s)]);
		const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxMetricRegions, 1> mu = S.partialPivLu().solve(-errors);
		for (int s = 0; s < numRegions && mu.allFinite(); ++s) x += mu[s] * m_response[size_t(s)];
		const double before = worst;
		worst = allGradients(x, errors);
		if (!mu.allFinite() || !(worst < before))
		{
			x = start;
			return false;
		}
		for (int r = 0; r < numRegions; ++r)
			for (size_t n = 0; n < fixed.size(); ++n)
				if (fixed[n]) m_gradients[size_t(r)].segment<3>(3 * Eigen::Index(n)).setZero();
	}
	return true;
}

double btFemVolumeConstraint::projectInMass(Eigen::VectorXd& x, const std::vector<unsigned char>& fixed)
{
	// Newton on each region's C_r along M^-1 grad C_r, safeguarded: C is cubic in x, so with few
	// free nodes (most held by contact) the linear step can overshoot without bound (stress seed
	// 162 at a re-linearisation cap of 30: a boot 27 % over its volume thrown 0.475 m, then
	// non-finite). A step is halved until it shrinks |C_r| and moves no node further than
	// kMaxMove of the region's size from where the projection began; a region it cannot improve
	// keeps its error (the rounds and the next substep go on from a finite state).
	constexpr double kMaxMove = 0.25;
	const Eigen::VectorXd start = x;
	Eigen::VectorXd trialNodes;
	double worst = 0;
	bool moved = false;
	for (int sweep = 0; sweep < 30; ++sweep)
	{
		worst = 0;
		moved = false;  // by this sweep
		for (int r = 0; r < getNumRegions(); ++r)
		{
			const std::vector<int>& nodes = m_regionNodes[size_t(r)];
			const double error = regionVolumeAndGradient(r, x) - m_restVolume[size_t(r)];
			double denominator = 0;
			for (int n : nodes)
				if (!fixed[size_t(n)]) denominator += m_gradient.segment<3>(3 * n).squaredNorm() / m_shared.m_nodeMass[size_t(n)];
			worst = std::max(worst, std::abs(error) / m_restVolume[size_t(r)]);
			if (!(denominator > 0) || std::abs(error) <= m_tolerance * m_restVolume[size_t(r)]) continue;
			const double maxMove = kMaxMove * std::cbrt(m_restVolume[size_t(r)]);
			Eigen::VectorXd step(3 * Eigen::Index(nodes.size()));
			for (size_t k = 0; k < nodes.size(); ++k)
			{
				const int n = nodes[k];
				step.segment<3>(3 * Eigen::Index(k)) = fixed[size_t(n)] ? Eigen::Vector3d::Zero() : Eigen::Vector3d((-error / denominator / m_shared.m_nodeMass[size_t(n)]) * m_gradient.segment<3>(3 * n));
			}
			trialNodes.resize(step.size());
			for (size_t k = 0; k < nodes.size(); ++k) trialNodes.segment<3>(3 * Eigen::Index(k)) = x.segment<3>(3 * nodes[k]);
			for (double alpha = 1; alpha > 1.0 / 1024; alpha *= 0.5)
			{
				double farthest = 0;
				for (size_t k = 0; k < nodes.size(); ++k)
				{
					const int n = nodes[k];
					x.segment<3>(3 * n) = trialNodes.segment<3>(3 * Eigen::Index(k)) + alpha * step.segment<3>(3 * Eigen::Index(k));
					farthest = std::max(farthest, (x.segment<3>(3 * n) - start.segment<3>(3 * n)).norm());
				}
				const double trialError = regionVolume(r, x) - m_restVolume[size_t(r)];
				if (farthest <= maxMove && std::abs(trialError) < std::abs(error))
				{
					moved = true;
					break;
				}
				for (size_t k = 0; k < nodes.size(); ++k) x.segment<3>(3 * nodes[k]) = trialNodes.segment<3>(3 * Eigen::Index(k));  // rejected
			}
		}
		if (worst <= m_tolerance) break;
	}
	// The error left where the last sweep ended: the loop's `worst` was measured before its steps
	// (exact when it took none, the common case of a body already within its tolerance).
	if (!moved) return worst;
	worst = 0;
	for (int r = 0; r < getNumRegions(); ++r) worst = std::max(worst, std::abs(regionVolume(r, x) - m_restVolume[size_t(r)]) / m_restVolume[size_t(r)]);
	return worst;
}

double btFemVolumeConstraint::project(Eigen::VectorXd& x, Eigen::VectorXd& v, const std::vector<unsigned char>& fixed, const btFemBlockMatrix* metric)
{
	// The mass correction moves only the nodes a region's volume depends on (its boundary); the
	// step-metric one spreads the same volume change over the body, so its largest node move is
	// of the same order (equal for a uniformly compressed ball). Where it moves a node more than
	// kMaxMoveRatio times as far, held nodes or a degenerate start have made it ill-posed (stress
	// seed 565: 2.3 m for a 0.15 m ball, through the other body) and the mass correction is used.
	constexpr double kMaxMoveRatio = 4;
	Eigen::VectorXd inMass = x;
	double worst = projectInMass(inMass, fixed);
	const bool usable = metric && metric->numRows() * 3 == x.size() && getNumRegions() <= kMaxMetricRegions;
	if (usable)
	{
		Eigen::VectorXd inMetric = x;
		double worstInMetric = 0;
		if (projectInMetric(inMetric, fixed, *metric, worstInMetric) && worstInMetric <= std::max(worst, m_tolerance) &&
			(inMetric - x).cwiseAbs().maxCoeff() <= kMaxMoveRatio * (inMass - x).cwiseAbs().maxCoeff())
		{
			inMass.swap(inMetric);
			worst = worstInMetric;
		}
	}
	x.swap(inMass);
	projectVelocity(x, v, fixed);
	return worst;
}

void btFemVolumeConstraint::projectVelocity(const Eigen::VectorXd& x, Eigen::VectorXd& v, const std::vector<unsigned char>& fixed)
{
	// Remove dV_r/dt = grad C_r . v from the velocity (mass-weighted), region by region. The held
	// nodes' motion is prescribed, so its share of the rate is taken out by the free nodes alone:
	// with few of them that needs large speeds (stress seed 162 at a re-linearisation cap of 30:
	// 0.36 J of kinetic energy became 255 J). The correction is cut to what keeps the free nodes'
	// kinetic energy from growing: an inelastic constraint takes energy out, it never puts it in.
	for (int r = 0; r < getNumRegions(); ++r)
	{
		regionVolumeAndGradient(r, x);
		double freeRate = 0, heldRate = 0, denominator = 0;
		for (int n : m_regionNodes[size_t(r)])
		{
			const double rate = m_gradient.segment<3>(3 * n).dot(v.segment<3>(3 * n));
			if (fixed[size_t(n)])
			{
				heldRate += rate;  // prescribed motion still changes volume
				continue;
			}
			freeRate += rate;
			denominator += m_gradient.segment<3>(3 * n).squaredNorm() / m_shared.m_nodeMass[size_t(n)];
		}
		if (!(denominator > 0)) continue;
		// v + s lambda M^-1 g changes the free nodes' kinetic energy by s lambda freeRate +
		// s^2 lambda^2 denominator / 2 (<= 0 for s <= -2 freeRate / (lambda denominator)).
		const double lambda = -(freeRate + heldRate) / denominator;
		const double cut = lambda * freeRate < 0 ? -2 * freeRate / (lambda * denominator) : 0;
		const double s = std::clamp(cut, 0.0, 1.0);
		if (!(s > 0)) continue;
		for (int n : m_regionNodes[size_t(r)])
			if (!fixed[size_t(n)]) v.segment<3>(3 * n) += (s * lambda / m_shared.m_nodeMass[size_t(n)]) * m_gradient.segment<3>(3 * n);
	}
}

#include "btFemVolumeTerm.h"

#include "btFemBodyAccess.h"
#include "btFemVolumeConstraint.h"

#include <algorithm>
#include <cmath>

namespace
{
/// A body's own solution this far off its volume (in tolerances) joins the coupled solve: below
/// it the projection restores the volume of a body that touches nothing well (in the step
/// matrix's metric, nothing held); above it the projection does work the model counts as elastic
/// energy (stress seed 974: 5.8 % in one substep, 7.7 -> 16.1 J).
constexpr double kAloneInTolerances = 10;
}  // namespace

void btFemVolumeTerm::begin(const btFemStepContext& ctx, const std::vector<size_t>& group)
{
	m_regions.clear();
	for (size_t b : group)
	{
		const btFemBody& body = *ctx.m_bodies[b].m_body;
		const btFemVolumeConstraint* constraint = btFemBodyAccess::volumeConstraint(body);
		if (!constraint) continue;
		const btFemSharedSettings& shared = body.getSharedSettings();
		const std::vector<unsigned char>& fixed = *ctx.m_bodies[b].m_fixed;
		for (int r = 0; r < constraint->getNumRegions(); ++r)
		{
			Region region;
			region.m_body = int(b);
			region.m_constraint = constraint;
			region.m_region = r;
			for (int n : constraint->getRegionNodes(r))
				if (!fixed[size_t(n)]) region.m_nodes.push_back(n);
			if (region.m_nodes.empty()) continue;  // nothing the solve can move
			region.m_restVolume = constraint->getRestVolume(r);
			region.m_deadZone = kDeadZone * constraint->getTolerance() * region.m_restVolume;
			double modulusVolume = 0;  // sum of (lambda + 2 mu) V: the region's volume-weighted P-wave modulus times V_r0
			for (int e : constraint->getRegionTets(r)) modulusVolume += (shared.m_tets[size_t(e)].m_lambda + 2 * shared.m_tets[size_t(e)].m_mu) * shared.m_tets[size_t(e)].m_volume;
			region.m_stiffness = kStiffness * modulusVolume / (region.m_restVolume * region.m_restVolume);
			region.m_gradient.setZero(3 * Eigen::Index(region.m_nodes.size()));
			m_regions.push_back(std::move(region));
		}
	}
	m_numActive = 0;
	m_activeRegions.clear();
	m_worst = 0;
	m_stiffenings = 0;
	m_startRecorded = false;
}

bool btFemVolumeTerm::stiffenViolated()
{
	if (m_stiffenings >= kMaxStiffenings) return false;
	bool any = false;
	for (Region& r : m_regions)
		if (r.m_stiffenable && std::abs(r.m_error) > kStiffenAbove * r.m_deadZone)
		{
			r.m_stiffness *= kStiffenFactor;
			any = true;
		}
	m_stiffenings += any ? 1 : 0;
	return any;
}

double btFemVolumeTerm::excess(const Region& r, double error) const
{
	return std::max(0.0, std::abs(error) - r.m_deadZone);
}

int btFemVolumeTerm::evaluate(const btFemStepContext& ctx)
{
	m_numActive = 0;
	m_worst = 0;
	m_activeRegions.clear();
	for (size_t index = 0; index < m_regions.size(); ++index)
	{
		Region& r = m_regions[index];
		const Eigen::VectorXd& x = ctx.m_bodies[size_t(r.m_body)].m_x;
		r.m_error = r.m_constraint->regionVolume(r.m_region, x) - r.m_restVolume;
		m_worst = std::max(m_worst, std::abs(r.m_error) / r.m_restVolume);
		if (!m_startRecorded) r.m_stiffenable = std::abs(r.m_error) <= kStiffenAbove * r.m_deadZone;
		if (!(excess(r, r.m_error) > 0)) continue;  // inside the dead zone: no force, no gradient needed
		++m_numActive;
		m_activeRegions.push_back(int(index));
		if (m_full.size() != x.size()) m_full.resize(x.size());
		r.m_constraint->regionVolumeAndGradient(r.m_region, x, m_full);
		for (size_t k = 0; k < r.m_nodes.size(); ++k) r.m_gradient.segment<3>(3 * Eigen::Index(k)) = m_full.segment<3>(3 * r.m_nodes[k]);
	}
	m_startRecorded = true;
	return m_numActive;
}

double btFemVolumeTerm::energy(const btFemStepContext& ctx, const Vectors& disp, double alpha) const
{
	double sum = 0;
	Eigen::VectorXd x;
	for (const Region& r : m_regions)
	{
		const btFemStepBody& body = ctx.m_bodies[size_t(r.m_body)];
		const Eigen::VectorXd& d = disp[size_t(r.m_body)];
		double error = r.m_error;
		if (alpha != 0 && d.size() == body.m_x.size())
		{
			x = body.m_x + alpha * d;
			error = r.m_constraint->regionVolume(r.m_region, x) - r.m_restVolume;
		}
		const double e = excess(r, error);
		sum += 0.5 * r.m_stiffness * e * e;
	}
	return sum;
}

double btFemVolumeTerm::dotActive(int k, const Vectors& v) const
{
	const Region& r = m_regions[size_t(m_activeRegions[size_t(k)])];
	const Eigen::VectorXd& in = v[size_t(r.m_body)];
	double s = 0;
	for (size_t i = 0; i < r.m_nodes.size(); ++i) s += r.m_gradient.segment<3>(3 * Eigen::Index(i)).dot(in.segment<3>(3 * r.m_nodes[i]));
	return s;
}

void btFemVolumeTerm::addActive(int k, double s, Vectors& v) const
{
	const Region& r = m_regions[size_t(m_activeRegions[size_t(k)])];
	Eigen::VectorXd& out = v[size_t(r.m_body)];
	for (size_t i = 0; i < r.m_nodes.size(); ++i) out.segment<3>(3 * r.m_nodes[i]) += s * r.m_gradient.segment<3>(3 * Eigen::Index(i));
}

void btFemVolumeTerm::addGradient(double h, Vectors& g) const
{
	for (const Region& r : m_regions)
	{
		const double e = excess(r, r.m_error);
		if (!(e > 0)) continue;
		const double scale = h * r.m_stiffness * e * (r.m_error > 0 ? 1 : -1);
		Eigen::VectorXd& out = g[size_t(r.m_body)];
		for (size_t k = 0; k < r.m_nodes.size(); ++k) out.segment<3>(3 * r.m_nodes[k]) += scale * r.m_gradient.segment<3>(3 * Eigen::Index(k));
	}
}

void btFemVolumeTerm::applyHessian(double h, const Vectors& p, Vectors& out) const
{
	for (const Region& r : m_regions)
	{
		if (!(excess(r, r.m_error) > 0)) continue;
		const Eigen::VectorXd& in = p[size_t(r.m_body)];
		double s = 0;
		for (size_t k = 0; k < r.m_nodes.size(); ++k) s += r.m_gradient.segment<3>(3 * Eigen::Index(k)).dot(in.segment<3>(3 * r.m_nodes[k]));
		s *= h * h * r.m_stiffness;
		Eigen::VectorXd& o = out[size_t(r.m_body)];
		for (size_t k = 0; k < r.m_nodes.size(); ++k) o.segment<3>(3 * r.m_nodes[k]) += s * r.m_gradient.segment<3>(3 * Eigen::Index(k));
	}
}

bool btFemNeedsVolumeSolve(const btFemBody& body, const Eigen::VectorXd& x)
{
	const btFemVolumeConstraint* constraint = btFemBodyAccess::volumeConstraint(body);
	if (!constraint) return false;
	for (int r = 0; r < constraint->getNumRegions(); ++r)
		if (std::abs(constraint->regionVolume(r, x) / constraint->getRestVolume(r) - 1) > kAloneInTolerances * constraint->getTolerance()) return true;
	return false;
}

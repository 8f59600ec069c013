#include "btFemVolumeTerm.h"

#include "btFemBodyAccess.h"
#include "btFemVolumeConstraint.h"

#include <algorithm>
#include <cmath>

namespace
{
/// Signed volume of a tet and, if wanted, its gradient added into the four nodes' slots.
double tetVolume(const std::array<int, 4>& t, const Eigen::VectorXd& x)
{
	const Eigen::Vector3d p0 = x.segment<3>(3 * t[0]);
	return (x.segment<3>(3 * t[1]) - p0).dot((x.segment<3>(3 * t[2]) - p0).cross(x.segment<3>(3 * t[3]) - p0)) / 6;
}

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
			region.m_tets = &constraint->getRegionTets(r);
			for (int n : constraint->getRegionNodes(r))
				if (!fixed[size_t(n)]) region.m_nodes.push_back(n);
			if (region.m_nodes.empty()) continue;  // nothing the solve can move
			region.m_restVolume = constraint->getRestVolume(r);
			region.m_deadZone = kDeadZone * constraint->getTolerance() * region.m_restVolume;
			double modulusVolume = 0;  // sum of (lambda + 2 mu) V: the region's volume-weighted P-wave modulus times V_r0
			for (int e : *region.m_tets) modulusVolume += (shared.m_tets[size_t(e)].m_lambda + 2 * shared.m_tets[size_t(e)].m_mu) * shared.m_tets[size_t(e)].m_volume;
			region.m_stiffness = kStiffness * modulusVolume / (region.m_restVolume * region.m_restVolume);
			region.m_gradient.setZero(3 * Eigen::Index(region.m_nodes.size()));
			m_regions.push_back(std::move(region));
		}
	}
	m_numActive = 0;
	m_activeRegions.clear();
	m_worst = 0;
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
	std::vector<Eigen::Vector3d> full;  // gradient on every node of the body, scattered then gathered
	for (size_t index = 0; index < m_regions.size(); ++index)
	{
		Region& r = m_regions[index];
		const btFemStepBody& body = ctx.m_bodies[size_t(r.m_body)];
		const std::vector<btFemTetRestData>& tets = body.m_body->getSharedSettings().m_tets;
		const Eigen::VectorXd& x = body.m_x;
		double volume = 0;
		for (int e : *r.m_tets) volume += tetVolume(tets[size_t(e)].m_nodes, x);
		r.m_error = volume - r.m_restVolume;
		m_worst = std::max(m_worst, std::abs(r.m_error) / r.m_restVolume);
		if (!(excess(r, r.m_error) > 0)) continue;  // inside the dead zone: no force, no gradient needed
		++m_numActive;
		m_activeRegions.push_back(int(index));
		full.assign(size_t(body.m_body->getNumNodes()), Eigen::Vector3d::Zero());
		for (int e : *r.m_tets)
		{
			const std::array<int, 4>& t = tets[size_t(e)].m_nodes;
			const Eigen::Vector3d p0 = x.segment<3>(3 * t[0]);
			const Eigen::Vector3d e1 = x.segment<3>(3 * t[1]) - p0, e2 = x.segment<3>(3 * t[2]) - p0, e3 = x.segment<3>(3 * t[3]) - p0;
			const Eigen::Vector3d g1 = e2.cross(e3) / 6, g2 = e3.cross(e1) / 6, g3 = e1.cross(e2) / 6;
			full[size_t(t[1])] += g1;
			full[size_t(t[2])] += g2;
			full[size_t(t[3])] += g3;
			full[size_t(t[0])] -= g1 + g2 + g3;
		}
		for (size_t k = 0; k < r.m_nodes.size(); ++k) r.m_gradient.segment<3>(3 * Eigen::Index(k)) = full[size_t(r.m_nodes[k])];
	}
	return m_numActive;
}

double btFemVolumeTerm::regionVolume(const btFemStepContext& ctx, const Region& r, const Eigen::VectorXd& x) const
{
	const std::vector<btFemTetRestData>& tets = ctx.m_bodies[size_t(r.m_body)].m_body->getSharedSettings().m_tets;
	double volume = 0;
	for (int e : *r.m_tets) volume += tetVolume(tets[size_t(e)].m_nodes, x);
	return volume;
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
			error = regionVolume(ctx, r, x) - r.m_restVolume;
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
	const btFemSharedSettings& shared = body.getSharedSettings();
	for (int r = 0; r < constraint->getNumRegions(); ++r)
	{
		double volume = 0;
		for (int e : constraint->getRegionTets(r)) volume += tetVolume(shared.m_tets[size_t(e)].m_nodes, x);
		if (std::abs(volume / constraint->getRestVolume(r) - 1) > kAloneInTolerances * constraint->getTolerance()) return true;
	}
	return false;
}

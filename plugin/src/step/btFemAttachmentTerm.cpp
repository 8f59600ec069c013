#include "btFemAttachmentTerm.h"
#include "btFemConvert.h"

#include <Eigen/Geometry>
#include <algorithm>

namespace
{
/// Where a point of a rigid body at `point` (centre `centre`) goes under the solve's displacement
/// d = (translation, rotation vector) of that body, in double.
Eigen::Vector3d displaced(const Eigen::Vector3d& point, const Eigen::Vector3d& centre, const Eigen::Matrix<double, 6, 1>& d)
{
	const Eigen::Vector3d theta = d.tail<3>();
	const double angle = theta.norm();
	const Eigen::Vector3d arm = point - centre;
	const Eigen::Vector3d turned = angle > 0 ? Eigen::Vector3d(Eigen::AngleAxisd(angle, theta / angle) * arm) : arm;
	return centre + d.head<3>() + turned;
}
}  // namespace

void btFemAttachmentTerm::begin(const btFemStepContext& ctx, const std::vector<size_t>& group, double h)
{
	m_springs.clear();
	std::vector<unsigned char> inGroup(ctx.m_bodies.size(), 0);
	for (size_t b : group) inGroup[b] = 1;
	for (const btFemStepAttachment& a : ctx.m_attachments)
	{
		if (!inGroup[size_t(a.m_body)]) continue;
		const btFemStepBody& body = ctx.m_bodies[size_t(a.m_body)];
		if ((*body.m_fixed)[size_t(a.m_node)]) continue;
		Spring s;
		s.m_body = a.m_body;
		s.m_node = a.m_node;
		s.m_rigid = a.m_rigid;
		s.m_local = a.m_localPoint;
		s.m_rigidTerm.m_unknown = ctx.m_rigids[size_t(a.m_rigid)].m_unknown;
		s.m_rigidTerm.m_coeff = -1;
		const double mass = a.m_node < int(body.m_stepMass.size()) && body.m_stepMass[size_t(a.m_node)] > 0 ? body.m_stepMass[size_t(a.m_node)]
																										   : double(body.m_body->getNodeMass(a.m_node));
		s.m_k = kStiffness * mass / (h * h);
		m_springs.push_back(s);
	}
}

void btFemAttachmentTerm::evaluate(const btFemStepContext& ctx)
{
	for (Spring& s : m_springs)
	{
		const btTransform& T = ctx.m_rigids[size_t(s.m_rigid)].m_object->getWorldTransform();
		s.m_centre = toEigen(T.getOrigin());
		s.m_point = toEigen(T.getBasis() * toBullet(s.m_local)) + s.m_centre;
		s.m_rigidTerm.m_arm = s.m_point - s.m_centre;
		s.m_offset = ctx.m_bodies[size_t(s.m_body)].m_x.segment<3>(3 * s.m_node) - s.m_point;
	}
}

double btFemAttachmentTerm::energy(const btFemStepContext& ctx, const Vectors& disp, double alpha) const
{
	double sum = 0;
	for (const Spring& s : m_springs)
	{
		Eigen::Vector3d x = ctx.m_bodies[size_t(s.m_body)].m_x.segment<3>(3 * s.m_node);
		if (size_t(s.m_body) < disp.size() && disp[size_t(s.m_body)].size()) x += alpha * disp[size_t(s.m_body)].segment<3>(3 * s.m_node);
		Eigen::Vector3d p = s.m_point;
		const int u = s.m_rigidTerm.m_unknown;
		if (u >= 0 && size_t(u) < disp.size() && disp[size_t(u)].size() == 6)
			p = displaced(s.m_point, s.m_centre, Eigen::Matrix<double, 6, 1>(alpha * disp[size_t(u)]));
		sum += 0.5 * s.m_k * (x - p).squaredNorm();
	}
	return sum;
}

void btFemAttachmentTerm::addGradient(double h, Vectors& g) const
{
	for (const Spring& s : m_springs)
	{
		const Eigen::Vector3d force = h * s.m_k * s.m_offset;
		g[size_t(s.m_body)].segment<3>(3 * s.m_node) += force;
		if (s.m_rigidTerm.m_unknown >= 0) g[size_t(s.m_rigidTerm.m_unknown)] += s.m_rigidTerm.jacobian().transpose() * force;
	}
}

void btFemAttachmentTerm::applyHessian(double h, const Vectors& p, Vectors& out) const
{
	for (const Spring& s : m_springs)
	{
		Eigen::Vector3d rel = p[size_t(s.m_body)].segment<3>(3 * s.m_node);
		const Eigen::Matrix<double, 3, 6> J = s.m_rigidTerm.jacobian();
		if (s.m_rigidTerm.m_unknown >= 0) rel += J * p[size_t(s.m_rigidTerm.m_unknown)];
		rel *= h * h * s.m_k;
		out[size_t(s.m_body)].segment<3>(3 * s.m_node) += rel;
		if (s.m_rigidTerm.m_unknown >= 0) out[size_t(s.m_rigidTerm.m_unknown)] += J.transpose() * rel;
	}
}

void btFemAttachmentTerm::forEachTerm(double h, const std::function<void(const std::array<btFemContactTerm, 4>&, int, const btFemRigidTerm&, const Eigen::Matrix3d&)>& f) const
{
	for (const Spring& s : m_springs)
	{
		std::array<btFemContactTerm, 4> terms;
		terms[0].m_body = s.m_body;
		terms[0].m_node = s.m_node;
		terms[0].m_coeff = 1;
		f(terms, 1, s.m_rigidTerm, h * h * s.m_k * Eigen::Matrix3d::Identity());
	}
}

double btFemAttachmentTerm::maxOffset() const
{
	double m = 0;
	for (const Spring& s : m_springs) m = std::max(m, s.m_offset.norm());
	return m;
}

void btFemAttachmentTerm::forEachNode(const std::function<void(int, int)>& f) const
{
	for (const Spring& s : m_springs) f(s.m_body, s.m_node);
}

#include "btFemJointTerm.h"

#include <BulletDynamics/ConstraintSolver/btTypedConstraint.h>
#include <BulletDynamics/Dynamics/btDiscreteDynamicsWorld.h>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>

namespace
{
/// Bullet's constraint arrays are indexed row * rowskip.
constexpr int kRowSkip = 4;

bool movesInSolve(const btFemStepRigid& r) { return r.m_unknown >= 0 && !r.m_kinematic; }
}  // namespace

void btFemJointTerm::begin(const btFemStepContext& ctx, double)
{
	m_joints.clear();
	m_rows.clear();
	m_load.assign(ctx.m_rigids.size(), 0.0);
	if (!ctx.m_world) return;
	std::map<const btCollisionObject*, int> index;
	for (size_t r = 0; r < ctx.m_rigids.size(); ++r) index[ctx.m_rigids[r].m_object] = int(r);
	bool any = false;
	for (const btFemStepRigid& r : ctx.m_rigids) any = any || movesInSolve(r);
	if (!any) return;
	// The load a rigid body carries: the FEM bodies attached to it, each counted once per body.
	std::vector<std::pair<int, int>> counted;
	for (const btFemStepAttachment& a : ctx.m_attachments)
	{
		if (std::find(counted.begin(), counted.end(), std::make_pair(a.m_body, a.m_rigid)) != counted.end()) continue;
		counted.emplace_back(a.m_body, a.m_rigid);
		m_load[size_t(a.m_rigid)] += double(ctx.m_bodies[size_t(a.m_body)].m_body->getTotalMass());
	}
	for (int c = 0; c < ctx.m_world->getNumConstraints(); ++c)
	{
		btTypedConstraint* joint = ctx.m_world->getConstraint(c);
		if (!joint->isEnabled()) continue;
		Joint j;
		j.m_constraint = joint;
		const btCollisionObject* ends[2] = {&joint->getRigidBodyA(), &joint->getRigidBodyB()};
		bool moving = false;
		for (int e = 0; e < 2; ++e)
		{
			auto at = index.find(ends[e]);
			j.m_rigid[e] = at == index.end() ? -1 : at->second;
			moving = moving || (j.m_rigid[e] >= 0 && movesInSolve(ctx.m_rigids[size_t(j.m_rigid[e])]));
		}
		if (moving) m_joints.push_back(j);
	}
}

void btFemJointTerm::evaluate(const btFemStepContext& ctx, double h)
{
	m_rows.clear();
	m_maxLinearError = 0;
	for (const Joint& j : m_joints)
	{
		btTypedConstraint::btConstraintInfo1 info1;
		j.m_constraint->getInfo1(&info1);
		const int n = info1.m_numConstraintRows;
		if (n <= 0) continue;
		std::vector<btScalar> J1l(size_t(n * kRowSkip), 0), J1a(J1l), J2l(J1l), J2a(J1l), error(J1l), cfm(J1l);
		std::vector<btScalar> lower(size_t(n * kRowSkip), -SIMD_INFINITY), upper(size_t(n * kRowSkip), SIMD_INFINITY);
		btTypedConstraint::btConstraintInfo2 info2;
		info2.fps = btScalar(1 / h);
		info2.erp = 1;
		info2.m_J1linearAxis = J1l.data();
		info2.m_J1angularAxis = J1a.data();
		info2.m_J2linearAxis = J2l.data();
		info2.m_J2angularAxis = J2a.data();
		info2.rowskip = kRowSkip;
		info2.m_constraintError = error.data();
		info2.cfm = cfm.data();
		info2.m_lowerLimit = lower.data();
		info2.m_upperLimit = upper.data();
		info2.m_numIterations = 10;
		info2.m_damping = 1;
		j.m_constraint->getInfo2(&info2);
		for (int i = 0; i < n; ++i)
		{
			const size_t o = size_t(i * kRowSkip);
			if (lower[o] > -SIMD_INFINITY / 2 || upper[o] < SIMD_INFINITY / 2) continue;  // a limit or a motor: Bullet's
			Row row;
			double inverseMass = 0;
			bool moving = false;
			for (int e = 0; e < 2; ++e)
			{
				const btScalar* lin = e == 0 ? &J1l[o] : &J2l[o];
				const btScalar* ang = e == 0 ? &J1a[o] : &J2a[o];
				row.m_J[e] << lin[0], lin[1], lin[2], ang[0], ang[1], ang[2];
				if (j.m_rigid[e] < 0) continue;
				const btFemStepRigid& r = ctx.m_rigids[size_t(j.m_rigid[e])];
				if (r.m_unknown < 0) continue;
				row.m_unknown[e] = r.m_unknown;
				if (r.m_kinematic) continue;  // prescribed: it takes none of the row's impulse
				moving = true;
				const double grow = 1 + m_load[size_t(j.m_rigid[e])] / std::max(r.m_mass, 1e-12);
				inverseMass += row.m_J[e].head<3>().squaredNorm() / (grow * r.m_mass);
				inverseMass += row.m_J[e].tail<3>().dot(r.m_inertia.ldlt().solve(Eigen::Vector3d(row.m_J[e].tail<3>()))) / grow;
			}
			if (!moving || !(inverseMass > 0) || !row.m_J[0].allFinite() || !row.m_J[1].allFinite() || !std::isfinite(double(error[o]))) continue;
			row.m_error = double(error[o]) * h;
			row.m_k = kStiffness / (inverseMass * h * h);
			if (row.m_J[0].tail<3>().isZero() && row.m_J[1].tail<3>().isZero()) m_maxLinearError = std::max(m_maxLinearError, std::abs(row.m_error));
			m_rows.push_back(row);
		}
	}
}

double btFemJointTerm::energy(const Vectors& disp, double alpha) const
{
	// disp is h times the direction: the row's error after the step is e - alpha J disp.
	double sum = 0;
	for (const Row& r : m_rows)
	{
		double moved = 0;
		for (int e = 0; e < 2; ++e)
			if (r.m_unknown[e] >= 0 && size_t(r.m_unknown[e]) < disp.size() && disp[size_t(r.m_unknown[e])].size() == 6) moved += r.m_J[e].dot(disp[size_t(r.m_unknown[e])]);
		const double residual = r.m_error - alpha * moved;
		sum += 0.5 * r.m_k * residual * residual;
	}
	return sum;
}

void btFemJointTerm::addGradient(double h, Vectors& g) const
{
	for (const Row& r : m_rows)
		for (int e = 0; e < 2; ++e)
			if (r.m_unknown[e] >= 0) g[size_t(r.m_unknown[e])] -= h * r.m_k * r.m_error * r.m_J[e];
}

void btFemJointTerm::applyHessian(double h, const Vectors& p, Vectors& out) const
{
	for (const Row& r : m_rows)
	{
		double s = 0;
		for (int e = 0; e < 2; ++e)
			if (r.m_unknown[e] >= 0) s += r.m_J[e].dot(p[size_t(r.m_unknown[e])]);
		s *= h * h * r.m_k;
		for (int e = 0; e < 2; ++e)
			if (r.m_unknown[e] >= 0) out[size_t(r.m_unknown[e])] += s * r.m_J[e];
	}
}

void btFemJointTerm::forEachBlock(double h, const std::function<void(size_t, size_t, const Matrix6&)>& f) const
{
	for (const Row& r : m_rows)
		for (int a = 0; a < 2; ++a)
			for (int b = 0; b < 2; ++b)
				if (r.m_unknown[a] >= 0 && r.m_unknown[b] >= 0) f(size_t(r.m_unknown[a]), size_t(r.m_unknown[b]), Matrix6(h * h * r.m_k * r.m_J[a] * r.m_J[b].transpose()));
}

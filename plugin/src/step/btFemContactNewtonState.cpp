#include "btFemContactNewtonSolver.h"

namespace btFemContactNewtonDetail
{
void Newton::resize(Vectors& v, bool zero)
{
	v.resize(m_ctx.m_bodies.size() + m_ctx.m_rigids.size());
	for (size_t b : m_group)
		if (zero || v[b].size() != m_ctx.m_bodies[b].m_x.size()) v[b].setZero(m_ctx.m_bodies[b].m_x.size());
	for (size_t k : m_rigidGroup)
		if (zero || v[k].size() != 6) v[k].setZero(6);
}

double Newton::dot(const Vectors& a, const Vectors& b) const
{
	double sum = 0;
	for (size_t i : m_unknowns) sum += a[i].dot(b[i]);
	return sum;
}

double Newton::maxNorm(const Vectors& a) const
{
	double m = 0;
	for (size_t i : m_group)
		if (a[i].size()) m = std::max(m, a[i].cwiseAbs().maxCoeff());
	// A rigid body: how far its points move (a rotation times its radius).
	for (size_t k : m_rigidGroup)
		if (a[k].size() == 6)
			m = std::max({m, a[k].head<3>().cwiseAbs().maxCoeff(), a[k].tail<3>().cwiseAbs().maxCoeff() * m_rigidRadius[k - m_ctx.m_bodies.size()]});
	return m;
}

Matrix6 Newton::rigidMass(size_t entry) const
{
	const btFemStepRigid& r = rigidOf(entry);
	Matrix6 M = Matrix6::Zero();
	M.topLeftCorner<3, 3>() = r.m_mass * Eigen::Matrix3d::Identity();
	M.bottomRightCorner<3, 3>() = r.m_inertia;
	return M;
}

void Newton::setUpRigids()
{
	// A dynamic rigid body in a pair moves with the solve: six unknowns, its velocity change u
	// from the motion that brings it to its start pose (Bullet's, taken back by the motion limit),
	// and the inertial term 1/2 (u - c)^T M (u - c), c the change back to Bullet's own pose.
	// Its contacts then push it within the substep instead of one substep late.
	const size_t numBodies = m_ctx.m_bodies.size();
	m_rigidRadius.assign(m_ctx.m_rigids.size(), 0.0);
	for (size_t r = 0; r < m_ctx.m_rigids.size(); ++r)
	{
		btFemStepRigid& rigid = m_ctx.m_rigids[r];
		rigid.m_unknown = -1;
		rigid.m_kinematic = false;
		if (setUpKinematic(r)) continue;
		if (!rigid.m_dynamic || !rigid.m_rigid) continue;
		btRigidBody* rb = rigid.m_rigid;
		btTransform bullet = rb->getWorldTransform(), limited = bullet;
		for (const btFemRigidPoses& poses : m_ctx.m_rigidPoses)
			if (poses.m_object == rb)
			{
				bullet = poses.m_bullet;
				limited = poses.m_limited;
				// An earlier round changed its velocity by its u - c: back to Bullet's.
				rb->setLinearVelocity(poses.m_linearVelocity);
				rb->setAngularVelocity(poses.m_angularVelocity);
			}
		rb->setWorldTransform(limited);  // an earlier round may have moved it
		rigid.m_startPose = limited;
		rigid.m_u.setZero();
		rigid.m_target.head<3>() = toEigen(bullet.getOrigin() - limited.getOrigin()) / m_h;
		rigid.m_target.tail<3>() = btFemRotationVector(bullet.getRotation(), limited.getRotation()) / m_h;
		rigid.m_mass = 1.0 / double(rb->getInvMass());
		const btMatrix3x3& invI = rb->getInvInertiaTensorWorld();
		Eigen::Matrix3d inv;
		for (int i = 0; i < 3; ++i)
			for (int j = 0; j < 3; ++j) inv(i, j) = double(invI[i][j]);
		// A body with locked rotations (zero inverse inertia) keeps them: a huge inertia.
		rigid.m_inertia = inv.determinant() > 0 ? Eigen::Matrix3d(inv.inverse()) : Eigen::Matrix3d(1e12 * rigid.m_mass * Eigen::Matrix3d::Identity());
		btVector3 centre;
		btScalar radius;
		rb->getCollisionShape()->getBoundingSphere(centre, radius);
		m_rigidRadius[r] = double(radius) + double(centre.length());
		rigid.m_unknown = int(numBodies + r);
		m_rigidGroup.push_back(numBodies + r);
	}
	m_unknowns = m_group;
	m_unknowns.insert(m_unknowns.end(), m_rigidGroup.begin(), m_rigidGroup.end());
}

bool Newton::setUpKinematic(size_t r)
{
	// A kinematic body that moves in this substep is swept through it: six unknowns like a
	// dynamic body's, from its pose at the substep's start towards the prescribed end, with a mass
	// so far above the FEM bodies' that contact cannot hold it back (it ends within h^2 F / M,
	// about 3e-8 m for 100 N at 1/60 s). The barriers then see the tool's motion through the
	// substep, and carry the nodes in front of it, instead of finding it already past them.
	btFemStepRigid& rigid = m_ctx.m_rigids[r];
	const btTransform* start = m_ctx.kinematicStart(rigid.m_object);
	if (!start || !rigid.m_rigid || rigid.m_dynamic) return false;
	btRigidBody* rb = rigid.m_rigid;
	const btTransform end = rb->getWorldTransform();
	double femMass = 0;
	for (size_t b : m_group) femMass += double(m_ctx.m_bodies[b].m_body->getTotalMass());
	rigid.m_kinematic = true;
	rigid.m_endPose = end;
	rigid.m_startPose = *start;
	rb->setWorldTransform(*start);
	rigid.m_u.setZero();
	rigid.m_target.head<3>() = toEigen(end.getOrigin() - start->getOrigin()) / m_h;
	rigid.m_target.tail<3>() = btFemRotationVector(end.getRotation(), start->getRotation()) / m_h;
	btVector3 centre;
	btScalar radius;
	rb->getCollisionShape()->getBoundingSphere(centre, radius);
	m_rigidRadius[r] = double(radius) + double(centre.length());
	rigid.m_mass = kKinematicMassRatio * std::max(femMass, 1e-6);
	rigid.m_inertia = rigid.m_mass * std::max(m_rigidRadius[r] * m_rigidRadius[r], 1e-12) * Eigen::Matrix3d::Identity();
	rigid.m_unknown = int(m_ctx.m_bodies.size() + r);
	m_rigidGroup.push_back(m_ctx.m_bodies.size() + r);
	return true;
}

void Newton::updateRigidPose(size_t entry)
{
	btFemStepRigid& r = rigidOf(entry);
	r.m_rigid->setWorldTransform(btFemDisplaceRigid(r.m_startPose, Vector6(m_h * r.m_u)));
}

void Newton::updatePositions(size_t b)
{
	btFemStepBody& body = m_ctx.m_bodies[b];
	body.m_x = body.m_x0 + m_h * (body.m_v0 + body.m_deltaV);
	const Eigen::Index n = body.m_x.size() / 3;
	for (Eigen::Index i = 0; i < n; ++i)
	{
		body.m_sweptMin = body.m_sweptMin.cwiseMin(body.m_x.segment<3>(3 * i));
		body.m_sweptMax = body.m_sweptMax.cwiseMax(body.m_x.segment<3>(3 * i));
	}
}

void Newton::finish()
{
	btFemContactStats& stats = m_ctx.m_stats;
	evaluate(m_prims, m_active);
	stats.m_numContacts = int(m_active.size());
	stats.m_minDistanceRatio = 1;
	for (size_t b : m_group) m_ctx.m_bodies[b].m_contactNodes.assign(m_ctx.m_bodies[b].m_x.size() / 3, 0);
	// Attached nodes are held by the volume projection as contact nodes are: it must not pull
	// them off their rigid body.
	m_attach.evaluate(m_ctx);
	m_attach.forEachNode([&](int body, int node) {
		m_ctx.m_bodies[size_t(body)].m_contactNodes[size_t(node)] = 1;
		++stats.m_numAttachments;
	});
	stats.m_maxAttachmentOffset = std::max(stats.m_maxAttachmentOffset, m_attach.maxOffset());
	m_joints.evaluate(m_ctx, m_h);
	stats.m_maxJointError = std::max(stats.m_maxJointError, m_joints.maxLinearError());
	m_rigidRigid.evaluate(m_ctx);
	stats.m_numRigidRigid = m_rigidRigid.numActive();
	for (const btFemContactPrimitive& p : m_prims)
		if (p.m_d < p.m_dhat) stats.m_minDistanceRatio = std::min(stats.m_minDistanceRatio, p.m_d / p.m_dhat);
	for (int k : m_active)
	{
		const btFemContactPrimitive& p = m_prims[size_t(k)];
		if (p.m_kind == btFemPrimitiveKind::VertexFace)
			++stats.m_numVertexFace;
		else if (p.m_kind == btFemPrimitiveKind::EdgeEdge)
			++stats.m_numEdgeEdge;
		else
		{
			++stats.m_numRigid;
			if (p.m_kind == btFemPrimitiveKind::ShapeFace) ++stats.m_numRigidSurface;
		}
		for (int t = 0; t < p.m_numTerms; ++t) m_ctx.m_bodies[size_t(p.m_terms[size_t(t)].m_body)].m_contactNodes[size_t(p.m_terms[size_t(t)].m_node)] = 1;
		if (p.m_rigid < 0 || !m_ctx.m_rigids[size_t(p.m_rigid)].m_dynamic || m_ctx.m_rigids[size_t(p.m_rigid)].m_unknown >= 0) continue;
		// Reaction on a dynamic rigid body: minus the barrier force on the FEM side, as an impulse.
		// The FEM side's force is -kappa b'(d) n on the vertex (n points from the rigid side to it);
		// for a rigid corner n points from the FEM face to the corner, the corner being "the vertex".
		const double force = -p.m_kappa * btFemBarrier::first(p.m_d, p.m_dhat);  // > 0
		const Eigen::Vector3d onRigid = btFemRigidIsPointSide(p.m_kind) ? Eigen::Vector3d(force * p.m_normal) : Eigen::Vector3d(-force * p.m_normal);
		btRigidBody* rb = m_ctx.m_rigids[size_t(p.m_rigid)].m_rigid;
		rb->applyImpulse(toBullet(m_h * onRigid), toBullet(p.m_rigidPoint) - rb->getCenterOfMassPosition());
		rb->activate();
	}
	for (const LaggedFriction& f : m_friction)
	{
		if (f.m_rigid < 0 || !m_ctx.m_rigids[size_t(f.m_rigid)].m_dynamic || f.m_rigidTerm.m_unknown >= 0) continue;
		const Eigen::Vector3d vt = tangentialVelocity(m_ctx, f, nullptr, 0);
		const double s = vt.norm();
		if (!(s > 0)) continue;
		// The friction force on the FEM vertex side is -(scale / h) f1 t; the rigid side gets the opposite.
		Eigen::Vector3d onRigid = f.m_scale / m_h * f1(s, f.m_epsilon) / s * vt;
		if (f.m_cornerFace) onRigid = -onRigid;
		btRigidBody* rb = m_ctx.m_rigids[size_t(f.m_rigid)].m_rigid;
		rb->applyImpulse(toBullet(m_h * onRigid), toBullet(f.m_point) - rb->getCenterOfMassPosition());
	}
	// A rigid body that moved with the solve ends at its iterate's pose, with the velocity of that
	// motion: Bullet's, changed by u - c.
	for (size_t k : m_rigidGroup)
	{
		btFemStepRigid& r = rigidOf(k);
		btRigidBody* rb = r.m_rigid;
		if (r.m_kinematic)
		{
			// Its motion is the application's: it ends where it was put, its velocity Bullet's.
			const Eigen::Vector3d lag = toEigen(rb->getWorldTransform().getOrigin() - r.m_endPose.getOrigin());
			m_ctx.m_stats.m_maxKinematicLag = std::max(m_ctx.m_stats.m_maxKinematicLag, lag.norm());
			rb->setWorldTransform(r.m_endPose);
			continue;
		}
		const Vector6 change = r.m_u - r.m_target;
		const btTransform T = rb->getWorldTransform();
		rb->setInterpolationWorldTransform(T);
		if (rb->getMotionState()) rb->getMotionState()->setWorldTransform(T);
		rb->setLinearVelocity(rb->getLinearVelocity() + toBullet(Eigen::Vector3d(change.head<3>())));
		rb->setAngularVelocity(rb->getAngularVelocity() + toBullet(Eigen::Vector3d(change.tail<3>())));
		rb->setInterpolationLinearVelocity(rb->getLinearVelocity());
		rb->setInterpolationAngularVelocity(rb->getAngularVelocity());
		if (!change.isZero()) rb->activate();
	}
}
}  // namespace btFemContactNewtonDetail

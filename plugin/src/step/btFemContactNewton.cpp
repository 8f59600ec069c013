#include "btFemContactNewton.h"
#include "btFemStageTimer.h"
#include "btFemBodyAccess.h"
#include "btFemBlockMatrix.h"
#include "btFemDirectSolve.h"
#include "btFemContactCandidates.h"
#include "btFemGroupFactorization.h"
#include "btFemInversionBarrier.h"
#include "btFemVolumeTerm.h"
#include "btFemAttachmentTerm.h"
#include "btFemJointTerm.h"
#include "btFemRigidRigidTerm.h"
#include "btFemConvert.h"
#include "contact/btFemBarrier.h"

#include <BulletCollision/CollisionShapes/btCollisionShape.h>
#include <Eigen/Dense>
#include <algorithm>
#include <iterator>
#include <chrono>
#include <cmath>
#include <limits>

namespace
{
using Clock = std::chrono::steady_clock;
using Vectors = std::vector<Eigen::VectorXd>;  // one entry per stage body, then one per stage rigid (6: linear, angular); empty outside the solve
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
/// Most active volume regions the PCG preconditioner is corrected for (btFemVolumeTerm); with more, PCG takes them as they are.
constexpr int kMaxVolumeCorrection = 16;
/// A swept kinematic body's mass in the solve over the total mass of the FEM bodies in it.
constexpr double kKinematicMassRatio = 1e6;
/// Nodes from which a body alone in its group (against static objects only) is preconditioned by
/// its two-level preconditioner instead of an exact factorisation (Newton::twoLevelBody). Measured
/// above it (1,331 and 2,197 nodes: 2-3x faster); below it the factorisation is kept, unmeasured.
constexpr int kTwoLevelMinNodes = 1000;

/// Friction of one pair, frozen for a Newton iteration.
struct LaggedFriction
{
	int m_numTerms = 0;
	std::array<btFemContactTerm, 4> m_terms;
	btFemRigidTerm m_rigidTerm;         ///< a rigid side moving with the solve
	Eigen::Matrix3d m_tangent;          ///< I - n n^T
	Eigen::Vector3d m_rigidVelocity;    ///< velocity of the rigid side at the contact point (subtracted)
	double m_scale = 0;                 ///< h mu lambda
	double m_epsilon = 0;               ///< smoothing velocity
	int m_rigid = -1;                   ///< for the reaction
	Eigen::Vector3d m_point;            ///< contact point on the rigid side
	bool m_cornerFace = false;
	bool m_stick = false;               ///< predicted to stick this Newton step: modelled on the sticking branch (predictSticking)
};

/// A candidate set and the bounds it was searched for: it serves every motion inside them.
struct CandidateCover
{
	btFemCandidateBounds m_bounds;  ///< where the nodes may be (btFemSweptBounds of the motion searched, grown by a margin)
	bool m_valid = false;           ///< the set may be reused (no rigid body moves with the solve)
};

/// Newton iterations before the volume term is stiffened where it is violated. Measured on
/// stress seed 344 (limit 1 %): stiffening from iteration 1, 3, 5, 10 or 20 ended 0.37, 0.62,
/// 0.60, 0.11 and 0.67 % off its volume; only at convergence (past the cap of 30), 2.4 %.
constexpr int kVolumeStiffenFrom = 5;

/// Smoothed Coulomb (IPC): f1 rises from 0 to 1 over [0, eps]; F0' = f1.
double f1(double s, double eps) { return s >= eps ? 1.0 : s / eps * (2 - s / eps); }
double f0(double s, double eps) { return s >= eps ? s - eps / 3 : s * s / eps - s * s * s / (3 * eps * eps) ; }

class Newton
{
public:
	explicit Newton(btFemStepContext& ctx) : m_ctx(ctx), m_s(*ctx.m_settings), m_h(ctx.m_h), m_groupFactor(ctx.m_groupFactor ? *ctx.m_groupFactor : m_ownFactor) {}
	void solve();

private:
	void resize(Vectors& v, bool zero = true);
	double dot(const Vectors& a, const Vectors& b) const;
	double maxNorm(const Vectors& a) const;
	void updatePositions(size_t b);
	void setUpRigids();
	bool setUpKinematic(size_t rigid);
	void updateRigidPose(size_t entry);
	btFemStepRigid& rigidOf(size_t entry) { return m_ctx.m_rigids[entry - m_ctx.m_bodies.size()]; }
	const btFemStepRigid& rigidOf(size_t entry) const { return m_ctx.m_rigids[entry - m_ctx.m_bodies.size()]; }
	Matrix6 rigidMass(size_t entry) const;
	void evaluate(std::vector<btFemContactPrimitive>& prims, std::vector<int>& active);
	void freezeFriction(const std::vector<btFemContactPrimitive>& prims, const std::vector<int>& active);
	void gradient(Vectors& g, Vectors& quadPart);
	void applyHessian(const Vectors& p, Vectors& out);
	int buildPreconditioner();
	void rebuildPreconditioner();
	bool buildGroupPreconditioner();
	bool twoLevelBody(size_t b) const;
	bool twoLevelGroup() const;
	bool updateGroupPreconditioner();
	void addContactTerms();
	void buildBodyPreconditioners();
	int pcg(const Vectors& g, Vectors& x, int cap = -1, bool* converged = nullptr);
	double contactEnergy(const std::vector<btFemContactPrimitive>& prims, const Vectors& disp, double alpha);
	double frictionEnergy(const Vectors& dir, double alpha) const;
	double stepBound(const std::vector<btFemContactPrimitive>& prims, const Vectors& disp);
	void finish();
	void chooseFirstGuess();
	bool relineariseLagging();
	bool predictSticking();
	void stickGradient(Vectors& g) const;
	double nonlinearGap(size_t b, double alpha);
	void findCandidates(std::vector<btFemContactPrimitive>& out, CandidateCover& cover);
	void stiffenClosingBarriers();
	void coverTargets(const Vectors& start, const Vectors (&targets)[2], const bool (&usable)[2]);
	void searchCover(std::vector<btFemContactPrimitive>& out, CandidateCover& cover, bool reusable);

	btFemStepContext& m_ctx;
	const btFemContactSettings& m_s;
	const double m_h;
	std::vector<size_t> m_group;                 ///< stage bodies in the solve
	std::vector<size_t> m_rigidGroup;            ///< vector entries of the rigid bodies moving with it
	std::vector<size_t> m_unknowns;              ///< both
	std::vector<double> m_rigidRadius;           ///< per rigid entry (after the bodies'): bounding radius about its centre of mass
	std::vector<Matrix6> m_rigidPrecond;         ///< per rigid entry: inverse of its own Newton block (block Jacobi path)
	std::vector<btFemContactPrimitive> m_prims;  ///< candidates covering the current iterate
	std::vector<btFemContactPrimitive> m_startPrims; ///< candidates of the chosen first guess
	CandidateCover m_cover;                      ///< what m_prims covers
	CandidateCover m_startCover;                 ///< what m_startPrims covers
	double m_coverMargin = 0;                    ///< how far (m) a search reaches beyond the motion it is for
	Vectors m_firstGuess;                        ///< the chosen first iterate
	double m_alpha0 = 0;                         ///< how far towards it CCD allowed
	bool m_freeReached = false;                  ///< the first guess is every body's own solution, reached in full
	std::vector<int> m_active;                   ///< of which within dhat
	std::vector<LaggedFriction> m_friction;      ///< this iteration's friction
	std::vector<std::vector<Eigen::Matrix3d>> m_precond; ///< inverse 3x3 diagonal blocks per body (block Jacobi bodies)
	std::vector<unsigned char> m_direct;         ///< per body: preconditioned by the exact factorisation of its own blocks
	std::vector<unsigned char> m_twoLevel;       ///< per body: preconditioned by the two-level preconditioner of its own blocks (twoLevelBody)
	btFemGroupFactorization m_ownFactor;         ///< used when the context brings none
	btFemGroupFactorization& m_groupFactor;      ///< the whole group's Newton matrix, factorised (the preconditioner when valid)
	bool m_useGroup = false;                     ///< precondition with m_groupFactor
	bool m_triedLastFactor = false;              ///< whether the factorisation kept from an earlier solve was offered
	bool m_factorHasStick = false;               ///< m_groupFactor was built with predictSticking's stick model
	int m_lastCg = 0;                            ///< PCG iterations of the last Newton step
	double m_kappaScale = 1;                     ///< every barrier's stiffness over its own (stiffenClosingBarriers)
	double m_lastCloseness = std::numeric_limits<double>::infinity(); ///< smallest d / dhat of the active pairs at the last iteration
	std::vector<unsigned char> m_nonlinear;      ///< per body: re-linearised in this solve (its line search adds the corotated energy's gap)
	std::vector<std::vector<int>> m_gapTets;     ///< per body: the tets that gap is summed over (sorted)
	int m_relinearisations = 0;                  ///< of the group, this solve
	btFemInversionBarrier m_inversion;           ///< keeps every tet's volume positive (btFemInversionBarrier.h)
	btFemVolumeTerm m_volume;                    ///< the volume constraint in the potential (btFemVolumeTerm.h)
	btFemAttachmentTerm m_attach;                ///< nodes tied to rigid bodies (btFemAttachmentTerm.h)
	btFemJointTerm m_joints;                     ///< Bullet joints of the rigid bodies in the solve (btFemJointTerm.h)
	btFemRigidRigidTerm m_rigidRigid;            ///< contacts between dynamic rigid bodies of the solve (btFemRigidRigidTerm.h)
	Vectors m_grad, m_quad, m_dir, m_disp, m_r, m_z, m_p, m_q, m_tmp;
	Vectors m_exactDir, m_stickGrad;             ///< the exact Newton direction and the stick model's gradient (predictSticking)
	std::vector<Vectors> m_volumeResponse;       ///< P^-1 a_k of each active volume region (pcg's Woodbury correction)
};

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

/// Block index of (row, col) in a pattern, or -1.
int findBlock(const btFemSparsityPattern& pattern, int row, int col)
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
}  // namespace

void btFemSolveContact(btFemStepContext& ctx)
{
	Newton newton(ctx);
	newton.solve();
}

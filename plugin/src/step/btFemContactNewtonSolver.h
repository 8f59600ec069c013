#ifndef BT_FEM_CONTACT_NEWTON_SOLVER_H
#define BT_FEM_CONTACT_NEWTON_SOLVER_H

// The coupled contact Newton of btFemContactNewton.h, as one class whose parts live in files by
// concept: its state and the rigid unknowns (btFemContactNewtonState.cpp), the potential's terms,
// gradient, Hessian and line-search energies (btFemContactNewtonTerms.cpp), the PCG and its
// preconditioners (btFemContactNewtonPreconditioner.cpp), and the first guess, candidates and the
// iteration itself (btFemContactNewton.cpp). Private to the step: nothing here is public API.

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
#include "btFemContactNewton.h"

#include <BulletCollision/CollisionShapes/btCollisionShape.h>
#include <Eigen/Dense>
#include <algorithm>
#include <iterator>
#include <chrono>
#include <cmath>
#include <limits>

namespace btFemContactNewtonDetail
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
inline double f1(double s, double eps) { return s >= eps ? 1.0 : s / eps * (2 - s / eps); }
inline double f0(double s, double eps) { return s >= eps ? s - eps / 3 : s * s / eps - s * s * s / (3 * eps * eps) ; }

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

/// Velocity of a lagged friction pair's contact point along its tangent plane, at the iterate
/// moved by alpha along `dir` (or at the iterate itself without `dir`).
Eigen::Vector3d tangentialVelocity(const btFemStepContext& ctx, const LaggedFriction& f, const Vectors* dir, double alpha);
/// The smoothed friction's Hessian of one lagged pair (btFemContactNewtonTerms.cpp).
Eigen::Matrix3d frictionHessian(const btFemStepContext& ctx, const LaggedFriction& f);
}  // namespace btFemContactNewtonDetail

#endif

#ifndef BT_FEM_RIGID_RIGID_TERM_H
#define BT_FEM_RIGID_RIGID_TERM_H

// Contact between two dynamic rigid bodies of the coupled solve (btFemRigidRigidPair: a box
// resting on a box that rests on a soft slab, a box pushed by the robot into another). Left to
// Bullet, it is solved before the FEM step for bodies that do not yet feel the FEM bodies: the
// lower box falls with the upper one in Bullet's step, the solve then lifts the lower box alone,
// and Bullet's next step answers the overlap by throwing the upper box off (issue 32). Here the
// pair is a term of the same solve, as the corners of a rigid body against the ground are
// (btFemRigidCorner.h), except that both sides move: every corner point c of each body (box
// corners, a sphere's centre, a capsule's segment ends, with their radius) against the other
// body's convex signed distance,
//   d_c(q_A, q_B) = sd_B(x_c(q_A)) - r_c - o_c,      E = sum_c kappa_c b(d_c, dhat),
// o_c an offset for a corner that started inside (it then keeps its start depth), kappa_c the
// barrier stiffness of the two bodies' effective masses at the corner. Gradient and Gauss-Newton
// Hessian through dd/du = h n . (J_A(c) du_A - J_B(p) du_B), n the other body's outward normal
// at its closest point p. Friction: IPC's smoothed Coulomb on the relative tangential velocity
// at each corner, its normal force and tangent plane lagged from the solve's start. The line
// search keeps every d_c > 0 (infinite energy otherwise) and a conservative step bound (the
// corner's relative motion bounded by |dt| + |dtheta| r on each side) keeps a step from
// tunnelling through a thin body.

#include "btFemStepContext.h"

#include <Eigen/Core>
#include <functional>
#include <vector>

class btFemRigidRigidTerm
{
public:
	using Vectors = std::vector<Eigen::VectorXd>;
	using Matrix6 = Eigen::Matrix<double, 6, 6>;

	/// Corners of ctx.m_rigidRigidPairs at the rigid bodies' current poses (the solve's start,
	/// u = 0): offsets, stiffnesses and the lagged friction.
	void begin(const btFemStepContext& ctx, double h, double frictionVelocity, bool friction);
	bool empty() const { return m_corners.empty(); }
	/// Distances, normals and arms at the current poses.
	void evaluate(const btFemStepContext& ctx);
	/// Barrier and friction energy at the current iterate plus alpha disp (disp: h dir per entry).
	/// `dir` (= disp / h) for the friction's velocities. Infinite if a corner would touch.
	double energy(const btFemStepContext& ctx, const Vectors& disp, const Vectors& dir, double alpha) const;
	void addGradient(const btFemStepContext& ctx, double h, Vectors& g) const;
	void applyHessian(const btFemStepContext& ctx, double h, const Vectors& p, Vectors& out) const;
	void forEachBlock(const btFemStepContext& ctx, double h, const std::function<void(size_t, size_t, const Matrix6&)>& f) const;
	/// Largest alpha in [0, 1] of disp that keeps keep of every close corner's distance.
	double stepBound(const Vectors& disp, double keep) const;
	int numActive() const;

private:
	struct Corner
	{
		int m_pair = -1;
		int m_body = -1, m_other = -1;                    ///< stage rigids: the corner's body and the shape it meets
		int m_unknown = -1, m_otherUnknown = -1;          ///< their solve entries
		Eigen::Vector3d m_local = Eigen::Vector3d::Zero(); ///< corner in its body's frame
		double m_radius = 0, m_offset = 0, m_dhat = 0, m_kappa = 0;
		// At the current iterate:
		double m_d = 0;                                   ///< distance less radius and offset
		Eigen::Vector3d m_normal = Eigen::Vector3d::UnitZ(); ///< outward normal of the other shape
		Eigen::Vector3d m_armA = Eigen::Vector3d::Zero(), m_armB = Eigen::Vector3d::Zero(); ///< corner - centre A, closest point - centre B
		// Lagged friction (from begin()):
		double m_frictionScale = 0;                       ///< h mu lambda
		Eigen::Matrix3d m_tangent = Eigen::Matrix3d::Zero();
		Eigen::Vector3d m_frictionArmA = Eigen::Vector3d::Zero(), m_frictionArmB = Eigen::Vector3d::Zero();
	};
	/// The 1x6 rows of dd/du (without h) of a corner on each side.
	static Eigen::Matrix<double, 1, 6> rowA(const Corner& c);
	static Eigen::Matrix<double, 1, 6> rowB(const Corner& c);
	/// Relative tangential velocity of a corner's friction at u + alpha dir.
	Eigen::Vector3d slip(const btFemStepContext& ctx, const Corner& c, const Vectors* dir, double alpha) const;
	Eigen::Matrix3d frictionHessian(const btFemStepContext& ctx, const Corner& c) const;

	std::vector<Corner> m_corners;
	double m_epsilon = 1e-3;                               ///< friction's smoothing velocity (m/s)
};

#endif

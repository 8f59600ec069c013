#ifndef BT_FEM_ATTACHMENT_TERM_H
#define BT_FEM_ATTACHMENT_TERM_H

// Attachments (btFemBody::attachNodeToRigidBody) inside the coupled solve. Each attached node is
// held to its point on the rigid body by a stiff zero-length spring in the solve's potential,
//   E_att = sum_i k_i / 2 |x_i - p_i(q)|^2,   h^2 k_i = kStiffness m_i,
// m_i the node's step mass (M (1 + h alpha) + (h^2 + h beta) K on its diagonal), so the spring
// outweighs everything else acting on the node by kStiffness: under a load F the node lags its
// point by about F h^2 / (kStiffness m_i) (a 1,000 kg soft body hanging from 40 nodes at 1/240 s:
// some 1e-7 m). The rigid body's six unknowns (p_i moves with them) and the FEM nodes are solved
// together, so the rigid body feels the FEM body's force within the same substep and the pair
// is as stable at 1000:1 as at 1:1: nothing is lagged or split. An implicit spring this stiff
// would be a stiff ODE for an explicit or staggered scheme; for backward Euler it is only a
// constraint with a small compliance.
//
// The rigid side's pose is Bullet's float btTransform: p_i at a trial step is computed in double
// from the current pose (a rigid motion of that point), so the line search sees no float noise.

#include "btFemStepContext.h"
#include "contact/btFemContactPrimitive.h"

#include <Eigen/Core>
#include <functional>
#include <vector>

class btFemGroupFactorization;

class btFemAttachmentTerm
{
public:
	using Vectors = std::vector<Eigen::VectorXd>;
	/// h^2 k_i over the node's step mass.
	static constexpr double kStiffness = 1e4;

	/// The attachments of the bodies in `group` (stage indices).
	void begin(const btFemStepContext& ctx, const std::vector<size_t>& group, double h);
	bool empty() const { return m_springs.empty(); }
	/// Each spring's point and arm at the current iterate (nodes' m_x, rigid bodies' poses).
	void evaluate(const btFemStepContext& ctx);
	/// E_att at the current iterate plus alpha disp (disp: position change per unknown entry).
	double energy(const btFemStepContext& ctx, const Vectors& disp, double alpha) const;
	/// g += h dE/d(unknowns).
	void addGradient(double h, Vectors& g) const;
	/// out += H p.
	void applyHessian(double h, const Vectors& p, Vectors& out) const;
	/// Each spring as a contact-like term (its node, its rigid term, its 3x3 Hessian h^2 k I), for
	/// the preconditioners.
	void forEachTerm(double h, const std::function<void(const std::array<btFemContactTerm, 4>&, int, const btFemRigidTerm&, const Eigen::Matrix3d&)>& f) const;
	/// Largest |x_i - p_i| at the last evaluate() (statistics).
	double maxOffset() const;
	/// Nodes held by an attachment: (stage body, node).
	void forEachNode(const std::function<void(int, int)>& f) const;

private:
	struct Spring
	{
		int m_body = -1, m_node = -1;   ///< stage body and node
		int m_rigid = -1;               ///< stage rigid object
		btFemRigidTerm m_rigidTerm;     ///< its unknowns (m_unknown -1: fixed in the solve), coefficient -1
		Eigen::Vector3d m_local = Eigen::Vector3d::Zero();  ///< held point in the rigid body's frame
		Eigen::Vector3d m_point = Eigen::Vector3d::Zero();  ///< that point at the current iterate
		Eigen::Vector3d m_centre = Eigen::Vector3d::Zero(); ///< the rigid body's centre of mass at the current iterate
		Eigen::Vector3d m_offset = Eigen::Vector3d::Zero(); ///< x_i - p_i at the current iterate
		double m_k = 0;                 ///< spring stiffness k_i (N/m)
	};
	std::vector<Spring> m_springs;
};

#endif

#ifndef BT_FEM_JOINT_TERM_H
#define BT_FEM_JOINT_TERM_H

// Bullet's joints (btTypedConstraint: hinge, point-to-point, slider, 6-dof...) of the rigid bodies
// that move with the coupled solve, as terms of it. Bullet's constraint solver runs before the FEM
// step and sees a rigid body with its own mass only: a light rigid body carrying a heavy soft one
// (attached, or pressed by it) has its joint solved for the wrong load, and the solve after it
// then moves the pair off the joint every substep (a soft body hung from a light hinged rigid
// body falls off the hinge; Bullet's own deformable world is unstable there). Here each
// bilateral row of the joint (getInfo2, evaluated at the iterate's poses with fps = 1/h, erp = 1,
// so its right-hand side is the position error e over h) is a stiff quadratic penalty
//   E_joint = sum_rows k_r / 2 (e_r - h J_r du)^2,   h^2 k_r = kStiffness m_r,
// m_r = 1 / (J_r M^-1 J_r^T) the row's effective mass with each rigid body's mass and inertia
// grown by the FEM bodies attached to it (the load the row carries). It is solved together with
// the FEM nodes, the attachments and the contacts, re-linearised at every Newton iterate, so the
// joint holds at the position level (no drift) whatever the mass ratio. Rows with limits (a
// hinge's limit, motors) stay Bullet's alone.

#include "btFemStepContext.h"

#include <Eigen/Core>
#include <functional>
#include <vector>

class btTypedConstraint;

class btFemJointTerm
{
public:
	using Vectors = std::vector<Eigen::VectorXd>;
	using Matrix6 = Eigen::Matrix<double, 6, 6>;
	/// h^2 k_r over the row's effective mass.
	static constexpr double kStiffness = 1e4;

	/// The enabled joints of the world with a dynamic rigid unknown of the solve at one end
	/// (after the solve's rigid set-up: m_unknown, m_mass, m_inertia, m_kinematic).
	void begin(const btFemStepContext& ctx, double h);
	bool empty() const { return m_joints.empty(); }
	/// Rows, errors and Jacobians at the rigid bodies' current poses.
	void evaluate(const btFemStepContext& ctx, double h);
	/// E_joint of the linearised rows along alpha disp (disp: position change per unknown entry).
	double energy(const Vectors& disp, double alpha) const;
	void addGradient(double h, Vectors& g) const;
	void applyHessian(double h, const Vectors& p, Vectors& out) const;
	/// Each row's J^T (h^2 k) J, block by block: f(entry a, entry b, block of a's rows and b's columns).
	void forEachBlock(double h, const std::function<void(size_t, size_t, const Matrix6&)>& f) const;
	/// Largest |e_r| over the linear rows at the last evaluate() (m; statistics).
	double maxLinearError() const { return m_maxLinearError; }
	int numRows() const { return int(m_rows.size()); }

private:
	struct Row
	{
		int m_unknown[2] = {-1, -1};                      ///< entries of the two bodies (-1: fixed in the solve)
		Eigen::Matrix<double, 6, 1> m_J[2];               ///< (linear, angular) Jacobian of each body
		double m_error = 0;                               ///< e_r: position error the row asks to remove (m or rad)
		double m_k = 0;                                   ///< stiffness k_r
	};
	struct Joint
	{
		btTypedConstraint* m_constraint = nullptr;
		int m_rigid[2] = {-1, -1};                        ///< stage rigid objects of body A and B (-1: not in the solve)
	};
	std::vector<Joint> m_joints;
	std::vector<Row> m_rows;
	std::vector<double> m_load;                           ///< per stage rigid: the attached FEM mass it carries (kg)
	double m_maxLinearError = 0;
};

#endif

#ifndef BT_FEM_CONTACT_SPRING_H
#define BT_FEM_CONTACT_SPRING_H

#include <Eigen/Core>
#include <array>

/// A contact carried into a body's implicit solve: the one-sided constraint
/// n . sum_k w_k x_k >= offset on this body's nodes, held by a stiff linear spring inside the
/// backward Euler system (the other side of the contact stays where it was). Because the solve
/// sees it, the whole body deforms around a contact (a soft body squeezes) instead of only the
/// contact nodes being moved afterwards. The contact stage adds them from the last substep's
/// load-carrying contacts; user code may add its own (a body pressed against a plane).
struct btFemContactSpring
{
	std::array<int, 3> m_nodes{{0, 0, 0}};       ///< nodes of this body
	std::array<double, 3> m_weights{{1, 0, 0}};  ///< barycentric weights of the contact point
	int m_count = 1;                             ///< nodes used (1 vertex, 2 edge, 3 face)
	Eigen::Vector3d m_normal = Eigen::Vector3d::UnitY(); ///< unit, the direction the point may move freely
	/// The point must stay at n . p >= offset (m). A point already below it is pushed out within
	/// the step, with the velocity that takes: callers that correct positions separately (the
	/// contact stage does) pass an offset no higher than the point.
	double m_offset = 0;
	double m_stiffness = 0;                      ///< spring constant (N/m), > 0
	/// Push already carried at p = offset (N, >= 0): the last substep's contact reaction, so a
	/// resting contact keeps its load and the spring only stiffens it (the force is
	/// m_preload + k (offset - n . p), and the spring lets go where that would pull).
	double m_preload = 0;
};

/// What the springs did in the last substep of one body.
struct btFemContactSpringStats
{
	int m_numSprings = 0;     ///< springs offered to the solve
	int m_numActive = 0;      ///< springs that pushed (predicted violation) in the final solve
	int m_numReleased = 0;    ///< springs dropped because they would have pulled (re-solves)
	int m_numResolves = 0;    ///< extra CG solves for released springs
};

#endif

#ifndef BT_FEM_CONTACT_SPRINGS_H
#define BT_FEM_CONTACT_SPRINGS_H

// Contact springs inside the linearised backward Euler system. A spring on the point
// p = sum_k w_k x_k with normal n pushes with f = (P + k (offset - n . p)) n w_k (P the preload)
// while that is positive at the predicted end point p + h v_p. Linearised like the elastic forces:
//   A += h^2 k (w w^T (x) n n^T),   b += h (P - k g*) w (x) n,  g* = n . (p + h v_p) - offset.
// A spring that would pull at the end of the step (the body moves away) is released and the
// system solved again, so the springs never glue surfaces together.

#include "BulletFEM/btFemContactSpring.h"
#include "BulletFEM/btFemSharedSettings.h"
#include "btFemBlockMatrix.h"

#include <Eigen/Core>
#include <vector>

/// Marks the springs whose predicted gap is violated; returns how many.
int btFemActivateSprings(const std::vector<btFemContactSpring>& springs, const Eigen::VectorXd& x, const Eigen::VectorXd& v, double h,
						 std::vector<char>& active);

/// Adds (sign = +1) or takes back (sign = -1) the terms of the springs flagged in `which`.
void btFemAddSpringTerms(const std::vector<btFemContactSpring>& springs, const std::vector<char>& which, const Eigen::VectorXd& x,
						 const Eigen::VectorXd& v, double h, double sign, btFemBlockMatrix& A, Eigen::VectorXd& b);

/// After a solve for dv: flags (in `released`) and deactivates the active springs that would pull
/// at x + h (v + dv); returns how many.
int btFemReleasePullingSprings(const std::vector<btFemContactSpring>& springs, const Eigen::VectorXd& x, const Eigen::VectorXd& v,
							   const Eigen::VectorXd& dv, double h, std::vector<char>& active, std::vector<char>& released);

#endif

#ifndef BT_FEM_RIGID_CORNER_H
#define BT_FEM_RIGID_CORNER_H

// A corner of a dynamic rigid body that moves with the contact solve against a static or
// kinematic rigid object with a convex signed distance (a plane, box, sphere, capsule, hull):
// the rigid-rigid contact of btFemRigidPair as barrier terms of the same Newton solve. The
// corner is a point fixed in the body's frame; its distance is the other shape's signed
// distance there, less an offset for a corner that started the substep inside.

#include "btFemRigidDistance.h"
#include "step/btFemStepContext.h"

#include <Eigen/Core>

/// The offset of a corner (body frame `local`) at the substep's start pose: a corner that starts
/// inside or touching keeps d - offset > 0 with the offset 1 % of dhat below its start depth
/// (it cannot go deeper and is pushed out); 0 for a corner outside.
double btFemRigidCornerOffset(const btFemRigidPair& pair, const btTransform& start, const Eigen::Vector3d& local);

/// Distance (less the offset), normal and closest point of the corner at body pose `pose`;
/// `point` gets the corner in the world. False if the other shape has no signed distance.
bool btFemRigidCornerDistance(const btFemRigidPair& pair, const btTransform& pose, const Eigen::Vector3d& local, double offset,
							  btFemRigidDistance& out, Eigen::Vector3d& point);

/// Step bound of a corner moving by (translation dt, rotation vector dtheta about the centre of
/// mass, arm r from it) times alpha: the signed distance is convex and 1-Lipschitz, so along the
/// motion it stays above d0 + alpha n.(dt + dtheta x r) - alpha^2 q, q bounding how far the
/// rotated corner leaves that straight line. Returns the largest alpha in [0, 1] at which that
/// bound is still keep * d0 (a corner sliding along a face is not slowed, as for FEM nodes).
double btFemRigidCornerStepBound(double d0, const Eigen::Vector3d& normal, const Eigen::Vector3d& dt, const Eigen::Vector3d& dtheta,
								 const Eigen::Vector3d& arm, double keep);

/// How far along [0, 1] of the motion `from -> to` (lerp and slerp) the corner keeps more than
/// keep times its start distance (conservative advancement); 1 if it starts at d <= 0.
double btFemRigidCornerMotionBound(const btFemRigidPair& pair, const btTransform& from, const btTransform& to, const Eigen::Vector3d& local,
								   double offset, double keep);

#endif

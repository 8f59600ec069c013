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

#include <vector>

/// A point of a rigid body's shape that meets another object first, in the body's frame, with a
/// radius: the corners of boxes and small hulls (radius 0), the centre of a sphere and the ends
/// of a capsule's segment (its radius). Its distance is the other shape's signed distance at the
/// point less the radius (exact for a ball outside a convex shape).
struct btFemRigidCornerPoint
{
	Eigen::Vector3d m_local = Eigen::Vector3d::Zero(); ///< body frame (origin: the centre of mass)
	double m_radius = 0;                               ///< m
};

/// The corner points of `shape` (none for shapes without: cylinders, cones, big hulls, ...).
void btFemRigidCornerPoints(const btCollisionShape* shape, std::vector<btFemRigidCornerPoint>& out);

/// The offset of a corner at the substep's start pose: its radius, and for a corner that starts
/// inside or touching, its start depth less 1 % of dhat (it keeps d - offset > 0: it cannot go
/// deeper and is pushed out).
double btFemRigidCornerOffset(const btFemRigidPair& pair, const btTransform& start, const btFemRigidCornerPoint& corner);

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

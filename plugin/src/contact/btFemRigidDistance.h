#ifndef BT_FEM_RIGID_DISTANCE_H
#define BT_FEM_RIGID_DISTANCE_H

// Signed distance from a point to a Bullet collision shape, in double precision where the
// shape allows it: static planes, boxes, spheres and capsules exactly; other convex shapes
// (hulls, cylinders, cones, ...) through GJK/EPA (float); compounds as the nearest child.
// Concave shapes (triangle meshes, heightfields) have no inside: their triangles enter the
// contact solve as static point-triangle pairs (btFemForEachRigidTriangle).

#include <BulletCollision/CollisionShapes/btCollisionShape.h>
#include <Eigen/Core>
#include <array>
#include <functional>
#include <vector>

/// Result of a distance query: positive outside, negative inside; the normal points outward
/// at the closest surface point (the direction that increases the distance).
struct btFemRigidDistance
{
	double m_distance = 0;                            ///< signed (m)
	Eigen::Vector3d m_normal = Eigen::Vector3d::UnitZ(); ///< unit, world frame
	Eigen::Vector3d m_closest = Eigen::Vector3d::Zero(); ///< closest surface point, world frame
};

/// True for shapes btFemRigidSignedDistance handles (convex, plane, compounds of those).
bool btFemHasSignedDistance(const btCollisionShape* shape);

/// Signed distance of world point p to `shape` at pose `frame`; false if the shape has none.
bool btFemRigidSignedDistance(const btCollisionShape* shape, const btTransform& frame, const Eigen::Vector3d& p, btFemRigidDistance& out);

/// Calls `visit` with the world-frame corners of every triangle of the concave parts of `shape`
/// overlapping the world box [lo, hi] (compound children included).
void btFemForEachRigidTriangle(const btCollisionShape* shape, const btTransform& frame, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
							   const std::function<void(const std::array<Eigen::Vector3d, 3>&, int feature)>& visit);

/// World-frame corners of the polyhedral parts of `shape` (boxes, small hulls): a sharp rigid
/// corner must not slip between the nodes of an FEM face.
void btFemRigidCorners(const btCollisionShape* shape, const btTransform& frame, std::vector<Eigen::Vector3d>& out);

#endif

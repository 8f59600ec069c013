#ifndef BT_FEM_CONVEX_DISTANCE_H
#define BT_FEM_CONVEX_DISTANCE_H

// Distance between a rigid convex shape and a triangle (an FEM boundary face), in double
// precision: the term that keeps a smooth or sharp rigid surface from passing into an FEM body
// between its nodes. Every convex Bullet shape is its core swept by a ball of its margin (a
// sphere: its centre and radius; a capsule: its segment and radius; a cylinder, cone or hull:
// Bullet's shape without margin, grown by the margin); boxes are taken whole and sharp, as the
// rest of the contact code takes them (btFemRigidDistance.cpp). The core's distance to the
// triangle is found by GJK (Gilbert, Johnson, Keerthi 1988, in double, brute-force sub-simplex
// projection), which ends exactly for a point, a segment and a box (polytopes).

#include <BulletCollision/CollisionShapes/btCollisionShape.h>
#include <Eigen/Core>
#include <array>

/// Closest points of a rigid convex shape and a triangle.
struct btFemShapeTriangleDistance
{
	double m_distance = 0;                               ///< surface to triangle (m): the cores' distance less the margin
	Eigen::Vector3d m_normal = Eigen::Vector3d::UnitZ(); ///< unit, from the triangle towards the shape (the distance's gradient in the shape's position)
	Eigen::Vector3d m_onShape = Eigen::Vector3d::Zero(); ///< closest point on the shape's surface (world)
	std::array<double, 3> m_weights{{1, 0, 0}};          ///< barycentrics of the closest point on the triangle
};

/// True for the shapes btFemShapeTriangle handles: convex ones (not planes, not compounds).
bool btFemHasConvexCore(const btCollisionShape* shape);

/// Distance of convex `shape` at pose `frame` to triangle `tri` (world). False when the shape is
/// not convex or its core touches the triangle (no direction to push along).
bool btFemShapeTriangle(const btCollisionShape* shape, const btTransform& frame, const std::array<Eigen::Vector3d, 3>& tri, btFemShapeTriangleDistance& out);

/// As btFemShapeTriangle for any shape with convex parts: the nearest of a compound's convex
/// children (false when none is convex or one touches the triangle).
bool btFemShapePartsTriangle(const btCollisionShape* shape, const btTransform& frame, const std::array<Eigen::Vector3d, 3>& tri, btFemShapeTriangleDistance& out);

#endif

#ifndef BULLETFEM_DEMOS_SCENE_RIGID_SHAPE_H
#define BULLETFEM_DEMOS_SCENE_RIGID_SHAPE_H

#include "SceneDescription.h"

#include <BulletCollision/CollisionShapes/btCollisionShape.h>
#include <LinearMath/btTransform.h>

#include <array>
#include <memory>
#include <vector>

/// The Bullet shape of rigid_bodies[index]: btStaticPlaneShape, btBoxShape, btSphereShape,
/// btCapsuleShape, or the btConvexHullShape of a mesh file's vertices (relative to the scene).
/// Errors name the file and the key path.
std::unique_ptr<btCollisionShape> buildRigidShape(const SceneDescription& scene, size_t index);

/// A triangle surface of a rigid body's shape in world coordinates, for pictures and ParaView.
/// A plane, being infinite, is drawn as a square centred under the scene's bounds, as large as
/// their diagonal. Faces of boxes and hulls get their own vertices (flat shading).
struct SceneRigidSurface
{
	std::vector<btVector3> m_vertices;
	std::vector<std::array<int, 3>> m_triangles;
};
SceneRigidSurface rigidSurface(const btCollisionShape& shape, const btTransform& pose, const SceneDescription& scene);

/// A plane shape's world plane: unit normal n and offset d with n . x = d on it.
void worldPlane(const btCollisionShape& planeShape, const btTransform& pose, btVector3& normal, btScalar& offset);

/// Rotation of XYZ Euler angles in degrees (X first, then Y, then Z), as for FEM bodies.
btQuaternion sceneRotation(const btVector3& degrees);

#endif

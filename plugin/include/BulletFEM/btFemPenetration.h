#ifndef BT_FEM_PENETRATION_H
#define BT_FEM_PENETRATION_H

#include <LinearMath/btVector3.h>
#include <vector>

class btFemBody;
class btCollisionWorld;
class btCollisionObject;

/// The deepest surface node of any FEM body inside another body's volume, or the deepest point of
/// a rigid shape's surface inside an FEM body, for the current state. Independent of the contact
/// solver: containment is an exact point-in-tet test on the FEM body's tets, depth the distance to
/// that body's boundary surface.
struct btFemPenetrationResult
{
	double m_depth = 0;                      ///< 0 when nothing penetrates (m)
	const btFemBody* m_body = nullptr;       ///< body whose node penetrates
	int m_node = -1;                         ///< that node
	const btCollisionObject* m_other = nullptr; ///< body (FEM or rigid) it is inside
	btVector3 m_point = btVector3(0, 0, 0);  ///< the node's position
	int m_numPenetratingNodes = 0;           ///< surface nodes inside some other body
	/// When the deepest point is on a rigid shape's surface: that rigid object (m_other is then
	/// the FEM body it is in, m_body null and m_node -1; m_point the surface point).
	const btCollisionObject* m_rigidInside = nullptr;
	int m_numPenetratingRigidPoints = 0;     ///< sampled rigid surface points inside some FEM body
};

/// FEM bodies among themselves (every ordered pair A != B).
btFemPenetrationResult btFemMeasurePenetration(const std::vector<const btFemBody*>& bodies);
btFemPenetrationResult btFemMeasurePenetration(const std::vector<btFemBody*>& bodies);

/// Every FEM body of the world against every other FEM body and against the convex and static
/// plane shapes of the world's rigid objects (a node inside a convex shape or below a plane), and
/// every convex rigid shape (a compound's convex children too) against the FEM bodies: its
/// surface sampled about 1/40 of its bounding radius apart (spheres, capsules and boxes exactly
/// on it; other convex shapes where rays from their centre leave them), each sample inside an
/// FEM body's tets counting with its distance to that body's surface. A sample spacing s misses
/// at most about s^2 / (8 r) of a curved surface's depth (r its radius). Pairs that Bullet's filtering keeps
/// from colliding (checkCollideWith: an FEM body and the rigid body it is attached to) are not measured.
btFemPenetrationResult btFemMeasurePenetration(const btCollisionWorld& world);

#endif

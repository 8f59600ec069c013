#ifndef BT_FEM_RIGID_OBSTACLE_H
#define BT_FEM_RIGID_OBSTACLE_H

#include <Eigen/Core>
#include <string>

class btCollisionObject;

/// A rigid Bullet object as a guide-path obstacle: its solid, at its current pose, never shrunk
/// (a rigid body does not give way to the robot). Static planes (the half-space below), boxes,
/// spheres, capsules, convex hulls and other convex shapes, and compounds of those: every shape
/// with an inside. Concave triangle meshes have none and are refused.
///
/// Queries use the shape's signed distance d(x) (BulletFEM's rigid contact distance: exact for
/// planes, boxes, spheres and capsules, GJK/EPA for other convex shapes). Along a segment
/// x(t) = a + t (b - a), d is a convex function of t for a convex shape (and linear for a plane),
/// so its minimum over [0, 1], found by golden-section search, decides whether the segment
/// meets the solid: no sampling resolution can let a path pass through a thin rigid obstacle.
/// A compound is tested child by child.
class btFemRigidObstacle
{
public:
	/// `object` is not owned and must outlive this; its pose is read at every query.
	/// Throws btFemError (naming `name`) for a null object or a shape without an inside.
	btFemRigidObstacle(const btCollisionObject* object, std::string name);

	const std::string& getName() const { return m_name; }
	const btCollisionObject* getObject() const { return m_object; }

	/// Signed distance of p to the solid (m): negative inside.
	double signedDistance(const Eigen::Vector3d& p) const;
	/// True if p is inside the solid or within `inflation` of it.
	bool contains(const Eigen::Vector3d& p, double inflation = 0) const;
	/// True if the segment a-b comes within `inflation` of the solid; `entry`, if given, receives
	/// a parameter t in [0, 1] at or before the first point that does.
	bool intersectsSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* entry = nullptr, double inflation = 0) const;

private:
	const btCollisionObject* m_object; ///< not owned
	std::string m_name;                ///< for messages
};

#endif

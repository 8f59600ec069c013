#ifndef BT_FEM_CONVERT_H
#define BT_FEM_CONVERT_H

// Bullet <-> Eigen at the boundary: the API speaks btVector3 (float), the solver double.

#include <Eigen/Core>
#include <LinearMath/btVector3.h>

inline Eigen::Vector3d toEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
inline btVector3 toBullet(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }

#endif

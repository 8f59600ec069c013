#ifndef BT_FEM_COFACTOR_H
#define BT_FEM_COFACTOR_H

#include <Eigen/Core>
#include <Eigen/Geometry>

/// Cofactor matrix of F, d det F / dF = det(F) F^-T, from cross products of F's columns (defined
/// for a singular F too: what the volume terms of the energies and the inversion barrier need).
inline Eigen::Matrix3d btFemCofactor(const Eigen::Matrix3d& F)
{
	Eigen::Matrix3d C;
	C.col(0) = F.col(1).cross(F.col(2));
	C.col(1) = F.col(2).cross(F.col(0));
	C.col(2) = F.col(0).cross(F.col(1));
	return C;
}

#endif

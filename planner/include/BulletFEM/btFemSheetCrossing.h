#ifndef BT_FEM_SHEET_CROSSING_H
#define BT_FEM_SHEET_CROSSING_H

#include <Eigen/Core>
#include <array>
#include <vector>

/// A piece of one of an obstacle's tets: a sub-tet given by its corners' barycentric coordinates
/// in that tet, so that it follows the tet however the obstacle deforms.
struct btFemTetPiece
{
	int m_tet = 0;                            ///< the obstacle's tet it lies in
	std::array<Eigen::Vector4d, 4> m_corners; ///< barycentric coordinates of its four corners in that tet
};

/// An obstacle's thin sheets, in pieces of its tets (btFemFindSheets).
struct btFemSheetPieces
{
	std::vector<btFemTetPiece> m_inside; ///< the uncrossable inside: farther than the radius from every edge of its sheet
	std::vector<btFemTetPiece> m_edges;  ///< the rest of the thin material: the strips along the sheets' edges
};

/// The thin sheets of an obstacle (issue 31, staggered plates), on its rest shape, for a robot of
/// contact radius `radius`. Material is thin where some line of length 2 `radius` through the
/// point has both ends outside it (a sheet or a rod thinner than the robot). A sheet's inside is
/// where its material reaches farther than `radius` in every direction along it (a circle of that
/// radius about the point, in the sheet's plane, lies in the material).
///
/// Why: a robot gets past a sheet only by pushing it aside until the sheet slips off it, round an
/// edge within its reach. Pushed by its inside, a sheet tents round the robot and, bent, wedges it
/// against whatever lies beyond; and a sheet's edge the robot pushed on its way comes back up
/// behind it and blocks a way that turns back over the sheet. The planner therefore keeps the
/// robot's body off sheet insides always, and off the edge strips too where a path allows it.
///
/// Tets with skip[t] (held material, solid anyway) are left out. Tets of mixed class are split
/// (1 into 8, at most twice) until each piece is of one class.
btFemSheetPieces btFemFindSheets(const std::vector<Eigen::Vector3d>& restNodes, const std::vector<std::array<int, 4>>& tets, const std::vector<bool>& skip,
								 double radius);

#endif

#ifndef BT_FEM_VTU_WRITER_H
#define BT_FEM_VTU_WRITER_H

#include "BulletFEM/btFemTetMesh.h"

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

/// A named per-point or per-cell array for a .vtu / .vtk file (components interleaved).
struct btFemVtuField
{
	std::string m_name;
	int m_components = 1;
	std::vector<double> m_values;  ///< size = components * (points or cells)
};

/// Everything a VTK unstructured-grid file holds: tets, then triangles (surfaces), then
/// polylines, in that cell order; cell fields have one value (tuple) per cell of all three.
struct btFemVtuData
{
	std::vector<Eigen::Vector3d> m_points;
	std::vector<btFemTetMesh::Tet> m_tets;
	std::vector<std::array<int, 3>> m_triangles;
	std::vector<std::vector<int>> m_polylines;
	/// Written as an XML comment at the top of a .vtu (e.g. which part id is which body).
	std::string m_comment;
	size_t numCells() const { return m_tets.size() + m_triangles.size() + m_polylines.size(); }
	std::vector<btFemVtuField> m_pointFields;
	std::vector<btFemVtuField> m_cellFields;
};

/// VTK XML UnstructuredGrid, ASCII (ParaView, VisIt, meshio read it).
void btFemWriteVtu(const btFemVtuData& data, const std::string& path);
/// VTK legacy ASCII 2.0 with POINT_DATA / CELL_DATA sections.
void btFemWriteVtkLegacyData(const btFemVtuData& data, const std::string& path);

#endif

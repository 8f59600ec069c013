#ifndef BT_FEM_TET_MESH_H
#define BT_FEM_TET_MESH_H

#include <LinearMath/btVector3.h>
#include <array>
#include <string>
#include <vector>

struct btFemMeshLoadReport;

/// Rest geometry of a tetrahedral body: node positions and tets of four node indices.
///
/// Every mesh that exists has passed validation: indices in range, no repeated node in a tet,
/// no zero-volume and no duplicate tets. Tets given with negative orientation are reoriented
/// (two nodes swapped) and counted in getNumReorientedTets(); that is the documented
/// behaviour, not an error, because many exporters write clockwise tets.
class btFemTetMesh
{
public:
	using Tet = std::array<int, 4>;
	using Triangle = std::array<int, 3>;

	btFemTetMesh() = default;

	/// Validates and builds a mesh. `source` names the input in error messages
	/// ("bunny.ele", "generator box", ...). Throws btFemError naming the offending tet.
	static btFemTetMesh fromArrays(const std::vector<btVector3>& nodes, const std::vector<Tet>& tets,
								   const std::string& source = "fromArrays");

	/// Axis-aligned box centred at the origin, cells[0] x cells[1] x cells[2] hexahedra, each split
	/// into six tets around its main diagonal (a conforming Kuhn subdivision).
	static btFemTetMesh box(const btVector3& halfExtents, const std::array<int, 3>& cells);
	static btFemTetMesh box(const btVector3& halfExtents, int cellsX, int cellsY, int cellsZ);
	static btFemTetMesh box(const btVector3& halfExtents, int cellsPerAxis);

	/// A conforming ball centred at the origin: a `resolution`^3 Kuhn-split cube whose nodes are
	/// mapped radially onto concentric spheres. Boundary nodes lie exactly on the sphere.
	static btFemTetMesh sphere(btScalar radius, int resolution);

	/// A thick ring (annulus) about the z axis: inner radius < outer radius, z in [-halfThickness,
	/// halfThickness]; cellsAround x cellsRadial x cellsAxial hexahedra of a polar grid that closes on
	/// itself (the seam's nodes are shared), each Kuhn-split into six tets.
	static btFemTetMesh ring(btScalar innerRadius, btScalar outerRadius, btScalar halfThickness, int cellsAround, int cellsRadial, int cellsAxial);

	/// Reads a tet mesh, the format chosen by the extension: .node/.ele (TetGen; either name),
	/// .msh (Gmsh 2.x / 4.1 ASCII), .vtk (VTK legacy ASCII unstructured grid), .mesh (MEDIT).
	/// Non-tet elements are skipped, inverted tets reoriented, unreferenced nodes dropped; all
	/// of it is counted in `report`. Malformed files throw btFemError naming file, line and what
	/// was expected. (Mesh I/O, issue 5; see docs/mesh-io.md.)
	static btFemTetMesh load(const std::string& path);
	static btFemTetMesh load(const std::string& path, btFemMeshLoadReport& report);

	/// Loads a closed, manifold surface with assimp (OBJ, STL, PLY, glTF/GLB, OFF, ...) and fills
	/// it with tets by isosurface stuffing (btFemIsosurfaceStuffing) on a lattice of spacing
	/// `targetEdgeLength`. Throws btFemError for open or non-manifold surfaces.
	static btFemTetMesh fromSurfaceFile(const std::string& path, btScalar targetEdgeLength);

	/// Writes the mesh, the format chosen by the extension: .node or .ele (TetGen, both files),
	/// .msh (Gmsh 4.1 ASCII), .vtk (VTK legacy ASCII), .vtu (VTK XML), .mesh (MEDIT).
	void save(const std::string& path) const;

	int getNumNodes() const { return int(m_nodes.size()); }
	int getNumTets() const { return int(m_tets.size()); }
	const btVector3& getNode(int i) const { return m_nodes[size_t(i)]; }
	const Tet& getTet(int i) const { return m_tets[size_t(i)]; }
	const std::vector<btVector3>& getNodes() const { return m_nodes; }
	const std::vector<Tet>& getTets() const { return m_tets; }
	const std::string& getSource() const { return m_source; }

	/// Signed volume of tet i (positive after validation).
	double getTetVolume(int i) const;
	/// Sum of tet volumes.
	btScalar computeVolume() const;
	/// Number of tets whose node order was flipped during validation.
	int getNumReorientedTets() const { return m_numReorientedTets; }

	/// Faces used by exactly one tet, wound counter-clockwise seen from outside (normal outward).
	const std::vector<Triangle>& getBoundaryTriangles() const { return m_boundary; }

	/// Translates / scales every node (rest shape). Useful before building bodies.
	void translate(const btVector3& offset);
	void scale(const btVector3& factors);

private:
	void validateAndOrient();
	void extractBoundary();

	std::vector<btVector3> m_nodes;      ///< rest positions
	std::vector<Tet> m_tets;             ///< node indices, positive orientation
	std::vector<Triangle> m_boundary;    ///< outward boundary triangles
	std::string m_source;                ///< where the mesh came from, for messages
	int m_numReorientedTets = 0;         ///< tets flipped to positive orientation
};

#endif

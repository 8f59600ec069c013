#ifndef BT_FEM_SURFACE_H
#define BT_FEM_SURFACE_H

// Boundary of one FEM body for contact: surface nodes, outward triangles, unique edges, and a
// bounding-volume hierarchy over each, refit to the swept bounds of every motion searched.

#include "BulletFEM/btFemTetMesh.h"
#include "btFemBvh.h"

#include <Eigen/Core>
#include <array>
#include <vector>

class btFemSurface
{
public:
	explicit btFemSurface(const btFemTetMesh& mesh);
	~btFemSurface();
	btFemSurface(const btFemSurface&) = delete;
	btFemSurface& operator=(const btFemSurface&) = delete;

	const std::vector<int>& getNodes() const { return m_nodes; }
	const std::vector<btFemTetMesh::Triangle>& getTriangles() const { return m_triangles; }
	const std::vector<std::array<int, 2>>& getEdges() const { return m_edges; }
	/// Mean boundary edge length at rest (the body's contact length scale).
	double getMeanEdgeLength() const { return m_meanEdge; }
	/// Nodes of the mesh the surface was built from: refit() takes positions of exactly this many.
	int getNumMeshNodes() const { return m_numMeshNodes; }

	/// Swept leaf bounds: each leaf covers its primitive at x0 and at x, grown by `reach`.
	/// Throws btFemError when x0 or x is not of getNumMeshNodes() nodes (a surface of another mesh).
	void refit(const Eigen::VectorXd& x0, const Eigen::VectorXd& x, double reach);

	/// Leaves index getNodes(), getTriangles() and getEdges().
	const btFemBvh& getNodeTree() const { return m_nodeTree; }
	const btFemBvh& getTriangleTree() const { return m_triangleTree; }
	const btFemBvh& getEdgeTree() const { return m_edgeTree; }

private:
	std::vector<int> m_nodes;                      ///< mesh indices of boundary nodes
	std::vector<std::array<int, 1>> m_nodePrims;   ///< the same, as one-node primitives for refit
	std::vector<btFemTetMesh::Triangle> m_triangles; ///< outward CCW
	std::vector<std::array<int, 2>> m_edges;       ///< unique boundary edges
	double m_meanEdge = 0;
	int m_numMeshNodes = 0;
	btFemBvh m_nodeTree, m_triangleTree, m_edgeTree;
	std::vector<btFemBvh::Box> m_boxes;            ///< refit scratch: primitive boxes
	std::vector<btFemBvh::Box> m_nodeBoxes;        ///< refit scratch: swept box per mesh node (surface nodes only)
};

#endif

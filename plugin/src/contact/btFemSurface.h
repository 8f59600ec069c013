#ifndef BT_FEM_SURFACE_H
#define BT_FEM_SURFACE_H

// Boundary of one FEM body for contact: surface nodes, outward triangles, unique edges, and a
// btDbvt over each, refit every substep to the swept bounds (start -> end of the substep).

#include "BulletFEM/btFemTetMesh.h"

#include <BulletCollision/BroadphaseCollision/btDbvt.h>
#include <Eigen/Core>
#include <array>
#include <memory>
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

	/// Swept leaf bounds: each leaf covers its primitive at x0 and at x, grown by `reach`. Leaves
	/// are stored fat (grown by a further `fatMargin`) so most substeps update few of them.
	/// Throws btFemError when x0 or x is not of getNumMeshNodes() nodes (a surface of another mesh).
	void refit(const Eigen::VectorXd& x0, const Eigen::VectorXd& x, double reach, double fatMargin);

	// Non-const: btDbvt's traversals use the tree's own stack.
	btDbvt& getNodeTree() { return *m_nodeTree; }
	btDbvt& getTriangleTree() { return *m_triangleTree; }
	btDbvt& getEdgeTree() { return *m_edgeTree; }

	/// The primitive index stored in a leaf.
	static int leafIndex(const btDbvtNode* leaf) { return int(reinterpret_cast<intptr_t>(leaf->data)); }

private:
	std::vector<int> m_nodes;                      ///< mesh indices of boundary nodes
	std::vector<std::array<int, 1>> m_nodePrims;   ///< the same, as one-node primitives for refit
	std::vector<btFemTetMesh::Triangle> m_triangles; ///< outward CCW
	std::vector<std::array<int, 2>> m_edges;       ///< unique boundary edges
	double m_meanEdge = 0;
	int m_numMeshNodes = 0;
	std::unique_ptr<btDbvt> m_nodeTree, m_triangleTree, m_edgeTree;
	std::vector<btDbvtNode*> m_nodeLeaves, m_triangleLeaves, m_edgeLeaves;
};

#endif

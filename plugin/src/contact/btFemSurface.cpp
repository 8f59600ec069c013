#include "btFemSurface.h"
#include "BulletFEM/btFemError.h"

#include <algorithm>
#include <string>

namespace
{
/// Bounds of one node at both ends of the motion, grown by `reach` (and by a hair more, so a
/// primitive exactly `reach` away still overlaps after rounding).
btFemBvh::Box sweptNodeBox(int node, const Eigen::VectorXd& x0, const Eigen::VectorXd& x, double reach)
{
	const Eigen::Vector3d a = x0.segment<3>(3 * node), b = x.segment<3>(3 * node);
	const Eigen::Vector3d lo = a.cwiseMin(b), hi = a.cwiseMax(b);
	const Eigen::Vector3d grow = Eigen::Vector3d::Constant(reach) + 1e-9 * (hi - lo) + 1e-12 * hi.cwiseAbs().cwiseMax(lo.cwiseAbs());
	return btFemBvh::Box(lo - grow, hi + grow);
}

/// A primitive's box: the union of its nodes' boxes.
template <class Primitive>
void refitTree(btFemBvh& tree, std::vector<btFemBvh::Box>& boxes, const std::vector<Primitive>& prims, const std::vector<btFemBvh::Box>& nodeBoxes)
{
	boxes.resize(prims.size());
	for (size_t i = 0; i < prims.size(); ++i)
	{
		btFemBvh::Box box = nodeBoxes[size_t(prims[i][0])];
		for (size_t k = 1; k < prims[i].size(); ++k) box.extend(nodeBoxes[size_t(prims[i][k])]);
		boxes[i] = box;
	}
	// Built once, from the first motion: the primitives never change, only where they are.
	if (tree.getNumLeaves() != int(prims.size()) || (tree.empty() && !prims.empty()))
		tree.build(boxes);
	else
		tree.refit(boxes);
}
}  // namespace

btFemSurface::btFemSurface(const btFemTetMesh& mesh)
	: m_triangles(mesh.getBoundaryTriangles()), m_numMeshNodes(mesh.getNumNodes())
{
	for (const btFemTetMesh::Triangle& t : m_triangles)
		for (int k = 0; k < 3; ++k)
		{
			m_nodes.push_back(t[size_t(k)]);
			const int a = t[size_t(k)], b = t[size_t((k + 1) % 3)];
			m_edges.push_back({{std::min(a, b), std::max(a, b)}});
		}
	std::sort(m_nodes.begin(), m_nodes.end());
	m_nodes.erase(std::unique(m_nodes.begin(), m_nodes.end()), m_nodes.end());
	for (int n : m_nodes) m_nodePrims.push_back({{n}});
	std::sort(m_edges.begin(), m_edges.end());
	m_edges.erase(std::unique(m_edges.begin(), m_edges.end()), m_edges.end());
	double sum = 0;
	for (const auto& e : m_edges) sum += double((mesh.getNode(e[0]) - mesh.getNode(e[1])).length());
	m_meanEdge = m_edges.empty() ? 0 : sum / double(m_edges.size());
}

btFemSurface::~btFemSurface() = default;

void btFemSurface::refit(const Eigen::VectorXd& x0, const Eigen::VectorXd& x, double reach)
{
	// The leaves index nodes of the mesh this surface was built from; positions of any other node
	// count would be read out of range (see the note in btFemDeformableNarrowPhase.cpp).
	const Eigen::Index n = 3 * Eigen::Index(m_numMeshNodes);
	if (x0.size() != n || x.size() != n)
		throw btFemError("btFemSurface::refit: positions of " + std::to_string(x.size() / 3) + " and " + std::to_string(x0.size() / 3) +
						 " nodes for a contact surface built for a mesh of " + std::to_string(m_numMeshNodes) + " nodes");
	m_nodeBoxes.resize(size_t(m_numMeshNodes));
	for (int node : m_nodes) m_nodeBoxes[size_t(node)] = sweptNodeBox(node, x0, x, reach);
	refitTree(m_nodeTree, m_boxes, m_nodePrims, m_nodeBoxes);
	refitTree(m_triangleTree, m_boxes, m_triangles, m_nodeBoxes);
	refitTree(m_edgeTree, m_boxes, m_edges, m_nodeBoxes);
}

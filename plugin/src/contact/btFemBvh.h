#ifndef BT_FEM_BVH_H
#define BT_FEM_BVH_H

// A bounding-volume hierarchy over a fixed set of primitives whose boxes change every query
// (the nodes, faces or edges of one FEM surface). The primitives never change, only their
// positions, so the tree is built once and then refit bottom-up in O(n) over flat arrays: no
// re-insertion, and the tree keeps the shape it was built with. (btDbvt::update re-inserts each
// leaf that left its box; for contact that is every leaf of a moving body, every Newton
// iteration, and it was a quarter of the substep.)
//
// Nodes are stored depth first: a node's left child follows it, so walking the array backwards
// visits children before their parents. Boxes are double precision, like the positions.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <utility>
#include <vector>

class btFemBvh
{
public:
	using Box = Eigen::AlignedBox3d;

	/// Builds the tree over `leafBoxes` (primitive i has box i), splitting at the median of the
	/// box centres along the widest axis. Clears the tree when there are none.
	void build(const std::vector<Box>& leafBoxes);
	/// New boxes for the same primitives (same count and order as build): leaves and parents.
	void refit(const std::vector<Box>& leafBoxes);

	bool empty() const { return m_nodes.empty(); }
	int getNumLeaves() const { return m_numLeaves; }

	/// Appends to `out` every primitive whose box overlaps `query`, in ascending index order.
	void query(const Box& query, std::vector<int>& out) const;
	/// Appends to `out` every (primitive of this, primitive of other) with overlapping boxes.
	void query(const btFemBvh& other, std::vector<std::pair<int, int>>& out) const;

private:
	struct Node
	{
		Box m_box;        ///< covers the node's primitives
		int m_right = -1; ///< index of the right child; -1 for a leaf (the left child is the next node)
		int m_leaf = -1;  ///< primitive index of a leaf; -1 for an inner node
	};
	int buildRange(std::vector<int>& order, int begin, int end, const std::vector<Eigen::Vector3d>& centres);

	std::vector<Node> m_nodes;    ///< depth-first, root first
	std::vector<int> m_leafNode;  ///< primitive -> its leaf node
	int m_numLeaves = 0;
};

#endif

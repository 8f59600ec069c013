#include "btFemBvh.h"

#include <algorithm>
#include <numeric>

namespace
{
// A median split halves every range, so a tree of n leaves is at most log2(n) + 2 deep: these
// stacks hold any tree that fits in memory.
constexpr int kMaxStack = 256;
}  // namespace

void btFemBvh::build(const std::vector<Box>& leafBoxes)
{
	m_nodes.clear();
	m_numLeaves = int(leafBoxes.size());
	m_leafNode.assign(leafBoxes.size(), -1);
	if (leafBoxes.empty()) return;
	std::vector<Eigen::Vector3d> centres(leafBoxes.size());
	for (size_t i = 0; i < leafBoxes.size(); ++i) centres[i] = leafBoxes[i].center();
	std::vector<int> order(leafBoxes.size());
	std::iota(order.begin(), order.end(), 0);
	m_nodes.reserve(2 * leafBoxes.size() - 1);
	buildRange(order, 0, int(order.size()), centres);
	refit(leafBoxes);
}

int btFemBvh::buildRange(std::vector<int>& order, int begin, int end, const std::vector<Eigen::Vector3d>& centres)
{
	const int index = int(m_nodes.size());
	m_nodes.emplace_back();
	if (end - begin == 1)
	{
		m_nodes[size_t(index)].m_leaf = order[size_t(begin)];
		m_leafNode[size_t(order[size_t(begin)])] = index;
		return index;
	}
	Box spread;
	for (int i = begin; i < end; ++i) spread.extend(centres[size_t(order[size_t(i)])]);
	int axis = 0;
	spread.sizes().maxCoeff(&axis);
	const int mid = begin + (end - begin) / 2;
	// Ties broken by primitive index: the same input always gives the same tree.
	std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end, [&](int a, int b) {
		const double ca = centres[size_t(a)][axis], cb = centres[size_t(b)][axis];
		return ca < cb || (ca == cb && a < b);
	});
	buildRange(order, begin, mid, centres);
	const int right = buildRange(order, mid, end, centres);
	m_nodes[size_t(index)].m_right = right;
	return index;
}

void btFemBvh::refit(const std::vector<Box>& leafBoxes)
{
	for (size_t i = 0; i < leafBoxes.size() && i < m_leafNode.size(); ++i) m_nodes[size_t(m_leafNode[i])].m_box = leafBoxes[i];
	for (size_t n = m_nodes.size(); n-- > 0;)
	{
		Node& node = m_nodes[n];
		if (node.m_leaf >= 0) continue;
		node.m_box = m_nodes[n + 1].m_box.merged(m_nodes[size_t(node.m_right)].m_box);
	}
}

void btFemBvh::query(const Box& box, std::vector<int>& out) const
{
	if (m_nodes.empty()) return;
	const size_t first = out.size();
	int stack[kMaxStack];
	int top = 0;
	stack[top++] = 0;
	while (top > 0)
	{
		const Node& node = m_nodes[size_t(stack[--top])];
		if (!node.m_box.intersects(box)) continue;
		if (node.m_leaf >= 0)
		{
			out.push_back(node.m_leaf);
			continue;
		}
		stack[top++] = node.m_right;
		stack[top++] = int(&node - m_nodes.data()) + 1;
	}
	std::sort(out.begin() + long(first), out.end());
}

void btFemBvh::query(const btFemBvh& other, std::vector<std::pair<int, int>>& out) const
{
	if (m_nodes.empty() || other.m_nodes.empty()) return;
	std::pair<int, int> stack[kMaxStack];
	int top = 0;
	stack[top++] = {0, 0};
	while (top > 0)
	{
		const auto [a, b] = stack[--top];
		const Node& na = m_nodes[size_t(a)];
		const Node& nb = other.m_nodes[size_t(b)];
		if (!na.m_box.intersects(nb.m_box)) continue;
		const bool leafA = na.m_leaf >= 0, leafB = nb.m_leaf >= 0;
		if (leafA && leafB)
		{
			out.emplace_back(na.m_leaf, nb.m_leaf);
			continue;
		}
		// Descend the larger box (or the only inner one): the pairs stay balanced.
		const bool descendA = !leafA && (leafB || na.m_box.volume() >= nb.m_box.volume());
		if (descendA)
		{
			stack[top++] = {na.m_right, b};
			stack[top++] = {a + 1, b};
		}
		else
		{
			stack[top++] = {a, nb.m_right};
			stack[top++] = {a, b + 1};
		}
	}
}

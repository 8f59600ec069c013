#include "btFemCrack.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>

namespace
{
using Tet = btFemTetMesh::Tet;

/// Local nodes of face f of a tet: the three other than f.
std::array<int, 3> faceNodes(const Tet& t, int f)
{
	std::array<int, 3> out{};
	int k = 0;
	for (int a = 0; a < 4; ++a)
		if (a != f) out[size_t(k++)] = t[size_t(a)];
	return out;
}

int sharedNodes(const Tet& a, const Tet& b)
{
	int n = 0;
	for (int i : a)
		for (int j : b) n += i == j;
	return n;
}

bool contains(const Tet& t, int node) { return std::find(t.begin(), t.end(), node) != t.end(); }

Eigen::Vector3d nodeAt(const Eigen::VectorXd& x, int i) { return x.segment<3>(3 * i); }

Eigen::Vector3d centroid(const btFemCrackState& s, int tet)
{
	Eigen::Vector3d c = Eigen::Vector3d::Zero();
	for (int n : s.m_tets[size_t(tet)]) c += nodeAt(s.m_positions, n);
	return c / 4;
}

int findRoot(std::vector<int>& parent, int i)
{
	while (parent[size_t(i)] != i) i = parent[size_t(i)] = parent[size_t(parent[size_t(i)])];
	return i;
}

void unite(std::vector<int>& parent, int a, int b)
{
	a = findRoot(parent, a);
	b = findRoot(parent, b);
	if (a != b) parent[size_t(std::max(a, b))] = std::min(a, b);
}

std::pair<int, int> tetPair(int a, int b) { return {std::min(a, b), std::max(a, b)}; }

/// Splits `node` among the face-connected groups of its tets (cut faces do not connect): the
/// group holding the lowest tet index keeps the node, every other group gets a copy. Returns the
/// copies made.
int splitNode(btFemCrackState& s, const std::vector<int>& star, int node, const btFemCutFaces& cuts)
{
	const int m = int(star.size());
	std::vector<int> parent(static_cast<size_t>(m));
	std::iota(parent.begin(), parent.end(), 0);
	for (int i = 0; i < m; ++i)
		for (int j = i + 1; j < m; ++j)
		{
			const Tet& a = s.m_tets[size_t(star[size_t(i)])];
			const Tet& b = s.m_tets[size_t(star[size_t(j)])];
			if (contains(a, node) && contains(b, node) && sharedNodes(a, b) == 3 && !cuts.count(tetPair(star[size_t(i)], star[size_t(j)])))
				unite(parent, i, j);
		}
	// star is sorted by tet index, so root 0's group holds the lowest tet: it keeps the node.
	std::vector<int> copyOfRoot(size_t(m), -1);
	int copies = 0;
	for (int i = 0; i < m; ++i)
	{
		const int root = findRoot(parent, i);
		if (root == findRoot(parent, 0)) continue;
		if (copyOfRoot[size_t(root)] < 0)
		{
			copyOfRoot[size_t(root)] = s.totalNodes();
			s.m_copiedFrom.push_back(node);
			const Eigen::Vector3d p = nodeAt(s.m_positions, node);
			s.m_positions.conservativeResize(s.m_positions.size() + 3);
			s.m_positions.tail<3>() = p;
			++copies;
		}
		Tet& t = s.m_tets[size_t(star[size_t(i)])];
		std::replace(t.begin(), t.end(), node, copyOfRoot[size_t(root)]);
	}
	return copies;
}

double restArea(const btFemCrackState& s, const std::array<int, 3>& f, const std::vector<btVector3>& rest)
{
	Eigen::Vector3d p[3];
	for (int k = 0; k < 3; ++k)
	{
		const btVector3& r = rest[size_t(s.originOf(f[size_t(k)]))];
		p[k] = Eigen::Vector3d(r.x(), r.y(), r.z());
	}
	return 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
}
}  // namespace

int btFemCrackState::originOf(int node) const
{
	while (node >= m_numNodes) node = m_copiedFrom[size_t(node - m_numNodes)];
	return node;
}

std::vector<std::vector<int>> btFemNodeStars(const std::vector<Tet>& tets, int numNodes)
{
	std::vector<std::vector<int>> stars(static_cast<size_t>(numNodes));
	for (size_t e = 0; e < tets.size(); ++e)
		for (int n : tets[e]) stars[size_t(n)].push_back(int(e));
	return stars;
}

int btFemTetAcross(const std::vector<Tet>& tets, const std::vector<std::vector<int>>& stars, int tet, int face)
{
	const std::array<int, 3> f = faceNodes(tets[size_t(tet)], face);
	for (int other : stars[size_t(f[0])])
		if (other != tet && contains(tets[size_t(other)], f[1]) && contains(tets[size_t(other)], f[2])) return other;
	return -1;
}

btFemCrackResult btFemCutAlongFace(btFemCrackState& s, btFemCutFaces& cuts, int tet, int face, const std::vector<btVector3>& restNodes)
{
	btFemCrackResult result;
	const std::vector<std::vector<int>> stars = btFemNodeStars(s.m_tets, s.totalNodes());
	const std::array<int, 3> f = faceNodes(s.m_tets[size_t(tet)], face);
	const Eigen::Vector3d a = nodeAt(s.m_positions, f[0]), b = nodeAt(s.m_positions, f[1]), c = nodeAt(s.m_positions, f[2]);
	const Eigen::Vector3d normal = (b - a).cross(c - a).normalized();

	// The faces shared around the three nodes before the cut, to count those it separates.
	std::vector<std::pair<int, int>> sharedBefore;
	for (int n : f)
	{
		const std::vector<int>& star = stars[size_t(n)];
		for (size_t i = 0; i < star.size(); ++i)
			for (size_t j = i + 1; j < star.size(); ++j)
				if (sharedNodes(s.m_tets[size_t(star[i])], s.m_tets[size_t(star[j])]) == 3) sharedBefore.push_back(tetPair(star[i], star[j]));
	}
	std::sort(sharedBefore.begin(), sharedBefore.end());
	sharedBefore.erase(std::unique(sharedBefore.begin(), sharedBefore.end()), sharedBefore.end());

	for (int n : f)
	{
		const std::vector<int>& star = stars[size_t(n)];
		const Eigen::Vector3d origin = nodeAt(s.m_positions, n);
		std::vector<bool> above(star.size());
		for (size_t i = 0; i < star.size(); ++i) above[i] = (centroid(s, star[i]) - origin).dot(normal) > 0;
		for (size_t i = 0; i < star.size(); ++i)
			for (size_t j = i + 1; j < star.size(); ++j)
				if (above[i] != above[j] && sharedNodes(s.m_tets[size_t(star[i])], s.m_tets[size_t(star[j])]) == 3)
					cuts.insert(tetPair(star[i], star[j]));
		result.m_newNodes += splitNode(s, star, n, cuts);
	}

	for (const std::pair<int, int>& p : sharedBefore)
	{
		const Tet& ta = s.m_tets[size_t(p.first)];
		if (sharedNodes(ta, s.m_tets[size_t(p.second)]) == 3) continue;
		++result.m_separatedFaces;
		// The face of the first tet that faced the second: its local node not in the second's origins.
		std::array<int, 4> originA{}, originB{};
		for (int k = 0; k < 4; ++k)
		{
			originA[size_t(k)] = s.originOf(ta[size_t(k)]);
			originB[size_t(k)] = s.originOf(s.m_tets[size_t(p.second)][size_t(k)]);
		}
		for (int k = 0; k < 4; ++k)
			if (!contains(originB, originA[size_t(k)]))
			{
				result.m_separatedRestArea += restArea(s, faceNodes(ta, k), restNodes);
				break;
			}
	}
	return result;
}

std::vector<int> btFemComponentTetCounts(const std::vector<Tet>& tets, int numNodes)
{
	std::vector<int> parent(static_cast<size_t>(numNodes));
	std::iota(parent.begin(), parent.end(), 0);
	for (const Tet& t : tets)
		for (int k = 1; k < 4; ++k) unite(parent, t[0], t[size_t(k)]);
	std::vector<int> size(static_cast<size_t>(numNodes), 0);
	for (const Tet& t : tets) ++size[size_t(findRoot(parent, t[0]))];
	std::vector<int> out;
	for (int s : size)
		if (s > 0) out.push_back(s);
	std::sort(out.rbegin(), out.rend());
	return out;
}

int btFemSmallestComponentTets(const std::vector<Tet>& tets, int numNodes)
{
	const std::vector<int> sizes = btFemComponentTetCounts(tets, numNodes);
	return sizes.empty() ? 0 : sizes.back();
}

int btFemCountComponents(const std::vector<Tet>& tets, int numNodes) { return int(btFemComponentTetCounts(tets, numNodes).size()); }

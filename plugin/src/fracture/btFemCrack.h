#ifndef BT_FEM_CRACK_H
#define BT_FEM_CRACK_H

// The topology of a separation along tet faces: which nodes split, which tets take the copies.
// Geometry is never changed: a split node's copy starts where the node is, so no tet moves,
// shrinks or degenerates.

#include "BulletFEM/btFemTetMesh.h"

#include <Eigen/Core>
#include <set>
#include <utility>
#include <vector>

/// The faces a body has been cut along so far, as the pairs of tets (lower index first) on either
/// side. A cut face may still join its tets through its nodes (a crack's front, where the cut has
/// not yet gone all round a node); once every node of it is split it is boundary.
using btFemCutFaces = std::set<std::pair<int, int>>;

/// A body's connectivity being cut: tets over nodes 0 .. numNodes + copies - 1.
struct btFemCrackState
{
	std::vector<btFemTetMesh::Tet> m_tets;     ///< tets (indices never change; their nodes do)
	int m_numNodes = 0;                        ///< nodes before the cut
	std::vector<int> m_copiedFrom;             ///< node numNodes + k copies node m_copiedFrom[k]
	Eigen::VectorXd m_positions;               ///< current positions of every node, copies included (3 a node)

	int totalNodes() const { return m_numNodes + int(m_copiedFrom.size()); }
	/// The original node a node stands for (itself, or what its copy came from, followed back).
	int originOf(int node) const;
};

/// What one cut did.
struct btFemCrackResult
{
	int m_newNodes = 0;        ///< copies made
	int m_separatedFaces = 0;  ///< faces shared before and boundary after
	double m_separatedRestArea = 0; ///< their rest area (one side each, m^2)
};

/// Tets around each node, by node (built once per cut: nodes change as the cut proceeds).
std::vector<std::vector<int>> btFemNodeStars(const std::vector<btFemTetMesh::Tet>& tets, int numNodes);

/// The tet across face `face` (the one opposite local node `face`) of tet `tet`, or -1 (boundary).
int btFemTetAcross(const std::vector<btFemTetMesh::Tet>& tets, const std::vector<std::vector<int>>& stars, int tet, int face);

/// Cuts along face `face` of tet `tet` (an interior face): every node of it is split by the face's
/// plane at the current positions, the tets about it whose centroids lie on either side getting
/// their own copy, and every face that plane crosses around those nodes is marked cut. A node's
/// tets stay together wherever an uncut face joins them, so a node at a crack's front is not
/// split until the cut goes all round it. `restNodes` gives rest positions (areas).
btFemCrackResult btFemCutAlongFace(btFemCrackState& state, btFemCutFaces& cuts, int tet, int face, const std::vector<btVector3>& restNodes);

/// Connected pieces of a tet mesh (tets joined through a shared node).
int btFemCountComponents(const std::vector<btFemTetMesh::Tet>& tets, int numNodes);
/// The number of tets of each piece, largest first.
std::vector<int> btFemComponentTetCounts(const std::vector<btFemTetMesh::Tet>& tets, int numNodes);
/// The number of tets of the smallest piece (as btFemCountComponents counts them).
int btFemSmallestComponentTets(const std::vector<btFemTetMesh::Tet>& tets, int numNodes);

#endif

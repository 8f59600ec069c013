#ifndef BT_FEM_SHRUNK_OBSTACLE_H
#define BT_FEM_SHRUNK_OBSTACLE_H

#include "btFemObstacleShrinker.h"

#include <BulletCollision/BroadphaseCollision/btDbvt.h>
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

class btFemBody;

/// The solid region a guide path must avoid for one obstacle: the obstacle's tets, each node moved by
/// its btFemObstacleShrink. The shrink is affine with positive factors, so every shrunk tet is a
/// proper (positive-volume) tet and the region is exactly the union of these tets.
///
/// Queries are exact (double precision, each tet as the intersection of its four face half-spaces),
/// with a btDbvt over the tet bounds to visit only the tets near the query. Points on a tet's
/// boundary count as inside, so a path that merely touches the solid is rejected.
class btFemShrunkObstacle
{
public:
	btFemShrunkObstacle(const btFemBody& obstacle, const btFemObstacleShrink& shrink);
	/// A solid given as node positions and tets indexing them (the physical shrink's core cells,
	/// issue 14). The tets may have either orientation; degenerate ones (no volume) are skipped.
	/// getShrink() is the identity shrink.
	btFemShrunkObstacle(const std::string& name, const std::vector<Eigen::Vector3d>& nodes, const std::vector<std::array<int, 4>>& tets);
	/// The same with solid points besides the tets (issue 31: the held nodes of an obstacle's yielding
	/// tets, which the robot cannot push away however the tets around them deform): `points` index
	/// `nodes`. A point has no volume; it blocks what comes within the inflation of it.
	btFemShrunkObstacle(const std::string& name, const std::vector<Eigen::Vector3d>& nodes, const std::vector<std::array<int, 4>>& tets,
						const std::vector<int>& points);
	~btFemShrunkObstacle();
	btFemShrunkObstacle(const btFemShrunkObstacle&) = delete;
	btFemShrunkObstacle& operator=(const btFemShrunkObstacle&) = delete;

	const std::string& getName() const { return m_name; }
	const btFemObstacleShrink& getShrink() const { return m_shrink; }
	int getNumTets() const { return int(m_tets.size()); }
	/// The first `count` tets are already regions of the robot's centre (the physical shrink's probe
	/// cells): no inflation ever applies to them, only to the other tets and the points.
	void setCentreSpaceTets(int count) { m_numCentreSpaceTets = count; }
	int getNumCentreSpaceTets() const { return m_numCentreSpaceTets; }
	/// Solid points (node indices into getNodes()).
	const std::vector<int>& getPoints() const { return m_points; }
	/// Corner node indices of tet t (into getNodes()).
	const std::array<int, 4>& getTet(int t) const { return m_tetNodes[size_t(t)]; }
	/// Shrunk node positions (same indexing as the body's nodes).
	const std::vector<Eigen::Vector3d>& getNodes() const { return m_nodes; }
	void getAabb(btVector3& aabbMin, btVector3& aabbMax) const;
	/// Volume of the shrunk region (m^3).
	double getVolume() const;

	/// True if p is inside (or on the boundary of) a shrunk tet. With `inflation` > 0: within that
	/// Euclidean distance (m) of a tet or of a solid point, exactly (point-triangle distances; issue
	/// 31: moving the face planes out instead reached far past a thin tet's sharp corners).
	bool contains(const Eigen::Vector3d& p, double inflation = 0) const;
	/// True if the segment a-b meets a shrunk tet (inflated as in contains: the exact segment-tet and
	/// segment-point distance); `entry`, if given, receives the smallest segment parameter t in
	/// [0, 1] at which it does.
	bool intersectsSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* entry = nullptr, double inflation = 0) const;

private:
	/// A tet as four outward face planes n . x <= d (inside when every one holds).
	struct TetPlanes
	{
		std::array<Eigen::Vector3d, 4> m_normal;
		std::array<double, 4> m_offset;
	};

	/// Bounds, tolerances, face planes and the tree of m_nodes and `tets`.
	void build(const std::vector<std::array<int, 4>>& tets);
	bool tetContains(int tet, const Eigen::Vector3d& p, double slack) const;
	bool tetClipSegment(int tet, const Eigen::Vector3d& a, const Eigen::Vector3d& d, double slack, double& t0) const;
	/// intersectsSegment for inflation > 0 (exact capsule distances).
	bool intersectsInflated(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* entry, double inflation) const;
	/// Exact distance of p to tet (0 inside).
	double tetDistance(int tet, const Eigen::Vector3d& p) const;
	/// Exact distance of the segment a-b to tet (0 where it crosses it).
	double tetSegmentDistance(int tet, const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
	/// Distance of the segment a-b to leaf `leaf` (a tet, or a solid point past the tets).
	double leafSegmentDistance(int leaf, const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;

	std::string m_name;                 ///< the body's name, for messages
	btFemObstacleShrink m_shrink;       ///< the map that produced the nodes
	std::vector<Eigen::Vector3d> m_nodes; ///< shrunk node positions
	std::vector<TetPlanes> m_tets;      ///< face planes of each shrunk tet
	std::vector<std::array<int, 4>> m_tetNodes; ///< corner node indices of each tet
	std::vector<int> m_points;          ///< solid points (node indices); leaves m_tets.size() + i of the tree
	int m_numCentreSpaceTets = 0;       ///< leading tets never inflated (setCentreSpaceTets)
	std::vector<double> m_tetVolumes;   ///< shrunk tet volumes
	Eigen::Vector3d m_aabbMin, m_aabbMax; ///< bounds of the shrunk nodes
	double m_tolerance = 0;             ///< inside tolerance (m): scale * 1e-12
	double m_pad = 0;                   ///< how much the leaf boxes are enlarged (m)
	btDbvt m_tree;                      ///< tet bounds (enlarged by m_pad: float boxes over double geometry)
};

#endif

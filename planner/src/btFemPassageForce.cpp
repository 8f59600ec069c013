#include "BulletFEM/btFemPassageForce.h"

#include "btFemClosestPoint.h"
#include "btFemMaterialMean.h"

#include <BulletFEM/btFemBody.h>
#include <BulletFEM/btFemObstacleShrinker.h>
#include <BulletFEM/btFemShrunkObstacle.h>

#include <algorithm>
#include <cmath>

namespace
{
double meanMassDamping(const btFemBody& body)
{
	return btFemVolumeWeightedMean(body, [](const btFemMaterial& m) { return m.m_massDamping; });
}

/// Lateral stiffness of an obstacle held at its fixed nodes, as a clamped cantilever (N/m).
double cantileverStiffness(const btFemBody& obstacle, const btFemObstacleShrink& frame)
{
	if (obstacle.getNumFixedNodes() == 0) return 0;
	double e[3] = {frame.m_extents[0], frame.m_extents[1], frame.m_extents[2]};
	std::sort(e, e + 3);
	const double length = e[2], width = e[1], thickness = e[0];
	if (!(length > 0)) return 0;
	const double inertia = width * thickness * thickness * thickness / 12;
	return 3 * btFemObstacleShrinker::meanYoungsModulus(obstacle) * inertia / (length * length * length);
}

/// Overlap of a sphere of radius r about p with the obstacle: r minus the exact distance to its
/// boundary triangles (r when p is inside; 0 when the sphere does not reach it).
double overlap(const btFemBody& obstacle, const btFemShrunkObstacle& solid, const Eigen::Vector3d& p, double r)
{
	if (!solid.contains(p, r)) return 0;  // quick, conservative rejection
	if (solid.contains(p)) return r;
	const std::vector<Eigen::Vector3d>& x = solid.getNodes();
	double distance = HUGE_VAL;
	for (const btFemTetMesh::Triangle& t : obstacle.getMesh().getBoundaryTriangles())
		distance = std::min(distance, (p - btFemClosestOnTriangle(p, x[size_t(t[0])], x[size_t(t[1])], x[size_t(t[2])])).norm());
	return std::max(0.0, r - distance);
}
}  // namespace

std::vector<btFemPassageForce> btFemEstimatePassageForces(const btFemBody& robot, double radius, const std::vector<btVector3>& path, double speed,
														  const std::vector<btFemBody*>& obstacles, double step)
{
	std::vector<btFemPassageForce> out;
	const btFemObstacleShrinker shrinker;
	const double robotDamping = meanMassDamping(robot) * double(robot.getTotalMass()) * speed;
	for (size_t o = 0; o < obstacles.size(); ++o)
	{
		btFemObstacleShrink frame = shrinker.computeShrink(*obstacles[o], btFemObstacleShrinker::meanYoungsModulus(robot));
		for (double& s : frame.m_shrink) s = 0;  // the obstacle as it is
		const btFemShrunkObstacle solid(*obstacles[o], frame);
		btFemPassageForce f;
		f.m_obstacle = int(o);
		double s = 0;
		bool met = false;
		for (size_t i = 1; i < path.size(); ++i)
		{
			const Eigen::Vector3d a(path[i - 1].x(), path[i - 1].y(), path[i - 1].z()), b(path[i].x(), path[i].y(), path[i].z());
			const double piece = (b - a).norm();
			const int samples = std::max(1, int(std::ceil(piece / step)));
			for (int j = 0; j < samples; ++j, s += piece / samples)
			{
				const double d = overlap(*obstacles[o], solid, a + (double(j) / samples) * (b - a), radius);
				if (d <= 0) continue;
				if (!met) f.m_sEnter = s;
				met = true;
				f.m_sExit = s;
				if (d > f.m_depth) f.m_depth = d, f.m_sDeepest = s;
			}
		}
		if (!met) continue;
		const double obstacleDamping = meanMassDamping(*obstacles[o]) * double(obstacles[o]->getTotalMass()) / 3 * speed;
		f.m_force = cantileverStiffness(*obstacles[o], frame) * std::sqrt(2 * radius * f.m_depth) + obstacleDamping + robotDamping;
		out.push_back(f);
	}
	return out;
}

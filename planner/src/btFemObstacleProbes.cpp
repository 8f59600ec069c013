#include "BulletFEM/btFemObstacleProbes.h"

#include <BulletFEM/btFemBody.h>
#include <BulletFEM/btFemError.h>
#include "btFemTetKernels.h"


#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

namespace
{
void requireParameter(bool ok, const char* field, double value, const char* rule)
{
	if (!ok || !std::isfinite(value))
		throw btFemError(std::string("btFemPhysicalShrinkParameters: ") + field + " = " + std::to_string(value) + " must be " + rule);
}

/// One cached result and everything it was computed from.
struct CacheEntry
{
	std::shared_ptr<const btFemSharedSettings> m_rest; ///< the rest shape (held, so the pointer stays unique)
	std::vector<unsigned char> m_fixed;                ///< the fixed flags
	double m_key[7];                                   ///< parameters and robot
	std::shared_ptr<const btFemObstacleProbes> m_probes;
};

std::mutex g_cacheMutex;
std::vector<CacheEntry> g_cache;
int g_hits = 0, g_misses = 0;

/// Linear rest stiffness of the free dofs, each tet's from its material kernel at rest
/// (btFemTetKernels::restStiffness: linear elasticity's for every model).
Eigen::SparseMatrix<double> restStiffness(const btFemSharedSettings& shared, const std::vector<int>& dof, int numDofs)
{
	std::vector<Eigen::Triplet<double>> entries;
	entries.reserve(shared.m_tets.size() * 144);
	double diagonal = 0;
	Eigen::Matrix3d blocks[16];
	for (const btFemTetRestData& tet : shared.m_tets)
	{
		btFemTetKernels::restStiffness(tet, blocks);
		for (int a = 0; a < 4; ++a)
		{
			const int da = dof[size_t(tet.m_nodes[size_t(a)])];
			diagonal += tet.m_volume * (2 * tet.m_mu + tet.m_lambda) * tet.m_gradients.col(a).squaredNorm();
			if (da < 0) continue;
			for (int b = 0; b < 4; ++b)
			{
				const int db = dof[size_t(tet.m_nodes[size_t(b)])];
				if (db < 0) continue;
				for (int r = 0; r < 3; ++r)
					for (int c = 0; c < 3; ++c) entries.emplace_back(da + r, db + c, blocks[a * 4 + b](r, c));
			}
		}
	}
	// A body without fixed nodes is free to move as a whole: a tiny spring to the rest pose keeps
	// K invertible, and the prescribed nodes then carry it along at (almost) no energy.
	const double spring = 1e-6 * diagonal / std::max(1, numDofs);
	for (int i = 0; i < numDofs; ++i) entries.emplace_back(i, i, spring);
	Eigen::SparseMatrix<double> K(numDofs, numDofs);
	K.setFromTriplets(entries.begin(), entries.end());
	return K;
}

/// Whether one tet's linear strain under the displacement `u(node)` is within both limits.
template <class Displacement>
bool tetWithinLimits(const btFemTetRestData& tet, Displacement& u, double maxStrain, double maxVolume)
{
	Eigen::Matrix3d grad = Eigen::Matrix3d::Zero();
	for (int a = 0; a < 4; ++a) grad += u(tet.m_nodes[size_t(a)]) * tet.m_gradients.col(a).transpose();
	const Eigen::Matrix3d strain = 0.5 * (grad + grad.transpose());
	if (std::abs(strain.trace()) > maxVolume) return false;
	// max |eigenvalue| <= Frobenius norm: the eigen solve only where the cheap bound is not enough.
	if (strain.norm() <= maxStrain) return true;
	Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
	eig.computeDirect(strain, Eigen::EigenvaluesOnly);
	return eig.eigenvalues().cwiseAbs().maxCoeff() <= maxStrain;
}

/// Principal axes of the rest nodes (eigenvectors of their covariance): the translation pushes.
Eigen::Matrix3d principalAxes(const std::vector<Eigen::Vector3d>& nodes)
{
	Eigen::Vector3d mean = Eigen::Vector3d::Zero();
	for (const Eigen::Vector3d& x : nodes) mean += x;
	mean /= double(nodes.size());
	Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
	for (const Eigen::Vector3d& x : nodes) covariance += (x - mean) * (x - mean).transpose();
	return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance).eigenvectors();
}
}  // namespace

void btFemPhysicalShrinkParameters::validate() const
{
	requireParameter(m_maxStrain > 0, "m_maxStrain", m_maxStrain, "> 0");
	requireParameter(m_maxVolumeChange > 0, "m_maxVolumeChange", m_maxVolumeChange, "> 0");
	requireParameter(true, "m_probeRadius", m_probeRadius, "finite (<= 0: the robot's bounding radius)");
	requireParameter(true, "m_maxForce", m_maxForce, "finite (<= 0: pi r^2 E_robot m_maxStrain)");
	requireParameter(true, "m_probeSpacing", m_probeSpacing, "finite (<= 0: half the probe radius)");
	requireParameter(true, "m_supportDistance", m_supportDistance, "finite (0: 5 % of the probe radius, < 0: neighbours ignored)");
	requireParameter(m_robotMaxStrain > 0 && m_robotMaxStrain < 1, "m_robotMaxStrain", m_robotMaxStrain, "in (0, 1)");
	requireParameter(m_pushAcceleration > 0, "m_pushAcceleration", m_pushAcceleration, "> 0");
	if (!(m_pushForceLimit > 0))
		throw btFemError("btFemPhysicalShrinkParameters: m_pushForceLimit = " + std::to_string(m_pushForceLimit) + " must be > 0 (HUGE_VAL: none)");
	requireParameter(m_robotSqueeze >= 0, "m_robotSqueeze", m_robotSqueeze, ">= 0");
}

double btFemPhysicalShrinkParameters::pushForce(double mass) const
{
	if (m_maxForce > 0) return m_maxForce;
	return std::min(mass * m_pushAcceleration, m_pushForceLimit);
}

double btFemPhysicalShrinkParameters::robotSqueeze(double radius, double contactModulus, double force) const
{
	const double byStrain = m_robotMaxStrain * radius;
	if (!(contactModulus > 0)) return byStrain;
	const double byForce = std::sqrt(15 * std::sqrt(2.0) * force / (32 * contactModulus));
	return std::min(byStrain, byForce);
}

std::shared_ptr<const btFemObstacleProbes> btFemObstacleProbes::get(const btFemBody& obstacle, const btFemPhysicalShrinkParameters& parameters,
																	double robotRadius, double robotYoungsModulus)
{
	return get(obstacle, obstacle.getFixedFlags(), parameters, robotRadius, robotYoungsModulus);
}

std::shared_ptr<const btFemObstacleProbes> btFemObstacleProbes::get(const btFemBody& obstacle, const std::vector<unsigned char>& held,
																	const btFemPhysicalShrinkParameters& parameters, double robotRadius,
																	double robotYoungsModulus)
{
	const double key[7] = {parameters.m_maxStrain,	parameters.m_maxVolumeChange, parameters.m_probeRadius > 0 ? parameters.m_probeRadius : robotRadius,
						   parameters.m_maxForce,	parameters.m_probeSpacing,	  robotYoungsModulus,
						   parameters.m_robotSqueeze};
	{
		const std::lock_guard<std::mutex> lock(g_cacheMutex);
		for (const CacheEntry& e : g_cache)
			if (e.m_rest == obstacle.getSharedSettingsPtr() && e.m_fixed == held && std::equal(key, key + 7, e.m_key))
			{
				++g_hits;
				return e.m_probes;
			}
	}
	auto probes = std::make_shared<const btFemObstacleProbes>(obstacle, held, parameters, robotRadius, robotYoungsModulus);
	const std::lock_guard<std::mutex> lock(g_cacheMutex);
	++g_misses;
	CacheEntry entry{obstacle.getSharedSettingsPtr(), held, {}, probes};
	std::copy(key, key + 7, entry.m_key);
	g_cache.push_back(std::move(entry));
	return probes;
}

int btFemObstacleProbes::cacheHits()
{
	const std::lock_guard<std::mutex> lock(g_cacheMutex);
	return g_hits;
}

int btFemObstacleProbes::cacheMisses()
{
	const std::lock_guard<std::mutex> lock(g_cacheMutex);
	return g_misses;
}

void btFemObstacleProbes::clearCache()
{
	const std::lock_guard<std::mutex> lock(g_cacheMutex);
	g_cache.clear();
}

btFemObstacleProbes::btFemObstacleProbes(const btFemBody& obstacle, const btFemPhysicalShrinkParameters& parameters, double robotRadius,
										 double robotYoungsModulus)
	: btFemObstacleProbes(obstacle, obstacle.getFixedFlags(), parameters, robotRadius, robotYoungsModulus)
{
}

btFemObstacleProbes::btFemObstacleProbes(const btFemBody& obstacle, const std::vector<unsigned char>& held,
										 const btFemPhysicalShrinkParameters& parameters, double robotRadius, double robotYoungsModulus)
{
	if (held.size() != size_t(obstacle.getNumNodes()))
		throw btFemError("btFemObstacleProbes '" + obstacle.getName() + "': " + std::to_string(held.size()) + " held flags for " +
						 std::to_string(obstacle.getNumNodes()) + " nodes");
	const auto begin = std::chrono::steady_clock::now();
	parameters.validate();
	m_radius = parameters.m_probeRadius > 0 ? parameters.m_probeRadius : robotRadius;
	if (!(m_radius > 0) || !std::isfinite(m_radius))
		throw btFemError("btFemObstacleProbes '" + obstacle.getName() + "': probe radius " + std::to_string(m_radius) + " m must be > 0");
	// What the robot can push with: its own stress at the strain limit over its cross-section. A
	// stiffer obstacle than that deforms the robot instead (this is what makes the core depend on E).
	m_maxForce = parameters.m_maxForce > 0 ? parameters.m_maxForce : M_PI * m_radius * m_radius * robotYoungsModulus * parameters.m_maxStrain;
	m_spacing = parameters.m_probeSpacing > 0 ? parameters.m_probeSpacing : m_radius / 2;
	// Springs in series (issue 31): the robot may be squeezed up to its limit (m_robotSqueeze, from
	// its strain limit and its push force) and the obstacle within its own limits. The probe asks
	// whether both can hold at once, so the obstacle must clear the sphere the squeezed robot
	// occupies; immovable (held) material must keep out of it altogether.
	const double squeeze = std::min(parameters.m_robotSqueeze, 0.999 * m_radius);
	m_heldClearance = m_radius - squeeze;
	m_contactRadius = m_heldClearance;
	m_restNodes = obstacle.getSharedSettings().m_restPositions;
	computeProbes(obstacle, held, parameters);
	buildCore();
	embedCore(obstacle.getSharedSettings());
	collectHeldMaterial(obstacle, held);
	findSheet(obstacle);
	m_computeTime = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
}

void btFemObstacleProbes::computeProbes(const btFemBody& obstacle, const std::vector<unsigned char>& held, const btFemPhysicalShrinkParameters& parameters)
{
	const btFemSharedSettings& shared = obstacle.getSharedSettings();
	const int numNodes = int(m_restNodes.size());
	std::vector<int> dof(size_t(numNodes), -1);
	int numDofs = 0;
	for (int i = 0; i < numNodes; ++i)
		if (!held[size_t(i)])
		{
			dof[size_t(i)] = numDofs;
			numDofs += 3;
		}
	if (double(numDofs) * numDofs * 8 > 2e9)
		throw btFemError("btFemObstacleProbes '" + obstacle.getName() + "': " + std::to_string(numDofs / 3) +
						 " free nodes are too many for the probes' cached inverse; use a coarser mesh or the heuristic shrink");

	Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> factor;
	if (numDofs > 0)
	{
		factor.compute(restStiffness(shared, dof, numDofs));
		if (factor.info() != Eigen::Success) throw btFemError("btFemObstacleProbes '" + obstacle.getName() + "': the rest stiffness is singular");
	}
	std::vector<Eigen::VectorXd> inverseColumn(static_cast<size_t>(numDofs));  // columns of K^-1, computed when first needed
	auto column = [&](int d) -> const Eigen::VectorXd& {
		Eigen::VectorXd& c = inverseColumn[size_t(d)];
		if (c.size() == 0) c = factor.solve(Eigen::VectorXd::Unit(numDofs, d));
		return c;
	};

	// A push that breaks a strain limit does so next to the fixed nodes (the root of a bending
	// plate) or at the edge of the pushed patch: those tets are checked first, and the displacement
	// of a node is only computed when a checked tet needs it, so a failing push stops early.
	std::vector<int> fixedTets;
	std::vector<std::vector<int>> nodeTets(static_cast<size_t>(numNodes));
	for (size_t t = 0; t < shared.m_tets.size(); ++t)
	{
		bool touchesFixed = false;
		for (int n : shared.m_tets[t].m_nodes)
		{
			touchesFixed = touchesFixed || dof[size_t(n)] < 0;
			nodeTets[size_t(n)].push_back(int(t));
		}
		if (touchesFixed) fixedTets.push_back(int(t));
	}
	std::vector<int> tetStamp(shared.m_tets.size(), -1), nodeStamp(size_t(numNodes), -1);
	std::vector<Eigen::Vector3d> nodeU(static_cast<size_t>(numNodes));
	int stamp = 0;

	const Eigen::Matrix3d axes = principalAxes(m_restNodes);
	Eigen::Vector3d lo = m_restNodes[0], hi = m_restNodes[0];
	for (const Eigen::Vector3d& x : m_restNodes)
	{
		lo = lo.cwiseMin(x);
		hi = hi.cwiseMax(x);
	}
	// Symmetric about the centre of the rest bounds, so a symmetric obstacle gets symmetric probes
	// (a ring's axis is a grid line).
	const Eigen::Vector3d centre = 0.5 * (lo + hi);
	Eigen::Vector3i half;
	for (int k = 0; k < 3; ++k)
	{
		half[k] = int(std::ceil((0.5 * (hi[k] - lo[k]) + m_radius) / m_spacing));
		m_size[size_t(k)] = 2 * half[k] + 1;
	}
	m_origin = centre - m_spacing * half.cast<double>();
	const size_t numProbes = size_t(m_size[0]) * size_t(m_size[1]) * size_t(m_size[2]);
	m_status.assign(numProbes, btFemProbeStatus::NoContact);
	m_energy.assign(numProbes, 0);
	m_force.assign(numProbes, 0);

	const double r = m_contactRadius;
	std::vector<int> inside;
	double largestEnergy = 0;
	std::vector<size_t> fixedInside;
	for (int k = 0; k < m_size[2]; ++k)
		for (int j = 0; j < m_size[1]; ++j)
			for (int i = 0; i < m_size[0]; ++i)
			{
				const size_t probe = size_t(index(i, j, k));
				const Eigen::Vector3d p = probePoint(i, j, k);
				inside.clear();
				bool heldNode = false;
				// Held nodes are not pushed: they stay where they are, and the planner keeps the
				// robot's squeezed half-width from them exactly (getHeldTets, getHeldPoints). What the
				// probe judges is whether the free nodes in the sphere can be pushed out, against them.
				for (int n = 0; n < numNodes; ++n)
					if ((m_restNodes[size_t(n)] - p).squaredNorm() < r * r)
					{
						if (dof[size_t(n)] >= 0) inside.push_back(n);
						else heldNode = true;
					}
				if (inside.empty())
				{
					if (heldNode) fixedInside.push_back(probe);
					continue;
				}
				m_status[probe] = btFemProbeStatus::Blocked;
				++m_numSolved;
				const int m = 3 * int(inside.size());
				Eigen::MatrixXd S(m, m);
				for (int b = 0; b < m; ++b)
				{
					const Eigen::VectorXd& c = column(dof[size_t(inside[size_t(b / 3)])] + b % 3);
					for (int a = 0; a < m; ++a) S(a, b) = c[dof[size_t(inside[size_t(a / 3)])] + a % 3];
				}
				const Eigen::LDLT<Eigen::MatrixXd> schur(0.5 * (S + S.transpose()));

				// The pushes: radial (nearest point of the sphere: a hole opening), and translating the
				// whole patch out along +-each principal axis (a plate pushed aside).
				std::vector<Eigen::VectorXd> pushes;
				Eigen::VectorXd radial(m);
				bool radialDefined = true;
				for (size_t a = 0; a < inside.size(); ++a)
				{
					const Eigen::Vector3d d = m_restNodes[size_t(inside[a])] - p;
					if (d.norm() < 1e-9 * r) radialDefined = false;
					else radial.segment<3>(3 * int(a)) = (r - d.norm()) * d.normalized();
				}
				if (radialDefined) pushes.push_back(radial);
				for (int axis = 0; axis < 3; ++axis)
					for (double sign : {1.0, -1.0})
					{
						const Eigen::Vector3d e = sign * axes.col(axis);
						double shift = 0;
						for (int n : inside)
						{
							const Eigen::Vector3d d = m_restNodes[size_t(n)] - p;
							const double along = d.dot(e);
							shift = std::max(shift, std::sqrt(std::max(0.0, r * r - (d - along * e).squaredNorm())) - along);
						}
						Eigen::VectorXd u(m);
						for (size_t a = 0; a < inside.size(); ++a) u.segment<3>(3 * int(a)) = shift * e;
						pushes.push_back(u);
					}

				struct Candidate
				{
					double m_energy, m_force;
					Eigen::VectorXd m_lambda;
				};
				std::vector<Candidate> candidates;
				for (const Eigen::VectorXd& u : pushes)
				{
					Eigen::VectorXd lambda = schur.solve(u);
					// The force the robot must push forward with (issue 31), by work: the push's
					// energy U is done over the entry length L = sqrt(2 r d), d the deepest nodal
					// push, and the peak is taken as twice the mean, 2 U / L: the same law as the
					// robot's own squeeze (btFemPhysicalShrinkParameters::robotSqueeze). The summed
					// nodal reactions would count a hole's opposite sides, which cancel, as a push.
					double deepest = 0;
					for (size_t a = 0; a < inside.size(); ++a) deepest = std::max(deepest, u.segment<3>(3 * int(a)).norm());
					const double energy = 0.5 * u.dot(lambda);
					const double force = deepest > 0 ? 2 * energy / std::sqrt(2 * r * deepest) : 0.0;
					candidates.push_back({energy, force, std::move(lambda)});
				}
				// The radial push once more with sliding (frictionless) contact: only each node's
				// normal displacement is prescribed (u_a . n_a = depth_a), the tangential part relaxes.
				// The sticking pushes above pin every node of the patch in place, which overstates
				// the strain at the patch's edge (a ring's hole looked closed for its volume change).
				if (radialDefined)
				{
					const int count = int(inside.size());
					Eigen::MatrixXd normals = Eigen::MatrixXd::Zero(m, count);
					Eigen::VectorXd depth(count);
					for (int a = 0; a < count; ++a)
					{
						const Eigen::Vector3d d = m_restNodes[size_t(inside[size_t(a)])] - p;
						normals.block<3, 1>(3 * a, a) = d.normalized();
						depth[a] = r - d.norm();
					}
					const Eigen::MatrixXd sliding = normals.transpose() * S * normals;
					const Eigen::VectorXd normalForce = Eigen::LDLT<Eigen::MatrixXd>(0.5 * (sliding + sliding.transpose())).solve(depth);
					const double energy = 0.5 * depth.dot(normalForce);
					const double force = 2 * energy / std::sqrt(2 * r * depth.maxCoeff());
					candidates.push_back({energy, force, normals * normalForce});
				}
				std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.m_energy < b.m_energy; });
				m_energy[probe] = candidates.front().m_energy;
				m_force[probe] = candidates.front().m_force;
				for (const Candidate& c : candidates)
				{
					if (c.m_force > m_maxForce) continue;
					// The field u = K^-1 C^T lambda, node by node as the checks need it (fixed nodes: 0).
					++stamp;
					auto u = [&](int n) -> const Eigen::Vector3d& {
						if (nodeStamp[size_t(n)] == stamp) return nodeU[size_t(n)];
						nodeStamp[size_t(n)] = stamp;
						Eigen::Vector3d& value = nodeU[size_t(n)];
						value.setZero();
						if (dof[size_t(n)] >= 0)
							for (int b = 0; b < m; ++b) value += c.m_lambda[b] * column(dof[size_t(inside[size_t(b / 3)])] + b % 3).segment<3>(dof[size_t(n)]);
						return value;
					};
					auto check = [&](int t) {
						if (tetStamp[size_t(t)] == stamp) return true;
						tetStamp[size_t(t)] = stamp;
						return tetWithinLimits(shared.m_tets[size_t(t)], u, parameters.m_maxStrain, parameters.m_maxVolumeChange);
					};
					bool within = true;
					for (size_t f = 0; f < fixedTets.size() && within; ++f) within = check(fixedTets[f]);
					for (size_t a = 0; a < inside.size() && within; ++a)
						for (size_t q = 0; q < nodeTets[size_t(inside[a])].size() && within; ++q) within = check(nodeTets[size_t(inside[a])][q]);
					for (int t = 0; t < int(shared.m_tets.size()) && within; ++t) within = check(t);
					if (!within) continue;
					m_status[probe] = btFemProbeStatus::Clearable;
					m_energy[probe] = c.m_energy;
					m_force[probe] = c.m_force;
					break;
				}
				largestEnergy = std::max(largestEnergy, m_energy[probe]);
			}
	// A sphere on a fixed node has no finite push; its energy is taken as the obstacle's largest, so
	// the field stays finite where the cells are not solid.
	for (size_t probe : fixedInside) m_energy[probe] = largestEnergy;
}

void btFemObstacleProbes::collectHeldMaterial(const btFemBody& obstacle, const std::vector<unsigned char>& held)
{
	// Material that cannot move at all, whatever the robot's force: the planner keeps the robot's
	// squeezed half-width from it, exactly (issue 31: a fully fixed wall is solid at any thickness).
	const btFemSharedSettings& shared = obstacle.getSharedSettings();
	std::vector<unsigned char> cornerOfHeldTet(m_restNodes.size(), 0);
	for (size_t t = 0; t < shared.m_tets.size(); ++t)
	{
		bool all = true;
		for (int n : shared.m_tets[t].m_nodes) all = all && held[size_t(n)];
		if (!all) continue;
		m_heldTets.push_back(int(t));
		for (int n : shared.m_tets[t].m_nodes) cornerOfHeldTet[size_t(n)] = 1;
	}
	for (size_t n = 0; n < m_restNodes.size(); ++n)
		if (held[n] && !cornerOfHeldTet[n]) m_heldPoints.push_back(int(n));
}

void btFemObstacleProbes::findSheet(const btFemBody& obstacle)
{
	// A sheet pushed through far from its edges cannot slip off the robot (issue 31, the pinch of
	// staggered plates): its inside is solid for the robot's centre whatever the probes say.
	const btFemSharedSettings& shared = obstacle.getSharedSettings();
	std::vector<std::array<int, 4>> tets;
	for (const btFemTetRestData& t : shared.m_tets) tets.push_back(t.m_nodes);
	std::vector<bool> skip(tets.size(), false);
	for (int t : m_heldTets) skip[size_t(t)] = true;
	m_sheets = btFemFindSheets(m_restNodes, tets, skip, m_contactRadius);
}

void btFemObstacleProbes::buildCore()
{
	// Corners of the probes' cubes form the grid shifted by half a spacing, one point more per axis.
	const int cx = m_size[0] + 1, cy = m_size[1] + 1;
	std::vector<int> cornerNode(size_t(cx) * size_t(cy) * size_t(m_size[2] + 1), -1);
	auto node = [&](int i, int j, int k) {
		int& n = cornerNode[size_t((k * cy + j) * cx + i)];
		if (n < 0)
		{
			n = int(m_coreNodes.size());
			m_coreNodes.push_back(m_origin + m_spacing * Eigen::Vector3d(i - 0.5, j - 0.5, k - 0.5));
		}
		return n;
	};
	static const int kPermutations[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
	for (int k = 0; k < m_size[2]; ++k)
		for (int j = 0; j < m_size[1]; ++j)
			for (int i = 0; i < m_size[0]; ++i)
			{
				if (m_status[size_t(index(i, j, k))] != btFemProbeStatus::Blocked) continue;
				// One box for a run of blocked probes along x: the same solid as their cubes, with a
				// tenth of the tets for the planner's tree to hold.
				int end = i + 1;
				while (end < m_size[0] && m_status[size_t(index(end, j, k))] == btFemProbeStatus::Blocked) ++end;
				m_numBlocked += end - i;
				int corner[8];
				for (int b = 0; b < 8; ++b) corner[b] = node((b & 1) ? end : i, j + ((b >> 1) & 1), k + ((b >> 2) & 1));
				// Six tets around the box's main diagonal.
				for (const auto& perm : kPermutations)
				{
					int bits = 0;
					std::array<int, 4> tet;
					tet[0] = corner[0];
					for (int s = 0; s < 3; ++s)
					{
						bits ^= 1 << perm[s];
						tet[size_t(s + 1)] = corner[bits];
					}
					m_coreTets.push_back(tet);
				}
				i = end - 1;
			}
}

void btFemObstacleProbes::embedCore(const btFemSharedSettings& shared)
{
	std::vector<Eigen::Vector3d> centroids;
	centroids.reserve(shared.m_tets.size());
	for (const btFemTetRestData& tet : shared.m_tets)
	{
		Eigen::Vector3d c = Eigen::Vector3d::Zero();
		for (int n : tet.m_nodes) c += 0.25 * m_restNodes[size_t(n)];
		centroids.push_back(c);
	}
	m_coreCarrier.clear();
	m_coreWeights.clear();
	for (const Eigen::Vector3d& x : m_coreNodes)
	{
		size_t best = 0;
		double bestDistance = HUGE_VAL;
		for (size_t t = 0; t < centroids.size(); ++t)
		{
			const double d = (centroids[t] - x).squaredNorm();
			if (d < bestDistance)
			{
				bestDistance = d;
				best = t;
			}
		}
		const std::array<int, 4>& n = shared.m_tets[best].m_nodes;
		Eigen::Matrix3d edges;
		for (int k = 0; k < 3; ++k) edges.col(k) = m_restNodes[size_t(n[size_t(k + 1)])] - m_restNodes[size_t(n[0])];
		const Eigen::Vector3d w = edges.partialPivLu().solve(x - m_restNodes[size_t(n[0])]);
		m_coreCarrier.push_back(n);
		m_coreWeights.emplace_back(1 - w.sum(), w[0], w[1], w[2]);
	}
}

std::vector<Eigen::Vector3d> btFemObstacleProbes::placeCoreNodes(const Eigen::VectorXd& positions) const
{
	std::vector<Eigen::Vector3d> out(m_coreNodes.size());
	for (size_t i = 0; i < m_coreNodes.size(); ++i)
	{
		out[i].setZero();
		for (int k = 0; k < 4; ++k) out[i] += m_coreWeights[i][k] * positions.segment<3>(3 * m_coreCarrier[i][size_t(k)]);
	}
	return out;
}

double btFemObstacleProbes::getCoreVolume() const { return m_numBlocked * m_spacing * m_spacing * m_spacing; }

double btFemObstacleProbes::energyAtRest(const Eigen::Vector3d& p) const
{
	const Eigen::Vector3d g = (p - m_origin) / m_spacing;
	int base[3];
	double frac[3];
	for (int k = 0; k < 3; ++k)
	{
		if (!(g[k] >= 0 && g[k] <= m_size[size_t(k)] - 1)) return 0;
		base[k] = std::min(int(std::floor(g[k])), m_size[size_t(k)] - 2);
		base[k] = std::max(base[k], 0);
		frac[k] = g[k] - base[k];
	}
	double value = 0;
	for (int b = 0; b < 8; ++b)
	{
		const int di = b & 1, dj = (b >> 1) & 1, dk = (b >> 2) & 1;
		const int ii = std::min(base[0] + di, m_size[0] - 1), jj = std::min(base[1] + dj, m_size[1] - 1), kk = std::min(base[2] + dk, m_size[2] - 1);
		const double w = (di ? frac[0] : 1 - frac[0]) * (dj ? frac[1] : 1 - frac[1]) * (dk ? frac[2] : 1 - frac[2]);
		value += w * m_energy[size_t(index(ii, jj, kk))];
	}
	return value;
}

#include "BulletFEM/btFemGuidePathPlanner.h"

#include "btFemDeterministicPRM.h"
#include "btFemEnergyObjective.h"
#include "btFemFreeSpace.h"
#include "btFemMaterialMean.h"
#include "contact/btFemContactGeometry.h"
#include "btFemOmplAdapters.h"
#include "btFemOmplPlannerFactory.h"

#include <BulletFEM/btFemBody.h>
#include <BulletFEM/btFemControlNode.h>
#include <BulletFEM/btFemError.h>
#include <BulletFEM/btFemHeuristicDeformationField.h>
#include <BulletFEM/btFemProbeDeformationField.h>

#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace
{
Eigen::Vector3d toEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
btVector3 toBullet(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }

/// Exact distance of p to the tet (a, b, c, d): 0 inside.
double pointTetDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& d)
{
	if (btFemPointInTet(p, a, b, c, d)) return 0;
	double best = (btFemClosestPointOnTriangle(p, a, b, c) - p).norm();
	best = std::min(best, (btFemClosestPointOnTriangle(p, a, b, d) - p).norm());
	best = std::min(best, (btFemClosestPointOnTriangle(p, a, c, d) - p).norm());
	return std::min(best, (btFemClosestPointOnTriangle(p, b, c, d) - p).norm());
}

std::string formatPoint(const btVector3& p)
{
	std::ostringstream out;
	out << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
	return out.str();
}

std::string formatNumber(double value)
{
	std::ostringstream out;
	out << value;
	return out.str();
}

/// Sets OMPL's console level for the lifetime of the object, then puts the old one back.
class btFemScopedOmplLogLevel
{
public:
	btFemScopedOmplLogLevel(bool active, ompl::msg::LogLevel level) : m_active(active), m_previous(ompl::msg::getLogLevel())
	{
		if (m_active) ompl::msg::setLogLevel(level);
	}
	~btFemScopedOmplLogLevel()
	{
		if (m_active) ompl::msg::setLogLevel(m_previous);
	}

private:
	bool m_active;
	ompl::msg::LogLevel m_previous;
};

/// Restarts OMPL's seed stream. OMPL 1.5.2's RNG::setSeed does so even after the first RNG exists
/// (it then logs an error, because RNGs that already exist keep their state); every RNG that one
/// search creates is created after this call, in the same order, so the search is reproducible.
void reseedOmpl(unsigned int seed)
{
	const btFemScopedOmplLogLevel silent(true, ompl::msg::LOG_NONE);
	ompl::RNG::setSeed(seed);
}

/// OMPL's vertex reduction and shortcutting until nothing improves. Every change is a motion the
/// (exact) motion validator accepted. No B-spline smoothing: the follower wants few, true corners.
void simplifyPath(const ob::SpaceInformationPtr& si, og::PathGeometric& path)
{
	og::PathSimplifier simplifier(si);
	for (int round = 0; round < 5; ++round)
	{
		bool changed = simplifier.reduceVertices(path);
		changed = simplifier.shortcutPath(path) || changed;
		if (!changed) break;
	}
	simplifier.reduceVertices(path);
	simplifier.collapseCloseVertices(path);
}

/// Vertex reduction that keeps the objective's cost from rising: a corner goes only when the
/// direct motion is valid and costs no more than the two it replaces. OMPL 1.5.2's reduceVertices
/// checks validity only, so it would cut straight through a stiff obstacle's soft region.
bool reduceVerticesByCost(const ob::SpaceInformationPtr& si, const ob::OptimizationObjective& objective, og::PathGeometric& path)
{
	std::vector<ob::State*>& states = path.getStates();
	bool changed = false;
	for (size_t j = 1; j + 1 < states.size();)
	{
		const double direct = objective.motionCost(states[j - 1], states[j + 1]).value();
		const double around = objective.motionCost(states[j - 1], states[j]).value() + objective.motionCost(states[j], states[j + 1]).value();
		if (direct <= around && si->checkMotion(states[j - 1], states[j + 1]))
		{
			si->freeState(states[j]);
			states.erase(states.begin() + long(j));
			changed = true;
		}
		else
			++j;
	}
	return changed;
}

/// The energy objective's simplification: cost-aware vertex reduction, and OMPL's shortcutting
/// with the objective, each change kept only if the path's cost does not rise.
void simplifyPathForObjective(const ob::SpaceInformationPtr& si, const ob::OptimizationObjectivePtr& objective, og::PathGeometric& path)
{
	og::PathSimplifier simplifier(si, ob::GoalPtr(), objective);
	for (int round = 0; round < 5; ++round)
	{
		bool changed = reduceVerticesByCost(si, *objective, path);
		og::PathGeometric trial(path);
		if (simplifier.shortcutPath(trial) && trial.cost(objective).value() < path.cost(objective).value())
		{
			path = trial;
			changed = true;
		}
		if (!changed) break;
	}
}

/// Subdivides every segment so that no piece is longer than `step`.
std::vector<btVector3> interpolate(const std::vector<Eigen::Vector3d>& corners, double step)
{
	std::vector<btVector3> out;
	out.push_back(toBullet(corners.front()));
	for (size_t i = 1; i < corners.size(); ++i)
	{
		const Eigen::Vector3d a = corners[i - 1], b = corners[i];
		const int pieces = step > 0 ? std::max(1, int(std::ceil((b - a).norm() / step))) : 1;
		for (int j = 1; j < pieces; ++j) out.push_back(toBullet(a + (double(j) / pieces) * (b - a)));
		out.push_back(toBullet(b));
	}
	return out;
}

double polylineLength(const std::vector<btVector3>& path)
{
	double length = 0;
	for (size_t i = 1; i < path.size(); ++i) length += double((path[i] - path[i - 1]).length());
	return length;
}
}  // namespace

void btFemGuidePathSettings::validate() const
{
	if (!btFemOmplPlannerFactory::has(m_plannerName))
	{
		std::string names;
		for (const std::string& n : btFemOmplPlannerFactory::names()) names += (names.empty() ? "" : ", ") + n;
		throw btFemError("btFemGuidePathSettings: unknown planner '" + m_plannerName + "' (available: " + names + ")");
	}
	if (!(m_timeLimit > 0) || !std::isfinite(m_timeLimit))
		throw btFemError("btFemGuidePathSettings: m_timeLimit = " + formatNumber(m_timeLimit) + " s must be > 0 and finite");
	if (!std::isfinite(m_interpolationStep))
		throw btFemError("btFemGuidePathSettings: m_interpolationStep must be finite");
	if (!(m_energyWeight >= 0) || !std::isfinite(m_energyWeight))
		throw btFemError("btFemGuidePathSettings: m_energyWeight = " + formatNumber(m_energyWeight) + " m/J must be >= 0 and finite");
	if (m_energyMilestones < 1)
		throw btFemError("btFemGuidePathSettings: m_energyMilestones = " + std::to_string(m_energyMilestones) + " must be >= 1");
	if (!std::isfinite(m_clearance))
		throw btFemError("btFemGuidePathSettings: m_clearance must be finite (< 0: the robot's radius, 0: none)");
	if (m_objective == btFemPlanningObjective::Energy && !btFemOmplPlannerFactory::isOptimizing(m_plannerName))
	{
		std::string names;
		for (const std::string& n : btFemOmplPlannerFactory::optimizingNames()) names += (names.empty() ? "" : ", ") + n;
		throw btFemError("btFemGuidePathSettings: m_objective Energy needs an optimizing planner, and '" + m_plannerName +
						 "' stops at its first path (use one of: " + names + ")");
	}
	m_shrink.validate();
	if (m_shrinkMethod != btFemShrinkMethod::Heuristic && m_shrinkMethod != btFemShrinkMethod::Physical)
		throw btFemError("btFemGuidePathSettings: m_shrinkMethod = " + std::to_string(int(m_shrinkMethod)) + " is not a btFemShrinkMethod");
	m_physical.validate();
}

btFemGuidePathPlanner::btFemGuidePathPlanner(btFemBody* robot, const std::vector<btFemBody*>& obstacles, const btVector3& boundsMin,
											 const btVector3& boundsMax, const btFemGuidePathSettings& settings)
	: m_robot(robot), m_boundsMin(boundsMin), m_boundsMax(boundsMax), m_settings(settings)
{
	if (!robot) throw btFemError("btFemGuidePathPlanner: null robot");
	if (robot->getNumFixedNodes() == robot->getNumNodes())
		throw btFemError("btFemGuidePathPlanner: robot '" + robot->getName() + "' has every node fixed, so it cannot follow a path");
	if (robot->getNumFixedNodes() == robot->getNumNodes())
		throw btFemError("btFemGuidePathPlanner: every node of robot '" + robot->getName() + "' is fixed, so it cannot move along a path");
	for (size_t i = 0; i < obstacles.size(); ++i)
	{
		if (!obstacles[i]) throw btFemError("btFemGuidePathPlanner: obstacle " + std::to_string(i) + " is null");
		if (obstacles[i] != robot) m_obstacles.push_back(obstacles[i]);
	}
	for (int k = 0; k < 3; ++k)
		if (!(boundsMin[k] < boundsMax[k]) || !std::isfinite(boundsMin[k]) || !std::isfinite(boundsMax[k]))
			throw btFemError("btFemGuidePathPlanner: bounds " + formatPoint(boundsMin) + " - " + formatPoint(boundsMax) +
							 " must satisfy min < max on every axis");
	m_settings.validate();
	m_robotYoungsModulus = btFemObstacleShrinker::meanYoungsModulus(*robot);
	m_robotContactModulus =
		btFemVolumeWeightedMean(*robot, [](const btFemMaterial& m) { return m.m_youngsModulus / (1 - m.m_poissonRatio * m.m_poissonRatio); });
	m_controlNode = btFemControlNode::find(*robot);
	for (int n = 0; n < robot->getNumNodes(); ++n)
		m_robotRadius = std::max(m_robotRadius, double((robot->getNodePosition(n) - robot->getNodePosition(m_controlNode)).length()));
	// The body's half-width is measured from its centre, not from the control node (which may sit
	// off-centre): in a passage, contact centres the body whatever node the follower pulls.
	const btVector3 centre = robot->getCenterOfMass();
	for (int n = 0; n < robot->getNumNodes(); ++n)
		m_bodyRadius = std::max(m_bodyRadius, double((robot->getNodePosition(n) - centre).length()));
	updateObstacles();
}

btFemGuidePathPlanner::~btFemGuidePathPlanner() = default;

void btFemGuidePathPlanner::setShrinkParameters(const btFemShrinkParameters& parameters)
{
	parameters.validate();
	m_settings.m_shrink = parameters;
}

std::vector<std::string> btFemGuidePathPlanner::getAvailablePlanners() { return btFemOmplPlannerFactory::names(); }

std::vector<std::string> btFemGuidePathPlanner::getOptimizingPlanners() { return btFemOmplPlannerFactory::optimizingNames(); }

btVector3 btFemGuidePathPlanner::getControlPoint() const { return m_robot->getNodePosition(m_controlNode); }

double btFemGuidePathPlanner::physicalRadius() const
{
	return m_settings.m_physical.m_probeRadius > 0 ? m_settings.m_physical.m_probeRadius : m_bodyRadius;
}

double btFemGuidePathPlanner::getRigidKeptDistance() const
{
	if (m_settings.m_shrinkMethod != btFemShrinkMethod::Physical) return 0;
	return std::max(0.0, physicalRadius() - resolvedPhysicalParameters().m_robotSqueeze);
}

btFemPhysicalShrinkParameters btFemGuidePathPlanner::resolvedPhysicalParameters() const
{
	btFemPhysicalShrinkParameters p = m_settings.m_physical;
	const double radius = p.m_probeRadius > 0 ? p.m_probeRadius : m_bodyRadius;
	const double force = p.pushForce(double(m_robot->getTotalMass()));
	p.m_maxForce = force;
	p.m_robotSqueeze = p.robotSqueeze(radius, m_robotContactModulus, force);
	return p;
}

void btFemGuidePathPlanner::updateObstacles() { updateObstacles({}); }

void btFemGuidePathPlanner::updateObstacles(const std::vector<Eigen::Vector3d>& exempt)
{
	m_keptDistances.clear();
	const btFemObstacleShrinker shrinker(m_settings.m_shrink);
	m_shrunk.clear();
	m_fields.clear();
	m_heldClearance.clear();
	const btFemPhysicalShrinkParameters physical = resolvedPhysicalParameters();
	m_pushForce = physical.m_maxForce;
	m_robotSqueeze = physical.m_robotSqueeze;
	// Physical: the neighbours that hold an obstacle's nodes.
	const std::vector<std::unique_ptr<btFemShrunkObstacle>> asTheyAre =
		m_settings.m_shrinkMethod == btFemShrinkMethod::Physical ? obstaclesAsTheyAre() : std::vector<std::unique_ptr<btFemShrunkObstacle>>();
	for (size_t o = 0; o < m_obstacles.size(); ++o)
	{
		btFemBody* obstacle = m_obstacles[o];
		if (m_settings.m_shrinkMethod == btFemShrinkMethod::Heuristic)
		{
			m_shrunk.push_back(std::make_unique<btFemShrunkObstacle>(*obstacle, shrinker.computeShrink(*obstacle, m_robotYoungsModulus)));
			m_fields.push_back(std::make_unique<btFemHeuristicDeformationField>(*obstacle, *m_robot, m_robotRadius));
			continue;
		}
		// Physical: the probes are cached per rest shape; only placing the core at the obstacle's
		// current pose is done at every plan.
		std::shared_ptr<const btFemObstacleProbes> probes =
			btFemObstacleProbes::get(*obstacle, heldNodes(int(o), asTheyAre), physical, m_bodyRadius, m_robotYoungsModulus);
		const btFemRestPose pose = btFemRestPose::fit(*obstacle);
		// The robot at a start where it fits shows that the cells about it were predicted wrong (the
		// obstacle has deformed since rest, or the robot pressed in dynamically): the cells within
		// its radius of that point are left out, so that the path can leave the way the body can.
		m_shrunk.push_back(physicalCore(*obstacle, *probes, exempt, probes->getContactRadius()));
		m_heldClearance.push_back(probes->getHeldClearance());
		m_fields.push_back(std::make_unique<btFemProbeDeformationField>(obstacle->getName(), probes, pose));
	}
}

std::vector<unsigned char> btFemGuidePathPlanner::heldNodes(int index, const std::vector<std::unique_ptr<btFemShrunkObstacle>>& asTheyAre) const
{
	// Its real neighbours: a node resting on another obstacle (FEM or rigid) cannot be pushed into
	// it, so the probes hold it like a fixed node. Conservative: it could still slide or lift off.
	const btFemBody& body = *m_obstacles[size_t(index)];
	std::vector<unsigned char> held = body.getFixedFlags();
	const btFemPhysicalShrinkParameters& p = m_settings.m_physical;
	if (p.m_supportDistance < 0) return held;
	const double radius = p.m_probeRadius > 0 ? p.m_probeRadius : m_robotRadius;
	const double distance = p.m_supportDistance > 0 ? p.m_supportDistance : 0.05 * radius;
	for (int i = 0; i < body.getNumNodes(); ++i)
	{
		if (held[size_t(i)]) continue;
		const Eigen::Vector3d x = body.getPositions().segment<3>(3 * i);
		for (size_t k = 0; k < asTheyAre.size() && !held[size_t(i)]; ++k)
			if (int(k) != index && asTheyAre[k]->contains(x, distance)) held[size_t(i)] = 1;
		for (size_t k = 0; k < m_rigid.size() && !held[size_t(i)]; ++k)
			if (m_rigid[k]->contains(x, distance)) held[size_t(i)] = 1;
	}
	return held;
}

void btFemGuidePathPlanner::placePieces(const btFemBody& obstacle, const std::vector<btFemTetPiece>& pieces, std::vector<Eigen::Vector3d>& nodes,
										std::vector<std::array<int, 4>>& tets)
{
	const btFemSharedSettings& shared = obstacle.getSharedSettings();
	const Eigen::VectorXd& x = obstacle.getPositions();
	for (const btFemTetPiece& piece : pieces)
	{
		const std::array<int, 4>& n = shared.m_tets[size_t(piece.m_tet)].m_nodes;
		std::array<int, 4> corners;
		for (size_t c = 0; c < 4; ++c)
		{
			Eigen::Vector3d p = Eigen::Vector3d::Zero();
			for (size_t k = 0; k < 4; ++k) p += piece.m_corners[c][Eigen::Index(k)] * x.segment<3>(3 * n[k]);
			corners[c] = int(nodes.size());
			nodes.push_back(p);
		}
		tets.push_back(corners);
	}
}

std::unique_ptr<btFemShrunkObstacle> btFemGuidePathPlanner::physicalCore(const btFemBody& obstacle, const btFemObstacleProbes& probes,
																		 const std::vector<Eigen::Vector3d>& exempt,
																		 double exemptRadius)
{
	// The probes' cells (robot-centre space, carried by the obstacle's deformation), then the held
	// material at the obstacle's current nodes.
	std::vector<Eigen::Vector3d> nodes = probes.placeCoreNodes(obstacle.getPositions());
	nodes.reserve(nodes.size() + size_t(obstacle.getNumNodes()));
	std::vector<std::array<int, 4>> cells;
	for (const std::array<int, 4>& tet : probes.getCoreTets())
	{
		const bool nearExempt = std::any_of(exempt.begin(), exempt.end(), [&](const Eigen::Vector3d& q) {
			return pointTetDistance(q, nodes[size_t(tet[0])], nodes[size_t(tet[1])], nodes[size_t(tet[2])], nodes[size_t(tet[3])]) < exemptRadius;
		});
		if (!nearExempt) cells.push_back(tet);
	}
	const btFemSharedSettings& shared = obstacle.getSharedSettings();
	const Eigen::VectorXd& x = obstacle.getPositions();
	const int offset = int(nodes.size());
	for (int i = 0; i < obstacle.getNumNodes(); ++i) nodes.push_back(x.segment<3>(3 * i));
	std::vector<std::array<int, 4>> tets = cells;
	const int centreSpace = int(tets.size());
	for (int t : probes.getHeldTets())
	{
		std::array<int, 4> n = shared.m_tets[size_t(t)].m_nodes;
		for (int& i : n) i += offset;
		tets.push_back(n);
	}
	// Thin sheets (btFemFindSheets; issue 31, staggered plates), each piece carried by its tet's
	// current nodes, kept at the robot's squeezed half-width like held material: their insides
	// always, their edge strips in the first of the two searches (plan()).
	std::vector<btFemTetPiece> sheet = probes.getSheets().m_inside;
	if (m_keepOffSheetEdges) sheet.insert(sheet.end(), probes.getSheets().m_edges.begin(), probes.getSheets().m_edges.end());
	placePieces(obstacle, sheet, nodes, tets);
	std::vector<int> points;
	for (int i : probes.getHeldPoints()) points.push_back(i + offset);
	auto core = std::make_unique<btFemShrunkObstacle>(obstacle.getName(), nodes, tets, points);
	// The constructor drops degenerate tets only; cells and body tets have volume, so they stay the first ones.
	core->setCentreSpaceTets(centreSpace);
	return core;
}

std::vector<std::unique_ptr<btFemShrunkObstacle>> btFemGuidePathPlanner::obstaclesAsTheyAre() const
{
	const btFemObstacleShrinker shrinker(m_settings.m_shrink);
	std::vector<std::unique_ptr<btFemShrunkObstacle>> out;
	for (btFemBody* obstacle : m_obstacles)
	{
		btFemObstacleShrink none = shrinker.computeShrink(*obstacle, m_robotYoungsModulus);
		for (double& k : none.m_shrink) k = 0;
		out.push_back(std::make_unique<btFemShrunkObstacle>(*obstacle, none));
	}
	return out;
}

bool btFemGuidePathPlanner::robotFitsAt(const btVector3& p) const
{
	const Eigen::Vector3d shift = toEigen(p) - toEigen(getControlPoint());
	const double tolerance = 1e-3 * std::max(m_robotRadius, 1e-9);
	const std::vector<std::unique_ptr<btFemShrunkObstacle>> bodies = obstaclesAsTheyAre();
	// A node counts as inside only when it is deeper than the tolerance: it stays inside when moved
	// that far along each of the six axis directions.
	auto deeplyInside = [&](const btFemShrunkObstacle& body, const Eigen::Vector3d& q) {
		if (!body.contains(q)) return false;
		for (int k = 0; k < 3; ++k)
			for (double sign : {1.0, -1.0})
			{
				Eigen::Vector3d e = Eigen::Vector3d::Zero();
				e[k] = sign * tolerance;
				if (!body.contains(q + e)) return false;
			}
		return true;
	};
	const Eigen::VectorXd& x = m_robot->getPositions();
	for (int n = 0; n < m_robot->getNumNodes(); ++n)
	{
		const Eigen::Vector3d q = x.segment<3>(3 * n) + shift;
		for (const auto& body : bodies)
			if (deeplyInside(*body, q)) return false;
		for (const auto& rigid : m_rigid)
			if (rigid->signedDistance(q) < -tolerance) return false;
	}
	return true;
}

double btFemGuidePathPlanner::getProbeComputeTime() const
{
	double seconds = 0;
	for (const auto& field : m_fields)
		if (const auto* probeField = dynamic_cast<const btFemProbeDeformationField*>(field.get())) seconds += probeField->getProbes().getComputeTime();
	return seconds;
}

const btFemDeformationField& btFemGuidePathPlanner::getDeformationField(int i) const
{
	if (i < 0 || i >= int(m_fields.size())) throw btFemError("btFemGuidePathPlanner::getDeformationField: no obstacle " + std::to_string(i));
	if (!m_fields[size_t(i)])
		throw btFemError("btFemGuidePathPlanner::getDeformationField: obstacle '" + m_shrunk[size_t(i)]->getName() +
						 "' has no deformation field (heuristic shrink)");
	return *m_fields[size_t(i)];
}

void btFemGuidePathPlanner::addRigidObstacle(const btCollisionObject* object, const std::string& name)
{
	m_rigid.push_back(std::make_unique<btFemRigidObstacle>(object, name));
}

void btFemGuidePathPlanner::addPenaltyRegion(const btVector3& center, double radius)
{
	if (!(radius > 0) || !std::isfinite(radius))
		throw btFemError("btFemGuidePathPlanner::addPenaltyRegion: radius = " + formatNumber(radius) + " m must be > 0 and finite");
	if (!toEigen(center).allFinite()) throw btFemError("btFemGuidePathPlanner::addPenaltyRegion: centre " + formatPoint(center) + " is not finite");
	btFemPenaltyRegion region;
	region.m_center = toEigen(center);
	region.m_radius = radius;
	m_penalties.push_back(region);
}

bool btFemGuidePathPlanner::isPointFree(const btVector3& p) const
{
	const Eigen::Vector3d q = toEigen(p);
	if ((q.array() < toEigen(m_boundsMin).array()).any() || (q.array() > toEigen(m_boundsMax).array()).any()) return false;
	for (size_t i = 0; i < m_shrunk.size(); ++i)
		if (m_shrunk[i]->contains(q, keptDistance(i))) return false;
	for (size_t i = 0; i < m_rigid.size(); ++i)
		if (m_rigid[i]->contains(q, keptDistance(m_shrunk.size() + i))) return false;
	return true;
}

double btFemGuidePathPlanner::keptDistance(size_t i) const
{
	if (i < m_keptDistances.size()) return m_keptDistances[i];
	if (m_settings.m_shrinkMethod != btFemShrinkMethod::Physical) return 0.0;
	// Before a plan(): the full distances, with no start or goal to make room for.
	return i < m_heldClearance.size() ? m_heldClearance[i] : std::max(0.0, physicalRadius() - m_robotSqueeze);
}

bool btFemGuidePathPlanner::isSegmentFree(const btVector3& a, const btVector3& b) const
{
	if (!isPointFree(a) || !isPointFree(b)) return false;
	for (size_t i = 0; i < m_shrunk.size(); ++i)
		if (m_shrunk[i]->intersectsSegment(toEigen(a), toEigen(b), nullptr, keptDistance(i))) return false;
	for (size_t i = 0; i < m_rigid.size(); ++i)
		if (m_rigid[i]->intersectsSegment(toEigen(a), toEigen(b), nullptr, keptDistance(m_shrunk.size() + i))) return false;
	return true;
}

bool btFemGuidePathPlanner::isPathFree(const std::vector<btVector3>& path) const
{
	if (path.empty()) return false;
	if (path.size() == 1) return isPointFree(path.front());
	for (size_t i = 1; i < path.size(); ++i)
		if (!isSegmentFree(path[i - 1], path[i])) return false;
	return true;
}

namespace
{
/// Distance the search keeps from every shrunk tet: many float roundings of a coordinate of this
/// scene's size, so that the btScalar waypoints are as valid as the double ones that were checked.
double searchClearance(const btVector3& boundsMin, const btVector3& boundsMax)
{
	double size = 1;
	for (int k = 0; k < 3; ++k) size = std::max({size, std::abs(double(boundsMin[k])), std::abs(double(boundsMax[k]))});
	return 1e-6 * size;
}
}  // namespace

btFemFreeSpace btFemGuidePathPlanner::freeSpace() const
{
	std::vector<const btFemShrunkObstacle*> obstacles;
	for (const auto& o : m_shrunk) obstacles.push_back(o.get());
	std::vector<const btFemRigidObstacle*> rigid;
	for (const auto& o : m_rigid) rigid.push_back(o.get());
	return btFemFreeSpace(toEigen(m_boundsMin), toEigen(m_boundsMax), obstacles, rigid, searchClearance(m_boundsMin, m_boundsMax));
}

std::vector<double> btFemGuidePathPlanner::inflations(const btVector3& start, const btVector3& goal, double clearance) const
{
	std::vector<double> out;
	const bool physical = m_settings.m_shrinkMethod == btFemShrinkMethod::Physical;
	if (!physical && !(clearance > 0)) return out;
	const double micro = searchClearance(m_boundsMin, m_boundsMax);
	const Eigen::Vector3d s = toEigen(start), g = toEigen(goal);
	// Largest inflation up to `full` that leaves the start and goal outside (bisection): a start
	// beside a wall must not make the problem invalid, it only gets less room from that wall.
	// Physical (issue 31): only a start or goal where the robot's body fits (in contact, not in
	// penetration) lowers it; elsewhere the full distance stands and the point is reported invalid.
	auto fit = [&](auto contains, double full) {
		const bool lowerForStart = !physical || m_startFits, lowerForGoal = !physical || m_goalFits;
		auto blocks = [&](double d) { return (lowerForStart && contains(s, micro + d)) || (lowerForGoal && contains(g, micro + d)); };
		if (!blocks(full)) return full;
		double lo = 0, hi = full;
		for (int i = 0; i < 40; ++i)
		{
			const double mid = 0.5 * (lo + hi);
			(blocks(mid) ? hi : lo) = mid;
		}
		return lo;
	};
	for (size_t i = 0; i < m_shrunk.size(); ++i)
	{
		const auto& o = m_shrunk[i];
		auto contains = [&](const Eigen::Vector3d& p, double d) { return o->contains(p, d); };
		if (physical)
		{
			// The held material keeps the robot's squeezed half-width; the cells are in the robot
			// centre's space already (btFemShrunkObstacle::setCentreSpaceTets).
			out.push_back(fit(contains, m_heldClearance[i]));
			continue;
		}
		const btFemObstacleShrink& k = o->getShrink();
		// Shrunk obstacles are the paper's soft regions and keep no clearance (Table I stays the paper's).
		const bool unshrinkable = k.m_shrink[0] == 0 && k.m_shrink[1] == 0 && k.m_shrink[2] == 0;
		out.push_back(unshrinkable ? fit(contains, clearance) : 0.0);
	}
	// A rigid body gives nothing: the robot's centre keeps its squeezed half-width (physical), or the clearance.
	const double rigid = physical ? std::max(0.0, physicalRadius() - m_robotSqueeze) : clearance;
	for (const auto& o : m_rigid) out.push_back(fit([&](const Eigen::Vector3d& p, double d) { return o->contains(p, d); }, rigid));
	return out;
}

std::vector<btFemPenaltyRegion> btFemGuidePathPlanner::searchPenalties(const btVector3& start, const btVector3& goal) const
{
	// The search inflates every ball by its clearance: keep twice that between the clipped ball
	// and the start or goal, so that both stay valid states.
	const double margin = 2 * searchClearance(m_boundsMin, m_boundsMax);
	std::vector<btFemPenaltyRegion> out;
	for (btFemPenaltyRegion region : m_penalties)
	{
		region.m_radius = std::min({region.m_radius, (toEigen(start) - region.m_center).norm() - margin,
									(toEigen(goal) - region.m_center).norm() - margin});
		if (region.m_radius > 0) out.push_back(region);
	}
	return out;
}

std::string btFemGuidePathPlanner::describeBlocked(const btVector3& p, const std::vector<double>& inflation) const
{
	btFemFreeSpace space = freeSpace();
	space.setInflations(inflation);
	if (!space.inBounds(toEigen(p))) return formatPoint(p) + " is outside the bounds " + formatPoint(m_boundsMin) + " - " + formatPoint(m_boundsMax);
	const int blocking = space.blockingObstacle(toEigen(p));
	if (blocking < 0) return "";
	if (blocking >= int(m_shrunk.size()))
		return formatPoint(p) + " is inside rigid obstacle '" + m_rigid[size_t(blocking) - m_shrunk.size()]->getName() + "'";
	const std::string& name = m_shrunk[size_t(blocking)]->getName();
	const std::string which = name.empty() ? "#" + std::to_string(blocking) : "'" + name + "'";
	if (m_settings.m_shrinkMethod == btFemShrinkMethod::Physical)
		return formatPoint(p) + " is inside the solid part of obstacle " + which + " (where the robot, pushing with " + formatNumber(m_pushForce) +
			   " N and squeezed by up to " + formatNumber(m_robotSqueeze) + " m a side, cannot be" +
			   (robotFitsAt(p) ? "" : "; the robot's body there would overlap an obstacle") + ")";
	return formatPoint(p) + " is inside the solid (unshrinkable) part of obstacle " + which;
}

btFemGuidePathResult btFemGuidePathPlanner::plan(const btVector3& goal) { return plan(getControlPoint(), goal); }

btFemGuidePathResult btFemGuidePathPlanner::plan(const btVector3& start, const btVector3& goal)
{
	const auto begin = std::chrono::steady_clock::now();
	m_settings.validate();
	const bool physical = m_settings.m_shrinkMethod == btFemShrinkMethod::Physical;
	// Issue 31: a start or goal where the robot's body fits (touching, not penetrating) is valid,
	// however close it is to solid material: the robot is (or will be) there.
	m_startFits = physical && robotFitsAt(start);
	m_goalFits = physical && robotFitsAt(goal);
	std::vector<Eigen::Vector3d> exempt;
	if (m_startFits) exempt.push_back(toEigen(start));
	if (m_goalFits) exempt.push_back(toEigen(goal));
	updateObstacles(exempt);
	btFemGuidePathResult result;
	const std::vector<double> checked = physical ? inflations(start, goal, 0) : std::vector<double>();
	m_keptDistances = checked;
	const std::string startProblem = describeBlocked(start, checked);
	const std::string goalProblem = startProblem.empty() ? describeBlocked(goal, checked) : "";
	if (!startProblem.empty())
	{
		result.status = btFemGuidePathStatus::InvalidStart;
		result.error = "btFemGuidePathPlanner: invalid start: " + startProblem;
	}
	else if (!goalProblem.empty())
	{
		result.status = btFemGuidePathStatus::InvalidGoal;
		result.error = "btFemGuidePathPlanner: invalid goal: " + goalProblem;
	}
	else
	{
		// The full clearance, then half of it, then none (the micro-clearance only): the body keeps
		// its half-width where the free space allows it, and a narrow passage is still found.
		const double full = m_settings.m_clearance < 0 ? m_robotRadius : m_settings.m_clearance;
		// Physical (issue 31): the distances kept are the physics' (the robot's squeezed half-width
		// from immovable material), with no fallback: where the robot cannot pass, no path. One
		// exception, thin sheets' edges: a path may push one aside (the paper's plates: a gap
		// narrower than the robot between two sheets' edges), but not then turn back over that
		// sheet, into which the pushed edge springs back (staggered plates). Such a path is replaced
		// by one that keeps the robot's body off every sheet edge, where there is one.
		if (physical) result = search(start, goal, 0);
		if (physical && result.found && turnsBackOverAPushedSheet(result.path))
		{
			m_keepOffSheetEdges = true;
			updateObstacles(exempt);
			const std::vector<double> strict = inflations(start, goal, 0);
			btFemGuidePathResult offEdges;
			if (describeBlocked(start, strict).empty() && describeBlocked(goal, strict).empty()) offEdges = search(start, goal, 0, true);
			m_keepOffSheetEdges = false;
			if (offEdges.found)
			{
				result = offEdges;
				result.keptOffSheetEdges = true;
				m_keptDistances = strict;
			}
			else
			{
				updateObstacles(exempt);
				m_keptDistances = checked;
			}
		}
		else if (!physical)
			for (double clearance : {full, 0.5 * full, 0.0})
			{
				result = search(start, goal, clearance);
				if (result.found || clearance == 0) break;
			}
	}
	result.planningTime = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
	return result;
}

namespace
{
/// Distance from p to the nearest of a set of tets (brute force: a sheet has a few hundred pieces).
double distanceToTets(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& nodes, const std::vector<std::array<int, 4>>& tets)
{
	double best = HUGE_VAL;
	for (const std::array<int, 4>& t : tets)
		best = std::min(best, pointTetDistance(p, nodes[size_t(t[0])], nodes[size_t(t[1])], nodes[size_t(t[2])], nodes[size_t(t[3])]));
	return best;
}
}  // namespace

bool btFemGuidePathPlanner::turnsBackOverAPushedSheet(const std::vector<btVector3>& path) const
{
	if (m_settings.m_shrinkMethod != btFemShrinkMethod::Physical || path.size() < 2) return false;
	const double reach = std::max(0.0, physicalRadius() - m_robotSqueeze);
	for (size_t i = 0; i < m_fields.size() && i < m_obstacles.size(); ++i)
	{
		const auto* field = dynamic_cast<const btFemProbeDeformationField*>(m_fields[i].get());
		if (!field || field->getProbes().getSheets().m_inside.empty() || field->getProbes().getSheets().m_edges.empty()) continue;
		std::vector<Eigen::Vector3d> edgeNodes, insideNodes;
		std::vector<std::array<int, 4>> edges, inside;
		placePieces(*m_obstacles[i], field->getProbes().getSheets().m_edges, edgeNodes, edges);
		placePieces(*m_obstacles[i], field->getProbes().getSheets().m_inside, insideNodes, inside);
		// Once the body has pushed an edge (the centre within its reach of it), the centre must get
		// clear of the sheet (twice its reach) before it comes over the sheet's inside (the sheet's
		// nearest material is inside material): the pushed edge, carried along or springing back,
		// is then between the robot and where it goes.
		bool pushed = false;
		for (const btVector3& q : path)
		{
			const Eigen::Vector3d p = toEigen(q);
			const double toEdge = distanceToTets(p, edgeNodes, edges);
			if (toEdge < reach)
			{
				pushed = true;
				continue;
			}
			if (!pushed) continue;
			const double toInside = distanceToTets(p, insideNodes, inside), toSheet = std::min(toEdge, toInside);
			if (toSheet >= 2 * reach) pushed = false;
			else if (toInside <= toSheet + 0.1 * reach) return true;
		}
	}
	return false;
}

namespace
{
/// The first, preferred search of two may fail: it stops after this many PRM milestones (a count,
/// not the clock: one seed, one outcome). staggered_plates connects within a few hundred.
constexpr unsigned int kPreferenceMilestones = 2000;
}  // namespace

btFemGuidePathResult btFemGuidePathPlanner::search(const btVector3& start, const btVector3& goal, double clearance, bool preference) const
{
	btFemGuidePathResult result;
	std::string noPath = "btFemGuidePathPlanner: no guide path in " + formatNumber(m_settings.m_timeLimit) + " s";
	if (!m_penalties.empty()) noPath += " around " + std::to_string(m_penalties.size()) + " penalty region(s)";
	const btFemScopedOmplLogLevel quiet(m_settings.m_quietOmpl, ompl::msg::LOG_WARN);
	// Seed first: every OMPL object below creates its RNGs from the restarted stream.
	if (m_settings.m_seed > 0) reseedOmpl(m_settings.m_seed);

	auto space = std::make_shared<ob::RealVectorStateSpace>(3);
	ob::RealVectorBounds bounds(3);
	for (int k = 0; k < 3; ++k)
	{
		bounds.setLow(unsigned(k), double(m_boundsMin[k]));
		bounds.setHigh(unsigned(k), double(m_boundsMax[k]));
	}
	space->setBounds(bounds);
	auto si = std::make_shared<ob::SpaceInformation>(space);
	btFemFreeSpace region = freeSpace();
	region.setInflations(inflations(start, goal, clearance));
	region.setPenaltyRegions(searchPenalties(start, goal));
	si->setStateValidityChecker(std::make_shared<btFemStateValidityChecker>(si, region));
	si->setMotionValidator(std::make_shared<btFemMotionValidator>(si, region));
	si->setup();

	auto pdef = std::make_shared<ob::ProblemDefinition>(si);
	ob::ScopedState<ob::RealVectorStateSpace> s(space), g(space);
	for (int k = 0; k < 3; ++k)
	{
		s[unsigned(k)] = double(start[k]);
		g[unsigned(k)] = double(goal[k]);
	}
	pdef->setStartAndGoalStates(s, g);
	std::vector<const btFemDeformationField*> fields;
	for (const auto& f : m_fields) fields.push_back(f.get());
	const double energyStep = 0.25 * std::max(m_robotRadius, 1e-6);  // the fields vary over the robot's size
	const bool energy = m_settings.m_objective == btFemPlanningObjective::Energy;
	auto energyObjective = std::make_shared<btFemEnergyObjective>(si, fields, m_settings.m_energyWeight, 2 * std::max(m_robotRadius, 1e-6), energyStep);
	ob::OptimizationObjectivePtr objective = energyObjective;
	if (energy)
		objective->setCostThreshold(ob::Cost(0));  // never met: optimize within the time limit (PRMstar: the milestone budget)
	else
	{
		// Any path is good enough for a guide: without a threshold, optimizing planners run to the limit.
		objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
		objective->setCostThreshold(ob::Cost(std::numeric_limits<double>::infinity()));
	}
	pdef->setOptimizationObjective(objective);

	ob::PlannerPtr planner = btFemOmplPlannerFactory::create(m_settings.m_plannerName, si);
	if (auto* prm = dynamic_cast<btFemDeterministicPRM*>(planner.get()); prm && energy) prm->setMilestoneBudget(unsigned(m_settings.m_energyMilestones));
	planner->setProblemDefinition(pdef);
	planner->setup();
	ob::PlannerTerminationCondition stop = ob::timedPlannerTerminationCondition(m_settings.m_timeLimit);
	if (preference)
	{
		if (auto* prm = dynamic_cast<btFemDeterministicPRM*>(planner.get()))
			stop = ob::plannerOrTerminationCondition(stop, ob::PlannerTerminationCondition([prm] { return prm->milestoneCount() >= kPreferenceMilestones; }));
		else stop = ob::timedPlannerTerminationCondition(0.2 * m_settings.m_timeLimit);
	}
	const ob::PlannerStatus status = planner->solve(stop);
	// An approximate solution ends somewhere else than the goal: that is no guide path.
	if (status != ob::PlannerStatus::EXACT_SOLUTION || !pdef->hasExactSolution())
	{
		result.error = noPath + " (planner " + m_settings.m_plannerName + ": " + status.asString() + ")";
		return result;
	}
	og::PathGeometric path(*pdef->getSolutionPath()->as<og::PathGeometric>());
	if (m_settings.m_simplify) energy ? simplifyPathForObjective(si, objective, path) : simplifyPath(si, path);
	if (!path.check())
	{
		result.error = noPath + " (the planner's path failed the exact validity check)";
		return result;
	}

	std::vector<Eigen::Vector3d> corners;
	for (size_t i = 0; i < path.getStateCount(); ++i) corners.push_back(btFemStateToEigen(path.getState(unsigned(i))));
	corners.front() = toEigen(start);  // the same values, but bit-exact in btScalar
	corners.back() = toEigen(goal);
	const double diagonal = double((m_boundsMax - m_boundsMin).length());
	const double step = m_settings.m_interpolationStep == 0 ? diagonal / 100 : m_settings.m_interpolationStep;
	std::vector<btVector3> waypoints = interpolate(corners, step);
	if (!isPathFree(waypoints))
	{
		result.error = noPath + " (the path failed the exact validity check after rounding to btScalar)";
		return result;
	}
	result.found = true;
	result.status = btFemGuidePathStatus::Found;
	result.path = std::move(waypoints);
	result.length = polylineLength(result.path);
	result.clearance = m_settings.m_shrinkMethod == btFemShrinkMethod::Physical ? std::max(0.0, physicalRadius() - m_robotSqueeze) : clearance;
	result.predictedEnergy = btFemPredictedPeakEnergy(fields, corners, energyStep);
	result.cost = energy ? energyObjective->pathCost(corners) : result.length;
	return result;
}

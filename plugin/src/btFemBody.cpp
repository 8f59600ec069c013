#include "BulletFEM/btFemBody.h"
#include "BulletFEM/btFemDynamicsWorld.h"
#include "BulletFEM/btFemCollisionShape.h"
#include "BulletFEM/btFemError.h"

#include "btFemImplicitIntegrator.h"
#include "btFemTetKernels.h"
#include "btFemVolumeConstraint.h"
#include "fracture/btFemCrack.h"

#include <BulletDynamics/Dynamics/btRigidBody.h>

#include <atomic>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace
{
Eigen::Vector3d toEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
btVector3 toBullet(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }

/// Identifies btFemBody among collision objects (Bullet reserves the low internal types).
const int kFemInternalType = btCollisionObject::CO_USER_TYPE | 0x100;

/// Throws naming the body ("btFemBody 'robot'::addNodeForce: force on node 3 is not finite").
void requireFinite(const btVector3& v, const std::string& body, const std::string& what)
{
	if (!std::isfinite(v.x()) || !std::isfinite(v.y()) || !std::isfinite(v.z()))
		throw btFemError("btFemBody" + (body.empty() ? std::string() : " '" + body + "'") + "::" + what + " is not finite");
}

/// First node (3 entries) of `a` with a non-finite entry, or -1.
int firstNonFiniteNode(const Eigen::VectorXd& a)
{
	if (a.allFinite()) return -1;
	for (Eigen::Index i = 0; i < a.size(); ++i)
		if (!std::isfinite(a[i])) return int(i / 3);
	return -1;
}

/// First node of `a` that is not finite or beyond BT_LARGE_FLOAT (1e18 with float btScalar), or -1.
/// Such a state is an exploded body: the double state may still be finite, but Bullet's
/// broadphase (float AABBs, BT_LARGE_FLOAT as its infinity) can no longer handle it.
int firstExplodedNode(const Eigen::VectorXd& a)
{
	const double limit = double(BT_LARGE_FLOAT);
	if (a.allFinite() && (a.size() == 0 || a.cwiseAbs().maxCoeff() <= limit)) return -1;
	for (Eigen::Index i = 0; i < a.size(); ++i)
		if (!(std::abs(a[i]) <= limit)) return int(i / 3);
	return -1;
}
}  // namespace

btFemBody::btFemBody(const btFemTetMesh& mesh, const btFemMaterial& material) : btFemBody(btFemSharedSettings::create(mesh, material)) {}

btFemBody::btFemBody(std::shared_ptr<const btFemSharedSettings> shared) : m_shared(std::move(shared))
{
	if (!m_shared) throw btFemError("btFemBody: null shared settings");
	m_internalType = kFemInternalType;
	m_shape.reset(new btFemCollisionShape(this));
	setCollisionShape(m_shape.get());
	m_integrator.reset(new btFemImplicitIntegrator(*m_shared));
	static std::atomic<unsigned long> nextId{1};
	m_id = nextId++;
	initState();
}

btFemBody::~btFemBody()
{
	if (m_world) m_world->removeFemBody(this);
}

btFemBody* btFemBody::upcast(btCollisionObject* object)
{
	return object && object->getInternalType() == kFemInternalType ? static_cast<btFemBody*>(object) : nullptr;
}

const btFemBody* btFemBody::upcast(const btCollisionObject* object)
{
	return object && object->getInternalType() == kFemInternalType ? static_cast<const btFemBody*>(object) : nullptr;
}

void btFemBody::initState()
{
	const int n = getNumNodes();
	m_positions.resize(3 * n);
	for (int i = 0; i < n; ++i) m_positions.segment<3>(3 * i) = m_shared->m_restPositions[size_t(i)];
	m_velocities.setZero(3 * n);
	m_persistentForces.setZero(3 * n);
	m_substepForces.setZero(3 * n);
	m_fixed.assign(size_t(n), 0);
	m_rotations.assign(m_shared->m_tets.size(), Eigen::Matrix3d::Identity());
	updateAabb();
}

void btFemBody::checkNode(int node, const char* what) const
{
	if (node < 0 || node >= getNumNodes())
	{
		std::ostringstream msg;
		msg << "btFemBody" << (m_name.empty() ? "" : " '" + m_name + "'") << "::" << what << ": node index " << node << " out of range [0, "
			<< getNumNodes() << ")";
		throw btFemError(msg.str());
	}
}

btVector3 btFemBody::getNodeRestPosition(int node) const
{
	checkNode(node, "getNodeRestPosition");
	return toBullet(m_shared->m_restPositions[size_t(node)]);
}

btScalar btFemBody::getNodeMass(int node) const
{
	checkNode(node, "getNodeMass");
	return btScalar(m_shared->m_nodeMass[size_t(node)]);
}

btVector3 btFemBody::getNodePosition(int node) const
{
	checkNode(node, "getNodePosition");
	return toBullet(m_positions.segment<3>(3 * node));
}

btVector3 btFemBody::getNodeVelocity(int node) const
{
	checkNode(node, "getNodeVelocity");
	return toBullet(m_velocities.segment<3>(3 * node));
}

void btFemBody::setNodePosition(int node, const btVector3& position)
{
	checkNode(node, "setNodePosition");
	requireFinite(position, m_name, "setNodePosition: position of node " + std::to_string(node));
	m_positions.segment<3>(3 * node) = toEigen(position);
	updateAabb();
}

void btFemBody::setNodeVelocity(int node, const btVector3& velocity)
{
	checkNode(node, "setNodeVelocity");
	requireFinite(velocity, m_name, "setNodeVelocity: velocity of node " + std::to_string(node));
	m_velocities.segment<3>(3 * node) = toEigen(velocity);
}

void btFemBody::setLinearVelocity(const btVector3& velocity)
{
	requireFinite(velocity, m_name, "setLinearVelocity: velocity");
	for (int i = 0; i < getNumNodes(); ++i) m_velocities.segment<3>(3 * i) = toEigen(velocity);
}

void btFemBody::setPositions(const Eigen::VectorXd& positions)
{
	if (positions.size() != m_positions.size() || !positions.allFinite())
		throw btFemError("btFemBody::setPositions: expected " + std::to_string(m_positions.size()) + " finite values");
	m_positions = positions;
	updateAabb();
}

void btFemBody::setVelocities(const Eigen::VectorXd& velocities)
{
	if (velocities.size() != m_velocities.size() || !velocities.allFinite())
		throw btFemError("btFemBody::setVelocities: expected " + std::to_string(m_velocities.size()) + " finite values");
	m_velocities = velocities;
}

void btFemBody::transform(const btTransform& t)
{
	const btQuaternion q = t.getRotation();
	Eigen::Quaterniond rotation(double(q.w()), double(q.x()), double(q.y()), double(q.z()));
	if (!(rotation.norm() > 0) || !std::isfinite(rotation.norm())) throw btFemError("btFemBody::transform: rotation is not a valid rotation");
	rotation.normalize();  // in double, so the placed rest shape carries no strain
	const Eigen::Matrix3d R = rotation.toRotationMatrix();
	const Eigen::Vector3d offset = toEigen(t.getOrigin());
	if (!offset.allFinite()) throw btFemError("btFemBody::transform: translation is not finite");
	for (int i = 0; i < getNumNodes(); ++i)
	{
		m_positions.segment<3>(3 * i) = R * m_positions.segment<3>(3 * i) + offset;
		m_velocities.segment<3>(3 * i) = R * m_velocities.segment<3>(3 * i);
	}
	for (Eigen::Matrix3d& r : m_rotations) r = R * r;
	updateAabb();
}

void btFemBody::fixNode(int node)
{
	checkNode(node, "fixNode");
	for (const btFemAttachment& a : m_attachments)
		if (a.m_node == node)
			throw btFemError("btFemBody" + (m_name.empty() ? std::string() : " '" + m_name + "'") + "::fixNode: node " + std::to_string(node) +
							 " is attached to a rigid body; a node cannot both be fixed and move with it");
	m_fixed[size_t(node)] = 1;
	m_velocities.segment<3>(3 * node).setZero();
}

void btFemBody::unfixNode(int node)
{
	checkNode(node, "unfixNode");
	m_fixed[size_t(node)] = 0;
}

bool btFemBody::isNodeFixed(int node) const
{
	checkNode(node, "isNodeFixed");
	return m_fixed[size_t(node)] != 0;
}

int btFemBody::fixNodesInAabb(const btVector3& aabbMin, const btVector3& aabbMax)
{
	int count = 0;
	for (int i = 0; i < getNumNodes(); ++i)
	{
		const btVector3 p = getNodePosition(i);
		if (p.x() >= aabbMin.x() && p.y() >= aabbMin.y() && p.z() >= aabbMin.z() && p.x() <= aabbMax.x() && p.y() <= aabbMax.y() &&
			p.z() <= aabbMax.z())
		{
			fixNode(i);
			++count;
		}
	}
	return count;
}

void btFemBody::attachNodeToRigidBody(int node, btRigidBody* body)
{
	checkNode(node, "attachNodeToRigidBody");
	const std::string who = "btFemBody" + (m_name.empty() ? std::string() : " '" + m_name + "'") + "::attachNodeToRigidBody: ";
	if (!body) throw btFemError(who + "the rigid body of node " + std::to_string(node) + " is null");
	if (m_fixed[size_t(node)]) throw btFemError(who + "node " + std::to_string(node) + " is fixed; a fixed node cannot also move with a rigid body");
	btFemAttachment a;
	a.m_node = node;
	a.m_rigidBody = body;
	a.m_localPoint = body->getCenterOfMassTransform().inverse() * getNodePosition(node);
	auto same = std::find_if(m_attachments.begin(), m_attachments.end(), [&](const btFemAttachment& o) { return o.m_node == node; });
	if (same != m_attachments.end())
		*same = a;
	else
		m_attachments.push_back(a);
	// Like btSoftBody's anchors: the attached nodes sit in or on the rigid shape, and contact
	// between the two would fight the attachment.
	setIgnoreCollisionCheck(body, true);
	body->setIgnoreCollisionCheck(this, true);
}

int btFemBody::attachNodesInAabbToRigidBody(const btVector3& aabbMin, const btVector3& aabbMax, btRigidBody* body)
{
	int count = 0;
	for (int i = 0; i < getNumNodes(); ++i)
	{
		const btVector3 p = getNodePosition(i);
		if (p.x() >= aabbMin.x() && p.y() >= aabbMin.y() && p.z() >= aabbMin.z() && p.x() <= aabbMax.x() && p.y() <= aabbMax.y() &&
			p.z() <= aabbMax.z())
		{
			attachNodeToRigidBody(i, body);
			++count;
		}
	}
	if (count == 0)
	{
		btVector3 lo, hi;
		getAabb(lo, hi);
		std::ostringstream msg;
		msg << "btFemBody" << (m_name.empty() ? "" : " '" + m_name + "'") << "::attachNodesInAabbToRigidBody: no node lies in the box [" << aabbMin.x() << ", "
			<< aabbMin.y() << ", " << aabbMin.z() << "] - [" << aabbMax.x() << ", " << aabbMax.y() << ", " << aabbMax.z() << "] (the body spans [" << lo.x()
			<< ", " << lo.y() << ", " << lo.z() << "] - [" << hi.x() << ", " << hi.y() << ", " << hi.z() << "])";
		throw btFemError(msg.str());
	}
	return count;
}

int btFemBody::detachFromRigidBody(btRigidBody* body)
{
	const size_t before = m_attachments.size();
	m_attachments.erase(std::remove_if(m_attachments.begin(), m_attachments.end(), [&](const btFemAttachment& a) { return a.m_rigidBody == body; }),
						m_attachments.end());
	if (body && m_attachments.size() != before)
	{
		setIgnoreCollisionCheck(body, false);
		body->setIgnoreCollisionCheck(this, false);
	}
	return int(before - m_attachments.size());
}

int btFemBody::getNumFixedNodes() const
{
	int count = 0;
	for (unsigned char f : m_fixed) count += f ? 1 : 0;
	return count;
}

void btFemBody::addNodeForce(int node, const btVector3& force)
{
	checkNode(node, "addNodeForce");
	requireFinite(force, m_name, "addNodeForce: force on node " + std::to_string(node));
	m_persistentForces.segment<3>(3 * node) += toEigen(force);
}

void btFemBody::addNodeForceForSubstep(int node, const btVector3& force)
{
	checkNode(node, "addNodeForceForSubstep");
	requireFinite(force, m_name, "addNodeForceForSubstep: force on node " + std::to_string(node));
	m_substepForces.segment<3>(3 * node) += toEigen(force);
}

void btFemBody::addAccelerationForSubstep(const btVector3& acceleration)
{
	requireFinite(acceleration, m_name, "addAccelerationForSubstep: acceleration");
	const Eigen::Vector3d a = toEigen(acceleration);
	for (int i = 0; i < getNumNodes(); ++i) m_substepForces.segment<3>(3 * i) += m_shared->m_nodeMass[size_t(i)] * a;
}

void btFemBody::clearForces()
{
	m_persistentForces.setZero();
	m_substepForces.setZero();
}

btScalar btFemBody::getVolume() const
{
	double volume = 0;
	for (const btFemTetRestData& t : m_shared->m_tets)
	{
		const Eigen::Vector3d p0 = m_positions.segment<3>(3 * t.m_nodes[0]);
		volume += (m_positions.segment<3>(3 * t.m_nodes[1]) - p0).dot((m_positions.segment<3>(3 * t.m_nodes[2]) - p0).cross(m_positions.segment<3>(3 * t.m_nodes[3]) - p0));
	}
	return btScalar(volume / 6);
}

void btFemBody::computeTetEnergies(std::vector<double>& energies) const
{
	std::vector<Eigen::Matrix3d> rotations = m_rotations;
	m_integrator->updateRotations(m_positions, rotations);
	energies.resize(m_shared->m_tets.size());
	for (size_t e = 0; e < m_shared->m_tets.size(); ++e)
	{
		const btFemTetRestData& t = m_shared->m_tets[e];
		const Eigen::Matrix3d F = btFemTetKernels::deformationGradient(t, m_positions);
		energies[e] = btFemTetKernels::tetEnergy(t, rotations[e], F);
	}
}

btScalar btFemBody::getElasticEnergy() const
{
	std::vector<double> energies;
	computeTetEnergies(energies);
	double sum = 0;
	for (double e : energies) sum += e;
	return btScalar(sum);
}

btScalar btFemBody::getKineticEnergy() const
{
	double sum = 0;
	for (int i = 0; i < getNumNodes(); ++i) sum += 0.5 * m_shared->m_nodeMass[size_t(i)] * m_velocities.segment<3>(3 * i).squaredNorm();
	return btScalar(sum);
}

btVector3 btFemBody::getCenterOfMass() const
{
	Eigen::Vector3d sum = Eigen::Vector3d::Zero();
	for (int i = 0; i < getNumNodes(); ++i) sum += m_shared->m_nodeMass[size_t(i)] * m_positions.segment<3>(3 * i);
	return toBullet(sum / m_shared->m_totalMass);
}

btVector3 btFemBody::getLinearMomentum() const
{
	Eigen::Vector3d sum = Eigen::Vector3d::Zero();
	for (int i = 0; i < getNumNodes(); ++i) sum += m_shared->m_nodeMass[size_t(i)] * m_velocities.segment<3>(3 * i);
	return toBullet(sum);
}

void btFemBody::computeElasticForces(Eigen::VectorXd& forces) const
{
	std::vector<Eigen::Matrix3d> rotations = m_rotations;
	m_integrator->updateRotations(m_positions, rotations);
	m_integrator->elasticForces(m_positions, rotations, forces);
}

std::vector<btVector3> btFemBody::computeElasticForces() const
{
	Eigen::VectorXd forces;
	computeElasticForces(forces);
	std::vector<btVector3> out(static_cast<size_t>(getNumNodes()));
	for (int i = 0; i < getNumNodes(); ++i) out[size_t(i)] = toBullet(forces.segment<3>(3 * i));
	return out;
}

void btFemBody::getAabb(btVector3& aabbMin, btVector3& aabbMax) const
{
	aabbMin = m_aabbMin;
	aabbMax = m_aabbMax;
}

void btFemBody::updateAabb()
{
	if (m_positions.size() == 0) return;
	Eigen::Vector3d lo = m_positions.segment<3>(0), hi = lo;
	for (int i = 1; i < getNumNodes(); ++i)
	{
		lo = lo.cwiseMin(m_positions.segment<3>(3 * i));
		hi = hi.cwiseMax(m_positions.segment<3>(3 * i));
	}
	m_aabbMin = toBullet(lo);
	m_aabbMax = toBullet(hi);
}

void btFemBody::setVolumeConstraint(bool enabled, int numRegions, double tolerance)
{
	if (!enabled)
		m_volumeConstraint.reset();
	else
		m_volumeConstraint.reset(new btFemVolumeConstraint(*m_shared, numRegions, tolerance));
	m_volumeRegions = numRegions;
	m_volumeTolerance = tolerance;
}

std::vector<int> btFemBody::computePieceTetCounts() const { return btFemComponentTetCounts(getMesh().getTets(), getNumNodes()); }

bool btFemBody::canFracture() const
{
	for (const btFemTetRestData& t : m_shared->m_tets)
		if (t.m_toughness > 0) return true;
	return false;
}

namespace
{
/// `a` (3 a node) grown to `total` nodes: copies take their source's values, or zero.
void growNodeVector(Eigen::VectorXd& a, int numNodes, const std::vector<int>& copiedFrom, bool copyValues)
{
	a.conservativeResize(3 * (numNodes + Eigen::Index(copiedFrom.size())));
	for (size_t k = 0; k < copiedFrom.size(); ++k)
	{
		const Eigen::Index to = 3 * (numNodes + Eigen::Index(k));
		if (copyValues)
			a.segment<3>(to) = a.segment<3>(3 * copiedFrom[k]);
		else
			a.segment<3>(to).setZero();
	}
}
}  // namespace

void btFemBody::replaceTopology(const std::vector<btFemTetMesh::Tet>& tets, const std::vector<int>& copiedFrom)
{
	const int n = getNumNodes();
	std::vector<btVector3> nodes = getMesh().getNodes();
	for (int source : copiedFrom) nodes.push_back(nodes[size_t(source)]);
	const btFemTetMesh mesh = btFemTetMesh::fromArrays(nodes, tets, getMesh().getSource());
	m_shared = btFemSharedSettings::create(mesh, m_shared->m_materials, m_shared->m_tetMaterial);
	growNodeVector(m_positions, n, copiedFrom, true);
	growNodeVector(m_velocities, n, copiedFrom, true);
	growNodeVector(m_persistentForces, n, copiedFrom, false);
	growNodeVector(m_substepForces, n, copiedFrom, false);
	if (m_stepForces.size() == 3 * n) growNodeVector(m_stepForces, n, copiedFrom, false);
	const size_t numAttachments = m_attachments.size();
	for (size_t k = 0; k < copiedFrom.size(); ++k)
	{
		m_fixed.push_back(m_fixed[size_t(copiedFrom[k])]);
		for (size_t a = 0; a < numAttachments; ++a)
			if (m_attachments[a].m_node == copiedFrom[k])
			{
				btFemAttachment copy = m_attachments[a];
				copy.m_node = n + int(k);
				m_attachments.push_back(copy);
			}
	}
	// The saved state is the one a fault goes back to: the split has happened, so it is this one.
	m_savedPositions = m_positions;
	m_savedVelocities = m_velocities;
	m_savedRotations = m_rotations;
	m_integrator.reset(new btFemImplicitIntegrator(*m_shared));
	if (m_volumeConstraint) m_volumeConstraint.reset(new btFemVolumeConstraint(*m_shared, m_volumeRegions, m_volumeTolerance));
	updateAabb();
}

void btFemBody::stepDynamics(double h, const btVector3& gravity)
{
	prepareStep(h, gravity);
	solveUnconstrained(h);
	commitStep(h, m_integrator->getDeltaV());
	projectVolume(nullptr);
}

void btFemBody::prepareStep(double h, const btVector3& gravity, bool updateRotations)
{
	if (!(h > 0) || !std::isfinite(h)) throw btFemError("btFemBody::stepDynamics: time step " + std::to_string(h) + " must be finite and > 0");
	m_stepForces = m_persistentForces + m_substepForces;
	m_stepGravity = gravity;
	m_stats.m_relinearisations = 0;
	btFemBodyStateView state{m_positions, m_velocities, m_stepForces, m_fixed, m_rotations};
	m_integrator->prepare(state, h, toEigen(gravity), m_solverSettings, m_stats, updateRotations);
}

void btFemBody::solveUnconstrained(double h)
{
	startFromTrend(h);
	solveFromStart(h);
}

void btFemBody::startFromTrend(double h)
{
	m_integrator->startFromTrend(h, m_solverSettings);
	m_stats.m_cgIterations = 0;
	m_stats.m_solveSeconds = 0;
}

void btFemBody::solveFromStart(double h)
{
	btFemBodyStateView state{m_positions, m_velocities, m_stepForces, m_fixed, m_rotations};
	m_integrator->solveFromStart(state, h, m_solverSettings, m_stats);
	m_integrator->refineNonlinear(state, h, toEigen(m_stepGravity), m_solverSettings, m_stats);
}

void btFemBody::relinearise(double h, const Eigen::VectorXd& x1)
{
	btFemBodyStateView state{m_positions, m_velocities, m_stepForces, m_fixed, m_rotations};
	m_integrator->relinearise(state, x1, h, toEigen(m_stepGravity), m_solverSettings, m_stats);
	++m_stats.m_relinearisations;
}

void btFemBody::commitStep(double h, const Eigen::VectorXd& deltaV)
{
	btFemBodyStateView state{m_positions, m_velocities, m_stepForces, m_fixed, m_rotations};
	btFemImplicitIntegrator::commit(state, h, deltaV);
	if (&deltaV != &m_integrator->getDeltaV()) m_integrator->setDeltaV(deltaV);
	m_substepForces.setZero();
	updateAabb();
}

void btFemBody::projectVolume(const std::vector<unsigned char>* heldNodes, bool inStepMetric)
{
	m_stats.m_constraintSeconds = 0;
	if (!m_volumeConstraint)
	{
		m_stats.m_volumeError = std::abs(getVolume() / m_shared->m_restVolume - 1);
		return;
	}
	if (heldNodes && heldNodes->size() != m_fixed.size())
		throw btFemError("btFemBody::projectVolume: body '" + m_name + "': held-node mask has " + std::to_string(heldNodes->size()) + " entries for " +
						 std::to_string(m_fixed.size()) + " nodes");
	const auto start = std::chrono::steady_clock::now();
	if (heldNodes)
	{
		std::vector<unsigned char> held = m_fixed;
		for (size_t i = 0; i < held.size(); ++i) held[i] = held[i] || (*heldNodes)[i];
		m_stats.m_volumeError = m_volumeConstraint->project(m_positions, m_velocities, held, inStepMetric ? &m_integrator->getMatrix() : nullptr);
	}
	else
		m_stats.m_volumeError = m_volumeConstraint->project(m_positions, m_velocities, m_fixed, inStepMetric ? &m_integrator->getMatrix() : nullptr);
	m_stats.m_constraintSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
	updateAabb();
}

btFemStaticResult btFemBody::solveStatic(const btVector3& gravity, const btFemStaticSettings& settings)
{
	if (getNumFixedNodes() == 0) throw btFemError("btFemBody::solveStatic: body '" + m_name + "' has no fixed nodes, so no static equilibrium exists");
	btFemBodyStateView state{m_positions, m_velocities, m_persistentForces, m_fixed, m_rotations};
	const btFemStaticResult result = m_integrator->solveStatic(state, toEigen(gravity), settings);
	m_velocities.setZero();
	updateAabb();
	return result;
}

int btFemBody::findNonFiniteStateNode() const
{
	const int p = firstExplodedNode(m_positions), v = firstExplodedNode(m_velocities);
	return p < 0 ? v : (v < 0 ? p : std::min(p, v));
}

int btFemBody::findNonFiniteForceNode() const
{
	// Each term is finite (addNodeForce* reject non-finite input), so only their sum can overflow.
	if ((m_persistentForces + m_substepForces).allFinite()) return -1;
	return firstNonFiniteNode(m_persistentForces + m_substepForces);
}

void btFemBody::saveState()
{
	m_savedPositions = m_positions;
	m_savedVelocities = m_velocities;
	m_savedRotations = m_rotations;
}

void btFemBody::restoreSavedState()
{
	if (m_savedPositions.size() != m_positions.size()) throw btFemError("btFemBody::restoreSavedState: body '" + m_name + "' has no saved state");
	m_positions = m_savedPositions;
	m_velocities = m_savedVelocities;
	m_rotations = m_savedRotations;
	// The integrator keeps the last velocity change as CG's warm start: a fresh one forgets it.
	m_integrator.reset(new btFemImplicitIntegrator(*m_shared));
	m_substepForces.setZero();
	updateAabb();
}

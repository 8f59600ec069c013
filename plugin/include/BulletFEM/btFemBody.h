#ifndef BT_FEM_BODY_H
#define BT_FEM_BODY_H

#include "btFemAttachment.h"
#include "btFemMaterial.h"
#include "btFemSharedSettings.h"
#include "btFemSolverSettings.h"
#include "btFemTetMesh.h"

#include <BulletCollision/CollisionDispatch/btCollisionObject.h>
#include <LinearMath/btTransform.h>
#include <Eigen/Core>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

class btFemCollisionShape;
class btRigidBody;
class btFemDynamicsWorld;
class btFemImplicitIntegrator;
class btFemVolumeConstraint;

/// A corotational (stiffness-warped) tetrahedral FEM body living in a btFemDynamicsWorld.
///
/// It is a btCollisionObject whose world transform stays the identity: node positions are in
/// world coordinates. Where code written for btRigidBody reads getWorldTransform(), read
/// getCenterOfMassTransform() (centre of mass and best-fit rotation) instead. Its AABB follows the nodes so that Bullet's broadphase pairs it with others.
/// State is kept in double precision in flat arrays (3 doubles a node); the Bullet-facing
/// accessors convert to btScalar.
///
/// Fixed nodes are kinematic: the solver never changes them, but setNodePosition /
/// setNodeVelocity on a fixed node prescribes its motion (a moving clamp).
class btFemBody : public btCollisionObject
{
public:
	btFemBody(const btFemTetMesh& mesh, const btFemMaterial& material);
	explicit btFemBody(std::shared_ptr<const btFemSharedSettings> shared);
	/// Leaves its btFemDynamicsWorld if it is still in one, so a body may be destroyed before
	/// the world that holds it (the world keeps no dangling pointer).
	~btFemBody() override;
	btFemBody(const btFemBody&) = delete;
	btFemBody& operator=(const btFemBody&) = delete;

	/// The btFemBody behind a collision object, or nullptr.
	static btFemBody* upcast(btCollisionObject* object);
	static const btFemBody* upcast(const btCollisionObject* object);

	// ---- rest data ----
	const btFemSharedSettings& getSharedSettings() const { return *m_shared; }
	const std::shared_ptr<const btFemSharedSettings>& getSharedSettingsPtr() const { return m_shared; }
	const btFemTetMesh& getMesh() const { return m_shared->m_mesh; }
	int getNumNodes() const { return int(m_shared->m_nodeMass.size()); }
	int getNumTets() const { return int(m_shared->m_tets.size()); }
	btVector3 getNodeRestPosition(int node) const;
	btScalar getNodeMass(int node) const;
	btScalar getTotalMass() const { return btScalar(m_shared->m_totalMass); }
	btScalar getRestVolume() const { return btScalar(m_shared->m_restVolume); }

	// ---- state ----
	btVector3 getNodePosition(int node) const;
	btVector3 getNodeVelocity(int node) const;
	void setNodePosition(int node, const btVector3& position);
	void setNodeVelocity(int node, const btVector3& velocity);
	/// Sets every node's velocity (a rigid launch).
	void setLinearVelocity(const btVector3& velocity);
	/// Applies a rigid transform to the current node positions (rotates velocities too).
	/// The rotation is re-orthonormalised in double precision so a rigid placement causes no strain.
	void transform(const btTransform& transform);

	/// Flat double-precision state, 3 entries a node (x0 y0 z0 x1 ...). For solvers and tests.
	const Eigen::VectorXd& getPositions() const { return m_positions; }
	const Eigen::VectorXd& getVelocities() const { return m_velocities; }
	void setPositions(const Eigen::VectorXd& positions);
	void setVelocities(const Eigen::VectorXd& velocities);

	// ---- boundary conditions ----
	void fixNode(int node);
	void unfixNode(int node);
	bool isNodeFixed(int node) const;
	/// Fixes every node inside the box (rest or current position: current); returns how many.
	int fixNodesInAabb(const btVector3& aabbMin, const btVector3& aabbMax);
	int getNumFixedNodes() const;
	const std::vector<unsigned char>& getFixedFlags() const { return m_fixed; }

	// ---- attachments to rigid bodies ----
	/// Ties `node` to `body` where the node is now: the node moves with the rigid body and the
	/// rigid body feels this body's force on it, two-way inside the world's contact solve (with the
	/// rigid body's Bullet joints, so a soft body can hang from a hinged rigid one at any mass
	/// ratio). The two no longer collide with each other (Bullet's setIgnoreCollisionCheck).
	/// Re-attaching a node moves its attachment. Throws btFemError for a bad node index, a null
	/// body, or a fixed node (the application holds it already).
	void attachNodeToRigidBody(int node, btRigidBody* body);
	/// Attaches every node inside the box (current positions); returns how many. Throws
	/// btFemError, naming the box and the body's extent, when no node lies inside.
	int attachNodesInAabbToRigidBody(const btVector3& aabbMin, const btVector3& aabbMax, btRigidBody* body);
	/// Removes every attachment to `body` (call it before deleting the rigid body); returns how many.
	int detachFromRigidBody(btRigidBody* body);
	const std::vector<btFemAttachment>& getAttachments() const { return m_attachments; }

	// ---- forces ----
	/// Adds a force that acts in every substep until clearForces() (called at the end of
	/// stepSimulation), like btRigidBody::applyForce.
	void addNodeForce(int node, const btVector3& force);
	/// Adds a force that acts only in the next substep (for btActionInterface controllers that
	/// run every substep, such as the path follower).
	void addNodeForceForSubstep(int node, const btVector3& force);
	/// Adds m_i * a to every node for the next substep (a uniform acceleration).
	void addAccelerationForSubstep(const btVector3& acceleration);
	void clearForces();

	// ---- measures ----
	btScalar getVolume() const;
	btScalar getElasticEnergy() const;
	btScalar getKineticEnergy() const;
	btVector3 getCenterOfMass() const;
	/// The body seen as a rigid body, like btRigidBody::getCenterOfMassTransform(): origin at
	/// the current centre of mass, basis the rotation of the affine map that best fits the rest
	/// shape onto the current one (mass-weighted least squares; a stretch is no rotation). It
	/// maps an offset from the rest centre of mass
	/// to world space; a body placed by transform(T) reads T back while undeformed if its rest
	/// centre of mass is at the origin. (getWorldTransform() is the identity, see above.)
	btTransform getCenterOfMassTransform() const;
	btVector3 getLinearMomentum() const;
	/// Per-tet corotated strain energy at the current positions (J).
	void computeTetEnergies(std::vector<double>& energies) const;
	/// Elastic node forces -R K (R^T x - x0) at the current positions, 3 doubles a node.
	void computeElasticForces(Eigen::VectorXd& forces) const;
	std::vector<btVector3> computeElasticForces() const;
	void getAabb(btVector3& aabbMin, btVector3& aabbMax) const;

	// ---- volume preservation ----
	/// Keeps the volume of `numRegions` spatially compact tet groups (1 = the whole body) within
	/// `tolerance` (relative) of rest after every substep, by a mass-weighted projection of
	/// positions and of the velocity component that would change the volume.
	void setVolumeConstraint(bool enabled, int numRegions = 1, double tolerance = 1e-3);
	bool isVolumeConstraintEnabled() const { return m_volumeConstraint != nullptr; }

	// ---- solver ----
	btFemSolverSettings& getSolverSettings() { return m_solverSettings; }
	const btFemSolverSettings& getSolverSettings() const { return m_solverSettings; }
	const btFemStepStats& getLastStepStats() const { return m_stats; }
	/// One implicit substep of length h under `gravity`, then the volume constraint: for using a
	/// body without a world (no contact). Consumes the substep forces.
	void stepDynamics(double h, const btVector3& gravity);
	/// Static equilibrium under gravity plus the persistent node forces (fixed nodes held).
	btFemStaticResult solveStatic(const btVector3& gravity, const btFemStaticSettings& settings = btFemStaticSettings());

	// ---- fracture (issue 36, btFemFracture.h) ----
	/// Whether some tet's material has a toughness (> 0): the world checks this body for fracture.
	bool canFracture() const;
	/// Separations this body has had (each a btFemFractureEvent in its world's list).
	int getNumFractures() const { return m_numFractures; }
	/// Its connected pieces (1 until a crack goes right through). The pieces stay one body: one
	/// mesh, one set of nodes; contact, metrics and rendering see every piece's boundary.
	int getNumComponents() const { return m_numComponents; }
	/// The number of tets of each piece, largest first (one entry until a crack goes through).
	std::vector<int> computePieceTetCounts() const;
	/// The pairs of tets (lower index first) whose shared face has been cut so far.
	const std::set<std::pair<int, int>>& getCutFaces() const { return m_cutFaces; }

	void setName(const std::string& name) { m_name = name; }
	const std::string& getName() const { return m_name; }

	/// Per-tet rotations of the last substep (warm start of the polar decomposition).
	const std::vector<Eigen::Matrix3d>& getTetRotations() const { return m_rotations; }

	/// The world this body is in, or nullptr (set by btFemDynamicsWorld::addFemBody).
	btFemDynamicsWorld* getFemWorld() const { return m_world; }

	/// Stable id, unique in the process and increasing with creation order: contact data and
	/// sort orders are keyed by it, never by address.
	unsigned long getId() const { return m_id; }

private:
	friend class btFemDynamicsWorld;  // keeps m_world in step with its body list
	friend struct btFemBodyAccess;    // the substep's stages and the tests (plugin/src/btFemBodyAccess.h)

	// ---- world-only (reached through btFemBodyAccess) ----
	/// Recomputes the node AABB (the world calls it after every substep).
	void updateAabb();
	/// Rotations, forces and the backward Euler system of the next substep at the current state.
	void prepareStep(double h, const btVector3& gravity, bool updateRotations = true);
	/// Solves that system for the body alone (no contact) into the integrator's getDeltaV(),
	/// re-linearised at its own solution while rotations lag (btFemSolverSettings::m_maxRotationLag).
	void solveUnconstrained(double h);
	/// solveUnconstrained in two parts: the warm start (the trend of the last solutions) into
	/// getDeltaV(), then the solve from it. A body whose step the contact solve will solve anyway
	/// stops after the first (btFemPredict).
	void startFromTrend(double h);
	void solveFromStart(double h);
	/// Re-linearises the substep's system at the positions x1 of a trial solution (the contact solve's iterate).
	void relinearise(double h, const Eigen::VectorXd& x1);
	/// v += dv, x += h v; dv becomes the next warm start; consumes the substep forces.
	void commitStep(double h, const Eigen::VectorXd& deltaV);
	/// Applies the volume constraint, if on. Nodes flagged in `heldNodes` (one entry per node: the
	/// nodes in contact) are held like fixed ones, so restoring volume does not undo contact.
	/// `inStepMetric`: correct in the step matrix's metric (btFemVolumeConstraint.h), else the mass metric.
	void projectVolume(const std::vector<unsigned char>* heldNodes = nullptr, bool inStepMetric = true);
	/// First node whose position or velocity is not finite or beyond BT_LARGE_FLOAT, or -1.
	int findNonFiniteStateNode() const;
	/// First node whose total external force of the next substep is not finite, or -1.
	int findNonFiniteForceNode() const;
	/// Remembers positions, velocities and rotations (the world calls it before every substep).
	void saveState();
	/// Goes back to the saved state and restarts the solver's warm start. btFemError if none saved.
	void restoreSavedState();

	/// After a fracture: the same tets over nodes some of which were split (node n + k of the new
	/// numbering copies node copiedFrom[k]). Rebuilds the rest data for this body alone (other
	/// bodies sharing the old one keep it) and carries every per-node state over to the copies: same
	/// position and velocity (momentum is kept), same fixed flag and attachment; forces stay on the
	/// original node, so their sums do not change.
	void replaceTopology(const std::vector<btFemTetMesh::Tet>& tets, const std::vector<int>& copiedFrom);

	void checkNode(int node, const char* what) const;
	void initState();

	std::shared_ptr<const btFemSharedSettings> m_shared;      ///< immutable rest data
	std::unique_ptr<btFemCollisionShape> m_shape;             ///< broadphase proxy shape (AABB of the nodes)
	std::unique_ptr<btFemImplicitIntegrator> m_integrator;    ///< solver scratch buffers
	std::unique_ptr<btFemVolumeConstraint> m_volumeConstraint; ///< null when off
	Eigen::VectorXd m_positions;          ///< current node positions (3n)
	Eigen::VectorXd m_velocities;         ///< current node velocities (3n)
	Eigen::VectorXd m_persistentForces;   ///< forces until clearForces (3n)
	Eigen::VectorXd m_substepForces;      ///< forces of the next substep only (3n)
	Eigen::VectorXd m_stepForces;         ///< persistent + substep forces of the substep being solved (3n)
	std::vector<unsigned char> m_fixed;   ///< 1 for kinematic nodes
	std::vector<btFemAttachment> m_attachments; ///< nodes tied to rigid bodies, in the order attached
	std::vector<Eigen::Matrix3d> m_rotations; ///< per-tet rotation of the last substep
	Eigen::VectorXd m_savedPositions, m_savedVelocities;   ///< saveState(): state before the substep
	std::vector<Eigen::Matrix3d> m_savedRotations;         ///< saveState(): rotations before the substep
	btFemSolverSettings m_solverSettings; ///< CG settings
	btFemStepStats m_stats;               ///< last substep's statistics
	btVector3 m_aabbMin, m_aabbMax;       ///< node bounds
	btVector3 m_stepGravity{0, 0, 0};     ///< gravity of the substep being solved (prepareStep)
	std::string m_name;                   ///< for messages
	btFemDynamicsWorld* m_world = nullptr; ///< world holding the body, for the destructor to leave it
	unsigned long m_id = 0;               ///< stable id (creation order)
	int m_volumeRegions = 1;              ///< setVolumeConstraint's regions (rebuilt after a fracture)
	double m_volumeTolerance = 1e-3;      ///< and its tolerance
	std::set<std::pair<int, int>> m_cutFaces; ///< faces cut by fracture, as tet pairs
	int m_numFractures = 0;               ///< separations so far
	int m_numComponents = 1;              ///< connected pieces
};

#endif

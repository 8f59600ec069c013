#ifndef BT_FEM_CONTACT_SETTINGS_H
#define BT_FEM_CONTACT_SETTINGS_H

/// Settings of BulletFEM's contact stage (btFemContactSolver), read every substep.
///
/// Per-body material of contact comes from the btCollisionObject: getFriction() and
/// getRestitution() of each FEM body and rigid body. A pair combines them as Bullet does
/// (product), so the defaults (friction 0.5, restitution 0) give friction 0.25 and no bounce.
struct btFemContactSettings
{
	bool m_enabled = true;                ///< false: the world runs no FEM contact at all
	bool m_selfContact = false;           ///< vertex-face / edge-edge contact of a body with itself
	bool m_edgeEdge = true;               ///< edge-edge tests between FEM bodies (vertex-face is always on)
	bool m_rigidContact = true;           ///< FEM nodes against btRigidBody / static shapes in the world

	/// Gap the contact keeps between surfaces (m). <= 0: automatic, m_thicknessRatio times the
	/// smaller mean boundary edge length of the pair, so nodes stay strictly outside.
	double m_thickness = -1;
	double m_thicknessRatio = 0.01;       ///< automatic thickness / mean boundary edge length
	/// Contacts closer than thickness + slack count as touching (velocity stage, warm start).
	/// <= 0: equal to the thickness.
	double m_slack = -1;

	int m_maxOuterIterations = 6;         ///< detect -> project rounds per substep
	int m_positionIterations = 40;        ///< Gauss-Seidel sweeps of the position projection per round
	int m_velocityIterations = 12;        ///< Gauss-Seidel sweeps of the velocity (normal + friction) stage
	double m_positionTolerance = 1e-3;    ///< projection stops when every gap >= -tolerance * thickness

	/// A node that would need more correction than this fraction of its body's mean boundary edge
	/// length makes the pair roll back to the time of impact instead (a fast or tunnelling body keeps
	/// its shape rather than being squashed onto the surface).
	double m_rollbackRatio = 0.3;
	/// Pairs whose best-fit rigid motions approach faster than max(this, 3 |g| h) at the contact
	/// collide as bodies: a rigid-mode impulse with the pair's restitution (m/s).
	double m_impactVelocityThreshold = 0.2;
	/// Contact impulses of touching contacts are fed back as node forces into the next substep's
	/// implicit solve, so that resting reactions spread through the body (factor in [0, 1]).
	double m_warmStartFactor = 1.0;
	/// A fed-back contact force is capped so that, alone, it would move its contact point by at
	/// most this fraction of the contact's element size within the next step (f h^2 x the point's
	/// step compliance). A whole soft body stopped by a few contact nodes (a 2 kPa robot meeting a
	/// plate's rim with one edge) would otherwise get the body's momentum back as a force on
	/// those nodes and fling them out by metres. Resting loads are far below the cap.
	double m_warmStartReach = 0.5;
	/// Contact corrections move each node by 1 / diag of the implicit step's matrix
	/// (M (1 + h alpha) + (h^2 + h beta) K) instead of 1 / m: a stiff obstacle yields little to a
	/// soft body, as it would in a coupled solve. false: plain inverse-mass weighting.
	bool m_stiffnessWeighted = true;
	/// The last-resort revert of still-violated contacts acts only where the gap is violated by
	/// more than this fraction of the contact thickness (the surfaces are then close to touching).
	double m_fallbackViolation = 0.5;
	/// Experimental (docs/contact.md): load-carrying vertex-face and node-rigid contacts of a
	/// substep enter the next substep's implicit solve as contact springs on their softer side
	/// (btFemContactSpring), so that body deforms around them as a whole; false (default): their
	/// impulses are fed back as plain node forces.
	bool m_implicitContact = false;
	/// Spring stiffness of implicit contact: h^2 k = this x the contact point's step mass.
	double m_springRatio = 20;
};

/// What the contact stage did in the last substep.
struct btFemContactStats
{
	int m_numBodyPairs = 0;           ///< FEM-FEM and FEM-rigid pairs from the broadphase
	int m_numCandidates = 0;          ///< vertex-face + edge-edge + node-rigid candidates tested (last round)
	int m_numContacts = 0;            ///< contacts in the final set
	int m_numVertexFace = 0;          ///< of which vertex-face
	int m_numEdgeEdge = 0;            ///< of which edge-edge
	int m_numRigid = 0;               ///< of which FEM node against a rigid shape
	int m_numCcdHits = 0;             ///< contacts found by a continuous (crossing) test
	int m_outerIterations = 0;        ///< detect -> project rounds used
	int m_positionIterations = 0;     ///< Gauss-Seidel sweeps, all rounds
	int m_velocityIterations = 0;     ///< velocity sweeps
	int m_numRollbacks = 0;           ///< bodies rolled back to a time of impact
	int m_numImpacts = 0;             ///< body-level impacts (rigid-mode impulses)
	int m_numFallbackNodes = 0;       ///< nodes reverted to their start position as a last resort
	int m_numWarmStarted = 0;         ///< contacts that started from last substep's impulse
	double m_maxInitialViolation = 0; ///< worst gap violation the substep's motion produced, before any correction (m, >= 0)
	double m_maxResidual = 0;         ///< worst remaining gap violation after projection (m, >= 0)
	double m_seconds = 0;             ///< total time of the contact stage
	double m_detectSeconds = 0;       ///< broadphase + trees + narrow phase
	double m_solveSeconds = 0;        ///< projection + impacts + velocity stage
};

#endif

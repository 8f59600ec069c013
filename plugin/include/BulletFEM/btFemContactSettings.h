#ifndef BT_FEM_CONTACT_SETTINGS_H
#define BT_FEM_CONTACT_SETTINGS_H

/// Settings of BulletFEM's contact, which is part of every substep's implicit solve
/// (docs/contact.md): bodies in contact are solved together by Newton on their incremental
/// potential with a log barrier on every vertex-face and vertex-rigid distance and a CCD-bounded
/// line search, so no vertex ever crosses a surface.
///
/// Per-body friction comes from the btCollisionObject: getFriction() of each FEM body and rigid
/// object; a pair uses their product (Bullet's rule), so the defaults (0.5 each) give 0.25.
struct btFemContactSettings
{
	bool m_enabled = true;                ///< false: FEM bodies pass through everything
	bool m_rigidContact = true;           ///< FEM bodies against btRigidBody / static shapes in the world
	bool m_edgeEdge = true;               ///< edge-edge barrier terms between FEM bodies (vertex-face is always on)
	/// A log barrier on every tet's volume ratio below 0.1 in the same solve, with the line search
	/// bounded so no tet inverts (docs/contact.md, "Inverted tets"). Corotated elements alone resist
	/// inversion with a finite energy: a stiff body pressing a soft one can flatten its tets
	/// through zero volume and end inside them without any vertex crossing a face.
	bool m_inversionBarrier = true;

	/// Barrier activation distance dhat (m): surfaces closer than this repel. <= 0: automatic,
	/// m_distanceRatio times the smaller mean boundary edge length of the pair.
	double m_distance = -1;
	double m_distanceRatio = 0.01;        ///< automatic dhat / mean boundary edge length
	/// Barrier stiffness kappa = this x (effective step mass of the pair) / h^2: at d = dhat / 2 the
	/// barrier is about as stiff as the inertia and elasticity it acts against.
	double m_barrierStiffness = 10.0;
	/// While the closest pair of a Newton solve is nearer than 1e-4 of its dhat and still closing,
	/// every barrier of the solve doubles its stiffness (IPC's adaptive kappa), up to 1e12 times
	/// the above: against the force of a stiff body far from rest (a half-inverted start) the
	/// barrier's equilibrium gap would otherwise fall below round-off and a solve at its
	/// iteration cap would close it (docs/contact.md, "Barrier stiffness under overload").
	bool m_adaptiveBarrierStiffness = true;

	/// A body solved in contact in the last substep starts the coupled solve from the trend of its
	/// last solutions without solving its own step first (the solve's minimiser does not depend
	/// on where it starts; the trend is the closer start in a lasting contact). It is solved alone
	/// after all if the broadphase then finds it no pair. false: every body's own step is solved.
	/// Only a body with a trend (two converged solves behind it) whose trend turns no tet beyond
	/// m_maxRotationLag starts from it (its own solve would re-linearise there). On by default
	/// since session 14: a landing bunny's step costs 43 % fewer instructions, and the stress
	/// cases fail on the same seeds with it as without (docs/contact.md, "Where a substep starts").
	bool m_startFromTrend = true;

	int m_maxNewtonIterations = 30;       ///< Newton iterations of the coupled solve per substep
	/// Newton stops when h |delta dv|_inf <= this x dhat (the next step would move no node by more
	/// than this fraction of the barrier band).
	double m_newtonTolerance = 0.01;
	int m_maxCgIterations = 400;          ///< PCG iterations per Newton direction
	double m_cgTolerance = 1e-4;          ///< PCG stops at |r| <= this x |grad| (inexact Newton)
	/// Each line-search step keeps every pair's distance above this fraction of its value at the
	/// start of the step (additive CCD), so a pair approaches a contact in geometric steps.
	double m_ccdKeep = 0.1;

	bool m_friction = true;               ///< Coulomb friction in the same solve (lagged per Newton iteration)
	/// Below this relative tangential speed (m/s) friction is a smooth viscous ramp (IPC's eps_v):
	/// resting contacts creep at most about this fast.
	double m_frictionVelocity = 1e-3;
};

/// What the contact solve did in the last substep.
struct btFemContactStats
{
	int m_numBodyPairs = 0;           ///< FEM-FEM and FEM-rigid pairs from the broadphase over the substep's motion
	int m_numBodiesInContact = 0;     ///< FEM bodies solved together
	int m_numCandidates = 0;          ///< most candidate barrier terms of one Newton iteration
	int m_numContacts = 0;            ///< barrier terms active (distance < dhat) at the end
	int m_numVertexFace = 0;          ///< of which FEM vertex against FEM face
	int m_numEdgeEdge = 0;            ///< of which FEM edge against FEM edge
	int m_numRigid = 0;               ///< of which against a rigid object
	int m_newtonIterations = 0;       ///< Newton iterations
	int m_cgIterations = 0;           ///< PCG iterations, all Newton iterations
	int m_lineSearchCuts = 0;         ///< halvings of the line search
	int m_candidateSearches = 0;      ///< candidate searches of the Newton solve (a step inside the last search's bounds reuses its set)
	int m_rounds = 0;                 ///< solves (a body that the solve moved near another body joins it and the solve repeats)
	int m_barrierStiffenings = 0;     ///< Newton iterations that doubled the barriers' stiffness (a pair closer than 1e-4 dhat and closing)
	bool m_converged = true;          ///< Newton reached its tolerance
	double m_minDistanceRatio = 1;    ///< smallest distance / dhat among the terms within dhat (> 0 always)
	int m_numRigidSurface = 0;        ///< of the rigid terms, a rigid shape's surface against an FEM face
	double m_maxKinematicLag = 0;     ///< how far (m) a swept kinematic body ended from its prescribed pose in the solve (it is then put there)
	int m_numAttachments = 0;         ///< attached nodes held in the solve (btFemBody::attachNodeToRigidBody)
	double m_maxAttachmentOffset = 0; ///< largest distance (m) of an attached node from its point on the rigid body at the end of the solve
	int m_numRigidRigid = 0;          ///< corner terms between two dynamic rigid bodies within dhat at the end (btFemRigidRigidTerm)
	int m_numJointRows = 0;           ///< bilateral rows of Bullet joints solved with the FEM bodies (btFemJointTerm)
	double m_maxJointError = 0;       ///< largest position error (m) of those rows' linear ones at the end of the solve
	double m_seconds = 0;             ///< contact stages in all: m_pairSeconds + m_solveSeconds
	double m_detectSeconds = 0;       ///< broadphase and candidate search
	double m_solveSeconds = 0;        ///< Newton (its candidate searches included)

	// Where the substep's time went (issue 33; femplan run --profile writes their sums over a run
	// as metrics.json's simulation.stages). The stage seconds do not overlap: the Newton ones
	// together are m_solveSeconds less its bookkeeping. Counts are over every round.
	double m_predictSeconds = 0;         ///< the bodies' own implicit solves (what the contact solve starts from)
	double m_pairSeconds = 0;            ///< broadphase pairs over the substep's motion
	double m_candidateSeconds = 0;       ///< Newton: candidate searches (surface refits, tree queries, primitive tests)
	double m_evaluateSeconds = 0;        ///< Newton: barrier, friction and constraint terms and the gradient
	double m_preconditionerSeconds = 0;  ///< Newton: factorisations, their low-rank updates, block-Jacobi builds
	double m_pcgSeconds = 0;             ///< Newton: PCG iterations
	double m_lineSearchSeconds = 0;      ///< Newton: CCD step bounds and the energy trials along each direction
	double m_relinearizeSeconds = 0;     ///< Newton: re-linearising bodies whose tets turned past m_maxRotationLag
	double m_constraintSeconds = 0;      ///< after the solve: volume projection (and a user contact stage)
	int m_newtonSolves = 0;              ///< coupled solves (one a round)
	int m_totalNewtonIterations = 0;     ///< Newton iterations over every round (m_newtonIterations: the last round's)
	int m_totalCgIterations = 0;         ///< PCG iterations over every round
	int m_factorizations = 0;            ///< factorisations of a group's Newton matrix
	int m_factorUpdates = 0;             ///< low-rank corrections of a kept factorisation (btFemLowRankUpdate)
	int m_lineSearchTrials = 0;          ///< energy evaluations along the Newton directions
	int m_ccdTests = 0;                  ///< primitive step bounds (CCD) computed
	int m_totalCandidateSearches = 0;    ///< candidate searches over every round
	int m_relinearizations = 0;          ///< bodies re-linearised inside Newton

	/// Adds the stage seconds and counts of another substep (a run's profile is their sum).
	void accumulate(const btFemContactStats& s)
	{
		m_seconds += s.m_seconds;
		m_detectSeconds += s.m_detectSeconds;
		m_solveSeconds += s.m_solveSeconds;
		m_predictSeconds += s.m_predictSeconds;
		m_pairSeconds += s.m_pairSeconds;
		m_candidateSeconds += s.m_candidateSeconds;
		m_evaluateSeconds += s.m_evaluateSeconds;
		m_preconditionerSeconds += s.m_preconditionerSeconds;
		m_pcgSeconds += s.m_pcgSeconds;
		m_lineSearchSeconds += s.m_lineSearchSeconds;
		m_relinearizeSeconds += s.m_relinearizeSeconds;
		m_constraintSeconds += s.m_constraintSeconds;
		m_newtonSolves += s.m_newtonSolves;
		m_totalNewtonIterations += s.m_totalNewtonIterations;
		m_totalCgIterations += s.m_totalCgIterations;
		m_factorizations += s.m_factorizations;
		m_factorUpdates += s.m_factorUpdates;
		m_lineSearchTrials += s.m_lineSearchTrials;
		m_ccdTests += s.m_ccdTests;
		m_totalCandidateSearches += s.m_totalCandidateSearches;
		m_relinearizations += s.m_relinearizations;
	}
};

#endif

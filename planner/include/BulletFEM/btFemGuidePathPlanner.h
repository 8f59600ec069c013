#ifndef BT_FEM_GUIDE_PATH_PLANNER_H
#define BT_FEM_GUIDE_PATH_PLANNER_H

#include "btFemDeformationField.h"
#include "btFemObstacleProbes.h"
#include "btFemObstacleShrinker.h"
#include "btFemPenaltyRegion.h"
#include "btFemRigidObstacle.h"
#include "btFemSheetCrossing.h"
#include "btFemShrunkObstacle.h"

#include <Eigen/Core>
#include <LinearMath/btVector3.h>
#include <memory>
#include <string>
#include <vector>

class btFemBody;
class btCollisionObject;
class btFemFreeSpace;
struct btFemRestPose;

/// How obstacles are shrunk for the guide path (issue 14). Heuristic: the paper's scaling toward the
/// centroid (btFemObstacleShrinker); Physical: FEM probes and an immovable core.
enum class btFemShrinkMethod { Heuristic, Physical };

/// What the optimizing planners minimise (issue 14). Length: the path length (the paper). Energy:
/// length + m_energyWeight x the deformation energy the path is predicted to cause
/// (btFemEnergyObjective, docs/planner.md).
enum class btFemPlanningObjective { Length, Energy };

/// Settings of btFemGuidePathPlanner.
struct btFemGuidePathSettings
{
	/// OMPL geometric planner by class name ("PRM", "PRMstar", "LazyPRM", "RRTConnect", "RRT",
	/// "RRTstar", "BITstar", "KPIECE1", "EST", ...; see btFemGuidePathPlanner::getAvailablePlanners).
	/// "PRM" and "PRMstar" run single-threaded and stop at the first roadmap connection, so a seed
	/// gives one path. Optimizing planners are stopped at their first solution (cost threshold
	/// infinite): the path is a guide, and the simplifier shortens it afterwards.
	std::string m_plannerName = "PRM";
	/// ompl::RNG seed, > 0: the same seed, scene and settings give the identical path.
	/// 0 leaves OMPL's clock-based seeding alone (not reproducible).
	unsigned int m_seed = 1;
	/// Wall-clock limit of the planner's search (s), > 0.
	double m_timeLimit = 1.0;
	/// Shortcut / vertex reduction with OMPL's PathSimplifier (every change is checked with the exact
	/// segment test, so the simplified path stays valid).
	bool m_simplify = true;
	/// Largest spacing of the returned waypoints (m): segments are subdivided for the follower.
	/// 0: 1/100 of the bounds diagonal; < 0: no interpolation (the simplified corners only).
	double m_interpolationStep = 0;
	/// The obstacle-shrinking heuristic.
	btFemShrinkParameters m_shrink;
	/// Heuristic: the paper's shrink toward the centroid (m_shrink). Physical: FEM probes of robot-sized
	/// pushes within m_physical's limits; the solid is the region no admissible push clears.
	btFemShrinkMethod m_shrinkMethod = btFemShrinkMethod::Physical;
	/// Limits and probes of the physical shrink.
	btFemPhysicalShrinkParameters m_physical;
	/// Lower OMPL's console output to warnings and errors while plan() runs (OMPL's default level
	/// prints every planner's progress); the previous level is restored afterwards.
	bool m_quietOmpl = true;
	/// Length (default: stop at the first path, as before) or Energy (optimize to the budget below).
	btFemPlanningObjective m_objective = btFemPlanningObjective::Length;
	/// Energy objective: metres of path a joule of predicted deformation energy is worth (m/J, >= 0).
	double m_energyWeight = 1.0;
	/// Energy objective with "PRMstar": milestones the deterministic roadmap grows to (>= 1) before
	/// its cheapest path is taken (a count, not a clock, so a seed gives one path).
	int m_energyMilestones = 200;
	/// Distance the path keeps from rigid obstacles and unshrinkable (shrink 0) FEM obstacles (m),
	/// so that the robot's body fits, not only its centre; < 0: the robot's bounding radius (largest
	/// node distance from the control node). Halved, then dropped, where no path keeps it.
	/// 0 (the default): none, the paper's point robot; a soft robot that squeezes through a gap
	/// narrower than itself (paper Fig. 2) would otherwise be sent round it.
	/// With the Physical shrink the cores are already regions of the robot's centre (they hold the
	/// robot's radius around material that cannot give), so they get no clearance on top, and the
	/// rigid obstacles, which cannot give at all, keep at least the robot's bounding radius (with
	/// the same fallback): the whole solid is then in the robot centre's space.
	double m_clearance = 0;

	/// Throws btFemError naming the bad field.
	void validate() const;
};

/// Why plan() did or did not find a path.
enum class btFemGuidePathStatus
{
	Found,
	InvalidStart, ///< start outside the bounds or inside a shrunk (solid) obstacle; reported before planning
	InvalidGoal,  ///< goal outside the bounds or inside a shrunk (solid) obstacle; reported before planning
	NoPath        ///< no path within the time limit ("no guide path in T s")
};

/// What plan() returns. When !found, `path` is empty: an invalid path is never returned.
struct btFemGuidePathResult
{
	bool found = false;
	btFemGuidePathStatus status = btFemGuidePathStatus::NoPath;
	std::vector<btVector3> path;  ///< waypoints from the start (the control point) to the goal
	double length = 0;            ///< length of `path` (m)
	double planningTime = 0;      ///< wall time of the whole plan() call: shrinking, search, simplification (s)
	std::string error;            ///< empty when found, otherwise what went wrong
	double predictedEnergy = 0;   ///< sum over obstacles of the largest energy (J) its field predicts along `path`
	double cost = 0;              ///< the objective's cost of `path` (m; the length for Length)
	double clearance = 0;         ///< distance kept from rigid and unshrinkable obstacles (m), after any fallback
	/// Physical (issue 31): the path keeps the robot's body off every thin sheet, edges included
	/// (the first search); false: only off their insides (the fallback, or no sheet edges at all).
	bool keptOffSheetEdges = false;
};

/// Guide path of a deformable robot among deformable obstacles (paper section III.A).
///
/// The robot is a point in ompl::base::RealVectorStateSpace(3) bounded by a scene box. Every
/// obstacle body is shrunk by btFemObstacleShrinker (softer and longer means more shrink), and a
/// point is valid when it is inside the bounds and outside every shrunk tet (btFemShrunkObstacle,
/// an exact test). Motions are checked exactly too (segment against tets), so no discretisation
/// resolution can let a path slip through a thin obstacle.
///
/// The obstacles are re-shrunk from their current node positions at every plan(); bodies are not
/// owned and must outlive the planner.
class btFemGuidePathPlanner
{
public:
	/// `obstacles` may contain the robot itself (it is skipped), so world.getFemBodies() can be passed.
	/// Throws btFemError for a null robot or obstacle, a robot with every node fixed, or empty bounds.
	btFemGuidePathPlanner(btFemBody* robot, const std::vector<btFemBody*>& obstacles, const btVector3& boundsMin,
						  const btVector3& boundsMax, const btFemGuidePathSettings& settings = btFemGuidePathSettings());
	~btFemGuidePathPlanner();
	btFemGuidePathPlanner(const btFemGuidePathPlanner&) = delete;
	btFemGuidePathPlanner& operator=(const btFemGuidePathPlanner&) = delete;

	// ---- settings (OMPL-style accessors) ----
	btFemGuidePathSettings& getSettings() { return m_settings; }
	const btFemGuidePathSettings& getSettings() const { return m_settings; }
	void setPlannerName(const std::string& name) { m_settings.m_plannerName = name; }
	void setSeed(unsigned int seed) { m_settings.m_seed = seed; }
	void setTimeLimit(double seconds) { m_settings.m_timeLimit = seconds; }
	void setShrinkParameters(const btFemShrinkParameters& parameters);
	/// Planner names plan() accepts.
	static std::vector<std::string> getAvailablePlanners();
	/// The optimizing ones among them: the planners the Energy objective accepts.
	static std::vector<std::string> getOptimizingPlanners();

	// ---- problem ----
	btFemBody* getRobot() const { return m_robot; }
	/// The robot node the path starts from (btFemControlNode::find at construction).
	int getControlNode() const { return m_controlNode; }
	btVector3 getControlPoint() const;
	const btVector3& getBoundsMin() const { return m_boundsMin; }
	const btVector3& getBoundsMax() const { return m_boundsMax; }

	/// Re-shrinks every obstacle from its current node positions (plan() does it first).
	void updateObstacles();
	/// The same, leaving out of the probes' cells those within the robot's (squeezed) radius of one
	/// of `exempt` (a start or goal where the robot's body fits: the robot is there, so the cells
	/// about it were predicted wrong, and the path must be able to leave it).
	void updateObstacles(const std::vector<Eigen::Vector3d>& exempt);
	int getNumObstacles() const { return int(m_shrunk.size()); }
	const btFemShrunkObstacle& getShrunkObstacle(int i) const { return *m_shrunk[size_t(i)]; }
	/// The predicted elastic energy of obstacle i about the robot's centre (same indexing as
	/// getShrunkObstacle). Physical: from the FEM probes (btFemProbeDeformationField). Throws
	/// btFemError when there is none (the heuristic gets its field on the energy-objective branch).
	const btFemDeformationField& getDeformationField(int i) const;
	/// The robot's bounding radius (m): the largest distance of a robot node from the control node.
	/// The physical shrink's default probe radius.
	double getRobotRadius() const { return m_robotRadius; }
	/// The robot body's half-width (m): the largest node distance from its centre of mass. The
	/// physical shrink's probe radius and the base of the distance it keeps (issue 31).
	double getBodyRadius() const { return m_bodyRadius; }
	/// Physical shrink (issue 31): the force the planner lets the robot push with (N): the follower's
	/// robot mass x a, capped by the robot's force limit (btFemPhysicalShrinkParameters::pushForce).
	double getPushForce() const { return m_pushForce; }
	/// Physical shrink: how far the robot itself can be squeezed per side against immovable
	/// material (m), and so the distance its centre keeps from it, getRobotRadius() - this.
	double getRobotSqueeze() const { return m_robotSqueeze; }
	/// The distance the path keeps from a rigid obstacle's surface whatever happens (m): physical,
	/// the robot's squeezed half-width (getBodyRadius() - getRobotSqueeze()); heuristic, 0 (its
	/// clearance is a preference that falls back to none). A solid that already stands for the
	/// robot's body (another robot's reach, btFemMultiRobotPlanner) is made this much smaller.
	double getRigidKeptDistance() const;
	/// Whether the robot's body, moved so that its control point is at p, keeps every node outside
	/// every obstacle's tets and every rigid obstacle (to 1e-3 of its radius): a start or goal in
	/// contact, not in penetration (issue 31).
	bool robotFitsAt(const btVector3& p) const;
	/// Physical shrink: the seconds the FEM probes of the current obstacles took when they were
	/// computed (the uncached cost; a cache hit costs nothing now). 0 for the heuristic.
	double getProbeComputeTime() const;
	/// Adds a rigid Bullet object (static plane, box, sphere, capsule, convex hull, ...) as a solid
	/// obstacle at its current pose: never shrunk. Throws btFemError for a shape without an inside
	/// (btFemRigidObstacle). Not owned; must outlive the planner.
	void addRigidObstacle(const btCollisionObject* object, const std::string& name);
	int getNumRigidObstacles() const { return int(m_rigid.size()); }
	const btFemRigidObstacle& getRigidObstacle(int i) const { return *m_rigid[size_t(i)]; }

	/// A ball the search keeps out of from now on (issue 14: where the robot stalled, so that the
	/// re-plan goes another way). Penalties accumulate until clearPenaltyRegions(). They are solid
	/// for the point robot, but never make a plan() invalid: a ball that holds the start or the
	/// goal is shrunk for that search until both lie outside it (and left out when that leaves
	/// nothing), so the path can still leave the stall point, only not through the ball.
	/// isPointFree() and the other queries below ignore penalties. Throws btFemError for a radius
	/// that is not > 0 or a centre that is not finite.
	void addPenaltyRegion(const btVector3& center, double radius);
	void clearPenaltyRegions() { m_penalties.clear(); }
	int getNumPenaltyRegions() const { return int(m_penalties.size()); }
	const btFemPenaltyRegion& getPenaltyRegion(int i) const { return m_penalties[size_t(i)]; }

	/// The distance obstacle i (m_shrunk, then m_rigid) keeps in the queries below (0 before a plan()).
	double keptDistance(size_t i) const;
	/// Inside the bounds and outside every shrunk and rigid obstacle (physical: with the distances
	/// the last plan() kept from their immovable material).
	bool isPointFree(const btVector3& p) const;
	/// Every point of the segment is free (exact).
	bool isSegmentFree(const btVector3& a, const btVector3& b) const;
	/// Every segment of a polyline is free.
	bool isPathFree(const std::vector<btVector3>& path) const;

	// ---- planning ----
	/// A path from the control point to `goal`.
	btFemGuidePathResult plan(const btVector3& goal);
	/// A path between two given points (the robot only sets the stiffness scale of the shrink).
	btFemGuidePathResult plan(const btVector3& start, const btVector3& goal);

private:
	/// The box minus every shrunk and rigid obstacle, as the search sees it.
	btFemFreeSpace freeSpace() const;
	/// Why a point is not free, or empty when it is.
	std::string describeBlocked(const btVector3& p, const std::vector<double>& inflation) const;
	/// preference: a search that may fail cheaply (the first of two; PRM: at most
	/// kPreferenceMilestones milestones, other planners a fifth of the time limit).
	btFemGuidePathResult search(const btVector3& start, const btVector3& goal, double clearance, bool preference = false) const;
	/// Physical (issue 31): whether the path has the robot's body push a thin sheet's edge (the
	/// centre within the squeezed half-width of it) and then, before it is clear of that sheet by
	/// twice that, come over the sheet's inside, where the pushed edge is carried or springs back.
	bool turnsBackOverAPushedSheet(const std::vector<btVector3>& path) const;
	/// Appends the pieces, carried by their tets' current nodes, to a solid's nodes and tets.
	static void placePieces(const btFemBody& obstacle, const std::vector<btFemTetPiece>& pieces, std::vector<Eigen::Vector3d>& nodes,
							std::vector<std::array<int, 4>>& tets);
	/// Per-obstacle inflation for a clearance: the clearance for rigid and unshrinkable obstacles,
	/// 0 for shrunk ones, each lowered so that neither start nor goal is inside (shrunk first, then rigid).
	std::vector<double> inflations(const btVector3& start, const btVector3& goal, double clearance) const;
	/// The penalty balls of one search, clipped to keep the start and the goal outside.
	std::vector<btFemPenaltyRegion> searchPenalties(const btVector3& start, const btVector3& goal) const;
	/// Obstacle `index`'s fixed nodes and those within the support distance of another obstacle
	/// (`asTheyAre`: every obstacle unshrunk) or of a rigid obstacle.
	std::vector<unsigned char> heldNodes(int index, const std::vector<std::unique_ptr<btFemShrunkObstacle>>& asTheyAre) const;
	/// The physical shrink's solid: the probes' core cells carried to the obstacle's current shape.
	/// Plus the held material (getHeldTets, getHeldPoints) at the obstacle's current nodes; cells
	/// closer than `exemptRadius` to a point of `exempt` are left out.
	std::unique_ptr<btFemShrunkObstacle> physicalCore(const btFemBody& obstacle, const btFemObstacleProbes& probes,
															 const std::vector<Eigen::Vector3d>& exempt, double exemptRadius);
	/// Every obstacle as it is (unshrunk, at its current nodes): what rests on what, and where the robot's body fits.
	std::vector<std::unique_ptr<btFemShrunkObstacle>> obstaclesAsTheyAre() const;
	/// The physical shrink's probe parameters with the robot's force and squeeze resolved.
	btFemPhysicalShrinkParameters resolvedPhysicalParameters() const;
	/// The physical shrink's robot radius: m_probeRadius if set, else the body radius.
	double physicalRadius() const;

	btFemBody* m_robot;                       ///< not owned
	std::vector<btFemBody*> m_obstacles;      ///< not owned, robot excluded
	btVector3 m_boundsMin, m_boundsMax;       ///< scene box
	btFemGuidePathSettings m_settings;        ///< planner, seed, limits, shrink
	double m_robotYoungsModulus;              ///< volume-weighted mean E of the robot (Pa)
	int m_controlNode;                        ///< robot node the path starts from
	std::vector<std::unique_ptr<btFemShrunkObstacle>> m_shrunk; ///< from the last updateObstacles()
	std::vector<std::unique_ptr<btFemDeformationField>> m_fields; ///< parallel to m_shrunk: predicted energy per obstacle
	double m_robotRadius = 0;                 ///< largest node distance from the control node at construction (m)
	double m_bodyRadius = 0;                  ///< largest node distance from the centre of mass at construction (m)
	double m_robotContactModulus = 0;         ///< volume-weighted E / (1 - nu^2) of the robot (Pa)
	double m_pushForce = 0;                   ///< physical: the push force the probes allow (N)
	double m_robotSqueeze = 0;                ///< physical: the robot's own give per side (m)
	std::vector<double> m_heldClearance;      ///< physical, parallel to m_shrunk: distance kept from held material (m)
	std::vector<double> m_keptDistances;      ///< physical: the distance each obstacle (m_shrunk, then m_rigid) keeps, from the last plan()
	bool m_startFits = false, m_goalFits = false; ///< physical, this plan(): the robot's body fits at the start / goal
	bool m_keepOffSheetEdges = false;             ///< physical, updateObstacles(): thin sheets' edge strips are solid too (the first search)
	std::vector<std::unique_ptr<btFemRigidObstacle>> m_rigid;   ///< rigid obstacles, never shrunk
	std::vector<btFemPenaltyRegion> m_penalties;                ///< addPenaltyRegion, solid for the search
};

#endif

#ifndef BULLETFEM_DEMOS_SCENE_DESCRIPTION_H
#define BULLETFEM_DEMOS_SCENE_DESCRIPTION_H

#include <BulletFEM/btFemMaterial.h>
#include <LinearMath/btVector3.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

/// How a body's mesh is made: a generator or a file.
struct SceneMesh
{
	std::string m_generator;               ///< "box", "sphere", "ring", or empty for a file
	btVector3 m_halfExtents{0.5f, 0.5f, 0.5f}; ///< box
	std::array<int, 3> m_cells{{4, 4, 4}}; ///< box cells
	double m_radius = 0.5;                 ///< sphere
	int m_resolution = 4;                  ///< sphere
	double m_innerRadius = 0.1;            ///< ring: radius of the hole (m)
	double m_outerRadius = 0.2;            ///< ring: outer radius (m)
	double m_halfThickness = 0.05;         ///< ring: half its extent along its axis, z (m)
	std::string m_file;                    ///< tet mesh file (any format btFemTetMesh::load reads), relative to the scene file
	double m_scale = 1;                    ///< uniform scale of a file mesh
};

/// An axis-aligned box of nodes to clamp (world coordinates after placement).
struct SceneFixedRegion
{
	btVector3 m_min, m_max; ///< corners
};

/// Path-follower settings (paper III.B).
struct SceneFollower
{
	double m_maxDistance = 0.05;    ///< d_max (m)
	double m_acceleration = 2.0;    ///< m/s^2
	double m_maxSpeed = 0.5;        ///< v_max (m/s)
	double m_goalTolerance = 0.02;  ///< m
};

/// What one robot can do (issue 17): the force it can apply and the strain it can withstand.
struct SceneRobotLimits
{
	double m_maxForce = HUGE_VAL;   ///< cap of the magnitude of the summed control force (N)
	double m_maxStrain = HUGE_VAL;  ///< RMS strain above which the follower backs off
};

/// Nodes of an FEM body attached to a rigid body ("bodies[i].attach", issue 32).
struct SceneAttachment
{
	std::string m_rigidBody;                  ///< name of a rigid body of the scene
	btVector3 m_min{0, 0, 0}, m_max{0, 0, 0}; ///< the nodes inside this box (placed positions, m) move with it
};

/// One FEM body.
struct SceneBody
{
	std::string m_name;                       ///< unique, used in metrics
	bool m_robot = false;                     ///< exactly one body is the robot
	SceneMesh m_mesh;                         ///< geometry
	btVector3 m_position{0, 0, 0};            ///< placement translation
	btVector3 m_rotationDegrees{0, 0, 0};     ///< placement rotation, XYZ Euler angles (degrees)
	btFemMaterial m_material;                 ///< elasticity, density, damping
	std::vector<SceneFixedRegion> m_fixed;    ///< clamped node regions
	std::vector<SceneAttachment> m_attach;    ///< node regions attached to rigid bodies
	double m_restitution = 0;                 ///< contact restitution in [0, 1]
	double m_friction = 0.3;                  ///< Coulomb friction coefficient
	bool m_volumeConstraint = true;           ///< keep volume with the constraint
	int m_volumeRegions = 1;                  ///< constraint regions
	btVector3 m_color{0.7f, 0.7f, 0.7f};      ///< render colour
	// Robots only (issue 17):
	bool m_hasGoal = false;                   ///< "goal" given on the body
	btVector3 m_goal{0, 0, 0};                ///< its own goal (else the top-level one)
	bool m_hasFollower = false;               ///< "follower" given on the body
	SceneFollower m_follower;                 ///< its own follower (else the top-level one)
	SceneRobotLimits m_limits;                ///< "limits"
};

/// The collision shape of a rigid body (its local frame; the body's pose places it).
struct SceneRigidShape
{
	std::string m_type;                        ///< "plane", "box", "sphere", "capsule" or "mesh"
	btVector3 m_normal{0, 1, 0};               ///< plane: unit normal; the solid is on the other side
	double m_offset = 0;                       ///< plane: normal . x = offset on the plane
	btVector3 m_halfExtents{0.5f, 0.5f, 0.5f}; ///< box
	double m_radius = 0.5;                     ///< sphere, capsule
	double m_height = 1;                       ///< capsule: distance between the two cap centres, along local y
	std::string m_file;                        ///< mesh: surface or tet mesh file, relative to the scene file; its convex hull collides
	double m_scale = 1;                        ///< mesh: uniform scale
};

/// One Bullet rigid body: static (mass 0), kinematic (mass 0, prescribed velocity) or dynamic.
struct SceneRigidBody
{
	std::string m_name;                        ///< unique among all bodies
	SceneRigidShape m_shape;                   ///< geometry
	double m_mass = 0;                         ///< kg; 0: static or kinematic
	btVector3 m_position{0, 0, 0};             ///< placement translation
	btVector3 m_rotationDegrees{0, 0, 0};      ///< placement rotation, XYZ Euler angles (degrees)
	double m_friction = 0.5;                   ///< Coulomb friction coefficient
	double m_restitution = 0;                  ///< in [0, 1]
	btVector3 m_color{0.55f, 0.55f, 0.6f};     ///< render colour
	bool m_kinematic = false;                  ///< moved at m_velocity, not by forces
	btVector3 m_velocity{0, 0, 0};             ///< kinematic: constant linear velocity (m/s)
	bool m_hinged = false;                     ///< "hinge": joined to the world by a btHingeConstraint
	btVector3 m_hingePivot{0, 0, 0};           ///< hinge: pivot in world coordinates (placed)
	btVector3 m_hingeAxis{0, 0, 1};            ///< hinge: axis in world coordinates (unit)
};

/// Closed loop (issue 14, "planner.replan"): re-plan when the follower stalls.
struct SceneReplan
{
	bool m_enabled = true;       ///< re-plan after a stall (one-robot scenes)
	double m_stallTime = 2.0;    ///< s without progress beyond m_stallDistance that counts as a stall
	double m_stallDistance = 0;  ///< m of progress along the path that counts as moving on; 0: d_max / 2
	int m_maxReplans = 3;        ///< re-plans at most, per run
};

/// Guide-path planning settings.
struct ScenePlanner
{
	std::string m_name = "PRM";     ///< any OMPL geometric planner by name
	double m_timeLimit = 1.0;       ///< seconds
	unsigned m_seed = 1;            ///< OMPL RNG seed
	bool m_simplify = true;         ///< shortcut the path (validity-checked)
	double m_interpolationStep = 0; ///< waypoint spacing (m); 0: automatic
	// Shrink heuristic (btFemShrinkParameters, docs/planner.md):
	double m_maxShrink = 0.8;                ///< fraction of the longest extent removed for an infinitely soft obstacle
	double m_extentExponent = 1.0;           ///< how much more long axes shrink than short ones
	double m_halfShrinkStiffnessRatio = 1.0; ///< E_obstacle / E_robot at which the shrink halves
	double m_rigidStiffnessRatio = 100.0;    ///< E_obstacle / E_robot at and above which nothing shrinks
	// Issue 14 (docs/planner.md):
	std::string m_objective = "length";      ///< "length" | "energy"
	double m_energyWeight = 1.0;             ///< m of path per J of predicted deformation energy
	int m_energyMilestones = 200;           ///< energy with PRMstar: roadmap size before the cheapest path
	double m_clearance = 0;                  ///< kept from rigid / unshrinkable obstacles (m); 0: none (the paper)
	SceneReplan m_replan;                    ///< "replan": stall detection and re-planning
	// Physical shrink (issue 14, btFemPhysicalShrinkParameters):
	std::string m_shrinkMethod = "physical"; ///< planner.shrink.method: "heuristic" or "physical"
	double m_maxStrain = 0.2;                ///< largest principal strain of an admissible push
	double m_maxVolumeChange = 0.1;          ///< largest |relative volume change| of an admissible push
	double m_probeRadius = 0;                ///< probe sphere radius (m); 0: the robot's bounding radius
	double m_maxForce = 0;                   ///< push force (N) overriding the robot's mass x follower.acceleration (capped by limits.max_force); 0: that
	double m_probeSpacing = 0;               ///< probe grid spacing (m); 0: half the probe radius
	double m_supportDistance = 0;            ///< a node this close to another obstacle is held (m); 0: 5 % of the probe radius; < 0: off
};

/// Rendering settings.
struct SceneRender
{
	int m_width = 1024, m_height = 768; ///< pixels
	double m_fps = 30;                  ///< frames per simulated second
	btVector3 m_eye{2, 1.5f, 2};         ///< camera position
	btVector3 m_target{0, 0, 0};         ///< camera target
	btVector3 m_up{0, 1, 0};             ///< camera up
	double m_fovDegrees = 40;            ///< vertical field of view
	btVector3 m_toLight{0.4f, 1, 0.3f};  ///< direction toward the light
	bool m_colorByStrain = false;        ///< colour surfaces by strain energy density
	bool m_showShrunk = false;           ///< draw the shrunk obstacles the planner used
	int m_msaa = 4;                      ///< MSAA samples
};

/// A complete scene file.
struct SceneDescription
{
	std::string m_file;                 ///< path it was read from
	std::string m_name;                 ///< scene name
	std::string m_description;          ///< free text
	btVector3 m_boundsMin, m_boundsMax; ///< planning / simulation box
	btVector3 m_gravity{0, 0, 0};       ///< m/s^2
	double m_timeStep = 1.0 / 60;       ///< FEM substep (s)
	double m_duration = 10;             ///< simulated seconds at most
	double m_cgTolerance = 1e-6;        ///< solver
	int m_maxCgIterations = 400;        ///< solver
	std::vector<SceneBody> m_bodies;    ///< robot and obstacles
	std::vector<SceneRigidBody> m_rigidBodies; ///< Bullet rigid bodies (ground, instruments, bones)
	bool m_hasGoal = false;             ///< top-level "goal" given
	btVector3 m_goal{0, 0, 0};          ///< control-point goal of a robot without its own
	ScenePlanner m_planner;             ///< guide path
	SceneFollower m_follower;           ///< path following
	SceneRender m_render;               ///< pictures

	/// The first robot (the only one in a one-robot scene).
	const SceneBody& robot() const;
	/// Indices into m_bodies of every robot, in scene order.
	std::vector<int> robotIndices() const;
	/// The goal of body i (a robot): its own or the top-level one.
	btVector3 goalOf(int i) const;
	/// The follower of body i (a robot): its own or the top-level one.
	const SceneFollower& followerOf(int i) const;
};

/// Reads and validates a scene file; every error names the file and the key path.
SceneDescription loadSceneFile(const std::string& path);
/// Same, from JSON text (`file` names it in messages).
SceneDescription parseScene(const std::string& text, const std::string& file);

#endif

#ifndef BT_FEM_OBSTACLE_PROBES_H
#define BT_FEM_OBSTACLE_PROBES_H

#include "btFemSheetCrossing.h"

#include <Eigen/Core>
#include <cmath>
#include <array>
#include <memory>
#include <string>
#include <vector>

class btFemBody;
struct btFemSharedSettings;

/// Parameters of the physically based shrink (issue 14, the paper's section V): the limits within
/// which a robot-sized push may deform an obstacle. See docs/planner.md, "Physical shrinking".
struct btFemPhysicalShrinkParameters
{
	double m_maxStrain = 0.2;        ///< largest principal (linear) strain a push may cause in any tet, > 0
	double m_maxVolumeChange = 0.1;  ///< largest |tr(strain)| (relative volume change) in any tet, > 0
	double m_probeRadius = 0;        ///< probe sphere radius (m); <= 0: the robot's bounding radius
	double m_maxForce = 0;           ///< the push force (N), overriding the follower's; <= 0: pushForce(robot mass), resolved by btFemGuidePathPlanner (used directly: pi r^2 E_robot m_maxStrain)
	double m_probeSpacing = 0;       ///< probe grid spacing (m); <= 0: half the probe radius
	double m_supportDistance = 0;    ///< a node this close to another obstacle rests on it and is held (m); < 0: neighbours ignored; 0: 5 % of the probe radius
	// ---- the robot's side of the contact (issue 31: robot and obstacle are springs in series) ----
	double m_robotMaxStrain = 0.2;   ///< how far the robot may be squeezed, as a fraction of its radius per side (scene: the robot's limits.max_strain), > 0
	double m_pushAcceleration = 2;   ///< the follower's acceleration a (m/s^2): the planner's push force is robot mass x a, > 0
	double m_pushForceLimit = HUGE_VAL; ///< the robot's force cap (N, scene: limits.max_force), > 0; the push force is at most this
	double m_robotSqueeze = 0;       ///< resolved by btFemGuidePathPlanner (m, >= 0): how much the robot itself gives per side against immovable material; 0: a rigid sphere

	/// The push force (N) for a robot of `mass` (kg): m_maxForce if > 0, else min(mass x m_pushAcceleration, m_pushForceLimit).
	double pushForce(double mass) const;
	/// How far (m) a robot of radius r and contact modulus E* = E / (1 - nu^2), pushed forward with
	/// `force`, can be squeezed per side into a slot between immovable walls: the smaller of
	/// m_robotMaxStrain r and the Hertz depth d at which the forward force needed, 2 U(d) / L(d)
	/// (U: two Hertz contacts' energy, L = sqrt(2 r d) the entry length, twice the mean as its
	/// peak), reaches `force`: d = sqrt(15 sqrt(2) F / (32 E*)). docs/planner.md, section 7.
	double robotSqueeze(double radius, double contactModulus, double force) const;

	/// Throws btFemError naming the bad field (negative or non-finite limits).
	void validate() const;
};

/// What one probe found.
enum class btFemProbeStatus : unsigned char
{
	NoContact, ///< the sphere holds no node of the obstacle: nothing to push
	Clearable, ///< some push moves every node out of the sphere within the limits
	Blocked    ///< every push of the free nodes inside breaks a limit (held nodes are not pushed: they are getHeldTets / getHeldPoints)
};

/// The probes of one obstacle, in its rest frame: a regular grid of sphere centres over the
/// obstacle's rest bounds grown by the probe radius, and per centre whether the robot's sphere can
/// be there (the obstacle pushed out of it within the limits) and at what elastic energy.
///
/// Each probe is a linear static FEM solve on the obstacle's rest stiffness K with its real fixed
/// nodes: the nodes inside the sphere are prescribed (radially onto the sphere, or translated out
/// of it along one of the six principal directions), the rest relax. With the Schur complement of
/// the prescribed dofs, S = C K^-1 C^T, the reaction is lambda = S^-1 u_P, the energy 1/2 u_P.lambda
/// and the field u = K^-1 C^T lambda; K is factorised once and K^-1's columns are cached.
///
/// The grid, energies and statuses depend only on the rest shape, the fixed nodes, the parameters
/// and the robot; get() caches them process-wide under that key, so a re-plan reuses them.
class btFemObstacleProbes
{
public:
	/// Computes (or fetches from the cache) the probes of `obstacle` for a robot of bounding radius
	/// `robotRadius` (m) and volume-weighted Young's modulus `robotYoungsModulus` (Pa).
	static std::shared_ptr<const btFemObstacleProbes> get(const btFemBody& obstacle, const btFemPhysicalShrinkParameters& parameters,
														  double robotRadius, double robotYoungsModulus);
	/// The same with the nodes that cannot move given: `held[i]` != 0 for a fixed node or one that
	/// rests against a neighbour (another obstacle), one flag a node. Part of the cache key.
	static std::shared_ptr<const btFemObstacleProbes> get(const btFemBody& obstacle, const std::vector<unsigned char>& held,
														  const btFemPhysicalShrinkParameters& parameters, double robotRadius, double robotYoungsModulus);
	/// Number of get() calls that were answered from the cache / computed (for tests and timing).
	static int cacheHits();
	static int cacheMisses();
	/// Empties the cache (timing the uncached cost).
	static void clearCache();

	btFemObstacleProbes(const btFemBody& obstacle, const btFemPhysicalShrinkParameters& parameters, double robotRadius,
						double robotYoungsModulus);
	btFemObstacleProbes(const btFemBody& obstacle, const std::vector<unsigned char>& held, const btFemPhysicalShrinkParameters& parameters,
						double robotRadius, double robotYoungsModulus);

	double getProbeRadius() const { return m_radius; }
	double getMaxForce() const { return m_maxForce; }
	double getSpacing() const { return m_spacing; }
	/// Grid points per axis; point (i, j, k) is at origin + spacing * (i, j, k) in the rest frame.
	const std::array<int, 3>& getGridSize() const { return m_size; }
	const Eigen::Vector3d& getGridOrigin() const { return m_origin; }
	int getNumProbes() const { return int(m_status.size()); }
	int index(int i, int j, int k) const { return (k * m_size[1] + j) * m_size[0] + i; }
	Eigen::Vector3d probePoint(int i, int j, int k) const { return m_origin + m_spacing * Eigen::Vector3d(i, j, k); }
	btFemProbeStatus getStatus(int probe) const { return m_status[size_t(probe)]; }
	/// Elastic energy (J) of the cheapest push at that probe (admissible if Clearable; the cheapest
	/// of all when Blocked; 0 for NoContact).
	double getEnergy(int probe) const { return m_energy[size_t(probe)]; }
	/// Forward force (N) the robot needs for that push: 2 U / sqrt(2 r d) (work over the entry
	/// length, peak twice the mean; d the deepest nodal push, r the contact radius).
	double getForce(int probe) const { return m_force[size_t(probe)]; }
	/// Probes that needed an FEM solve (a sphere with nodes in it and no fixed node).
	int getNumSolved() const { return m_numSolved; }
	/// Wall time of the computation (s).
	double getComputeTime() const { return m_computeTime; }

	/// The probe sphere's radius: the robot's radius less its squeeze (springs in series: the push
	/// is admissible when the squeezed robot and the pushed obstacle are both within their limits).
	double getContactRadius() const { return m_contactRadius; }
	/// How close the robot's centre may come to immovable material: radius - m_robotSqueeze (m).
	double getHeldClearance() const { return m_heldClearance; }
	/// Tets whose four nodes are all held (fixed or resting on a neighbour): immovable material.
	const std::vector<int>& getHeldTets() const { return m_heldTets; }
	/// Held nodes that are not corners of a held tet: immovable points inside yielding material.
	const std::vector<int>& getHeldPoints() const { return m_heldPoints; }
	/// The obstacle's thin sheets for the contact radius (btFemFindSheets; not held tets): their
	/// uncrossable insides and their edge strips, in pieces of its tets.
	const btFemSheetPieces& getSheets() const { return m_sheets; }

	/// The core: a cube of side `spacing` centred on every Blocked probe (the region that probe
	/// stands for); each run of them along x is one box of six tets over getCoreNodes().
	const std::vector<std::array<int, 4>>& getCoreTets() const { return m_coreTets; }
	/// Rest-frame corners of the core cubes that getCoreTets() index.
	const std::vector<Eigen::Vector3d>& getCoreNodes() const { return m_coreNodes; }
	/// getCoreNodes() carried by the obstacle's deformation: each corner moves with the affine map
	/// of the rest tet whose centroid is nearest to it (extrapolated outside it), so the cells follow
	/// a bent plate, not only its best-fit rigid pose. `positions`: the obstacle's current nodes.
	std::vector<Eigen::Vector3d> placeCoreNodes(const Eigen::VectorXd& positions) const;
	/// Volume of the core in the rest frame (m^3).
	double getCoreVolume() const;
	/// Trilinear interpolation of the probe energies at a rest-frame point; 0 outside the grid.
	double energyAtRest(const Eigen::Vector3d& p) const;

	/// The obstacle's rest node positions the probes were computed on.
	const std::vector<Eigen::Vector3d>& getRestNodes() const { return m_restNodes; }

private:
	void computeProbes(const btFemBody& obstacle, const std::vector<unsigned char>& held, const btFemPhysicalShrinkParameters& parameters);
	void buildCore();
	void collectHeldMaterial(const btFemBody& obstacle, const std::vector<unsigned char>& held);
	void embedCore(const btFemSharedSettings& shared);
	void findSheet(const btFemBody& obstacle);

	double m_radius = 0;                 ///< probe sphere radius (m)
	double m_maxForce = 0;               ///< force limit of one push (N)
	double m_contactRadius = 0;          ///< probe sphere radius after the robot's share of the squeeze (m)
	double m_heldClearance = 0;          ///< robot centre's distance from held material (m)
	std::vector<int> m_heldTets;         ///< tets with every node held
	std::vector<int> m_heldPoints;       ///< held nodes outside every held tet
	btFemSheetPieces m_sheets;           ///< thin sheets: insides and edge strips
	double m_spacing = 0;                ///< grid spacing (m)
	Eigen::Vector3d m_origin;            ///< rest-frame position of grid point (0, 0, 0)
	std::array<int, 3> m_size{{0, 0, 0}}; ///< grid points per axis
	std::vector<btFemProbeStatus> m_status; ///< per grid point
	std::vector<double> m_energy;        ///< per grid point (J)
	std::vector<double> m_force;         ///< per grid point (N)
	std::vector<std::array<int, 4>> m_coreTets; ///< Kuhn tets of the blocked probes' cubes
	std::vector<Eigen::Vector3d> m_coreNodes;   ///< rest positions of their corners
	std::vector<std::array<int, 4>> m_coreCarrier; ///< per core node: the obstacle nodes of the tet that carries it
	std::vector<Eigen::Vector4d> m_coreWeights;    ///< per core node: its barycentric weights in that tet (any sign)
	std::vector<Eigen::Vector3d> m_restNodes;   ///< rest positions of the obstacle's nodes
	int m_numSolved = 0;                 ///< probes that needed a solve
	int m_numBlocked = 0;                ///< Blocked probes
	double m_computeTime = 0;            ///< seconds
};

#endif

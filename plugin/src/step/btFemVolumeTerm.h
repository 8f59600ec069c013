#ifndef BT_FEM_VOLUME_TERM_H
#define BT_FEM_VOLUME_TERM_H

// The volume constraint inside the coupled solve. A body with btFemBody::setVolumeConstraint
// keeps each region's volume V_r within a tolerance tau of its rest volume V_r0, but the
// corotated model resists tr(S - I), not det F: a soft body squeezed between others, or springing
// back from a stretch, leaves the solve several % off its volume (stress seeds 344: a 5.8 kPa
// sphere under a stiff box, 52 % off; 974: a bunny at nu = 0.489, 5.8 % in one substep). The
// projection after the solve must then restore it with the contact nodes held, moving few nodes
// far, and it does work the model counts as elastic energy (974: 7.7 -> 16.1 J). With this term
// in the solve's potential, the solve itself finds the volume-keeping shape (the soft sphere
// bulges sideways) and the projection has little or nothing left to do:
//   E_vol = sum_r k_r / 2 (|C_r| - tau_r)_+^2,  C_r = V_r(x) - V_r0,  tau_r = kDeadZone tau V_r0,
//   k_r = kStiffness (lambda + 2 mu)_r / V_r0,
// zero inside the dead zone, so a body that keeps its volume on its own solves exactly as
// before (the paper's model untouched). The Hessian is its Gauss-Newton part k_r g_r g_r^T,
// g_r = dV_r/dx (rank one per region, positive semi-definite): applied matrix-free, it is not in
// the factorisation; the solve's PCG corrects its preconditioner for it (Woodbury, pcg() in
// btFemContactNewton.cpp).
//
// One instance per coupled solve, on its stacked vectors (one Eigen vector of 3n per stage body).

#include "btFemStepContext.h"

#include <Eigen/Core>
#include <vector>

class btFemVolumeConstraint;

class btFemVolumeTerm
{
public:
	using Vectors = std::vector<Eigen::VectorXd>;

	/// k_r in units of the region's P-wave modulus over its rest volume: the solve's volume error
	/// beyond the dead zone is about 1 / kStiffness of what the model alone would leave.
	static constexpr double kStiffness = 100;
	/// The dead zone as a fraction of the constraint's tolerance: the solve ends inside it, so the
	/// projection, which stops at the tolerance, does not move the body.
	static constexpr double kDeadZone = 1.0;

	/// The volume-constrained bodies of `group`, region by region.
	void begin(const btFemStepContext& ctx, const std::vector<size_t>& group);
	bool empty() const { return m_regions.empty(); }

	/// C_r and g_r at the bodies' current iterate m_x. Returns the number of regions outside the dead zone.
	/// The first call after begin() must be at the solve's start positions (it decides which
	/// regions stiffenViolated() may stiffen).
	int evaluate(const btFemStepContext& ctx);
	bool anyActive() const { return m_numActive > 0; }

	/// E_vol at the current iterate plus alpha disp (disp: position change per stage body). One
	/// volume sum per region per call (a line search's trial; most accept the first): cheaper
	/// than the cubic in alpha that the volume along a line is, whose coefficients cost seven
	/// products per tet (measured: 4.8 % of the plates' instructions against 1.9 %).
	double energy(const btFemStepContext& ctx, const Vectors& disp, double alpha) const;
	/// g += h dE/dx (the unknowns are velocity changes: dx = h ddv).
	void addGradient(double h, Vectors& g) const;
	/// out += h^2 k_r g_r (g_r . p) over the active regions.
	void applyHessian(double h, const Vectors& p, Vectors& out) const;

	/// The active regions' Hessian is sum_k w_k a_k a_k^T (w_k = h^2 k_r, a_k = g_r on its body's
	/// entries): for a Woodbury correction of the solve's preconditioner.
	int numActiveRegions() const { return int(m_activeRegions.size()); }
	double activeWeight(int k, double h) const { return h * h * m_regions[size_t(m_activeRegions[size_t(k)])].m_stiffness; }
	/// a_k . v
	double dotActive(int k, const Vectors& v) const;
	/// v += s a_k
	void addActive(int k, double s, Vectors& v) const;

	/// After evaluate(): every region more than kStiffenAbove dead zones off its rest volume that
	/// started the substep within that bound gets kStiffenFactor times its k_r, at most
	/// kMaxStiffenings times per solve. True if one did: the solve goes on with the stiffer term.
	/// A region that starts far off (a folded or flattened body recovering) is left as it is: its
	/// penalty already dominates its potential (stress seed 289: a folded 81 MPa box, stiffened,
	/// held 4.9e9 J in the term and pushed a node 5 mm into an inverted neighbour).
	bool stiffenViolated();
	/// A converged solve may leave a region this many dead zones off (the projection restores the
	/// rest, its contact nodes held).
	static constexpr double kStiffenAbove = 1.25;
	static constexpr double kStiffenFactor = 10;
	static constexpr int kMaxStiffenings = 3;

	/// Largest |C_r| / V_r0 at the last evaluate().
	double worstError() const { return m_worst; }

private:
	/// One region of one body.
	struct Region
	{
		int m_body;                       ///< stage body
		const btFemVolumeConstraint* m_constraint; ///< the body's constraint (its volume sums)
		int m_region;                     ///< the region of that constraint
		std::vector<int> m_nodes;         ///< the nodes its volume depends on, free ones only
		double m_restVolume;              ///< V_r0
		double m_deadZone;                ///< tau_r (m^3)
		double m_stiffness;               ///< k_r (Pa / m^3)
		double m_error = 0;               ///< C_r at the last evaluate()
		bool m_stiffenable = false;       ///< within kStiffenAbove dead zones at the first evaluate() (the solve's start)
		Eigen::VectorXd m_gradient;       ///< g_r on m_nodes (3 per node), when active
	};

	double excess(const Region& r, double error) const;

	std::vector<Region> m_regions;
	int m_stiffenings = 0;            ///< stiffenViolated() rounds of this solve
	bool m_startRecorded = false;     ///< the first evaluate() after begin() (at the start positions) has set m_stiffenable
	std::vector<int> m_activeRegions; ///< indices into m_regions outside the dead zone at the last evaluate()
	Eigen::VectorXd m_full;           ///< a region's gradient on every node of its body (evaluate() scratch)
	int m_numActive = 0;
	double m_worst = 0;
};

/// Whether a volume-constrained body's positions x are off its volume by more than the coupled
/// solve's dead zone allows: a body that needs the solve even without contact.
bool btFemNeedsVolumeSolve(const btFemBody& body, const Eigen::VectorXd& x);

#endif

#ifndef BT_FEM_INVERSION_BARRIER_H
#define BT_FEM_INVERSION_BARRIER_H

// The inversion barrier of the coupled solve: on every held tet of a body in the solve whose
// volume ratio J = det F falls below its band w (at most kActivation),
//   E_inv = kappa_t V_t b(J; w),  b the IPC log barrier (contact/btFemBarrier.h),
// kappa_t the tet's P-wave modulus lambda + 2 mu. Corotated elements resist inversion only with a
// finite energy (about mu V at J = 0): a stiff body pressing a soft one flattens its tets through
// zero volume, the surface folds over itself, and a node of the other body ends inside the
// inverted tets without any vertex ever crossing a face (stress seeds 34, 114, 137, 153; the
// squeeze at half the robot's width). With the barrier in the potential and the line search
// bounded so that no held tet's J reaches zero (the determinant along a step is a cubic in the
// step length: its first crossing is found exactly), no iterate of the solve inverts a held tet.
// Above the band the potential is untouched: the corotated model stays the paper's.
//
// One instance per coupled solve; it works on the solve's stacked vectors (one Eigen vector of
// 3n per stage body, as btFemContactNewton.cpp's Vectors).

#include "btFemStepContext.h"

#include <Eigen/Core>
#include <vector>

class btFemGroupFactorization;

class btFemInversionBarrier
{
public:
	using Vectors = std::vector<Eigen::VectorXd>;

	/// Volume ratio below which the barrier acts. Far below any strain of a simulation the paper's
	/// model is meant for (a tet squeezed to a tenth of its volume), so only near-inversion feels it.
	static constexpr double kActivation = 0.1;
	/// Tets flatter than this at the start of a substep (or inverted) are not held. Holding the
	/// tets of noisy or flattened starts (J = 2e-19 .. 1e-7 in the stress set) against their own
	/// linearised elasticity kept Newton at its iteration cap and let a dynamic rigid body close
	/// in on the body by 10x a substep (seeds 27, 30, 35); holding a tet once held however thin it
	/// got failed four dynamic-rigid stress cases (30, 44, 84, 90) of 100. Such a tet (J > 0) is
	/// still kept above half its start J for the substep, by the step bound alone (no force), in
	/// a body that touches another one (begin(): a floor no force backs locked a body alone).
	static constexpr double kDegenerateRatio = 1e-4;

	/// The guarded tets of `group` at the bodies' current iterate (the solve's start), each with
	/// its band (btFemInversionBarrier.cpp, nextBand).
	void begin(const btFemStepContext& ctx, const std::vector<size_t>& group);

	/// Active tets (J < Jhat) at the bodies' current iterate m_x, with J's gradient. Returns their number.
	int evaluate(const btFemStepContext& ctx);
	bool anyActive() const { return !m_active.empty(); }

	/// The barrier energy at the current iterate plus alpha disp (disp: position change per body,
	/// empty for none). Infinite where a guarded tet has J <= 0. Only the tets the last
	/// stepBound() found able to reach Jhat within its step are summed, and the iterate's own
	/// active ones: the others contribute 0 for alpha in [0, 1].
	double energy(const btFemStepContext& ctx, const Vectors* disp, double alpha) const;

	/// Largest alpha in [0, 1] such that every guarded tet keeps J >= keep * J(0) on [0, alpha]
	/// along disp (exact on the cubic det(F + alpha D)), from the iterate of the last begin() or
	/// evaluate(). Also records the tets that may enter the band on the step, for energy().
	double stepBound(const btFemStepContext& ctx, const Vectors& disp, double keep);

	/// g += h dE/dx (the unknowns are velocity changes: dx = h ddv).
	void addGradient(double h, Vectors& g) const;
	/// out += h^2 H p, H the Gauss-Newton Hessian kappa V b''(J) dJ dJ^T of the active tets
	/// (positive semi-definite; the indefinite b'(J) d2J part is left out).
	void applyHessian(double h, const Vectors& p, Vectors& out) const;
	/// The same blocks into the group's factorisation.
	void addToFactorization(double h, btFemGroupFactorization& factor) const;
	/// The same blocks, body by body: visit(body, nodeA, nodeB, block) for every (a, b) of every active tet.
	template <class Visit>
	void forEachBlock(double h, Visit&& visit) const
	{
		for (const Active& t : m_active)
			for (int a = 0; a < 4; ++a)
				for (int b = 0; b < 4; ++b) visit(t.m_body, t.m_nodes[size_t(a)], t.m_nodes[size_t(b)], Eigen::Matrix3d(h * h * t.m_curvature * t.m_gradient.col(a) * t.m_gradient.col(b).transpose()));
	}

	/// Smallest volume ratio of a guarded tet at the current iterate (1 when none is below 1).
	double minVolumeRatio() const { return m_minRatio; }

private:
	/// A guarded tet.
	struct Guarded
	{
		int m_body;           ///< stage body
		int m_tet;            ///< tet of that body
		double m_stiffness;   ///< kappa V (J)
		double m_band;        ///< the barrier acts on J over (0, m_band) (nextBand)
		double m_gradientSum; ///< sum of |grad N_a| over its nodes: |D| <= max |d| times this
		Eigen::Matrix3d m_F;  ///< F at the last begin() / evaluate(): the iterate stepBound() starts from
		double m_normF;       ///< |F| (Frobenius) there
		double m_J;           ///< det F there
		double m_floor;       ///< > 0: a tet too flat for the barrier, kept above this J for the substep by the step bound alone
	};
	/// A tet inside the band at the current iterate.
	struct Active
	{
		int m_body;                             ///< stage body
		std::array<int, 4> m_nodes;             ///< its nodes
		double m_slope;                         ///< kappa V b'(J)
		double m_curvature;                     ///< kappa V b''(J)
		Eigen::Matrix<double, 3, 4> m_gradient; ///< dJ / dx of each node
	};

	std::vector<Guarded> m_guarded;    ///< every tet held on the positive side
	std::vector<Active> m_active;      ///< of which inside the band now
	std::vector<int> m_mayEnter;       ///< indices into m_guarded that the last step may bring into the band
	std::vector<double> m_maxDisplacement; ///< per stage body: largest node displacement of the last stepBound()'s step
	double m_minRatio = 1;
};

/// Largest alpha in [0, 1] such that every tet of one body that is not inverted at x keeps
/// J >= min(floor, J(x) / 10) along x + alpha disp; `limiting` (if given) gets the tets that
/// would fall below. The volume projection's bound: it may squeeze a tet, not flatten it.
double btFemInversionStepBound(const btFemSharedSettings& shared, const Eigen::VectorXd& x, const Eigen::VectorXd& disp, double floor,
							   std::vector<int>* limiting = nullptr);

/// Whether positions x bring a tet that is not inverted at x0 below the barrier's activation
/// ratio (or through zero): the body needs the coupled solve even without contact.
bool btFemNearInversion(const btFemSharedSettings& shared, const Eigen::VectorXd& x0, const Eigen::VectorXd& x);

#endif

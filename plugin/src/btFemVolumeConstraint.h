#ifndef BT_FEM_VOLUME_CONSTRAINT_H
#define BT_FEM_VOLUME_CONSTRAINT_H

#include "BulletFEM/btFemSharedSettings.h"
#include "btFemBlockMatrix.h"
#include "btFemConjugateGradient.h"

#include <Eigen/Core>
#include <vector>

/// Hard volume constraints on groups of tets: C_r(x) = V_r(x) - V_r0 = 0 for each region r.
///
/// Linear elasticity alone loses volume under large strain even at nu near 0.5, so after each
/// substep the positions are projected back onto the constraints, and the velocity component
/// along each constraint gradient is removed (mass-weighted, so it never adds kinetic energy).
///
/// The position correction is dx = Y mu with Y = A^-1 grad C in the metric of the substep's step
/// matrix A = M (1 + h alpha) + (h^2 + h beta) K' (the body's compliance), mu from the R x R system
/// grad C^T Y mu = -C, iterated on the nonlinear C. That is the smallest change in the step's
/// incremental potential that restores the volumes: it spreads like the response to a pressure
/// load. The mass metric (dx = M^-1 grad C mu) moved light surface nodes alone and put elastic
/// energy in: a soft bunny 4.4 % under its volume went from 0.015 J to 1.0 J (stress seed 236).
class btFemVolumeConstraint
{
public:
	/// Splits the tets into `numRegions` spatially compact groups by recursive bisection of
	/// their centroids along the longest axis.
	btFemVolumeConstraint(const btFemSharedSettings& shared, int numRegions, double tolerance);

	/// Regions up to which the step-metric projection is used (one A solve per region); with more,
	/// the mass metric (its cost does not grow with the count).
	static constexpr int kMaxMetricRegions = 8;

	/// Projects; returns the largest relative volume error |C_r| / V_r0 left. `metric` is the
	/// step matrix A of the substep (null, or not on this mesh: the mass metric).
	double project(Eigen::VectorXd& x, Eigen::VectorXd& v, const std::vector<unsigned char>& fixed, const btFemBlockMatrix* metric = nullptr);
	int getNumRegions() const { return int(m_regionTets.size()); }
	const std::vector<int>& getRegionTets(int r) const { return m_regionTets[size_t(r)]; }
	const std::vector<int>& getRegionNodes(int r) const { return m_regionNodes[size_t(r)]; }
	double getRestVolume(int r) const { return m_restVolume[size_t(r)]; }
	double getTolerance() const { return m_tolerance; }
	/// V_r at positions x.
	double regionVolume(int r, const Eigen::VectorXd& x) const;
	/// V_r at x; dV_r/dx into `gradient` (3n) at the region's nodes (its other entries untouched).
	double regionVolumeAndGradient(int r, const Eigen::VectorXd& x, Eigen::VectorXd& gradient) const;

private:
	double regionVolumeAndGradient(int region, const Eigen::VectorXd& x) { return regionVolumeAndGradient(region, x, m_gradient); }
	/// dV_r/dx of every region at x into m_gradients; returns the largest |C_r| / V_r0.
	double allGradients(const Eigen::VectorXd& x, Eigen::VectorXd& errors);
	/// Position projection in A's metric; false if A is not SPD on the free nodes (then the mass
	/// metric is used).
	bool projectInMetric(Eigen::VectorXd& x, const std::vector<unsigned char>& fixed, const btFemBlockMatrix& A, double& worst);
	/// Position projection in the mass metric (Gauss-Seidel over regions).
	double projectInMass(Eigen::VectorXd& x, const std::vector<unsigned char>& fixed);
	void projectVelocity(const Eigen::VectorXd& x, Eigen::VectorXd& v, const std::vector<unsigned char>& fixed);

	const btFemSharedSettings& m_shared;       ///< rest data
	std::vector<std::vector<int>> m_regionTets; ///< tets of each region
	std::vector<std::vector<int>> m_regionNodes; ///< nodes touched by each region
	std::vector<double> m_restVolume;          ///< V_r0
	double m_tolerance;                        ///< relative target
	Eigen::VectorXd m_gradient;                ///< dV_r/dx scratch (3n)
	std::vector<Eigen::VectorXd> m_gradients;  ///< dV_r/dx of each region, fixed nodes zeroed (3n each)
	std::vector<Eigen::VectorXd> m_response;   ///< Y_r = A^-1 dV_r/dx (3n each; the next call's warm start)
	btFemCgWorkspace m_cg;                     ///< scratch of the A solves
};

#endif

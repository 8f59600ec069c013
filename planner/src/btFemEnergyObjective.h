#ifndef BT_FEM_ENERGY_OBJECTIVE_H
#define BT_FEM_ENERGY_OBJECTIVE_H

#include <BulletFEM/btFemDeformationField.h>

#include <ompl/base/OptimizationObjective.h>
#include <vector>

/// The energy-aware objective of the guide path (issue 14, docs/planner.md):
///
///     cost(a -> b) = |b - a| + w * (1 / L_ref) * integral over the segment of sum_o U_o(p) ds
///
/// U_o the energy obstacle o's field predicts with the robot's centre at p (J), w the energy
/// weight (m/J), L_ref the reference length (the robot's diameter): pushing an obstacle at U for
/// one robot diameter of travel costs w U. The integral is additive over a split segment, so a
/// path's cost is the sum of its motions' costs, as OMPL needs. It is taken with the midpoint rule
/// on pieces of at most `step` (m). Costs are >= the length, so the length is an admissible
/// heuristic (motionCostHeuristic) for BIT*, informed RRT* and the like.
class btFemEnergyObjective : public ompl::base::OptimizationObjective
{
public:
	/// Fields are not owned and must outlive the objective.
	btFemEnergyObjective(const ompl::base::SpaceInformationPtr& si, std::vector<const btFemDeformationField*> fields, double weight,
						 double referenceLength, double step);

	ompl::base::Cost stateCost(const ompl::base::State* s) const override;
	ompl::base::Cost motionCost(const ompl::base::State* s1, const ompl::base::State* s2) const override;
	ompl::base::Cost motionCostHeuristic(const ompl::base::State* s1, const ompl::base::State* s2) const override;

	/// The energy term of a segment: (1 / L_ref) * integral of sum_o U_o (J).
	double motionEnergy(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
	/// Sum of every field at p (J).
	double energyAt(const Eigen::Vector3d& p) const;
	/// Cost of a polyline (m).
	double pathCost(const std::vector<Eigen::Vector3d>& path) const;

private:
	std::vector<const btFemDeformationField*> m_fields; ///< not owned
	double m_weight;                                    ///< w (m/J)
	double m_referenceLength;                           ///< L_ref (m)
	double m_step;                                      ///< largest integration piece (m)
};

/// Sum over the fields of the largest energy each predicts at the points of `path`, sampled every
/// `step` (m): the prediction of the obstacles' summed peak elastic energy (J).
double btFemPredictedPeakEnergy(const std::vector<const btFemDeformationField*>& fields, const std::vector<Eigen::Vector3d>& path, double step);

#endif

#include "btFemEnergyObjective.h"

#include "btFemOmplAdapters.h"

#include <algorithm>
#include <cmath>

namespace ob = ompl::base;

btFemEnergyObjective::btFemEnergyObjective(const ob::SpaceInformationPtr& si, std::vector<const btFemDeformationField*> fields, double weight,
										   double referenceLength, double step)
	: ob::OptimizationObjective(si), m_fields(std::move(fields)), m_weight(weight), m_referenceLength(referenceLength), m_step(step)
{
	description_ = "Path length + weight x predicted deformation energy";
}

ob::Cost btFemEnergyObjective::stateCost(const ob::State*) const { return identityCost(); }

double btFemEnergyObjective::energyAt(const Eigen::Vector3d& p) const
{
	double sum = 0;
	for (const btFemDeformationField* f : m_fields) sum += f->energyAt(p);
	return sum;
}

double btFemEnergyObjective::motionEnergy(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const
{
	const double length = (b - a).norm();
	if (!(length > 0) || m_fields.empty()) return 0;
	const int pieces = std::max(1, int(std::ceil(length / m_step)));
	double sum = 0;
	for (int i = 0; i < pieces; ++i) sum += energyAt(a + ((i + 0.5) / pieces) * (b - a));
	return sum * (length / pieces) / m_referenceLength;
}

ob::Cost btFemEnergyObjective::motionCost(const ob::State* s1, const ob::State* s2) const
{
	const Eigen::Vector3d a = btFemStateToEigen(s1), b = btFemStateToEigen(s2);
	return ob::Cost((b - a).norm() + (m_weight > 0 ? m_weight * motionEnergy(a, b) : 0.0));
}

ob::Cost btFemEnergyObjective::motionCostHeuristic(const ob::State* s1, const ob::State* s2) const
{
	return ob::Cost((btFemStateToEigen(s2) - btFemStateToEigen(s1)).norm());
}

double btFemEnergyObjective::pathCost(const std::vector<Eigen::Vector3d>& path) const
{
	double cost = 0;
	for (size_t i = 1; i < path.size(); ++i)
		cost += (path[i] - path[i - 1]).norm() + (m_weight > 0 ? m_weight * motionEnergy(path[i - 1], path[i]) : 0.0);
	return cost;
}

double btFemPredictedPeakEnergy(const std::vector<const btFemDeformationField*>& fields, const std::vector<Eigen::Vector3d>& path, double step)
{
	double total = 0;
	for (const btFemDeformationField* f : fields)
	{
		double peak = 0;
		for (size_t i = 0; i < path.size(); ++i)
		{
			const Eigen::Vector3d a = path[i], b = i + 1 < path.size() ? path[i + 1] : path[i];
			const int pieces = std::max(1, int(std::ceil((b - a).norm() / step)));
			for (int j = 0; j < pieces; ++j) peak = std::max(peak, f->energyAt(a + (double(j) / pieces) * (b - a)));
		}
		total += peak;
	}
	return total;
}

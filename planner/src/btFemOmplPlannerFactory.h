#ifndef BT_FEM_OMPL_PLANNER_FACTORY_H
#define BT_FEM_OMPL_PLANNER_FACTORY_H

#include <ompl/base/Planner.h>
#include <string>
#include <vector>

/// OMPL geometric planners by class name. "PRM" and "PRMstar" are the deterministic
/// single-threaded variants (btFemDeterministicPRM); the rest are OMPL's own classes. Left out:
/// the multithreaded pRRT / pSBL and SPARS / SPARStwo (their results depend on thread timing, so a
/// seed does not fix them), LBTRRT (ignores the cost threshold and always
/// runs to the time limit) and SST (it only approaches a point goal: approximate solutions).
struct btFemOmplPlannerFactory
{
	/// Null for an unknown name.
	static ompl::base::PlannerPtr create(const std::string& name, const ompl::base::SpaceInformationPtr& si);
	static bool has(const std::string& name);
	static std::vector<std::string> names();
	/// Planners that improve a path toward the objective's optimum (asymptotically optimal ones):
	/// the only ones the energy objective can use (issue 14).
	static bool isOptimizing(const std::string& name);
	static std::vector<std::string> optimizingNames();
};

#endif

#include "btFemOmplPlannerFactory.h"

#include "btFemDeterministicPRM.h"

#include <ompl/geometric/planners/est/BiEST.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/est/ProjEST.h>
#include <ompl/geometric/planners/fmt/BFMT.h>
#include <ompl/geometric/planners/fmt/FMT.h>
#include <ompl/geometric/planners/informedtrees/ABITstar.h>
#include <ompl/geometric/planners/informedtrees/AITstar.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/kpiece/LBKPIECE1.h>
#include <ompl/geometric/planners/pdst/PDST.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/prm/LazyPRMstar.h>
#include <ompl/geometric/planners/rlrt/BiRLRT.h>
#include <ompl/geometric/planners/rlrt/RLRT.h>
#include <ompl/geometric/planners/rrt/BiTRRT.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/LazyRRT.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTXstatic.h>
#include <ompl/geometric/planners/rrt/RRTsharp.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/geometric/planners/rrt/SORRTstar.h>
#include <ompl/geometric/planners/rrt/TRRT.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/geometric/planners/stride/STRIDE.h>

#include <functional>
#include <map>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace
{
using Maker = std::function<ob::PlannerPtr(const ob::SpaceInformationPtr&)>;

template <class T>
Maker make()
{
	return [](const ob::SpaceInformationPtr& si) { return std::make_shared<T>(si); };
}

const std::map<std::string, Maker>& makers()
{
	static const std::map<std::string, Maker> table = {
		{"PRM", [](const ob::SpaceInformationPtr& si) { return std::make_shared<btFemDeterministicPRM>(si, false); }},
		{"PRMstar", [](const ob::SpaceInformationPtr& si) { return std::make_shared<btFemDeterministicPRM>(si, true); }},
		{"LazyPRM", make<og::LazyPRM>()}, {"LazyPRMstar", make<og::LazyPRMstar>()},
		{"RRT", make<og::RRT>()}, {"RRTConnect", make<og::RRTConnect>()},
		{"RRTstar", make<og::RRTstar>()}, {"RRTsharp", make<og::RRTsharp>()},
		{"RRTXstatic", make<og::RRTXstatic>()}, {"InformedRRTstar", make<og::InformedRRTstar>()},
		{"SORRTstar", make<og::SORRTstar>()}, {"TRRT", make<og::TRRT>()},
		{"BiTRRT", make<og::BiTRRT>()},
		{"LazyRRT", make<og::LazyRRT>()}, {"BITstar", [](const ob::SpaceInformationPtr& si) {
			 // OMPL reserves the name "BITstar" for the r-disc variant and warns on the default k-nearest one.
			 return std::make_shared<og::BITstar>(si, "kBITstar");
		 }},
		{"ABITstar", make<og::ABITstar>()}, {"AITstar", make<og::AITstar>()},
		{"FMT", make<og::FMT>()}, {"BFMT", make<og::BFMT>()},
		{"KPIECE1", make<og::KPIECE1>()}, {"BKPIECE1", make<og::BKPIECE1>()},
		{"LBKPIECE1", make<og::LBKPIECE1>()}, {"EST", make<og::EST>()},
		{"BiEST", make<og::BiEST>()}, {"ProjEST", make<og::ProjEST>()},
		{"SBL", make<og::SBL>()}, {"STRIDE", make<og::STRIDE>()},
		{"PDST", make<og::PDST>()},
		{"RLRT", make<og::RLRT>()}, {"BiRLRT", make<og::BiRLRT>()},
	};
	return table;
}
}  // namespace

ob::PlannerPtr btFemOmplPlannerFactory::create(const std::string& name, const ob::SpaceInformationPtr& si)
{
	auto it = makers().find(name);
	return it == makers().end() ? nullptr : it->second(si);
}

bool btFemOmplPlannerFactory::has(const std::string& name) { return makers().count(name) > 0; }

std::vector<std::string> btFemOmplPlannerFactory::names()
{
	std::vector<std::string> out;
	for (const auto& entry : makers()) out.push_back(entry.first);
	return out;
}

namespace
{
/// Asymptotically optimal in OMPL 1.5.2 (and btFemDeterministicPRM's PRMstar with a milestone budget).
const char* const kOptimizing[] = {"PRMstar", "LazyPRMstar", "RRTstar", "RRTsharp", "RRTXstatic", "InformedRRTstar",
								   "SORRTstar", "BITstar", "ABITstar", "AITstar", "FMT", "BFMT"};
}  // namespace

bool btFemOmplPlannerFactory::isOptimizing(const std::string& name)
{
	for (const char* n : kOptimizing)
		if (name == n) return true;
	return false;
}

std::vector<std::string> btFemOmplPlannerFactory::optimizingNames() { return std::vector<std::string>(std::begin(kOptimizing), std::end(kOptimizing)); }

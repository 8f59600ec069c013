#include "btFemDeterministicPRM.h"

#include <ompl/base/goals/GoalSampleableRegion.h>

namespace ob = ompl::base;

btFemDeterministicPRM::btFemDeterministicPRM(const ob::SpaceInformationPtr& si, bool starStrategy) : ompl::geometric::PRM(si, starStrategy)
{
	setName(starStrategy ? "PRMstar" : "PRM");
}

ob::PlannerStatus btFemDeterministicPRM::solve(const ob::PlannerTerminationCondition& ptc)
{
	checkValidity();
	auto* goal = dynamic_cast<ob::GoalSampleableRegion*>(pdef_->getGoal().get());
	if (!goal) return ob::PlannerStatus::UNRECOGNIZED_GOAL_TYPE;
	while (const ob::State* start = pis_.nextStart()) startM_.push_back(addMilestone(si_->cloneState(start)));
	if (startM_.empty()) return ob::PlannerStatus::INVALID_START;
	while (goalM_.size() < goal->maxSampleCount())
	{
		const ob::State* g = pis_.nextGoal();
		if (!g) break;
		goalM_.push_back(addMilestone(si_->cloneState(g)));
	}
	if (goalM_.empty()) return ob::PlannerStatus::INVALID_GOAL;
	if (!simpleSampler_) simpleSampler_ = si_->allocStateSampler();

	ob::State* work = si_->allocState();
	ob::PathPtr solution = connectedSolution();
	while (!solution && !ptc)
	{
		addRandomMilestone(ptc, work);
		solution = connectedSolution();
	}
	if (solution && milestoneCount() < m_milestoneBudget)
	{
		while (milestoneCount() < m_milestoneBudget && !ptc) addRandomMilestone(ptc, work);
		solution = connectedSolution();  // A* with the objective's edge costs, over the grown roadmap
	}
	si_->freeState(work);
	if (!solution) return ob::PlannerStatus::TIMEOUT;
	pdef_->addSolutionPath(solution, false, 0.0, getName());
	return ob::PlannerStatus::EXACT_SOLUTION;
}

ob::PathPtr btFemDeterministicPRM::connectedSolution()
{
	for (Vertex start : startM_)
		for (Vertex goal : goalM_)
			if (sameComponent(start, goal)) return constructSolution(start, goal);
	return nullptr;
}

void btFemDeterministicPRM::addRandomMilestone(const ob::PlannerTerminationCondition& ptc, ob::State* work)
{
	do
	{
		simpleSampler_->sampleUniform(work);
		if (si_->isValid(work))
		{
			addMilestone(si_->cloneState(work));
			return;
		}
	} while (!ptc);
}

#ifndef BT_FEM_DETERMINISTIC_PRM_H
#define BT_FEM_DETERMINISTIC_PRM_H

#include <ompl/geometric/planners/prm/PRM.h>

/// OMPL's PRM (or PRM* with starStrategy), searched single-threaded and stopped at the first
/// roadmap connection of start and goal.
///
/// OMPL 1.5.2's PRM::solve grows the roadmap in one thread while a second thread polls for a
/// solution every millisecond, and alternates growing and expanding on a wall clock; the roadmap a
/// seed produces therefore depends on timing. Here every uniform sample that is valid becomes a
/// milestone (the paper's plain PRM: growRoadmap only), and start-goal connectivity is checked after
/// each one, so the same seed gives the same roadmap and the same path. The path is the shortest
/// one in the roadmap at that moment (A* over the milestone graph).
class btFemDeterministicPRM : public ompl::geometric::PRM
{
public:
	btFemDeterministicPRM(const ompl::base::SpaceInformationPtr& si, bool starStrategy);
	ompl::base::PlannerStatus solve(const ompl::base::PlannerTerminationCondition& ptc) override;
	/// Keep growing after the first connection until the roadmap has this many milestones (0: stop
	/// at the first connection), then return its cheapest path under the problem's objective
	/// (issue 14's energy objective). A count, not a clock, keeps one seed one path.
	void setMilestoneBudget(unsigned int milestones) { m_milestoneBudget = milestones; }

private:
	/// The roadmap path from a start to a goal in the same component, or null.
	ompl::base::PathPtr connectedSolution();
	/// Samples until one valid state is found (or ptc) and adds it as a milestone.
	void addRandomMilestone(const ompl::base::PlannerTerminationCondition& ptc, ompl::base::State* work);

	unsigned int m_milestoneBudget = 0; ///< roadmap size to grow to after the first connection
};

#endif

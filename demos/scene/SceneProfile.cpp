#include "SceneProfile.h"

#include <BulletFEM/BulletFEM.h>

#include <algorithm>

using nlohmann::ordered_json;

nlohmann::json sceneStageProfile(const btFemDynamicsWorld& world, double physicsSeconds, long ownCgIterations)
{
	const btFemContactStats& p = world.getProfile();
	const double fem = world.getProfileFemSeconds();
	const double newtonParts = p.m_candidateSeconds + p.m_evaluateSeconds + p.m_preconditionerSeconds + p.m_pcgSeconds + p.m_lineSearchSeconds +
							   p.m_relinearizeSeconds;
	// The remainders are what no timer covers: Newton's bookkeeping (first guess, friction
	// freezing, term set-up), the FEM step's gathering and commit, and outside it Bullet's rigid
	// pipeline (broadphase update, its constraint solver, integration) and the world's checks.
	const ordered_json seconds = {{"physics", physicsSeconds},
								  {"bullet_and_world", std::max(0.0, physicsSeconds - fem)},
								  {"fem_step", fem},
								  {"own_solves", p.m_predictSeconds},
								  {"pairs", p.m_pairSeconds},
								  {"newton", p.m_solveSeconds},
								  {"newton_candidates", p.m_candidateSeconds},
								  {"newton_evaluate", p.m_evaluateSeconds},
								  {"newton_preconditioner", p.m_preconditionerSeconds},
								  {"newton_pcg", p.m_pcgSeconds},
								  {"newton_line_search", p.m_lineSearchSeconds},
								  {"newton_relinearize", p.m_relinearizeSeconds},
								  {"newton_other", std::max(0.0, p.m_solveSeconds - newtonParts)},
								  {"constraints", p.m_constraintSeconds},
								  {"fem_other", std::max(0.0, fem - p.m_predictSeconds - p.m_pairSeconds - p.m_solveSeconds - p.m_constraintSeconds)}};
	const ordered_json counts = {{"newton_solves", p.m_newtonSolves},
								 {"newton_iterations", p.m_totalNewtonIterations},
								 {"newton_pcg_iterations", p.m_totalCgIterations},
								 {"line_search_trials", p.m_lineSearchTrials},
								 {"ccd_tests", p.m_ccdTests},
								 {"factorizations", p.m_factorizations},
								 {"factor_updates", p.m_factorUpdates},
								 {"candidate_searches", p.m_totalCandidateSearches},
								 {"relinearizations", p.m_relinearizations},
								 {"own_cg_iterations", ownCgIterations}};
	const long substeps = world.getProfileSubsteps();
	ordered_json perSubstep = ordered_json::object();
	for (const auto& [name, value] : seconds.items()) perSubstep[name + "_ms"] = substeps > 0 ? 1e3 * value.get<double>() / double(substeps) : 0.0;
	for (const auto& [name, value] : counts.items()) perSubstep[name] = substeps > 0 ? value.get<double>() / double(substeps) : 0.0;
	return ordered_json{{"substeps", substeps}, {"seconds", seconds}, {"counts", counts}, {"per_substep", perSubstep}};
}

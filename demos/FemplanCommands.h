#ifndef BULLETFEM_DEMOS_FEMPLAN_COMMANDS_H
#define BULLETFEM_DEMOS_FEMPLAN_COMMANDS_H

// femplan's subcommands. Each add* function registers one CLI11 subcommand with its typed,
// checked options on `app` and returns what runs it once the command line has been parsed.
#include <functional>

namespace CLI
{
class App;
}

struct FemplanCommand
{
	CLI::App* m_app;            ///< the subcommand: true (operator bool) when it was given
	std::function<int()> m_run; ///< runs it with the parsed options; returns the exit status
};

/// femplan mesh-info FILE [--edge H] (demos/FemplanMesh.cpp)
FemplanCommand addMeshInfoCommand(CLI::App& app);
/// femplan convert IN OUT [--edge H] (demos/FemplanMesh.cpp)
FemplanCommand addConvertCommand(CLI::App& app);
/// femplan run SCENE --out DIR [--no-render] [--duration S] [--quiet] [--vtk] (demos/FemplanRun.cpp)
FemplanCommand addRunCommand(CLI::App& app);
/// femplan plan SCENE --out DIR [--no-render] [--quiet]: guide paths only, no simulation (demos/FemplanPlan.cpp)
FemplanCommand addPlanCommand(CLI::App& app);
/// femplan table1 [--scenes DIR] [--out FILE.md]: the paper's Table I beside ours (demos/FemplanRun.cpp)
FemplanCommand addTable1Command(CLI::App& app);
/// femplan sweep SWEEP.json --out DIR [--jobs N] [--resume] [--emit slurm] (demos/FemplanSweep.cpp)
FemplanCommand addSweepCommand(CLI::App& app);
/// femplan sweep-collect DIR: aggregate a sweep folder (demos/FemplanSweep.cpp)
FemplanCommand addSweepCollectCommand(CLI::App& app);

#endif

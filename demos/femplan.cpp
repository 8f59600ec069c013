// femplan: the BulletFEM command-line tool. Each subcommand registers its options with CLI11
// (FemplanCommands.h); this file parses the command line and runs the one given.
//   femplan mesh-info FILE [--edge H]     quality report of a tet mesh, or of a surface (tetrahedralized with --edge)
//   femplan convert IN OUT [--edge H]     tet mesh format conversion, or surface -> tet mesh (--edge)
//   femplan run SCENE --out DIR ...       plan, simulate, render a scene (docs/scene-format.md)
//   femplan plan SCENE --out DIR ...      plan only: metrics.json, plan.png, vtk/plan.vtu (docs/planner.md)
//   femplan table1 [--scenes DIR] ...     the paper's Table I beside ours
//   femplan sweep SWEEP.json --out DIR    scene variants run by GNU parallel or Slurm (docs/sweeps.md)
//   femplan sweep-collect DIR             a sweep folder's summary (after a Slurm array)
//   femplan help [COMMAND]                the list, or one command's options
// Exit status: 0 success, 1 the command failed (a one-line message on stderr), 2 a usage error
// (femplan plan: also a scene it cannot load or plan for, so that 1 means no path).
#include "FemplanCommands.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

namespace
{
const int kUsageError = 2;

/// femplan help [COMMAND]: the same text as femplan --help, or femplan COMMAND --help.
int printHelp(CLI::App& app, const std::string& commandName)
{
	// Not app.help(): after a parse it describes the command given, here `help` itself.
	if (commandName.empty())
	{
		std::printf("%s", app.get_formatter()->make_help(&app, app.get_name(), CLI::AppFormatMode::Normal).c_str());
		return 0;
	}
	for (CLI::App* command : app.get_subcommands({}))
		if (command->get_name() == commandName)
		{
			std::printf("%s", command->help(app.get_name()).c_str());
			return 0;
		}
	std::fprintf(stderr, "femplan help: unknown command '%s'\n", commandName.c_str());
	return kUsageError;
}

/// The subcommand named by argv[1], or nullptr ("femplan bogus" reads better than CLI11's
/// "A subcommand is required").
CLI::App* namedCommand(CLI::App& app, int argc, char** argv)
{
	if (argc < 2 || argv[1][0] == '-') return nullptr;
	for (CLI::App* command : app.get_subcommands({}))
		if (command->get_name() == argv[1]) return command;
	return nullptr;
}

int usageError(CLI::App& app, int argc, char** argv, const std::string& message)
{
	CLI::App* command = namedCommand(app, argc, argv);
	const std::string name = command ? "femplan " + command->get_name() : std::string("femplan");
	std::fprintf(stderr, "%s: %s\nRun '%s --help' for the options.\n", name.c_str(), message.c_str(), name.c_str());
	return kUsageError;
}

/// Runs a parsed command; any failure is one line on stderr and exit status 1, never an abort.
int runCommand(const FemplanCommand& command)
{
	try
	{
		return command.m_run();
	}
	catch (const std::exception& e)
	{
		std::fflush(stdout);
		std::fprintf(stderr, "femplan %s: %s\n", command.m_app->get_name().c_str(), e.what());
		return 1;
	}
}
}  // namespace

int main(int argc, char** argv)
{
	// Line-buffered even into a pipe or a file, so that progress lines arrive as they are
	// printed, not all at exit (a C stdout is fully buffered unless it is a terminal).
	std::setvbuf(stdout, nullptr, _IOLBF, BUFSIZ);

	CLI::App app("femplan: plans and simulates BulletFEM scenes, inspects and converts tet meshes.", "femplan");
	app.require_subcommand(0, 1);  // one command at most: in `femplan help run`, run is help's argument
	const std::vector<FemplanCommand> commands = {addMeshInfoCommand(app), addConvertCommand(app), addRunCommand(app), addPlanCommand(app),
												  addTable1Command(app), addSweepCommand(app), addSweepCollectCommand(app)};
	std::string helpTopic;
	CLI::App* help = app.add_subcommand("help", "this list, or one command's options (femplan help run)");
	help->add_option("COMMAND", helpTopic, "the command to describe");

	if (argc < 2)
	{
		std::printf("%s", app.help().c_str());
		return kUsageError;
	}
	if (argv[1][0] != '-' && !namedCommand(app, argc, argv)) return usageError(app, argc, argv, "unknown command '" + std::string(argv[1]) + "'");
	try
	{
		app.parse(argc, argv);
	}
	catch (const CLI::CallForHelp&)
	{
		std::printf("%s", app.help().c_str());  // the given command's, or the list
		return 0;
	}
	catch (const CLI::ParseError& e)
	{
		return usageError(app, argc, argv, e.what());
	}
	if (*help) return printHelp(app, helpTopic);
	for (const FemplanCommand& command : commands)
		if (*command.m_app) return runCommand(command);
	return usageError(app, argc, argv, "no command given");
}

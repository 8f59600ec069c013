// femplan's scene search (see FemplanSceneSearch.h for the order).
#include "FemplanSceneSearch.h"

#include <BulletFEM/btFemError.h>

#include <filesystem>
#include <system_error>

namespace fs = std::filesystem;

namespace
{
/// The running executable (Linux), or an empty path.
fs::path executablePath()
{
	std::error_code error;
	const fs::path path = fs::canonical("/proc/self/exe", error);
	return error ? fs::path() : path;
}

/// Whether `exe` is the femplan this build tree made (not a copy installed from it).
bool isBuildTreeFemplan(const fs::path& exe)
{
	std::error_code error;
	const fs::path buildTreeDir = fs::canonical(BULLETFEM_BUILD_TREE_EXE_DIR, error);
	return !error && exe.parent_path() == buildTreeDir;
}

bool isFolder(const fs::path& path)
{
	std::error_code error;
	return fs::is_directory(path, error);
}

bool isFile(const fs::path& path)
{
	std::error_code error;
	return fs::is_regular_file(path, error);
}
}  // namespace

std::vector<std::string> femplanSceneFolders()
{
	std::vector<std::string> folders;
	const fs::path exe = executablePath();
	// The build tree's femplan reads the scenes being edited in the source tree, not a stale install.
	if (!exe.empty() && isBuildTreeFemplan(exe) && isFolder(BULLETFEM_SOURCE_SCENES_DIR)) folders.push_back(BULLETFEM_SOURCE_SCENES_DIR);
	if (!exe.empty())
	{
		const fs::path installed = (exe.parent_path() / BULLETFEM_INSTALLED_SCENES_FROM_BIN).lexically_normal();
		if (isFolder(installed)) folders.push_back(installed.string());
	}
	return folders;
}

std::string femplanFindScene(const std::string& nameOrPath)
{
	if (isFile(nameOrPath)) return nameOrPath;
	std::string tried = nameOrPath;
	const bool hasExtension = fs::path(nameOrPath).extension() == ".json";
	for (const std::string& folder : femplanSceneFolders())
		for (const std::string& candidate : {nameOrPath, nameOrPath + ".json"})
		{
			if (hasExtension && candidate != nameOrPath) continue;
			const fs::path path = fs::path(folder) / candidate;
			if (isFile(path)) return path.string();
			tried += ", " + path.string();
		}
	throw btFemError("scene '" + nameOrPath + "' not found (tried " + tried + ")");
}

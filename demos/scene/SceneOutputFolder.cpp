// The output folder of a scene run: created, checked and cleared of the previous run's outputs.
#include "SceneOutputFolder.h"

#include <BulletFEM/btFemError.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <system_error>

namespace fs = std::filesystem;

namespace
{
/// The files a run or a plan writes at the top of its folder.
const char* const kRunFiles[] = {"metrics.json", "series.csv", "plots.png", "video.mp4", "plan.png"};

[[noreturn]] void fail(const std::string& folder, const std::string& why)
{
	throw btFemError("cannot write the output folder '" + folder + "': " + why);
}

void createFolder(const std::string& folder)
{
	std::error_code error;
	fs::create_directories(folder, error);
	if (error) fail(folder, error.message());
	if (!fs::is_directory(folder, error)) fail(folder, "not a folder");
}

/// Writing a file is the only reliable test (permissions, read-only mounts, root's exemptions).
void checkWritable(const std::string& folder)
{
	const std::string probe = folder + "/.femplan-write-test";
	std::FILE* file = std::fopen(probe.c_str(), "w");
	if (!file) fail(folder, std::strerror(errno));
	std::fclose(file);
	std::remove(probe.c_str());
}

void removeFile(const fs::path& path)
{
	std::error_code error;
	fs::remove(path, error);
	if (error) fail(path.parent_path().string(), "cannot delete the previous run's " + path.filename().string() + ": " + error.message());
}

/// Deletes the files of `subfolder` whose names match `pattern` (frames, VTK pieces).
void removeMatching(const fs::path& subfolder, const std::regex& pattern)
{
	std::error_code error;
	if (!fs::is_directory(subfolder, error)) return;
	for (const fs::directory_entry& entry : fs::directory_iterator(subfolder, error))
		if (entry.is_regular_file(error) && std::regex_match(entry.path().filename().string(), pattern)) removeFile(entry.path());
}
}  // namespace

void prepareSceneOutputFolder(const std::string& folder)
{
	createFolder(folder);
	checkWritable(folder);
	for (const char* name : kRunFiles) removeFile(fs::path(folder) / name);
	removeMatching(fs::path(folder) / "frames", std::regex("frame_[0-9]+\\.png"));
	removeMatching(fs::path(folder) / "vtk", std::regex(".*\\.vtu|series\\.pvd"));
	removeMatching(fs::path(folder) / "vtk" / "series_data", std::regex("frame_[0-9]+\\.vtu"));  // btFemPvdSeries's frames
}

void writeSceneMetrics(const std::string& folder, const nlohmann::json& metrics)
{
	std::ofstream out(folder + "/metrics.json");
	out << metrics.dump(2) << "\n";
	if (!out.flush()) throw btFemError("cannot write " + folder + "/metrics.json");
}

#ifndef BULLETFEM_TESTS_SCENE_TEST_UTIL_H
#define BULLETFEM_TESTS_SCENE_TEST_UTIL_H

// Helpers shared by the scene tests (TestScene*.cpp).

#include <sstream>
#include <string>
#include <vector>

/// The comma-separated cells of one series.csv line.
inline std::vector<std::string> splitCsv(const std::string& line)
{
	std::vector<std::string> cells;
	std::stringstream in(line);
	for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
	return cells;
}

#endif

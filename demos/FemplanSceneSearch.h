#ifndef BULLETFEM_DEMOS_FEMPLAN_SCENE_SEARCH_H
#define BULLETFEM_DEMOS_FEMPLAN_SCENE_SEARCH_H

// Where femplan finds the shipped scenes, so that `femplan run spheres` and `femplan table1`
// work from any folder, in the build tree as well as installed:
//   1. the argument as a path (relative to the current folder);
//   2. the source tree's data/scenes, when this femplan is the one in the build tree;
//   3. the install prefix's share/BulletFEM/scenes, found relative to the executable
//      (PREFIX/bin/femplan -> PREFIX/share/BulletFEM/scenes).
// A name without ".json" also matches NAME.json in 2 and 3.
#include <string>
#include <vector>

/// The shipped scene folders that exist, in search order (2 and 3 above).
std::vector<std::string> femplanSceneFolders();

/// The scene file a `femplan run` argument names; throws btFemError listing every place tried.
std::string femplanFindScene(const std::string& nameOrPath);

#endif

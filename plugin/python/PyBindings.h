// The parts of the bulletfem module, one concept a file (bulletfem_module.cpp puts them together).
#ifndef BULLETFEM_PYTHON_PY_BINDINGS_H
#define BULLETFEM_PYTHON_PY_BINDINGS_H

#include <pybind11/pybind11.h>

#include <mutex>

namespace bulletfem_py
{
void bindMesh(pybind11::module_& m);      // PyMesh.cpp: TetMesh
void bindMaterial(pybind11::module_& m);  // PyBody.cpp: Material
void bindBody(pybind11::module_& m);      // PyBody.cpp: Body
void bindWorld(pybind11::module_& m);     // PyWorld.cpp: World, RigidBody, Follower
void bindPlanner(pybind11::module_& m);   // PyPlanner.cpp: plan_guide_path
void bindScene(pybind11::module_& m);     // PyScene.cpp: run_scene

/// Held (with the GIL released) by every call that plans: OMPL's seed stream and log level are
/// process-global, so two plans in two threads would race on them and lose reproducibility.
std::mutex& plannerMutex();
}  // namespace bulletfem_py

#endif

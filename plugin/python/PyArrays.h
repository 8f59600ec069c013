// Conversions between NumPy arrays / Python sequences and BulletFEM's types, with the checks
// the bindings promise: a wrong shape or dtype is a ValueError naming the argument, a NaN or
// infinity is a ValueError too; nothing is reshaped or cast silently.
#ifndef BULLETFEM_PYTHON_PY_ARRAYS_H
#define BULLETFEM_PYTHON_PY_ARRAYS_H

#include <LinearMath/btVector3.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <Eigen/Core>
#include <string>
#include <vector>

namespace bulletfem_py
{
namespace py = pybind11;

/// "(124, 3)", "(3,)", "a list" ...: how a bad argument looked, for messages.
std::string describeShape(const py::handle& object);

/// A 3-vector from any sequence of three finite numbers (tuple, list, array of shape (3,)).
/// `what` is "function: argument", e.g. "World: gravity".
Eigen::Vector3d toVector3d(const py::handle& object, const std::string& what);
btVector3 toBtVector3(const py::handle& object, const std::string& what);

/// A C-contiguous float64 array of shape (rows, 3) (rows < 0: any, but at least `minRows`).
/// NumPy arrays must already be float64 (no silent cast from float32 or int); other sequences
/// (lists of lists) are converted to float64. Every entry must be finite.
py::array_t<double, py::array::c_style> toRowsOf3(const py::handle& object, long rows, const std::string& what,
												  const std::string& expectation, long minRows = 0);

/// A flat copy of an (N, 3) array, row-major (x0 y0 z0 x1 ...), as btFemBody stores its state.
Eigen::VectorXd flatten(const py::array_t<double, py::array::c_style>& rows);
std::vector<btVector3> toBtVectors(const py::array_t<double, py::array::c_style>& rows);

/// (N, 3) float64 array copied from flat double state (3 entries a node). O(N).
py::array_t<double> rowsFromFlat(const Eigen::VectorXd& flat);
py::array_t<double> rowsFromVectors(const std::vector<btVector3>& points);
py::tuple tupleOf(const btVector3& v);

/// A file path from a str or any os.PathLike (pathlib.Path), through os.fspath.
std::string toPath(const py::handle& object);

}  // namespace bulletfem_py

#endif

#include "PyArrays.h"

#include <cmath>
#include <sstream>

namespace bulletfem_py
{
std::string describeShape(const py::handle& object)
{
	if (py::isinstance<py::array>(object))
	{
		const py::array a = py::reinterpret_borrow<py::array>(object);
		std::ostringstream out;
		out << "(";
		for (py::ssize_t i = 0; i < a.ndim(); ++i) out << (i ? ", " : "") << a.shape(i);
		out << (a.ndim() == 1 ? ",)" : ")") << " " << std::string(py::str(a.dtype()));
		return out.str();
	}
	return "a " + std::string(py::str(object.get_type().attr("__name__")));
}

namespace
{
/// Refuses NumPy arrays of another dtype: casting float32 or int state in silently would hide
/// a caller's bug (and a float32 round trip loses the double state's precision).
void requireFloat64(const py::handle& object, const std::string& what, const std::string& expectation)
{
	if (py::isinstance<py::array>(object) && !py::reinterpret_borrow<py::array>(object).dtype().is(py::dtype::of<double>()))
		throw py::value_error(what + " must be " + expectation + ", got " + describeShape(object));
}

void requireFinite(const double* data, py::ssize_t count, const std::string& what)
{
	for (py::ssize_t i = 0; i < count; ++i)
		if (!std::isfinite(data[i]))
			throw py::value_error(what + " contains a non-finite value (row " + std::to_string(i / 3) + ", column " +
								  std::to_string(i % 3) + ")");
}
}  // namespace

Eigen::Vector3d toVector3d(const py::handle& object, const std::string& what)
{
	// Three numbers of any numeric kind are fine for a vector argument (ints included).
	using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
	Array a;
	if (!py::isinstance<py::str>(object)) a = Array::ensure(object);
	if (!a || a.ndim() != 1 || a.shape(0) != 3)
		throw py::value_error(what + " must be 3 numbers (x, y, z), got " + describeShape(object));
	const double* d = a.data();
	for (int k = 0; k < 3; ++k)
		if (!std::isfinite(d[k])) throw py::value_error(what + " must be finite, got (" + std::to_string(d[0]) + ", " +
														std::to_string(d[1]) + ", " + std::to_string(d[2]) + ")");
	return Eigen::Vector3d(d[0], d[1], d[2]);
}

btVector3 toBtVector3(const py::handle& object, const std::string& what)
{
	const Eigen::Vector3d v = toVector3d(object, what);
	return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z()));
}

py::array_t<double, py::array::c_style> toRowsOf3(const py::handle& object, long rows, const std::string& what,
												  const std::string& expectation, long minRows)
{
	using Array = py::array_t<double, py::array::c_style>;
	requireFloat64(object, what, expectation);
	Array a;
	if (!py::isinstance<py::str>(object)) a = Array::ensure(object);  // a copy only if not contiguous
	if (!a || a.ndim() != 2 || a.shape(1) != 3 || (rows >= 0 && a.shape(0) != rows) || a.shape(0) < minRows)
		throw py::value_error(what + " must be " + expectation + ", got " + describeShape(object));
	requireFinite(a.data(), a.size(), what);
	return a;
}

Eigen::VectorXd flatten(const py::array_t<double, py::array::c_style>& rows)
{
	return Eigen::Map<const Eigen::VectorXd>(rows.data(), rows.size());
}

std::vector<btVector3> toBtVectors(const py::array_t<double, py::array::c_style>& rows)
{
	std::vector<btVector3> out(size_t(rows.shape(0)));
	const double* d = rows.data();
	for (size_t i = 0; i < out.size(); ++i)
		out[i] = btVector3(btScalar(d[3 * i]), btScalar(d[3 * i + 1]), btScalar(d[3 * i + 2]));
	return out;
}

py::array_t<double> rowsFromFlat(const Eigen::VectorXd& flat)
{
	py::array_t<double> out({py::ssize_t(flat.size() / 3), py::ssize_t(3)});
	std::copy(flat.data(), flat.data() + flat.size(), out.mutable_data());
	return out;
}

py::array_t<double> rowsFromVectors(const std::vector<btVector3>& points)
{
	py::array_t<double> out({py::ssize_t(points.size()), py::ssize_t(3)});
	double* d = out.mutable_data();
	for (size_t i = 0; i < points.size(); ++i)
		for (int k = 0; k < 3; ++k) d[3 * i + size_t(k)] = double(points[i][k]);
	return out;
}

std::string toPath(const py::handle& object) { return py::module_::import("os").attr("fspath")(object).cast<std::string>(); }

py::tuple tupleOf(const btVector3& v) { return py::make_tuple(double(v.x()), double(v.y()), double(v.z())); }

}  // namespace bulletfem_py

// bulletfem.TetMesh: btFemTetMesh (validated rest geometry) for Python.
#include "PyArrays.h"
#include "PyBindings.h"

#include <BulletFEM/btFemError.h>
#include <BulletFEM/btFemTetMesh.h>

#include <pybind11/stl.h>
#include <array>
#include <limits>

namespace bulletfem_py
{
namespace
{
std::array<int, 3> toCells(const py::handle& cells)
{
	if (py::isinstance<py::int_>(cells))
	{
		const int n = cells.cast<int>();
		return {{n, n, n}};
	}
	using Array = py::array_t<long long, py::array::c_style | py::array::forcecast>;
	if (py::isinstance<py::array>(cells) && py::reinterpret_borrow<py::array>(cells).dtype().kind() != 'i' &&
		py::reinterpret_borrow<py::array>(cells).dtype().kind() != 'u')
		throw py::value_error("TetMesh.box: cells must be an int or 3 ints, got " + describeShape(cells));
	Array a = py::isinstance<py::str>(cells) ? Array() : Array::ensure(cells);
	if (!a || a.ndim() != 1 || a.shape(0) != 3) throw py::value_error("TetMesh.box: cells must be an int or 3 ints, got " + describeShape(cells));
	for (int k = 0; k < 3; ++k)
		if (py::isinstance<py::float_>(py::reinterpret_borrow<py::sequence>(cells)[size_t(k)]))
			throw py::value_error("TetMesh.box: cells must be integers");
	std::array<int, 3> out;
	for (int k = 0; k < 3; ++k)
	{
		if (a.data()[k] < 1 || a.data()[k] > 100000) throw btFemError("TetMesh.box: cells must be in [1, 100000], got " + std::to_string(a.data()[k]));
		out[size_t(k)] = int(a.data()[k]);
	}
	return out;
}

std::vector<btFemTetMesh::Tet> toTets(const py::handle& object, size_t numNodes)
{
	const std::string expectation = "an (M, 4) integer array of node indices";
	if (py::isinstance<py::array>(object))
	{
		const char kind = py::reinterpret_borrow<py::array>(object).dtype().kind();
		if (kind != 'i' && kind != 'u') throw py::value_error("TetMesh.from_arrays: tets must be " + expectation + ", got " + describeShape(object));
	}
	using Array = py::array_t<long long, py::array::c_style | py::array::forcecast>;
	Array a = py::isinstance<py::str>(object) ? Array() : Array::ensure(object);
	if (!a || a.ndim() != 2 || a.shape(1) != 4)
		throw py::value_error("TetMesh.from_arrays: tets must be " + expectation + ", got " + describeShape(object));
	std::vector<btFemTetMesh::Tet> tets(size_t(a.shape(0)));
	const long long* d = a.data();
	for (size_t t = 0; t < tets.size(); ++t)
		for (size_t k = 0; k < 4; ++k)
		{
			const long long index = d[4 * t + k];
			// fromArrays checks the range too; this keeps a 64-bit index from wrapping into range.
			if (index < 0 || index >= (long long)numNodes)
				throw py::index_error("TetMesh.from_arrays: tets[" + std::to_string(t) + "][" + std::to_string(k) + "] = " +
									  std::to_string(index) + " is not a node index (0 .. " + std::to_string(numNodes) + " - 1)");
			tets[t][k] = int(index);
		}
	return tets;
}

py::array_t<long long> tetArray(const btFemTetMesh& mesh)
{
	py::array_t<long long> out({py::ssize_t(mesh.getNumTets()), py::ssize_t(4)});
	long long* d = out.mutable_data();
	for (int t = 0; t < mesh.getNumTets(); ++t)
		for (int k = 0; k < 4; ++k) d[4 * t + k] = mesh.getTet(t)[size_t(k)];
	return out;
}

py::array_t<long long> triangleArray(const btFemTetMesh& mesh)
{
	const auto& triangles = mesh.getBoundaryTriangles();
	py::array_t<long long> out({py::ssize_t(triangles.size()), py::ssize_t(3)});
	long long* d = out.mutable_data();
	for (size_t t = 0; t < triangles.size(); ++t)
		for (size_t k = 0; k < 3; ++k) d[3 * t + k] = triangles[t][k];
	return out;
}
}  // namespace

void bindMesh(py::module_& m)
{
	py::class_<btFemTetMesh>(m, "TetMesh", R"doc(
Validated rest geometry of a tetrahedral body: node positions (metres) and tets of four node
indices. Every TetMesh that exists is valid (indices in range, no degenerate or duplicate tets;
negatively oriented tets are reoriented and counted). Build one with TetMesh.box, TetMesh.sphere,
TetMesh.load, TetMesh.from_surface_file or TetMesh.from_arrays; invalid input raises
bulletfem.Error naming the file, line or tet. A mesh is a value: World.add_body copies it.
)doc")
		.def_static("box", [](py::object halfExtents, py::object cells) { return btFemTetMesh::box(toBtVector3(halfExtents, "TetMesh.box: half_extents"), toCells(cells)); },
					py::arg("half_extents"), py::arg("cells"),
					R"doc(Axis-aligned box centred at the origin.

half_extents: (hx, hy, hz) in metres, > 0. cells: an int (the same on every axis) or
(nx, ny, nz); each cell is a hexahedron split into six tets (Kuhn subdivision), so the mesh has
(nx+1)(ny+1)(nz+1) nodes and 6 nx ny nz tets.)doc")
		.def_static("sphere", [](double radius, int resolution) { return btFemTetMesh::sphere(btScalar(radius), resolution); }, py::arg("radius"),
					py::arg("resolution"),
					R"doc(A ball of `radius` metres centred at the origin: a resolution^3 Kuhn-split cube mapped
radially onto concentric spheres (boundary nodes lie exactly on the sphere).)doc")
		.def_static("load", [](py::object path) { return btFemTetMesh::load(toPath(path)); }, py::arg("path"),
					R"doc(Reads a tet mesh file; the format follows the extension: .node/.ele (TetGen), .msh (Gmsh
2.x / 4.1 ASCII), .vtk (VTK legacy ASCII), .mesh (MEDIT). Non-tet elements are skipped, inverted
tets reoriented, unreferenced nodes dropped. A malformed file raises bulletfem.Error naming the
file, the line and what was expected (docs/mesh-io.md).)doc")
		.def_static("from_surface_file", [](py::object path, double edgeLength) { return btFemTetMesh::fromSurfaceFile(toPath(path), btScalar(edgeLength)); },
					py::arg("path"), py::arg("edge_length"),
					R"doc(Loads a closed, manifold surface (OBJ, STL, PLY, glTF, OFF, ...) and fills it with tets by
isosurface stuffing on a lattice of spacing `edge_length` metres. Open or non-manifold surfaces
raise bulletfem.Error.)doc")
		.def_static(
			"from_arrays",
			[](py::object nodes, py::object tets) {
				const auto rows = toRowsOf3(nodes, -1, "TetMesh.from_arrays: nodes", "an (N, 3) float64 array of positions (m)", 4);
				return btFemTetMesh::fromArrays(toBtVectors(rows), toTets(tets, size_t(rows.shape(0))), "TetMesh.from_arrays");
			},
			py::arg("nodes"), py::arg("tets"),
			R"doc(Builds and validates a mesh from an (N, 3) float64 array of node positions (m) and an (M, 4)
integer array of node indices. Raises bulletfem.Error naming the offending tet.)doc")
		.def_property_readonly("num_nodes", &btFemTetMesh::getNumNodes, "Number of nodes.")
		.def_property_readonly("num_tets", &btFemTetMesh::getNumTets, "Number of tetrahedra.")
		.def_property_readonly("nodes", [](const btFemTetMesh& mesh) { return rowsFromVectors(mesh.getNodes()); },
							   "Rest node positions, an (N, 3) float64 array in metres (a copy, O(N)).")
		.def_property_readonly("tets", &tetArray, "Tets, an (M, 4) int64 array of node indices, positively oriented (a copy).")
		.def_property_readonly("boundary_triangles", &triangleArray,
							   "Boundary faces, a (K, 3) int64 array of node indices wound counter-clockwise seen from outside (a copy).")
		.def_property_readonly("source", &btFemTetMesh::getSource, "Where the mesh came from (file or generator), as used in messages.")
		.def_property_readonly("num_reoriented_tets", &btFemTetMesh::getNumReorientedTets,
							   "Tets whose node order was flipped to positive orientation during validation.")
		.def("volume", [](const btFemTetMesh& mesh) { return double(mesh.computeVolume()); }, "Total rest volume, the sum of tet volumes (m^3).")
		.def("save", [](const btFemTetMesh& mesh, py::object path) { mesh.save(toPath(path)); }, py::arg("path"),
			 "Writes the mesh; the format follows the extension: .node/.ele (TetGen), .msh (Gmsh 4.1), .vtk, .vtu, .mesh (MEDIT).")
		.def(
			"translated",
			[](const btFemTetMesh& mesh, py::object offset) {
				btFemTetMesh out = mesh;
				out.translate(toBtVector3(offset, "TetMesh.translated: offset"));
				return out;
			},
			py::arg("offset"), "A copy moved by `offset` (m).")
		.def(
			"scaled",
			[](const btFemTetMesh& mesh, py::object factors) {
				btFemTetMesh out = mesh;
				py::object f = py::isinstance<py::float_>(factors) || py::isinstance<py::int_>(factors) ? py::make_tuple(factors, factors, factors) : factors;
				out.scale(toBtVector3(f, "TetMesh.scaled: factors"));
				return out;
			},
			py::arg("factors"), "A copy scaled about the origin by one factor or (fx, fy, fz).")
		.def("__repr__", [](const btFemTetMesh& mesh) {
			return "<bulletfem.TetMesh " + std::to_string(mesh.getNumNodes()) + " nodes, " + std::to_string(mesh.getNumTets()) + " tets from " +
				   mesh.getSource() + ">";
		});
}

}  // namespace bulletfem_py

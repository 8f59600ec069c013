// Structured generators: boxes and balls built from Kuhn-split hexahedra.
#include "BulletFEM/btFemError.h"
#include "BulletFEM/btFemTetMesh.h"

#include <cmath>
#include <sstream>

namespace
{
/// Six tets around the main diagonal of a unit hex; corners are indexed by bits (x=1, y=2, z=4).
/// mirror[a] flips axis a of the pattern (diagonal from the other corner), which keeps
/// neighbouring hexes conforming as long as the flip of axis a depends only on the cell's
/// index along a.
void kuhnTets(const int corner[8], const bool mirror[3], const std::vector<btVector3>& nodes, std::vector<btFemTetMesh::Tet>& out)
{
	static const int kPermutations[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
	int start = 0;
	for (int a = 0; a < 3; ++a)
		if (mirror[a]) start |= 1 << a;
	for (const auto& perm : kPermutations)
	{
		int bits = start;
		btFemTetMesh::Tet t;
		t[0] = corner[bits];
		for (int k = 0; k < 3; ++k)
		{
			bits ^= 1 << perm[k];
			t[size_t(k + 1)] = corner[bits];
		}
		const btVector3 e1 = nodes[size_t(t[1])] - nodes[size_t(t[0])];
		const btVector3 e2 = nodes[size_t(t[2])] - nodes[size_t(t[0])];
		const btVector3 e3 = nodes[size_t(t[3])] - nodes[size_t(t[0])];
		if (e1.dot(e2.cross(e3)) < 0) std::swap(t[2], t[3]);
		out.push_back(t);
	}
}

void checkCells(int nx, int ny, int nz, const char* who)
{
	if (nx < 1 || ny < 1 || nz < 1 || double(nx) * ny * nz > 5e7)
	{
		std::ostringstream msg;
		msg << who << ": cells (" << nx << ", " << ny << ", " << nz << ") must each be >= 1 and total <= 5e7";
		throw btFemError(msg.str());
	}
}

/// Grid nodes of [-1,1]^3 (scaled later) and Kuhn tets; `symmetric` mirrors the pattern in the
/// lower half of each axis so that the mesh is symmetric about the centre.
void buildGrid(int nx, int ny, int nz, bool symmetric, std::vector<btVector3>& nodes, std::vector<btFemTetMesh::Tet>& tets)
{
	auto index = [&](int i, int j, int k) { return (k * (ny + 1) + j) * (nx + 1) + i; };
	nodes.resize(size_t(nx + 1) * size_t(ny + 1) * size_t(nz + 1));
	for (int k = 0; k <= nz; ++k)
		for (int j = 0; j <= ny; ++j)
			for (int i = 0; i <= nx; ++i)
				nodes[size_t(index(i, j, k))] = btVector3(btScalar(-1 + 2.0 * i / nx), btScalar(-1 + 2.0 * j / ny), btScalar(-1 + 2.0 * k / nz));
	tets.reserve(size_t(6) * size_t(nx) * size_t(ny) * size_t(nz));
	for (int k = 0; k < nz; ++k)
		for (int j = 0; j < ny; ++j)
			for (int i = 0; i < nx; ++i)
			{
				int corner[8];
				for (int b = 0; b < 8; ++b) corner[b] = index(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
				const bool mirror[3] = {symmetric && 2 * i < nx, symmetric && 2 * j < ny, symmetric && 2 * k < nz};
				kuhnTets(corner, mirror, nodes, tets);
			}
}
}  // namespace

btFemTetMesh btFemTetMesh::box(const btVector3& halfExtents, int cellsX, int cellsY, int cellsZ)
{
	checkCells(cellsX, cellsY, cellsZ, "btFemTetMesh::box");
	if (!(halfExtents.x() > 0 && halfExtents.y() > 0 && halfExtents.z() > 0))
		throw btFemError("btFemTetMesh::box: half extents must be > 0");
	std::vector<btVector3> nodes;
	std::vector<Tet> tets;
	buildGrid(cellsX, cellsY, cellsZ, false, nodes, tets);
	for (btVector3& p : nodes) p *= halfExtents;
	std::ostringstream source;
	source << "generator box " << cellsX << "x" << cellsY << "x" << cellsZ;
	return fromArrays(nodes, tets, source.str());
}

btFemTetMesh btFemTetMesh::box(const btVector3& halfExtents, const std::array<int, 3>& cells)
{
	return box(halfExtents, cells[0], cells[1], cells[2]);
}

btFemTetMesh btFemTetMesh::box(const btVector3& halfExtents, int cellsPerAxis)
{
	return box(halfExtents, cellsPerAxis, cellsPerAxis, cellsPerAxis);
}

btFemTetMesh btFemTetMesh::sphere(btScalar radius, int resolution)
{
	if (!(radius > 0) || !std::isfinite(radius)) throw btFemError("btFemTetMesh::sphere: radius must be finite and > 0");
	if (resolution < 2 || resolution > 300) throw btFemError("btFemTetMesh::sphere: resolution must be in [2, 300]");
	std::vector<btVector3> nodes;
	std::vector<Tet> tets;
	buildGrid(resolution, resolution, resolution, true, nodes, tets);
	// Map each cube shell |p|_inf = s onto the sphere of radius s (Nowell's smooth cube-to-sphere
	// map), so boundary nodes land on the sphere and tets stay positively oriented.
	for (btVector3& p : nodes)
	{
		const double x = p.x(), y = p.y(), z = p.z();
		const double s = std::max(std::abs(x), std::max(std::abs(y), std::abs(z)));
		if (s == 0) continue;
		const double u = x / s, v = y / s, w = z / s;
		const double mx = u * std::sqrt(std::max(0.0, 1 - v * v / 2 - w * w / 2 + v * v * w * w / 3));
		const double my = v * std::sqrt(std::max(0.0, 1 - w * w / 2 - u * u / 2 + w * w * u * u / 3));
		const double mz = w * std::sqrt(std::max(0.0, 1 - u * u / 2 - v * v / 2 + u * u * v * v / 3));
		p = btVector3(btScalar(radius * s * mx), btScalar(radius * s * my), btScalar(radius * s * mz));
	}
	std::ostringstream source;
	source << "generator sphere r=" << radius << " res=" << resolution;
	return fromArrays(nodes, tets, source.str());
}

btFemTetMesh btFemTetMesh::ring(btScalar innerRadius, btScalar outerRadius, btScalar halfThickness, int cellsAround, int cellsRadial, int cellsAxial)
{
	checkCells(cellsAround, cellsRadial, cellsAxial, "btFemTetMesh::ring");
	if (cellsAround < 3) throw btFemError("btFemTetMesh::ring: cellsAround must be >= 3");
	if (!(innerRadius > 0) || !(outerRadius > innerRadius) || !(halfThickness > 0) || !std::isfinite(outerRadius) || !std::isfinite(halfThickness))
		throw btFemError("btFemTetMesh::ring: radii must satisfy 0 < inner < outer, half thickness > 0, all finite");
	// Polar grid: i around (wraps, so no seam), j radial, k axial. A Kuhn split conforms across the
	// seam because every cell's local axes point the same way (i -> i + 1).
	auto index = [&](int i, int j, int k) { return (k * (cellsRadial + 1) + j) * cellsAround + (i % cellsAround); };
	std::vector<btVector3> nodes(size_t(cellsAround) * size_t(cellsRadial + 1) * size_t(cellsAxial + 1));
	for (int k = 0; k <= cellsAxial; ++k)
		for (int j = 0; j <= cellsRadial; ++j)
			for (int i = 0; i < cellsAround; ++i)
			{
				const double angle = 2 * M_PI * i / cellsAround;
				const double radius = innerRadius + (outerRadius - innerRadius) * double(j) / cellsRadial;
				nodes[size_t(index(i, j, k))] = btVector3(btScalar(radius * std::cos(angle)), btScalar(radius * std::sin(angle)),
														  btScalar(-halfThickness + 2.0 * halfThickness * k / cellsAxial));
			}
	std::vector<Tet> tets;
	for (int k = 0; k < cellsAxial; ++k)
		for (int j = 0; j < cellsRadial; ++j)
			for (int i = 0; i < cellsAround; ++i)
			{
				int corner[8];
				for (int b = 0; b < 8; ++b) corner[b] = index(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
				const bool mirror[3] = {false, false, false};
				kuhnTets(corner, mirror, nodes, tets);
			}
	std::ostringstream source;
	source << "generator ring " << cellsAround << "x" << cellsRadial << "x" << cellsAxial;
	return fromArrays(nodes, tets, source.str());
}

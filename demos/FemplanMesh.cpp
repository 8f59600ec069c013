// femplan mesh-info and femplan convert: tet mesh reports and conversions (docs/mesh-io.md).
#include "FemplanCommands.h"
#include "FemplanOptions.h"

#include <BulletFEM/BulletFEM.h>

#include <CLI/CLI.hpp>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

namespace
{
bool isSurfaceFile(const std::string& path)
{
	static const char* kSurface[] = {".obj", ".stl", ".ply", ".off", ".gltf", ".glb", ".dae", ".3ds", ".fbx"};
	std::string lower = path;
	for (char& c : lower) c = char(std::tolower((unsigned char)c));
	for (const char* ext : kSurface)
		if (lower.size() > std::strlen(ext) && lower.compare(lower.size() - std::strlen(ext), std::strlen(ext), ext) == 0) return true;
	return false;
}

/// A tet mesh from any input: tet formats directly, surfaces through the mesher (edge > 0).
btFemTetMesh loadAny(const std::string& path, double edge)
{
	if (!isSurfaceFile(path))
	{
		btFemMeshLoadReport report;
		btFemTetMesh mesh = btFemTetMesh::load(path, report);
		std::printf("%s", report.summary().c_str());
		return mesh;
	}
	btFemSurfaceMesh surface = btFemSurfaceMesh::load(path);
	const btFemSurfaceTopology topo = surface.computeTopology();
	std::printf("%s: surface, %d vertices (%d welded), %d triangles (%d collapsed dropped), %d edges, %d open, %d non-manifold, %d components\n", path.c_str(),
				surface.getNumVertices(), surface.getNumWeldedVertices(), surface.getNumTriangles(), surface.getNumCollapsedTriangles(), topo.m_numEdges,
				topo.m_numOpenEdges, topo.m_numNonManifoldEdges, topo.m_numComponents);
	if (topo.isClosedManifold()) std::printf("  enclosed volume %.6g\n", std::abs(surface.computeEnclosedVolume()));
	if (edge <= 0) throw btFemError(path + ": a surface; give --edge H to tetrahedralize it");
	btFemStuffingSettings settings;
	settings.m_edgeLength = edge;
	btFemStuffingReport r;
	btFemTetMesh mesh = btFemIsosurfaceStuffing::mesh(surface, settings, &r);
	std::printf("isosurface stuffing, h = %g: lattice %dx%dx%d, %d vertices warped, %d tets in %.1f ms, volume %.6g (%+.3f %% of the surface's)\n", edge,
				r.m_latticeCells[0], r.m_latticeCells[1], r.m_latticeCells[2], r.m_numWarpedVertices, r.m_numOutputTets, 1000 * r.m_seconds, r.m_meshVolume,
				100 * (r.m_meshVolume / r.m_surfaceVolume - 1));
	return mesh;
}

struct MeshOptions
{
	std::string m_in, m_out;
	double m_edge = 0;  ///< isosurface stuffing edge length, 0: not given
};

void addEdgeOption(CLI::App* command, MeshOptions& options)
{
	command->add_option("--edge", options.m_edge, "tetrahedralize a surface input with this lattice edge length (m)")->check(femplanPositive("length"));
}
}  // namespace

FemplanCommand addMeshInfoCommand(CLI::App& app)
{
	auto options = std::make_shared<MeshOptions>();
	CLI::App* command = app.add_subcommand("mesh-info", "quality report of a tet mesh (.node/.ele .msh .vtk .mesh) or a surface (tetrahedralized with --edge)");
	command->add_option("FILE", options->m_in, "the mesh file")->required();
	addEdgeOption(command, *options);
	return {command, [options] {
				const btFemTetMesh mesh = loadAny(options->m_in, options->m_edge);
				std::printf("%s", btFemComputeMeshQuality(mesh, 5).format().c_str());
				return 0;
			}};
}

FemplanCommand addConvertCommand(CLI::App& app)
{
	auto options = std::make_shared<MeshOptions>();
	CLI::App* command = app.add_subcommand("convert", "convert a tet mesh, or tetrahedralize a surface (--edge), into .node .msh .vtk .vtu .mesh");
	command->add_option("IN", options->m_in, "the input mesh or surface")->required();
	command->add_option("OUT", options->m_out, "the output tet mesh; its extension picks the format")->required();
	addEdgeOption(command, *options);
	return {command, [options] {
				const btFemTetMesh mesh = loadAny(options->m_in, options->m_edge);
				mesh.save(options->m_out);
				std::printf("wrote %s: %d nodes, %d tets\n", options->m_out.c_str(), mesh.getNumNodes(), mesh.getNumTets());
				return 0;
			}};
}

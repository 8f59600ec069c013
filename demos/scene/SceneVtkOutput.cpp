#include "SceneVtkOutput.h"
#include "SceneRigidShape.h"

#include <BulletFEM/btFemVtkFrame.h>

#include <sys/stat.h>

namespace
{
/// mkdir -p; returns its argument so that it can run before m_series is constructed.
const std::string& makeDirectories(const std::string& path)
{
	for (size_t pos = 0; (pos = path.find('/', pos + 1)) != std::string::npos;) ::mkdir(path.substr(0, pos).c_str(), 0755);
	::mkdir(path.c_str(), 0755);
	return path;
}

void addBodies(btFemVtkFrame& frame, SceneWorld& world)
{
	for (int i = 0; i < world.getNumBodies(); ++i) frame.addBody(world.body(i));
}

void addRigidSurfaces(btFemVtkFrame& frame, SceneWorld& world)
{
	for (int i = 0; i < world.getNumRigidBodies(); ++i)
	{
		const btRigidBody& body = world.rigidBody(i);
		const SceneRigidSurface surface = rigidSurface(*body.getCollisionShape(), body.getWorldTransform(), world.scene());
		std::vector<btVector3> velocities;
		for (const btVector3& v : surface.m_vertices) velocities.push_back(body.getVelocityInLocalPoint(v - body.getCenterOfMassPosition()));
		frame.addSurface(world.rigidDescription(i).m_name, surface.m_vertices, surface.m_triangles, velocities);
	}
}

/// Tet cells of the solids, each tagged with its obstacle and whether it is a probe cell.
void addSolids(btFemVtkFrame& frame, const std::vector<SceneSolid>& solids, std::vector<double>& obstacle, std::vector<double>& centreSpace)
{
	for (size_t i = 0; i < solids.size(); ++i)
	{
		std::vector<btVector3> nodes;
		for (const Eigen::Vector3d& x : solids[i].m_nodes) nodes.emplace_back(btScalar(x.x()), btScalar(x.y()), btScalar(x.z()));
		frame.addTets("solid of " + solids[i].m_name, nodes, solids[i].m_tets);
		for (size_t t = 0; t < solids[i].m_tets.size(); ++t)
		{
			obstacle.push_back(double(i));
			centreSpace.push_back(int(t) < solids[i].m_numCentreSpaceTets ? 1 : 0);
		}
	}
}
}  // namespace

SceneVtkOutput::SceneVtkOutput(const std::string& directory) : m_series(makeDirectories(directory) + "/series.pvd") {}

void SceneVtkOutput::writeFrame(double time, SceneWorld& world, const std::vector<btVector3>& guidePath)
{
	btFemVtkFrame frame;
	addBodies(frame, world);
	addRigidSurfaces(frame, world);
	if (guidePath.size() >= 2) frame.addPolyline("guide path", guidePath);
	m_series.writeFrame(time, frame);
}

void writeScenePlanVtu(const std::string& path, SceneWorld& world, const std::vector<SceneSolid>& solids,
					   const std::vector<std::vector<btVector3>>& guidePaths)
{
	const size_t slash = path.rfind('/');
	if (slash != std::string::npos) makeDirectories(path.substr(0, slash));
	btFemVtkFrame frame;
	addBodies(frame, world);
	std::vector<double> obstacle(size_t(frame.getNumCells()), -1), centreSpace(size_t(frame.getNumCells()), 0);
	addSolids(frame, solids, obstacle, centreSpace);
	addRigidSurfaces(frame, world);
	for (size_t k = 0; k < guidePaths.size(); ++k)
	{
		if (guidePaths[k].size() < 2) continue;
		const std::string& robot = world.bodyDescription(world.robotIndices()[k]).m_name;
		frame.addPolyline(guidePaths.size() == 1 ? "guide path" : "guide path of " + robot, guidePaths[k]);
	}
	obstacle.resize(size_t(frame.getNumCells()), -1);  // the surfaces and paths
	centreSpace.resize(size_t(frame.getNumCells()), 0);
	frame.addCellField("solid_of_obstacle", obstacle);
	frame.addCellField("centre_space", centreSpace);
	frame.write(path);
}

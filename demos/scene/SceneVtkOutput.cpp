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
}  // namespace

SceneVtkOutput::SceneVtkOutput(const std::string& directory) : m_series(makeDirectories(directory) + "/series.pvd") {}

void SceneVtkOutput::writeFrame(double time, SceneWorld& world, const std::vector<btVector3>& guidePath)
{
	btFemVtkFrame frame;
	for (int i = 0; i < world.getNumBodies(); ++i) frame.addBody(world.body(i));
	for (int i = 0; i < world.getNumRigidBodies(); ++i)
	{
		const btRigidBody& body = world.rigidBody(i);
		const SceneRigidSurface surface = rigidSurface(*body.getCollisionShape(), body.getWorldTransform(), world.scene());
		std::vector<btVector3> velocities;
		for (const btVector3& v : surface.m_vertices) velocities.push_back(body.getVelocityInLocalPoint(v - body.getCenterOfMassPosition()));
		frame.addSurface(world.rigidDescription(i).m_name, surface.m_vertices, surface.m_triangles, velocities);
	}
	if (guidePath.size() >= 2) frame.addPolyline("guide path", guidePath);
	m_series.writeFrame(time, frame);
}

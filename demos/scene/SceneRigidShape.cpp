// Scene rigid bodies: their Bullet shapes and the triangles that draw them.
#include "SceneRigidShape.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletFEM/btFemError.h>
#include <BulletFEM/btFemSurfaceMesh.h>
#include <BulletFEM/btFemTetMesh.h>
#include <LinearMath/btConvexHullComputer.h>

#include <cmath>

namespace
{
std::string directoryOf(const std::string& path)
{
	const size_t slash = path.find_last_of('/');
	return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

bool hasTetExtension(const std::string& path)
{
	for (const char* ext : {".node", ".ele", ".msh", ".vtk", ".mesh"})
	{
		const std::string e(ext);
		if (path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0) return true;
	}
	return false;
}

/// The vertices of a mesh file: a tet mesh's boundary nodes, or a surface's vertices.
std::vector<btVector3> meshVertices(const std::string& path)
{
	if (hasTetExtension(path)) return btFemSurfaceMesh::fromTetMeshBoundary(btFemTetMesh::load(path)).getVertices();
	return btFemSurfaceMesh::load(path).getVertices();
}

std::unique_ptr<btCollisionShape> hullShape(const SceneDescription& scene, const SceneRigidShape& s, const std::string& where)
{
	const std::string path = s.m_file[0] == '/' ? s.m_file : directoryOf(scene.m_file) + "/" + s.m_file;
	std::vector<btVector3> vertices;
	try
	{
		vertices = meshVertices(path);
	}
	catch (const btFemError& e)
	{
		throw btFemError(where + ".file: " + e.what());
	}
	auto hull = std::make_unique<btConvexHullShape>();
	for (const btVector3& v : vertices) hull->addPoint(v * btScalar(s.m_scale), false);
	// No optimizeConvexHull(): btConvexHullComputer rounds the points to an integer grid (1e-4 of
	// the size); the support mapping over all points is the exact hull.
	// The drawn hull is the collision surface: no margin around it (boxes alike, see below).
	// The cached bounding box includes the margin: recompute it after.
	hull->setMargin(0);
	hull->recalcLocalAabb();
	btVector3 lo, hi;
	hull->getAabb(btTransform::getIdentity(), lo, hi);
	if (!((hi - lo).x() > 0 && (hi - lo).y() > 0 && (hi - lo).z() > 0)) throw btFemError(where + ".file: " + path + ": the mesh is flat, its convex hull has no volume");
	return hull;
}

void addQuad(SceneRigidSurface& out, const btVector3& a, const btVector3& b, const btVector3& c, const btVector3& d)
{
	const int base = int(out.m_vertices.size());
	out.m_vertices.insert(out.m_vertices.end(), {a, b, c, d});
	out.m_triangles.push_back({base, base + 1, base + 2});
	out.m_triangles.push_back({base, base + 2, base + 3});
}

void boxSurface(const btVector3& h, SceneRigidSurface& out)
{
	for (int axis = 0; axis < 3; ++axis)
		for (int side = -1; side <= 1; side += 2)
		{
			btVector3 n(0, 0, 0), u(0, 0, 0), v(0, 0, 0);
			n[axis] = btScalar(side) * h[axis];
			u[(axis + 1) % 3] = h[(axis + 1) % 3];
			v[(axis + 2) % 3] = h[(axis + 2) % 3];
			if (side < 0) std::swap(u, v);  // outward winding on both sides
			addQuad(out, n - u - v, n + u - v, n + u + v, n - u + v);
		}
}

/// A sphere of `radius` whose upper half is moved up by `lift` and lower half down (a capsule
/// along y for lift > 0), as a latitude-longitude grid; a capsule's equator is there twice, the
/// band between the copies being its cylinder.
void roundSurface(double radius, double lift, SceneRigidSurface& out)
{
	const int rings = 16, sectors = 32;
	std::vector<std::pair<double, double>> rows;  // (polar angle, y offset)
	for (int i = 0; i <= rings / 2; ++i) rows.emplace_back(M_PI * i / rings, lift);
	for (int i = lift > 0 ? rings / 2 : rings / 2 + 1; i <= rings; ++i) rows.emplace_back(M_PI * i / rings, -lift);
	for (const auto& row : rows)
		for (int j = 0; j <= sectors; ++j)
		{
			const double phi = 2 * M_PI * j / sectors, r = radius * std::sin(row.first);
			out.m_vertices.emplace_back(btScalar(r * std::cos(phi)), btScalar(radius * std::cos(row.first) + row.second), btScalar(r * std::sin(phi)));
		}
	for (int i = 0; i + 1 < int(rows.size()); ++i)
		for (int j = 0; j < sectors; ++j)
		{
			const int a = i * (sectors + 1) + j, b = a + sectors + 1;
			out.m_triangles.push_back({a, a + 1, b});
			out.m_triangles.push_back({a + 1, b + 1, b});
		}
}

void hullSurface(const btConvexHullShape& hull, SceneRigidSurface& out)
{
	btConvexHullComputer computer;
	computer.compute(&hull.getUnscaledPoints()->getX(), sizeof(btVector3), hull.getNumPoints(), 0, 0);
	for (int f = 0; f < computer.faces.size(); ++f)
	{
		const btConvexHullComputer::Edge* first = &computer.edges[computer.faces[f]];
		const int base = int(out.m_vertices.size());
		const btConvexHullComputer::Edge* e = first;
		do
		{
			out.m_vertices.push_back(computer.vertices[e->getSourceVertex()]);
			e = e->getNextEdgeOfFace();
		} while (e != first);
		for (int k = base + 1; k + 1 < int(out.m_vertices.size()); ++k) out.m_triangles.push_back({base, k, k + 1});
	}
}
}  // namespace

btQuaternion sceneRotation(const btVector3& degrees)
{
	const btScalar k = btScalar(M_PI / 180);
	const btQuaternion qx(btVector3(1, 0, 0), degrees.x() * k), qy(btVector3(0, 1, 0), degrees.y() * k), qz(btVector3(0, 0, 1), degrees.z() * k);
	return qz * qy * qx;  // X first, then Y, then Z
}

std::unique_ptr<btCollisionShape> buildRigidShape(const SceneDescription& scene, size_t index)
{
	const SceneRigidShape& s = scene.m_rigidBodies[index].m_shape;
	const std::string where = scene.m_file + ": rigid_bodies[" + std::to_string(index) + "].shape";
	if (s.m_type == "plane") return std::make_unique<btStaticPlaneShape>(s.m_normal, btScalar(s.m_offset));
	if (s.m_type == "box")
	{
		// Bullet keeps a box's margin inside its half extents: the surface stays the given box.
		return std::make_unique<btBoxShape>(s.m_halfExtents);
	}
	if (s.m_type == "sphere") return std::make_unique<btSphereShape>(btScalar(s.m_radius));
	if (s.m_type == "capsule") return std::make_unique<btCapsuleShape>(btScalar(s.m_radius), btScalar(s.m_height));
	if (s.m_type == "mesh") return hullShape(scene, s, where);
	throw btFemError(where + ".type: unknown shape type '" + s.m_type + "'");
}

void worldPlane(const btCollisionShape& planeShape, const btTransform& pose, btVector3& normal, btScalar& offset)
{
	const btStaticPlaneShape& plane = static_cast<const btStaticPlaneShape&>(planeShape);
	normal = pose.getBasis() * plane.getPlaneNormal();
	offset = plane.getPlaneConstant() + normal.dot(pose.getOrigin());
}

SceneRigidSurface rigidSurface(const btCollisionShape& shape, const btTransform& pose, const SceneDescription& scene)
{
	SceneRigidSurface out;
	switch (shape.getShapeType())
	{
		case STATIC_PLANE_PROXYTYPE:
		{
			btVector3 n;
			btScalar d;
			worldPlane(shape, pose, n, d);
			const btVector3 centre = btScalar(0.5) * (scene.m_boundsMin + scene.m_boundsMax);
			const btVector3 onPlane = centre - (n.dot(centre) - d) * n;
			btVector3 u, v;
			btPlaneSpace1(n, u, v);
			const btScalar half = (scene.m_boundsMax - scene.m_boundsMin).length();
			addQuad(out, onPlane - half * u - half * v, onPlane + half * u - half * v, onPlane + half * u + half * v, onPlane - half * u + half * v);
			if ((u.cross(v)).dot(n) < 0)
				for (auto& t : out.m_triangles) std::swap(t[1], t[2]);
			return out;  // already in world coordinates
		}
		case BOX_SHAPE_PROXYTYPE:
			boxSurface(static_cast<const btBoxShape&>(shape).getHalfExtentsWithMargin(), out);
			break;
		case SPHERE_SHAPE_PROXYTYPE:
			roundSurface(double(static_cast<const btSphereShape&>(shape).getRadius()), 0, out);
			break;
		case CAPSULE_SHAPE_PROXYTYPE:
		{
			const btCapsuleShape& capsule = static_cast<const btCapsuleShape&>(shape);
			roundSurface(double(capsule.getRadius()), double(capsule.getHalfHeight()), out);
			break;
		}
		case CONVEX_HULL_SHAPE_PROXYTYPE:
			hullSurface(static_cast<const btConvexHullShape&>(shape), out);
			break;
		default:
			break;  // scenes make no other shapes
	}
	for (btVector3& v : out.m_vertices) v = pose * v;
	return out;
}

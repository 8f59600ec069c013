#ifndef RIGID_SURFACE_TEST_UTIL_H
#define RIGID_SURFACE_TEST_UTIL_H

// An independent measure of rigid shapes inside FEM bodies for the tests (issue 32): points
// sampled on the rigid shape's surface, from the shape's own analytic formula, tested against
// the FEM body's tets exactly; the depth of a sample inside is its distance to the body's
// boundary surface. It does not use the solver's distances or the library's penetration measure
// (btFemPenetration.cpp samples shapes the same way, and is checked by this one: the two are kept
// apart on purpose).

#include "BulletFEM/btFemBody.h"
#include "contact/btFemContactGeometry.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <gtest/gtest.h>
#include <cmath>
#include <limits>
#include <vector>

/// Points on the surface of a sphere, capsule, box or Y-up cylinder (its local frame), about
/// `spacing` apart (a cylinder: its side and caps as Bullet grows its core by the margin; the
/// margin's rounded rim is left out).
inline std::vector<Eigen::Vector3d> sampleRigidSurface(const btCollisionShape& shape, double spacing)
{
	std::vector<Eigen::Vector3d> out;
	auto sphere = [&](const Eigen::Vector3d& centre, double r, double zLo, double zHi, int axis) {
		// Fibonacci points on the sphere, kept where the coordinate along `axis` lies in [zLo, zHi].
		const int n = std::max(64, int(4 * M_PI * r * r / (spacing * spacing)));
		for (int i = 0; i < n; ++i)
		{
			const double z = 1 - 2 * (i + 0.5) / n, phi = i * M_PI * (3 - std::sqrt(5.0));
			const double s = std::sqrt(1 - z * z);
			Eigen::Vector3d u(s * std::cos(phi), s * std::sin(phi), z);
			std::swap(u[2], u[axis]);
			if (u[axis] * r < zLo || u[axis] * r > zHi) continue;
			out.push_back(centre + r * u);
		}
	};
	if (shape.getShapeType() == SPHERE_SHAPE_PROXYTYPE)
		sphere(Eigen::Vector3d::Zero(), static_cast<const btSphereShape&>(shape).getRadius(), -1e9, 1e9, 2);
	else if (shape.getShapeType() == CAPSULE_SHAPE_PROXYTYPE)
	{
		const btCapsuleShape& c = static_cast<const btCapsuleShape&>(shape);
		const int axis = c.getUpAxis();
		const double r = c.getRadius(), half = c.getHalfHeight();
		Eigen::Vector3d top = Eigen::Vector3d::Zero(), bottom = Eigen::Vector3d::Zero();
		top[axis] = half;
		bottom[axis] = -half;
		sphere(top, r, 0, 1e9, axis);
		sphere(bottom, r, -1e9, 0, axis);
		const int around = std::max(16, int(2 * M_PI * r / spacing)), along = std::max(2, int(2 * half / spacing) + 1);
		for (int i = 0; i < around; ++i)
			for (int j = 0; j < along; ++j)
			{
				Eigen::Vector3d p = Eigen::Vector3d::Zero();
				const double a = 2 * M_PI * i / around;
				p[(axis + 1) % 3] = r * std::cos(a);
				p[(axis + 2) % 3] = r * std::sin(a);
				p[axis] = -half + 2 * half * j / (along - 1);
				out.push_back(p);
			}
	}
	else if (shape.getShapeType() == CYLINDER_SHAPE_PROXYTYPE)
	{
		const btCylinderShape& c = static_cast<const btCylinderShape&>(shape);
		const btVector3 e = c.getHalfExtentsWithoutMargin();
		const double m = c.getMargin(), r = e.x(), half = e.y();
		const int around = std::max(32, int(2 * M_PI * (r + m) / spacing)), along = std::max(2, int(2 * half / spacing) + 1);
		for (int i = 0; i < around; ++i)
		{
			const double a = 2 * M_PI * i / around;
			for (int j = 0; j < along; ++j) out.emplace_back((r + m) * std::cos(a), -half + 2 * half * j / (along - 1), (r + m) * std::sin(a));
			for (int k = 0; k * spacing < r; ++k)
				for (int side = -1; side <= 1; side += 2) out.emplace_back(k * spacing * std::cos(a), side * (half + m), k * spacing * std::sin(a));
		}
	}
	else if (shape.getShapeType() == BOX_SHAPE_PROXYTYPE)
	{
		const btVector3 e = static_cast<const btBoxShape&>(shape).getHalfExtentsWithMargin();
		for (int axis = 0; axis < 3; ++axis)
			for (int side = -1; side <= 1; side += 2)
			{
				const int u = (axis + 1) % 3, v = (axis + 2) % 3;
				const int nu = std::max(2, int(2 * e[u] / spacing) + 1), nv = std::max(2, int(2 * e[v] / spacing) + 1);
				for (int i = 0; i < nu; ++i)
					for (int j = 0; j < nv; ++j)
					{
						Eigen::Vector3d p;
						p[axis] = side * e[axis];
						p[u] = -e[u] + 2 * e[u] * i / (nu - 1);
						p[v] = -e[v] + 2 * e[v] * j / (nv - 1);
						out.push_back(p);
					}
			}
	}
	return out;
}

/// Deepest sample of the rigid body's surface inside `body` (0: none inside), brute force.
inline double rigidDepthInFemBody(const btRigidBody& rigid, const btFemBody& body, double spacing, int* numInside = nullptr)
{
	if (sampleRigidSurface(*rigid.getCollisionShape(), spacing).empty()) ADD_FAILURE() << "no samples for this shape type: the measure would always say 0";
	const btTransform& T = rigid.getWorldTransform();
	const auto& tets = body.getMesh().getTets();
	const Eigen::VectorXd& x = body.getPositions();
	auto node = [&](int i) { return Eigen::Vector3d(x.segment<3>(3 * i)); };
	double deepest = 0;
	int inside = 0;
	Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
	for (int i = 0; i < body.getNumNodes(); ++i)
	{
		lo = lo.cwiseMin(node(i));
		hi = hi.cwiseMax(node(i));
	}
	for (const Eigen::Vector3d& local : sampleRigidSurface(*rigid.getCollisionShape(), spacing))
	{
		const btVector3 w = T * btVector3(btScalar(local.x()), btScalar(local.y()), btScalar(local.z()));
		const Eigen::Vector3d p(w.x(), w.y(), w.z());
		if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;  // outside the body's box
		bool in = false;
		for (const auto& t : tets)
			if (btFemPointInTet(p, node(t[0]), node(t[1]), node(t[2]), node(t[3])))
			{
				in = true;
				break;
			}
		if (!in) continue;
		++inside;
		double d = std::numeric_limits<double>::infinity();
		for (const auto& t : body.getMesh().getBoundaryTriangles()) d = std::min(d, (p - btFemClosestPointOnTriangle(p, node(t[0]), node(t[1]), node(t[2]))).norm());
		deepest = std::max(deepest, d);
	}
	if (numInside) *numInside = inside;
	return deepest;
}

#endif

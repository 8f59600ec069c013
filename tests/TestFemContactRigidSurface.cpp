// Rigid surfaces against FEM faces (issue 32, item 2): a smooth or sharp rigid shape may not pass
// into an FEM body between its nodes. The distance routine against brute force, then shapes
// resting on a coarse soft slab, measured by sampling the rigid surface against the slab's tets
// (RigidSurfaceTestUtil.h), not by the solver's own distances.
#include "FemContactTestUtil.h"
#include "RigidSurfaceTestUtil.h"
#include "contact/btFemConvexDistance.h"

#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include "ReleasePassOnly.h"

#include <gtest/gtest.h>
#include <cstdio>
#include <cstdlib>
#include <random>

namespace
{
const btScalar kH = btScalar(1.0 / 60);

Eigen::Vector3d randomPoint(std::mt19937& rng, double r)
{
	std::uniform_real_distribution<double> u(-r, r);
	return Eigen::Vector3d(u(rng), u(rng), u(rng));
}

/// Signed distance of local point p to the full shape (analytic: sphere, capsule, box, cylinder
/// as Bullet rounds it: its core grown by the margin).
double analyticDistance(const btCollisionShape& shape, const Eigen::Vector3d& p)
{
	switch (shape.getShapeType())
	{
		case SPHERE_SHAPE_PROXYTYPE: return p.norm() - static_cast<const btSphereShape&>(shape).getRadius();
		case CAPSULE_SHAPE_PROXYTYPE:
		{
			const btCapsuleShape& c = static_cast<const btCapsuleShape&>(shape);
			Eigen::Vector3d q = Eigen::Vector3d::Zero();  // the nearest point of its segment
			q[c.getUpAxis()] = std::max(-double(c.getHalfHeight()), std::min(double(c.getHalfHeight()), p[c.getUpAxis()]));
			return (p - q).norm() - c.getRadius();
		}
		case BOX_SHAPE_PROXYTYPE:
		{
			const btVector3 e = static_cast<const btBoxShape&>(shape).getHalfExtentsWithMargin();
			const Eigen::Vector3d q = p.cwiseAbs() - Eigen::Vector3d(e.x(), e.y(), e.z());
			return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
		}
		case CYLINDER_SHAPE_PROXYTYPE:
		{
			// Y-up cylinder: its core (half extents less the margin), grown by the margin.
			const btCylinderShape& c = static_cast<const btCylinderShape&>(shape);
			const btVector3 e = c.getHalfExtentsWithoutMargin();
			const double radial = std::hypot(p.x(), p.z()) - e.x(), axial = std::abs(p.y()) - e.y();
			const double core = std::hypot(std::max(radial, 0.0), std::max(axial, 0.0)) + std::min(std::max(radial, axial), 0.0);
			return core - c.getMargin();
		}
	}
	return 0;
}

/// Brute-force distance of a triangle to a shape at the origin: the smallest analytic distance
/// over a fine barycentric grid of the triangle.
double bruteForce(const btCollisionShape& shape, const std::array<Eigen::Vector3d, 3>& t, int n)
{
	double best = 1e300;
	for (int i = 0; i <= n; ++i)
		for (int j = 0; i + j <= n; ++j)
		{
			const double a = double(i) / n, b = double(j) / n;
			best = std::min(best, analyticDistance(shape, (1 - a - b) * t[0] + a * t[1] + b * t[2]));
		}
	return best;
}
}  // namespace

TEST(FemRigidSurface, ShapeTriangleDistanceMatchesBruteForce)
{
	// Random triangles outside each shape; GJK's distance is never above the sampled minimum (it
	// is the exact one) and within the grid's resolution of it, and its closest points are a
	// point of the triangle at that distance from the shape.
	std::mt19937 rng(32);
	btSphereShape sphere(0.1f);
	btCapsuleShape capsule(0.05f, 0.2f);
	btBoxShape box(btVector3(0.1f, 0.05f, 0.2f));
	btCylinderShape cylinder(btVector3(0.08f, 0.1f, 0.08f));
	const btCollisionShape* shapes[] = {&sphere, &capsule, &box, &cylinder};
	const char* names[] = {"sphere", "capsule", "box", "cylinder"};
	const int n = 240;
	for (int s = 0; s < 4; ++s)
	{
		double worst = 0;
		int tested = 0;
		for (int trial = 0; trial < 60; ++trial)
		{
			const Eigen::Vector3d centre = randomPoint(rng, 0.3);
			std::array<Eigen::Vector3d, 3> t{{centre + randomPoint(rng, 0.12), centre + randomPoint(rng, 0.12), centre + randomPoint(rng, 0.12)}};
			const double brute = bruteForce(*shapes[s], t, n);
			if (brute < 0.005) continue;  // touching or inside: no separation to compare
			btFemShapeTriangleDistance d;
			ASSERT_TRUE(btFemShapeTriangle(shapes[s], btTransform::getIdentity(), t, d)) << names[s] << " trial " << trial;
			const Eigen::Vector3d onTriangle = d.m_weights[0] * t[0] + d.m_weights[1] * t[1] + d.m_weights[2] * t[2];
			// Grid spacing at most 0.24 / n * sqrt(3) per edge: the sampled minimum is that close.
			const double resolution = 0.25 * std::sqrt(3.0) * 2 / n;
			EXPECT_LE(d.m_distance, brute + 1e-6) << names[s] << " trial " << trial;
			EXPECT_GE(d.m_distance, brute - resolution) << names[s] << " trial " << trial;
			EXPECT_NEAR(analyticDistance(*shapes[s], onTriangle), d.m_distance, 1e-5) << names[s] << " trial " << trial;
			EXPECT_NEAR((onTriangle - d.m_onShape).norm(), d.m_distance, 1e-6) << names[s] << " trial " << trial;
			EXPECT_NEAR(analyticDistance(*shapes[s], d.m_onShape), 0.0, 1e-5) << names[s] << " trial " << trial;
			worst = std::max(worst, brute - d.m_distance);
			++tested;
		}
		std::printf("%s: %d triangles, largest brute force - GJK %.3g m\n", names[s], tested, worst);
		EXPECT_GT(tested, 20);
	}
}

namespace
{
struct SlabResult
{
	double m_depth = 0;        ///< deepest rigid surface sample inside the slab over the run (m)
	double m_finalSpeed = 0;   ///< rigid body's speed at the end (m/s)
	double m_nodeSpeed = 0;    ///< fastest slab node at the end (m/s)
	double m_height = 0;       ///< rigid body's centre height at the end (m)
};

/// A dynamic rigid body of `shape` (0.5 kg) dropped from `drop` above a 5e4 Pa slab whose top
/// nodes are 5 cm apart, clamped below, and left for `seconds`.
SlabResult dropOnCoarseSlab(btCollisionShape& shape, const btQuaternion& rotation, double restHeight, double drop, double seconds, const char* what)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	auto slab = makeBox(btVector3(0.2f, 0.05f, 0.2f), {{8, 2, 8}}, btFemMaterial(5e4f, 0.3f, 1000, 1.0f), btVector3(0, -0.05f, 0), "slab");
	fixPlane(*slab, 1, -0.1f);
	w.m_world.addFemBody(slab.get());
	const btScalar mass = 0.5f;
	btVector3 inertia;
	shape.calculateLocalInertia(mass, inertia);
	btRigidBody body(btRigidBody::btRigidBodyConstructionInfo(mass, nullptr, &shape, inertia));
	// Over the middle of a cell of the slab's top (nodes every 5 cm): the lowest point falls
	// between four nodes, as far from them as it can be.
	body.setWorldTransform(btTransform(rotation, btVector3(0.025f, btScalar(restHeight + drop), 0.025f)));
	body.setActivationState(DISABLE_DEACTIVATION);
	RigidInWorld inWorld(w.m_world, &body);
	SlabResult r;
	const int steps = int(seconds / kH + 0.5);
	for (int step = 0; step < steps; ++step)
	{
		w.step(1, kH);
		r.m_depth = std::max(r.m_depth, rigidDepthInFemBody(body, *slab, 0.002));
		if (getenv("RIGID_SURFACE_TRACE") && step % 15 == 0)
			std::printf("  t %.2f centre %.4f %.4f %.4f v %.4f %.4f %.4f w %.3f %.3f %.3f\n", (step + 1) * kH, body.getCenterOfMassPosition().x(), body.getCenterOfMassPosition().y(),
						body.getCenterOfMassPosition().z(), body.getLinearVelocity().x(), body.getLinearVelocity().y(), body.getLinearVelocity().z(), body.getAngularVelocity().x(),
						body.getAngularVelocity().y(), body.getAngularVelocity().z());
	}
	r.m_finalSpeed = std::max(double(body.getLinearVelocity().length()), double(body.getAngularVelocity().length()) * 0.05);
	for (int i = 0; i < slab->getNumNodes(); ++i) r.m_nodeSpeed = std::max(r.m_nodeSpeed, double(slab->getNodeVelocity(i).length()));
	r.m_height = body.getCenterOfMassPosition().y();
	std::printf("%s on a coarse slab: deepest surface point %.3g m inside, centre at %.4f m, speed %.3g m/s, slab nodes %.3g m/s\n", what, r.m_depth, r.m_height,
				r.m_finalSpeed, r.m_nodeSpeed);
	return r;
}
}  // namespace

TEST(FemRigidSurface, SphereDroppedOnACoarseSlabDoesNotSinkBetweenNodes)
{
	// The case: before, the ball came to rest 20 mm inside the slab (17 % of its volume),
	// its surface passing between the nodes while every node stayed outside it.
	btSphereShape sphere(0.04f);
	const SlabResult r = dropOnCoarseSlab(sphere, btQuaternion::getIdentity(), 0.04, 0.01, 3.0, "sphere r 4 cm");
	EXPECT_LT(r.m_depth, 1e-3 * 0.08);  // 1e-3 of the smallest body's size (the ball's diameter)
	EXPECT_GT(r.m_height, 0.04 - 0.005);  // it rests in the soft slab's dent, not through it
	// (Not yet checked: that it is quiet. A round body rolls to and fro across this coarse mesh's
	// nodes, 1-3 cm/s after 3 s, decaying slowly: nothing in the model resists rolling but the
	// slab's damping. Issue 32 notes it.)
	EXPECT_LT(r.m_nodeSpeed, 0.01);
}

TEST(FemRigidSurface, CapsuleAndCylinderLyingOnACoarseSlabStayOut)
{
	BULLETFEM_RELEASE_PASS_ONLY("FemRigidSurface.SphereDroppedOnACoarseSlabDoesNotSinkBetweenNodes (the same ShapeFace terms) and ShapeTriangleDistanceMatchesBruteForce (capsule and cylinder cores)");
	btCapsuleShape capsule(0.03f, 0.12f);
	const btQuaternion lying(btVector3(0, 0, 1), btScalar(M_PI / 2));
	const SlabResult c = dropOnCoarseSlab(capsule, lying, 0.03, 0.01, 3.0, "capsule r 3 cm lying");
	EXPECT_LT(c.m_depth, 1e-3 * 0.06);
	EXPECT_GT(c.m_height, 0.03 - 0.005);
	btCylinderShape cylinder(btVector3(0.03f, 0.06f, 0.03f));
	cylinder.setMargin(0.002f);  // Bullet's default 0.04 is larger than the radius
	const SlabResult y = dropOnCoarseSlab(cylinder, lying, 0.03, 0.01, 3.0, "cylinder r 3 cm lying");
	EXPECT_LT(y.m_depth, 1e-3 * 0.06);
	EXPECT_GT(y.m_height, 0.03 - 0.005);
}

TEST(FemRigidSurface, BoxOnItsEdgeDoesNotCutIntoACoarseSlab)
{
	// A long box balanced on an edge (45 degrees) between two rows of nodes, its ends overhanging
	// the slab (60 cm long over a 40 cm slab): no corner of it touches, only the edge's middle
	// presses, across the slab's faces.
	btBoxShape box(btVector3(0.03f, 0.03f, 0.3f));
	const btQuaternion edge(btVector3(0, 0, 1), btScalar(M_PI / 4));
	const SlabResult r = dropOnCoarseSlab(box, edge, 0.03 * std::sqrt(2.0), 0.005, 3.0, "long box on its edge");
	EXPECT_LT(r.m_depth, 1e-3 * 0.06);
	EXPECT_LT(r.m_finalSpeed, 0.01);
	EXPECT_LT(r.m_nodeSpeed, 0.01);
}

TEST(FemRigidSurface, PenetrationMeasureCountsARigidShapeInsideAnFemBody)
{
	// A static sphere (r 2 cm) sunk 2 cm into a slab whose top nodes are 5 cm apart, between four
	// of them: no node is inside the sphere, yet half the ball is inside the slab. The measure
	// finds the ball's lowest point 2 cm below the slab's top face.
	FemTestWorld w;
	auto slab = makeBox(btVector3(0.2f, 0.05f, 0.2f), {{8, 2, 8}}, btFemMaterial(5e4f, 0.3f, 1000, 1.0f), btVector3(0, -0.05f, 0), "slab");
	w.m_world.addFemBody(slab.get());
	btSphereShape sphere(0.02f);
	btRigidBody ball(0, nullptr, &sphere);
	ball.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0.025f, 0, 0.025f)));
	RigidInWorld inWorld(w.m_world, &ball);
	const btFemPenetrationResult r = btFemMeasurePenetration(w.m_world);
	std::printf("sphere sunk 2 cm between nodes: depth %.4g m, %d nodes and %d rigid surface points inside\n", r.m_depth, r.m_numPenetratingNodes, r.m_numPenetratingRigidPoints);
	EXPECT_EQ(r.m_numPenetratingNodes, 0);
	EXPECT_NEAR(r.m_depth, 0.02, 1e-4);  // sampling 1/40 of the radius apart misses at most r / 12800
	EXPECT_EQ(r.m_rigidInside, &ball);
	EXPECT_EQ(r.m_other, slab.get());
	EXPECT_GT(r.m_numPenetratingRigidPoints, 100);
}

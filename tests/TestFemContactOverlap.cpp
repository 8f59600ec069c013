// Contact robustness (issue 8): FEM bodies created overlapping: deeply, one fully inside another,
// at identical positions, and the follower test's robot sphere created around a second ball and
// driven out of it. From the first substep the contact stage sees surface features of one body
// against many of the other (the worst case of the tree traversal, the warm start and the rollback
// and projection rounds). Stepping must not crash (the sanitizer pass runs this file), every node
// stays finite, nothing faults, and the bodies separate or at least do not sink further into each
// other (btFemMeasurePenetration does not grow). Contact prevents crossings from outside; it does
// not push out a vertex that starts inside (docs/contact.md), so "does not grow" is the check.
#include "FemContactTestUtil.h"
#include "ReleasePassOnly.h"
#include "contact/btFemSurface.h"

#include <algorithm>
#include <cstdio>
#include <functional>

namespace
{
const btScalar kH = btScalar(1.0 / 240);
const int kSubsteps = 60;

bool allFinite(const btFemBody& b)
{
	return b.getPositions().allFinite() && b.getVelocities().allFinite() && b.getPositions().cwiseAbs().maxCoeff() < 1e3;
}

struct OverlapRun
{
	double m_before = 0, m_after = 0, m_worst = 0;
};

/// kSubsteps single substeps; after each: no exception, every body finite. `each` runs before every substep.
OverlapRun stepAndCheck(FemTestWorld& w, const char* what, const std::function<void(int)>& each = nullptr)
{
	OverlapRun r;
	r.m_before = r.m_worst = penetration(w.m_world);
	for (int i = 0; i < kSubsteps; ++i)
	{
		if (each) each(i);
		EXPECT_NO_THROW(w.step(1, kH)) << what << ": substep " << i;
		for (const btFemBody* b : w.m_world.getFemBodies())
			if (!allFinite(*b))
			{
				ADD_FAILURE() << what << ": body '" << b->getName() << "' not finite after substep " << i;
				return r;
			}
		r.m_worst = std::max(r.m_worst, penetration(w.m_world));
	}
	r.m_after = penetration(w.m_world);
	std::printf("%s: penetration %.4g m at the start, %.4g m after %d substeps (worst %.4g m); last substep: %d pairs, %d candidates, %d contacts\n",
				what, r.m_before, r.m_after, kSubsteps, r.m_worst, w.m_world.getContactStats().m_numBodyPairs,
				w.m_world.getContactStats().m_numCandidates, w.m_world.getContactStats().m_numContacts);
	EXPECT_TRUE(w.m_world.getFaults().empty()) << what << ": " << w.m_world.getFaults().front().message();
	return r;
}

/// Steps two bodies created overlapping by more than `minOverlap` (m) and checks that the overlap
/// does not grow.
void expectOverlapDoesNotGrow(FemTestWorld& w, btFemBody& a, btFemBody& b, const char* what, double minOverlap)
{
	w.m_world.addFemBody(&a);
	w.m_world.addFemBody(&b);
	const OverlapRun r = stepAndCheck(w, what);
	EXPECT_GT(r.m_before, minOverlap);
	EXPECT_LE(r.m_after, r.m_before * 1.01 + 1e-4);
}

btFemMaterial soft() { return btFemMaterial(2e4f, 0.3f, 1000, 0.05f); }
btFemMaterial stiff() { return btFemMaterial(1e6f, 0.3f, 1000, 0.05f); }
}  // namespace

TEST(FemContactOverlap, BallsOverlappingDeeplyDoNotSinkFurther)
{
	FemTestWorld w;
	auto a = makeBall(0.1f, 3, soft(), btVector3(0, 0, 0), "a");
	auto b = makeBall(0.1f, 3, soft(), btVector3(0.08f, 0.01f, 0.005f), "b");  // 60 % of the diameter inside
	expectOverlapDoesNotGrow(w, *a, *b, "balls overlapping 60 %", 0.05);
}

TEST(FemContactOverlap, BoxesOverlappingDeeplyDoNotSinkFurther)
{
	FemTestWorld w;
	auto a = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}, stiff(), btVector3(0, 0, 0), "a");
	auto b = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}, stiff(), btVector3(0.05f, 0.03f, 0.12f), "b");
	expectOverlapDoesNotGrow(w, *a, *b, "boxes overlapping deeply", 0.05);
}

TEST(FemContactOverlap, BallFullyInsideBoxUnderGravity)
{
	FemTestWorld w(btVector3(0, 0, -9.81f));
	auto box = makeBox(btVector3(0.2f, 0.2f, 0.2f), {{4, 4, 4}}, stiff(), btVector3(0, 0, 0), "box");
	auto ball = makeBall(0.08f, 3, soft(), btVector3(0.01f, -0.02f, 0.015f), "ball");
	expectOverlapDoesNotGrow(w, *box, *ball, "ball fully inside box", 0.1);
}

TEST(FemContactOverlap, SphereCreatedAroundABallAndDrivenOutOfIt)
{
	// The geometry of the ASan report of issue 8 (TestPlannerFollower before commit b60ee93): a
	// 0.2 m robot sphere created around a 0.1 m ball at the same centre, then driven sideways
	// through it at 0.6 m/s (the follower's speed). The measure grows as the robot's surface
	// crosses the ball, by kinematics alone; checked: no crash, finite, no fault.
	FemTestWorld w;
	auto ball = makeBall(0.1f, 3, btFemMaterial(1e5f, 0.3f, 1000), btVector3(0, 0, 0), "ball");
	auto robot = makeBall(0.2f, 3, btFemMaterial(1e5f, 0.3f, 1000, 0.5f), btVector3(0, 0, 0), "robot");
	w.m_world.addFemBody(ball.get());
	w.m_world.addFemBody(robot.get());
	stepAndCheck(w, "robot sphere around a ball, driven out", [&](int) { robot->setLinearVelocity(btVector3(0.6f, 0, 0)); });
	EXPECT_GT(robot->getCenterOfMass().x(), 0.1f);  // it did move
}

TEST(FemContactOverlap, IdenticalBallsStayFinite)
{
	// Coincident boundaries: every vertex lies on a face of the other body, so the measure (nodes
	// strictly inside) starts at 0 with the bodies overlapping completely, and coincident surfaces
	// have no consistent separating side (docs/contact.md). Bound: no deeper than the radius.
	FemTestWorld w;
	auto a = makeBall(0.1f, 3, soft(), btVector3(0, 0, 0), "a");
	auto b = makeBall(0.1f, 3, soft(), btVector3(0, 0, 0), "b");
	w.m_world.addFemBody(a.get());
	w.m_world.addFemBody(b.get());
	const OverlapRun r = stepAndCheck(w, "identical balls");
	EXPECT_LE(r.m_worst, 0.1);
}

TEST(FemContactOverlap, IdenticalBoxesUnderGravityStayFinite)
{
	BULLETFEM_RELEASE_PASS_ONLY("FemContactOverlap.IdenticalBallsStayFinite and ThreeBodiesPiledIntoEachOtherStayFinite");
	FemTestWorld w(btVector3(0, 0, -9.81f));
	auto a = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}, soft(), btVector3(0, 0, 0), "a");
	auto b = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}, soft(), btVector3(0, 0, 0), "b");
	w.m_world.addFemBody(a.get());
	w.m_world.addFemBody(b.get());
	const OverlapRun r = stepAndCheck(w, "identical boxes, self contact");
	EXPECT_LE(r.m_worst, 0.1);
}

TEST(FemContactOverlap, ThreeBodiesPiledIntoEachOtherStayFinite)
{
	// Each body overlaps both others; the small stiff ball is thrown through the pile.
	FemTestWorld w;
	auto a = makeBall(0.1f, 3, soft(), btVector3(0, 0, 0), "a");
	auto b = makeBox(btVector3(0.08f, 0.08f, 0.08f), {{2, 2, 2}}, stiff(), btVector3(0.05f, 0, 0), "b");
	auto c = makeBall(0.06f, 2, stiff(), btVector3(0.02f, 0.03f, 0.02f), "c");
	c->setLinearVelocity(btVector3(0, -5, 0));
	w.m_world.addFemBody(a.get());
	w.m_world.addFemBody(b.get());
	w.m_world.addFemBody(c.get());
	stepAndCheck(w, "pile of three");
}

TEST(FemContactOverlap, SurfaceRefitWithPositionsOfAnotherMeshThrows)
{
	// A surface indexes the nodes of its own mesh; positions of another node count would be read
	// out of range by the leaves (a stale cached surface), so refit refuses them.
	const btFemTetMesh mesh = btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 2);
	btFemSurface surface(mesh);
	EXPECT_EQ(surface.getNumMeshNodes(), mesh.getNumNodes());
	Eigen::VectorXd x(3 * mesh.getNumNodes());
	for (int i = 0; i < mesh.getNumNodes(); ++i) x.segment<3>(3 * i) = Eigen::Vector3d(mesh.getNode(i).x(), mesh.getNode(i).y(), mesh.getNode(i).z());
	EXPECT_NO_THROW(surface.refit(x, x, 1e-3));
	const Eigen::VectorXd shorter = x.head(x.size() - 3);
	EXPECT_THROW(surface.refit(shorter, shorter, 1e-3), btFemError);
	EXPECT_THROW(surface.refit(x, shorter, 1e-3), btFemError);
	EXPECT_NO_THROW(surface.refit(x, x, 1e-3));  // still usable
}

// A body removed from the world and a new one created at the same address (here in the same
// storage, which an allocator may well do): the new body must not inherit the old one's cached
// surface or stored contacts, whose node indices belong to another mesh.
TEST(FemContactOverlap, BodyRecreatedAtTheSameAddressStartsClean)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	btStaticPlaneShape groundShape(btVector3(0, 1, 0), 0);
	btRigidBody ground(0, nullptr, &groundShape);
	RigidInWorld groundInWorld(w.m_world, &ground);
	alignas(btFemBody) unsigned char storage[sizeof(btFemBody)];
	btFemBody* body = new (storage) btFemBody(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}), btFemMaterial(1e5f, 0.3f, 1000, 1.0f));
	body->transform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0.1f, 0)));
	w.m_world.addFemBody(body);
	for (int step = 0; step < 30; ++step) w.step(1, btScalar(1.0 / 60));
	ASSERT_GT(w.m_world.getContactStats().m_numContacts, 0);  // resting: stored contacts exist
	w.m_world.removeFemBody(body);
	body->~btFemBody();
	btFemBody* other = new (storage) btFemBody(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), {{1, 1, 1}}), btFemMaterial(1e5f, 0.3f, 1000, 1.0f));
	ASSERT_EQ(static_cast<void*>(other), static_cast<void*>(storage));
	other->transform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0.1f, 0)));
	w.m_world.addFemBody(other);
	for (int step = 0; step < 30; ++step) EXPECT_NO_THROW(w.step(1, btScalar(1.0 / 60)));
	EXPECT_LT(penetration(w.m_world), 1e-4);
	EXPECT_LT(double(other->getKineticEnergy()), 1e-3);
	w.m_world.removeFemBody(other);
	other->~btFemBody();
}

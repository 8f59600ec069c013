// btFemBody::getCenterOfMassTransform (issue 13): the pose a btRigidBody user reads, while the
// body's world transform stays the identity (its nodes are in world coordinates).
#include "FemTestUtil.h"

#include <gtest/gtest.h>

namespace
{
void expectNear(const btMatrix3x3& a, const btMatrix3x3& b, double tolerance)
{
	for (int r = 0; r < 3; ++r)
		for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[r][c], b[r][c], tolerance) << "entry " << r << "," << c;
}

void expectNear(const btVector3& a, const btVector3& b, double tolerance)
{
	for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tolerance) << "component " << i;
}
}  // namespace

TEST(FemBodyPose, RigidPlacementIsReadBack)
{
	// A box is centred on its centre of mass at rest, so its pose is the placement itself.
	btFemBody body(btFemTetMesh::box(btVector3(0.2f, 0.1f, 0.05f), 2), btFemMaterial());
	const btTransform placement(btQuaternion(btVector3(1, 2, 3).normalized(), btScalar(0.7)), btVector3(0.5f, -1, 2));
	body.transform(placement);
	const btTransform pose = body.getCenterOfMassTransform();
	expectNear(pose.getOrigin(), placement.getOrigin(), 1e-5);
	expectNear(pose.getBasis(), placement.getBasis(), 1e-5);
	EXPECT_TRUE(body.getWorldTransform().getBasis() == btMatrix3x3::getIdentity());
	EXPECT_TRUE(body.getWorldTransform().getOrigin() == btVector3(0, 0, 0));
}

TEST(FemBodyPose, StretchIsNotRotation)
{
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 2), btFemMaterial());
	Eigen::VectorXd x = body.getPositions();
	for (int i = 0; i < body.getNumNodes(); ++i) x[3 * i] *= 1.5;  // 50 % stretch along x
	body.setPositions(x);
	expectNear(body.getCenterOfMassTransform().getBasis(), btMatrix3x3::getIdentity(), 1e-6);
}

TEST(FemBodyPose, FollowsAFallingBody)
{
	FemTestWorld world(btVector3(0, -10, 0));
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 2), btFemMaterial());
	body.transform(btTransform(btQuaternion(btVector3(0, 0, 1), btScalar(0.3)), btVector3(0, 1, 0)));
	world.m_world.addFemBody(&body);
	world.step(30, btScalar(1.0 / 60));
	const btTransform pose = body.getCenterOfMassTransform();
	// Free fall for 0.5 s: y = 1 - g t^2 / 2 = -0.25 (backward Euler lags a little), no spin.
	EXPECT_NEAR(pose.getOrigin().y(), -0.25, 0.1);
	expectNear(pose.getOrigin(), body.getCenterOfMass(), 1e-6);
	expectNear(pose.getBasis(), btMatrix3x3(btQuaternion(btVector3(0, 0, 1), btScalar(0.3))), 1e-4);
	EXPECT_TRUE(body.getWorldTransform().getOrigin() == btVector3(0, 0, 0));
	world.m_world.removeFemBody(&body);
}

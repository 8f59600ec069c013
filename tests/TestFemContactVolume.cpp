// The volume constraint inside the coupled solve (plugin/src/step/btFemVolumeTerm.h): a
// volume-constrained body squeezed by contact deforms as an incompressible one does, sideways,
// instead of losing volume that the projection, with the contact nodes held, cannot give back.
#include "FemContactTestUtil.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace
{
const btScalar kH = btScalar(1.0 / 60);

struct Squeeze
{
	double m_worstVolumeError = 0; ///< largest |V / V0 - 1| over the run
	double m_worstPenetration = 0; ///< m
	double m_height = 0;           ///< the cube's height at the end (m)
	double m_width = 0;            ///< its larger horizontal extent at the end (m)
	double m_speed = 0;            ///< its largest node speed at the end (m/s)
};

/// A soft cube (0.2 m, E = 5 kPa, nu = 0.1) with a volume constraint on a static plane, a
/// dynamic rigid box of `boxMass` resting on it under gravity, for 5 s.
Squeeze squeezeUnderABox(double boxMass, double poisson)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	btStaticPlaneShape planeShape(btVector3(0, 1, 0), 0);
	btRigidBody plane(0, nullptr, &planeShape);
	RigidInWorld planeInWorld(w.m_world, &plane);
	auto cube = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{4, 4, 4}}, btFemMaterial(5e3f, btScalar(poisson), 1000, 4.0f), btVector3(0, 0.1f, 0), "cube");
	cube->setVolumeConstraint(true, 1, 1e-3);
	w.m_world.addFemBody(cube.get());
	btBoxShape boxShape(btVector3(0.15f, 0.05f, 0.15f));
	btVector3 inertia;
	boxShape.calculateLocalInertia(btScalar(boxMass), inertia);
	btRigidBody box(btRigidBody::btRigidBodyConstructionInfo(btScalar(boxMass), nullptr, &boxShape, inertia));
	box.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0.2f + 0.05f + 0.002f, 0)));
	box.setActivationState(DISABLE_DEACTIVATION);
	RigidInWorld boxInWorld(w.m_world, &box);
	Squeeze s;
	for (int step = 0; step < 300; ++step)
	{
		w.step(1, kH);
		s.m_worstVolumeError = std::max(s.m_worstVolumeError, std::abs(double(cube->getVolume() / cube->getRestVolume()) - 1));
		s.m_worstPenetration = std::max(s.m_worstPenetration, penetration(w.m_world));
	}
	btVector3 lo, hi;
	cube->getAabb(lo, hi);
	s.m_height = double(hi.y() - lo.y());
	s.m_width = double(std::max(hi.x() - lo.x(), hi.z() - lo.z()));
	for (int i = 0; i < cube->getNumNodes(); ++i) s.m_speed = std::max(s.m_speed, double(cube->getNodeVelocity(i).length()));
	std::printf("box %.1f kg, nu %.2f: volume error %.3g, penetration %.3g m, height %.4f m, width %.4f m, node speed %.3g m/s\n", boxMass, poisson,
				s.m_worstVolumeError, s.m_worstPenetration, s.m_height, s.m_width, s.m_speed);
	return s;
}
}  // namespace

// 5 kg on 0.04 m^2 is 1.2 kPa, a quarter of E: the cube shortens by some 20 %. With its volume
// kept, its cross-section grows by as much as its height shrinks (w^2 h = V0); a compressible
// model (nu = 0.1) alone would barely widen. Measured with the volume term switched off: the
// solve compressed the cube as the model says, and the projection, holding the nodes on the
// plane and under the box, had only the side nodes to restore the volume with: 61 % off its
// volume, 0.37 m wide, nodes still at 0.16 m/s after 3 s. With it: 9e-6, 0.218 m, 3e-3 m/s.
TEST(FemContactVolume, ACubeSqueezedUnderABoxKeepsItsVolumeByBulging)
{
	const Squeeze s = squeezeUnderABox(5, 0.1);
	EXPECT_LT(s.m_worstVolumeError, 2e-3);
	EXPECT_LT(s.m_worstPenetration, 2e-4);  // 1e-3 of the cube's size
	EXPECT_LT(s.m_height, 0.19);            // it does carry the load
	// Incompressible: w^2 h = 0.2^3 up to the bulge's curvature (the sides bow out, the AABB's
	// width is their widest point, so w^2 h >= V0).
	EXPECT_GT(s.m_width * s.m_width * s.m_height, 0.98 * 0.008);
	EXPECT_LT(s.m_speed, 0.01);  // at rest after 5 s
}

#ifndef BT_FEM_CONSERVATIVE_ADVANCE_H
#define BT_FEM_CONSERVATIVE_ADVANCE_H

// Conservative advancement of a rigid motion T(t), t in [0, 1]: how far a distance that changes at
// most `lipschitz` per unit t stays above keep times its start value. Shared by the rigid motion
// limits of FEM nodes (btFemSubstep.cpp) and of a rigid body's corners (btFemRigidCorner.cpp).

#include <LinearMath/btTransform.h>

/// Pose a fraction t of the way from a to b (translation lerp, rotation slerp).
inline btTransform btFemInterpolatePose(const btTransform& a, const btTransform& b, double t)
{
	const btScalar s = btScalar(t);
	return btTransform(a.getRotation().slerp(b.getRotation(), s), a.getOrigin().lerp(b.getOrigin(), s));
}

/// d0 > 0: the distance at t = 0; distanceAt(t, d) evaluates it at t (false: none, stop there).
/// Steps 0.9 (d - target) / lipschitz, so no step can cross the target; stops when a step gains
/// less than 5 % of the room there was.
template <class DistanceAt>
double btFemConservativeAdvance(double d0, double lipschitz, double keep, DistanceAt&& distanceAt)
{
	if (!(lipschitz > 0)) return 1.0;
	const double target = keep * d0;
	double t = 0;
	for (int iteration = 0; iteration < 100; ++iteration)
	{
		double dist = d0;
		if (iteration > 0 && !distanceAt(t, dist)) return t;
		if (!(dist > target) || (iteration > 0 && dist - target < 0.05 * (d0 - target))) return t;
		const double dt = 0.9 * (dist - target) / lipschitz;
		if (t + dt >= 1) return 1.0;
		t += dt;
	}
	return t;
}

#endif

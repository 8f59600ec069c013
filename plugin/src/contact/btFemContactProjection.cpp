#include "btFemContactProjection.h"
#include "btFemContactKinematics.h"

#include <algorithm>

using namespace btFemContactKinematics;

btFemProjectionResult btFemProjectContacts(std::vector<btFemContactBody>& bodies, std::vector<btFemContact>& contacts, int maxIterations,
										   double relativeTolerance)
{
	btFemProjectionResult result;
	for (int it = 0; it < maxIterations; ++it)
	{
		double worst = 0;
		bool converged = true;
		for (btFemContact& c : contacts)
		{
			if (c.m_takeBackOnly) continue;
			const double g = gap(bodies, c);
			if (g >= 0) continue;
			worst = std::max(worst, -g);
			if (-g > relativeTolerance * c.m_thickness) converged = false;
			const double w = inverseMass(bodies, c, c.m_normal, &btFemContactBody::m_weight);
			if (!(w > 0)) continue;
			applyPositionImpulse(bodies, c, c.m_normal, -g / w);
		}
		result.m_iterations = it + 1;
		result.m_maxViolation = worst;
		if (converged) break;
	}
	// The last sweep corrected what it measured; report what is left now.
	double left = 0;
	for (const btFemContact& c : contacts)
		if (!c.m_takeBackOnly) left = std::max(left, -gap(bodies, c));
	result.m_maxViolation = left;
	return result;
}

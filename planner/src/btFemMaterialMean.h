#ifndef BT_FEM_MATERIAL_MEAN_H
#define BT_FEM_MATERIAL_MEAN_H

#include <BulletFEM/btFemBody.h>

/// Volume-weighted mean over a body's tets of one material field (E, nu, damping, ...): what the
/// planner uses as "the" value of a body made of several materials. 0 for a body without volume.
template <class Field>
double btFemVolumeWeightedMean(const btFemBody& body, Field field)
{
	const btFemSharedSettings& shared = body.getSharedSettings();
	double sum = 0, volume = 0;
	for (size_t t = 0; t < shared.m_tets.size(); ++t)
	{
		sum += shared.m_tets[t].m_volume * double(field(shared.m_materials[size_t(shared.m_tetMaterial[t])]));
		volume += shared.m_tets[t].m_volume;
	}
	return volume > 0 ? sum / volume : 0;
}

#endif

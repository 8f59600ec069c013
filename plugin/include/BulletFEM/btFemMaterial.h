#ifndef BT_FEM_MATERIAL_H
#define BT_FEM_MATERIAL_H

#include <LinearMath/btScalar.h>
#include <string>

/// The strain energy of a material. All three share the small-strain limit of isotropic linear
/// elasticity with Lame parameters lambda and mu (lameLambda(), lameMu()); they part at large
/// strain, where the corotational model has no volume resistance of its own.
enum class btFemMaterialModel
{
	Corotational,      ///< the paper's stiffness-warped linear model (Mueller et al. 2002): mu |eps|^2 + lambda/2 tr(eps)^2, eps = sym(R^T F - I)
	StableNeoHookean,  ///< Smith, de Goes and Kim 2018: keeps its volume as nu -> 0.5, finite and smooth through inversion
	FixedCorotated,    ///< Stomakhin et al. 2012: mu |F - R|^2 + lambda/2 (det F - 1)^2
};

/// "corotational", "stable_neo_hookean", "fixed_corotated": the names of scene files and Python.
const char* btFemMaterialModelName(btFemMaterialModel model);
/// The model called `name`; false (model untouched) for an unknown name.
bool btFemMaterialModelFromName(const std::string& name, btFemMaterialModel& model);
/// The known names, comma-separated, for error messages.
std::string btFemMaterialModelNames();

/// Isotropic elastic material of a tetrahedral FEM body, with Rayleigh damping
/// C = m_massDamping * M + m_stiffnessDamping * K.
struct btFemMaterial
{
	btScalar m_youngsModulus = btScalar(1e5);  ///< E in Pa, > 0 (small-strain modulus of every model)
	btScalar m_poissonRatio = btScalar(0.3);   ///< nu, in (-1, 0.5): 0.5 is incompressible and singular
	btScalar m_density = btScalar(1000);       ///< rho in kg/m^3, > 0
	btScalar m_massDamping = btScalar(0);      ///< alpha in 1/s, >= 0 (drag on absolute velocity)
	btScalar m_stiffnessDamping = btScalar(0); ///< beta in s, >= 0 (damps strain rate)
	btFemMaterialModel m_model = btFemMaterialModel::Corotational;  ///< strain energy
	/// Fracture (issue 36): a tet whose largest principal (Cauchy) stress reaches this separates
	/// from its neighbours along its face most nearly normal to that stress (Pa, >= 0; 0: never breaks).
	btScalar m_toughness = btScalar(0);

	btFemMaterial() = default;
	btFemMaterial(btScalar youngsModulus, btScalar poissonRatio, btScalar density,
				  btScalar massDamping = 0, btScalar stiffnessDamping = 0, btFemMaterialModel model = btFemMaterialModel::Corotational)
		: m_youngsModulus(youngsModulus), m_poissonRatio(poissonRatio), m_density(density), m_massDamping(massDamping), m_stiffnessDamping(stiffnessDamping), m_model(model) {}

	/// Throws btFemError naming `where` and the bad field if any value is out of range or not finite.
	void validate(const std::string& where = "material") const;

	/// Lame's first parameter lambda = E nu / ((1 + nu)(1 - 2 nu)).
	double lameLambda() const;
	/// Shear modulus mu = E / (2 (1 + nu)).
	double lameMu() const;
};

#endif

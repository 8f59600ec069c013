#include "BulletFEM/btFemMaterial.h"
#include "BulletFEM/btFemError.h"

#include <cmath>
#include <sstream>

namespace
{
void require(bool ok, const std::string& where, const char* field, double value, const char* expected)
{
	if (ok) return;
	std::ostringstream msg;
	msg << where << ": " << field << " = " << value << " is invalid (expected " << expected << ")";
	throw btFemError(msg.str());
}
}  // namespace

void btFemMaterial::validate(const std::string& where) const
{
	const double E = m_youngsModulus, nu = m_poissonRatio, rho = m_density;
	require(std::isfinite(E) && E > 0, where, "Young's modulus", E, "a finite value > 0 Pa");
	require(std::isfinite(nu) && nu > -1 && nu < 0.5, where, "Poisson ratio", nu, "a value in (-1, 0.5)");
	require(std::isfinite(rho) && rho > 0, where, "density", rho, "a finite value > 0 kg/m^3");
	require(std::isfinite(double(m_massDamping)) && m_massDamping >= 0, where, "mass damping", m_massDamping, "a finite value >= 0");
	require(std::isfinite(double(m_stiffnessDamping)) && m_stiffnessDamping >= 0, where, "stiffness damping", m_stiffnessDamping,
			"a finite value >= 0");
	require(std::isfinite(double(m_toughness)) && m_toughness >= 0, where, "toughness", m_toughness, "a finite value >= 0 Pa (0: never breaks)");
	if (std::string(btFemMaterialModelName(m_model)) == "unknown")
		throw btFemError(where + ": model " + std::to_string(int(m_model)) + " is not a btFemMaterialModel (expected one of " + btFemMaterialModelNames() + ")");
}

double btFemMaterial::lameLambda() const
{
	const double E = m_youngsModulus, nu = m_poissonRatio;
	return E * nu / ((1 + nu) * (1 - 2 * nu));
}

double btFemMaterial::lameMu() const
{
	return double(m_youngsModulus) / (2 * (1 + double(m_poissonRatio)));
}

namespace
{
struct ModelName
{
	btFemMaterialModel m_model;
	const char* m_name;
};
const ModelName kModelNames[] = {{btFemMaterialModel::Corotational, "corotational"},
								 {btFemMaterialModel::StableNeoHookean, "stable_neo_hookean"},
								 {btFemMaterialModel::FixedCorotated, "fixed_corotated"}};
}  // namespace

const char* btFemMaterialModelName(btFemMaterialModel model)
{
	for (const ModelName& m : kModelNames)
		if (m.m_model == model) return m.m_name;
	return "unknown";
}

bool btFemMaterialModelFromName(const std::string& name, btFemMaterialModel& model)
{
	for (const ModelName& m : kModelNames)
		if (name == m.m_name)
		{
			model = m.m_model;
			return true;
		}
	return false;
}

std::string btFemMaterialModelNames()
{
	std::string names;
	for (const ModelName& m : kModelNames) names += (names.empty() ? "" : ", ") + std::string(m.m_name);
	return names;
}

#ifndef BT_FEM_HEURISTIC_DEFORMATION_FIELD_H
#define BT_FEM_HEURISTIC_DEFORMATION_FIELD_H

#include "btFemDeformationField.h"
#include "btFemShrunkObstacle.h"

#include <array>
#include <memory>
#include <vector>

class btFemBody;

/// The energy an obstacle holds with the robot's sphere (radius r) at p, from its stiffness and how
/// deep the sphere reaches into its current shape (issue 14; docs/planner.md, "Energy field").
///
/// delta = r - (signed distance of p to the obstacle's boundary triangles). Two springs in series
/// carry the same force F: the local contact (Hertz, a sphere on a half-space, E* from both bodies,
/// its contact radius sqrt(r d) capped at r: beyond d = r a flat punch of radius r) and the
/// obstacle's bending as a cantilever clamped at the fixed node nearest the contact point
/// (k = 3 E I / L^3, beam theory; I = w t^3 / 12 from the two smaller principal extents). delta = d_local + d_bend, and the energy is the obstacle's share of the Hertz energy
/// plus (1/2) k d_bend^2. An obstacle without fixed nodes holds none (it is pushed aside).
class btFemHeuristicDeformationField : public btFemDeformationField
{
public:
	/// `obstacle` at its current node positions; `robot` gives the other half of E*.
	btFemHeuristicDeformationField(const btFemBody& obstacle, const btFemBody& robot, double radius);
	~btFemHeuristicDeformationField() override;

	double energyAt(const Eigen::Vector3d& p) const override;
	const std::string& getName() const override { return m_name; }

	/// How deep the sphere about p reaches into the obstacle (m): r minus the signed distance to
	/// its surface (negative distance inside); <= 0 where it does not reach. `contact`, if given,
	/// receives the nearest surface point (where the sphere pushes).
	double depthAt(const Eigen::Vector3d& p, Eigen::Vector3d* contact = nullptr) const;
	/// Bending stiffness for a push at surface point q (N/m): 3 E I / L^3 with L the distance
	/// from q to the nearest fixed node; infinite at a fixed node; 0 without fixed nodes.
	double bendingStiffnessAt(const Eigen::Vector3d& q) const;
	/// Force (N) and energy (J) of a sphere of radius r pressed `delta` into a half-space of
	/// combined modulus eStar: Hertz up to delta = r, then a flat punch of radius r (C1 there).
	static double contactForce(double eStar, double r, double delta);
	static double contactEnergy(double eStar, double r, double delta);
	/// Energy (J) of the series pair for a total depth delta: the obstacle's share.
	double energyForDepth(double delta, double bendingStiffness) const;

	double getCombinedModulus() const { return m_eStar; }  ///< E* (Pa)
	double getSecondMoment() const { return m_inertia; }  ///< I = w t^3 / 12 (m^4)

private:
	/// depthAt, and the index of the nearest boundary triangle (-1 where the sphere misses).
	double depthAndFace(const Eigen::Vector3d& p, Eigen::Vector3d* contact, int& face) const;

	std::string m_name;                       ///< the obstacle's name
	double m_radius;                          ///< r (m)
	double m_eStar;                           ///< 1/E* = (1 - nu_o^2)/E_o + (1 - nu_r^2)/E_r (Pa)
	double m_share;                           ///< obstacle's part of the Hertz energy: its compliance / both
	double m_youngsModulus;                   ///< E_o, volume-weighted mean (Pa)
	double m_inertia;                         ///< second moment of the cross section (m^4)
	std::vector<Eigen::Vector3d> m_fixed;     ///< current positions of the fixed nodes
	std::vector<bool> m_fixedFlags;           ///< per node: fixed
	std::vector<std::array<int, 3>> m_triangles; ///< boundary triangles
	std::vector<Eigen::Vector3d> m_triangleCentres; ///< centroid of each boundary triangle
	std::vector<double> m_triangleRadii;      ///< bounding-sphere radius of each about its centroid
	std::unique_ptr<btFemShrunkObstacle> m_solid; ///< the obstacle unshrunk: inside test and node positions
};

#endif

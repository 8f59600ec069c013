#ifndef BT_FEM_SHARED_SETTINGS_H
#define BT_FEM_SHARED_SETTINGS_H

#include "btFemMaterial.h"
#include "btFemTetMesh.h"

#include <Eigen/Core>
#include <memory>
#include <vector>

/// Rest data of one tet, precomputed once: everything its material kernel needs that does not
/// change while the body moves.
struct btFemTetRestData
{
	std::array<int, 4> m_nodes;            ///< node indices (positive orientation)
	Eigen::Matrix<double, 3, 4> m_gradients; ///< rest gradients of the four linear shape functions (columns sum to 0)
	double m_volume = 0;                   ///< rest volume (m^3)
	double m_lambda = 0;                   ///< Lame lambda of this tet's material (Pa)
	double m_mu = 0;                       ///< shear modulus of this tet's material (Pa)
	double m_stiffnessDamping = 0;         ///< Rayleigh beta of this tet's material (s)
	btFemMaterialModel m_model = btFemMaterialModel::Corotational;  ///< strain energy of this tet's material
	double m_toughness = 0;                ///< principal stress at which it fractures (Pa); 0: never
};

/// Block-sparse (3x3 blocks) pattern of a body's assembled system matrix, built from node
/// adjacency. Rows are nodes; each tet scatters its 16 blocks to precomputed slots.
struct btFemSparsityPattern
{
	std::vector<int> m_rowStart;                  ///< first block of each row, size numNodes + 1
	std::vector<int> m_column;                    ///< column (node) of each block
	std::vector<int> m_diagonal;                  ///< block index of each row's diagonal
	std::vector<std::array<int, 16>> m_tetSlots;  ///< block index of (a, b) at a * 4 + b for each tet
};

/// Immutable, shareable rest data of an FEM body (mesh, materials, precomputed element data,
/// lumped masses, matrix pattern). Many bodies may point to one instance; per-body state
/// (positions, velocities, rotations) lives in btFemBody.
struct btFemSharedSettings
{
	btFemTetMesh m_mesh;                          ///< rest geometry (validated)
	std::vector<btFemMaterial> m_materials;       ///< material table
	std::vector<int> m_tetMaterial;               ///< material index of each tet
	std::vector<Eigen::Vector3d> m_restPositions; ///< rest node positions in double precision
	std::vector<btFemTetRestData> m_tets;         ///< per-tet rest data
	std::vector<double> m_nodeMass;               ///< lumped mass of each node (kg)
	std::vector<double> m_nodeMassDamping;        ///< lumped alpha * m of each node (kg/s)
	std::vector<double> m_nodeStiffness;          ///< trace / 3 of each node's diagonal rest stiffness block (N/m)
	std::vector<double> m_nodeStiffnessDamping;   ///< the same weighted by the tets' Rayleigh beta (N s/m)
	btFemSparsityPattern m_pattern;               ///< assembled matrix layout
	double m_restVolume = 0;                      ///< sum of tet rest volumes (m^3)
	double m_totalMass = 0;                       ///< sum of node masses (kg)

	/// Diagonal of node i's backward Euler matrix, M (1 + h alpha) + (h^2 + h beta) K, with K's
	/// block taken as trace / 3 (kg): how hard a unit impulse is resisted within one step.
	double stepMass(size_t node, double h) const
	{
		return m_nodeMass[node] + h * m_nodeMassDamping[node] + h * (h * m_nodeStiffness[node] + m_nodeStiffnessDamping[node]);
	}

	/// One material for every tet. Validates the material (btFemError on bad values).
	static std::shared_ptr<const btFemSharedSettings> create(const btFemTetMesh& mesh, const btFemMaterial& material);
	/// Several materials: tetMaterial[i] indexes `materials` for tet i.
	static std::shared_ptr<const btFemSharedSettings> create(const btFemTetMesh& mesh, const std::vector<btFemMaterial>& materials,
															 const std::vector<int>& tetMaterial);
};

#endif

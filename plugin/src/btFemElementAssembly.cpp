#include "btFemElementAssembly.h"

#include <Eigen/Geometry>
#include <cmath>

#include "btFemParallel.h"
#include "btFemRotation.h"
#include "btFemTetKernels.h"
#include "material/btFemHyperelasticKernel.h"

#include <atomic>
#include <limits>

namespace
{
const int kPrefetchAhead = 4;  ///< incidences ahead whose tet record the gather prefetches

inline void prefetchLine(const char* address)
{
#if defined(__GNUC__) || defined(__clang__)
	__builtin_prefetch(address);
#else
	(void)address;
#endif
}
}  // namespace

btFemElementAssembly::btFemElementAssembly(const btFemSharedSettings& shared) : m_shared(shared)
{
	const size_t numNodes = shared.m_nodeMass.size();
	m_nodeTetStart.assign(numNodes + 1, 0);
	for (const btFemTetRestData& t : shared.m_tets)
		for (int n : t.m_nodes) ++m_nodeTetStart[size_t(n) + 1];
	for (size_t i = 0; i < numNodes; ++i) m_nodeTetStart[i + 1] += m_nodeTetStart[i];
	m_nodeTets.resize(size_t(m_nodeTetStart.back()));
	std::vector<int> fill(m_nodeTetStart.begin(), m_nodeTetStart.end() - 1);
	for (size_t e = 0; e < shared.m_tets.size(); ++e)
		for (int a = 0; a < 4; ++a) m_nodeTets[size_t(fill[size_t(shared.m_tets[e].m_nodes[size_t(a)])]++)] = int(4 * e) + a;
	m_records.resize(shared.m_tets.size());
	// Hyperelastic tets start linearised at rest (their K there is linear elasticity's).
	int hyper = 0;
	for (const btFemTetRestData& t : shared.m_tets) hyper += t.m_model != btFemMaterialModel::Corotational;
	if (hyper == 0) return;
	m_hyperSlot.assign(shared.m_tets.size(), -1);
	m_hyper.resize(size_t(hyper));
	Eigen::VectorXd rest(3 * Eigen::Index(numNodes));
	for (size_t i = 0; i < numNodes; ++i) rest.segment<3>(3 * Eigen::Index(i)) = shared.m_restPositions[i];
	for (size_t e = 0, slot = 0; e < shared.m_tets.size(); ++e)
		if (shared.m_tets[e].m_model != btFemMaterialModel::Corotational)
		{
			m_hyperSlot[e] = int(slot++);
			m_hyper[size_t(m_hyperSlot[e])].m_stiffnessDeformation.setConstant(std::numeric_limits<double>::quiet_NaN());
			lineariseTet(e, rest, 0);
		}
}

bool btFemElementAssembly::lineariseTet(size_t e, const Eigen::VectorXd& point, double stiffnessHold)
{
	const btFemTetRestData& t = m_shared.m_tets[e];
	HyperRecord& r = m_hyper[size_t(m_hyperSlot[e])];
	for (int k = 0; k < 4; ++k) r.m_corners.col(k) = point.segment<3>(3 * t.m_nodes[size_t(k)]);
	r.m_deformation.noalias() = r.m_corners * t.m_gradients.transpose();
	r.m_energy = t.m_volume * btFemHyperelastic::energyDensity(t.m_model, t.m_lambda, t.m_mu, r.m_deformation);
	r.m_force.noalias() = -t.m_volume * btFemHyperelastic::firstPiolaStress(t.m_model, t.m_lambda, t.m_mu, r.m_deformation) * t.m_gradients;
	// The model keeps the energy and gradient of the point exactly; its curvature may be that of
	// a deformation within stiffnessHold (a modified Newton step), which spares the SVD and the
	// eigensystem, and lets an unchanged step matrix keep its factorisation.
	if ((r.m_deformation - r.m_stiffnessDeformation).cwiseAbs().maxCoeff() <= stiffnessHold && r.m_stiffnessDeformation.allFinite()) return false;
	btFemHyperelastic::projectedStiffness(t.m_model, t.m_lambda, t.m_mu, r.m_deformation, t.m_gradients, t.m_volume, r.m_stiffness, &r.m_frame);
	r.m_stiffnessDeformation = r.m_deformation;
	return true;
}

double btFemElementAssembly::linearisationLag(size_t tet, const Eigen::Matrix3d& F) const
{
	return (F - m_hyper[size_t(m_hyperSlot[tet])].m_deformation).cwiseAbs().maxCoeff();
}

double btFemElementAssembly::energyGap(size_t tet, const Eigen::VectorXd& x) const
{
	const btFemTetRestData& t = m_shared.m_tets[tet];
	const HyperRecord& r = m_hyper[size_t(m_hyperSlot[tet])];
	Eigen::Matrix<double, 3, 4> corners;
	for (int k = 0; k < 4; ++k) corners.col(k) = x.segment<3>(3 * t.m_nodes[size_t(k)]);
	const Eigen::Matrix<double, 3, 4> d = corners - r.m_corners;
	const Eigen::Map<const Eigen::Matrix<double, 12, 1>> dx(d.data());
	const Eigen::Map<const Eigen::Matrix<double, 12, 1>> f(r.m_force.data());
	const double model = r.m_energy - f.dot(dx) + 0.5 * dx.dot(r.m_stiffness * dx);
	const Eigen::Matrix3d F = corners * t.m_gradients.transpose();
	return t.m_volume * btFemHyperelastic::energyDensity(t.m_model, t.m_lambda, t.m_mu, F) - model;
}

size_t btFemElementAssembly::memoryBytes() const
{
	return m_records.size() * sizeof(TetRecord) + (m_nodeTetStart.size() + m_nodeTets.size() + m_hyperSlot.size()) * sizeof(int) +
		   m_hyper.size() * sizeof(HyperRecord);
}

namespace
{
/// exp(t w) R, w = skew(Fdot F^-1) the tet's spin (rad/s): the rotation the tet will have after
/// t if it keeps spinning. A flattened or inverted tet (no reliable F^-1) keeps R.
Eigen::Matrix3d advanceBySpin(const Eigen::Matrix3d& R, const Eigen::Matrix3d& F, const Eigen::Matrix3d& Fdot, double t)
{
	const double det = F.determinant();
	if (!(det > 1e-2 * F.squaredNorm() * F.norm() / (3.0 * std::sqrt(3.0)))) return R;
	Eigen::Matrix3d cofactor;  // F^-1 = cofactor^T / det
	cofactor.col(0) = F.col(1).cross(F.col(2));
	cofactor.col(1) = F.col(2).cross(F.col(0));
	cofactor.col(2) = F.col(0).cross(F.col(1));
	const Eigen::Matrix3d l = Fdot * cofactor.transpose() / det;
	const Eigen::Vector3d axis = 0.5 * t * Eigen::Vector3d(l(2, 1) - l(1, 2), l(0, 2) - l(2, 0), l(1, 0) - l(0, 1));
	const double angle = axis.norm();
	if (!(angle > 1e-12) || !std::isfinite(angle)) return R;
	return Eigen::AngleAxisd(angle, axis / angle).toRotationMatrix() * R;
}
}  // namespace

int btFemElementAssembly::elementPass(const btFemElementPassInput& in, std::vector<Eigen::Matrix3d>& rotations, int* turned)
{
	const Eigen::VectorXd* x = in.m_positions;
	const Eigen::VectorXd* v = in.m_velocities;
	const bool updateRotations = in.m_updateRotations;
	const double stiffCoeff = in.m_stiffCoeff, stiffDampingCoeff = in.m_stiffDampingCoeff, h = in.m_h, spinAhead = in.m_spinAhead, hold = in.m_hold;
	const int threads = in.m_threads;
	const Eigen::Index numTets = Eigen::Index(m_shared.m_tets.size());
	std::atomic<int> inverted{0};  // an integer count: the order of the additions does not matter
	std::atomic<int> changed{0};
	const int numThreads = btFemParallel::threadsFor(threads, Eigen::Index(m_shared.m_nodeMass.size()));
	btFemParallel::forRange(numThreads, numTets, [&](Eigen::Index first, Eigen::Index last) {
		int count = 0, turns = 0;
		for (Eigen::Index e = first; e < last; ++e)
		{
			const btFemTetRestData& t = m_shared.m_tets[size_t(e)];
			TetRecord& w = m_records[size_t(e)];
			Eigen::Matrix3d& R = rotations[size_t(e)];
			if (isHyperelastic(size_t(e)))
			{
				hyperelasticTet(size_t(e), in, count, turns);
				continue;
			}
			const Eigen::Matrix<double, 3, 4>& g = t.m_gradients;
			if (x)
			{
				const Eigen::Matrix3d F = btFemTetKernels::deformationGradient(t, *x);
				if (updateRotations)
				{
					if (F.determinant() <= 0) ++count;
					Eigen::Matrix3d next = btFemPolarRotation(F, R);
					if (spinAhead > 0 && v) next = advanceBySpin(next, F, btFemTetKernels::deformationGradient(t, *v), spinAhead);
					if ((next - R).cwiseAbs().maxCoeff() > hold || !next.allFinite())
					{
						R = next;
						++turns;
					}
				}
				const Eigen::Matrix3d P = t.m_volume * (R * btFemTetKernels::stress(t, btFemTetKernels::corotatedStrain(R, F)));
				w.m_elasticForce.noalias() = -P * g;
			}
			if (v)
			{
				// sum_b K_ab v_b = V R (lambda tr(E) I + mu (E + E^T)) b_a with E = R^T L,
				// L = sum_b v_b b_b^T: the blocks' product for the cost of one force evaluation.
				Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
				for (int k = 0; k < 4; ++k) L.noalias() += v->segment<3>(3 * t.m_nodes[size_t(k)]) * g.col(k).transpose();
				const Eigen::Matrix3d E = R.transpose() * L;
				Eigen::Matrix3d S = t.m_mu * (E + E.transpose());
				S.diagonal().array() += t.m_lambda * E.trace();
				const Eigen::Matrix3d P = ((t.m_stiffnessDamping + h) * t.m_volume) * (R * S);
				w.m_dampingForce.noalias() = P * g;
			}
			w.m_rotatedGradients.noalias() = R * g;
			const double c = (stiffCoeff + stiffDampingCoeff * t.m_stiffnessDamping) * t.m_volume;
			w.m_lambdaScale = c * t.m_lambda;
			w.m_muScale = c * t.m_mu;
		}
		inverted += count;
		changed += turns;
	});
	if (turned) *turned = changed;
	return inverted;
}

void btFemElementAssembly::hyperelasticTet(size_t e, const btFemElementPassInput& in, int& inverted, int& turned)
{
	const btFemTetRestData& t = m_shared.m_tets[e];
	TetRecord& w = m_records[e];
	HyperRecord& r = m_hyper[size_t(m_hyperSlot[e])];
	const Eigen::VectorXd* point = in.m_linearisationPoint ? in.m_linearisationPoint : in.m_positions;
	if (in.m_linearise && point && lineariseTet(e, *point, in.m_stiffnessHold)) ++turned;
	if (const Eigen::VectorXd* x = in.m_positions)
	{
		Eigen::Matrix<double, 3, 4> corners;
		for (int k = 0; k < 4; ++k) corners.col(k) = x->segment<3>(3 * t.m_nodes[size_t(k)]);
		const Eigen::Matrix3d F = corners * t.m_gradients.transpose();
		if (in.m_updateRotations && F.determinant() <= 0) ++inverted;
		if (in.m_linearise)
		{
			// The quadratic model's force at x: f(X) - K (x - X), x's own where x is X.
			const Eigen::Matrix<double, 3, 4> d = corners - r.m_corners;
			const Eigen::Map<const Eigen::Matrix<double, 12, 1>> dx(d.data());
			Eigen::Map<Eigen::Matrix<double, 12, 1>> f(w.m_elasticForce.data());
			f.noalias() = Eigen::Map<const Eigen::Matrix<double, 12, 1>>(r.m_force.data()) - r.m_stiffness * dx;
		}
		else
			w.m_elasticForce.noalias() = -t.m_volume * btFemHyperelastic::firstPiolaStress(t.m_model, t.m_lambda, t.m_mu, F) * t.m_gradients;
	}
	if (const Eigen::VectorXd* v = in.m_velocities)
	{
		Eigen::Matrix<double, 12, 1> vt;
		for (int k = 0; k < 4; ++k) vt.segment<3>(3 * k) = v->segment<3>(3 * t.m_nodes[size_t(k)]);
		Eigen::Map<Eigen::Matrix<double, 12, 1>> d(w.m_dampingForce.data());
		d.noalias() = (t.m_stiffnessDamping + in.m_h) * (r.m_stiffness * vt);
	}
	w.m_hyperScale = in.m_stiffCoeff + in.m_stiffDampingCoeff * t.m_stiffnessDamping;
}

void btFemElementAssembly::gatherRows(double massCoeff, double massDampingCoeff, btFemBlockMatrix* matrix, Eigen::VectorXd* elasticForces,
									  Eigen::VectorXd* dampingForce, int threads) const
{
	const Eigen::Index numNodes = Eigen::Index(m_shared.m_nodeMass.size());
	const btFemSparsityPattern& pattern = m_shared.m_pattern;
	if (elasticForces) elasticForces->resize(3 * numNodes);
	if (dampingForce) dampingForce->resize(3 * numNodes);
	Eigen::Matrix3d* blocks = matrix && numNodes > 0 ? &matrix->block(0) : nullptr;
	const int numIncidences = int(m_nodeTets.size());
	btFemParallel::forRange(btFemParallel::threadsFor(threads, numNodes), numNodes, [&](Eigen::Index first, Eigen::Index last) {
		for (Eigen::Index i = first; i < last; ++i)
		{
			if (blocks)
			{
				for (int k = pattern.m_rowStart[size_t(i)]; k < pattern.m_rowStart[size_t(i) + 1]; ++k) blocks[k].setZero();
				const double diagonal = massCoeff * m_shared.m_nodeMass[size_t(i)] + massDampingCoeff * m_shared.m_nodeMassDamping[size_t(i)];
				blocks[pattern.m_diagonal[size_t(i)]].diagonal().array() += diagonal;
			}
			Eigen::Vector3d f = Eigen::Vector3d::Zero(), d = Eigen::Vector3d::Zero();
			for (int p = m_nodeTetStart[size_t(i)]; p < m_nodeTetStart[size_t(i) + 1]; ++p)
			{
				if (p + kPrefetchAhead < numIncidences)
				{
					// The records of a node's tets lie up to a few MB apart: fetch ahead, all of it.
					const char* ahead = reinterpret_cast<const char*>(&m_records[size_t(m_nodeTets[size_t(p + kPrefetchAhead)] >> 2)]);
					for (size_t line = 0; line < sizeof(TetRecord); line += 64) prefetchLine(ahead + line);
				}
				const int e = m_nodeTets[size_t(p)] >> 2, a = m_nodeTets[size_t(p)] & 3;
				const TetRecord& w = m_records[size_t(e)];
				if (blocks && isHyperelastic(size_t(e)))
				{
					const Eigen::Matrix<double, 12, 12>& K = m_hyper[size_t(m_hyperSlot[size_t(e)])].m_stiffness;
					const int* slots = pattern.m_tetSlots[size_t(e)].data() + 4 * a;
					for (int b = 0; b < 4; ++b) blocks[slots[b]] += w.m_hyperScale * K.block<3, 3>(3 * a, 3 * b);
				}
				else if (blocks)
				{
					const int* slots = pattern.m_tetSlots[size_t(e)].data() + 4 * a;
					const Eigen::Vector3d ra = w.m_rotatedGradients.col(a);
					const Eigen::Vector3d la = w.m_lambdaScale * ra, ma = w.m_muScale * ra;
					for (int b = 0; b < 4; ++b)
					{
						const Eigen::Vector3d rb = w.m_rotatedGradients.col(b);
						Eigen::Matrix3d& B = blocks[slots[b]];
						for (int col = 0; col < 3; ++col) B.col(col) += la * rb[col] + rb * ma[col];
						B.diagonal().array() += ma.dot(rb);
					}
				}
				if (elasticForces) f += w.m_elasticForce.col(a);
				if (dampingForce) d += w.m_dampingForce.col(a);
			}
			if (elasticForces) elasticForces->segment<3>(3 * i) = f;
			if (dampingForce) dampingForce->segment<3>(3 * i) = d;
		}
	});
}

#include "StressScenario.h"

#include <algorithm>
#include <cmath>
#include <sstream>

/// splitmix64-seeded xorshift: the same numbers from the same seed on every platform and
/// standard library (std:: distributions are implementation-defined).
struct StressScenario::Rng
{
	uint64_t m_state;
	explicit Rng(uint64_t seed) : m_state(seed)
	{
		m_state = next() ^ 0x632BE59BD9B4E019ull;  // hash the seed: neighbouring seeds give unrelated streams
		m_state = next();
	}
	uint64_t next()
	{
		uint64_t z = (m_state += 0x9E3779B97F4A7C15ull);
		z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
		z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
		return z ^ (z >> 31);
	}
	double uniform(double lo, double hi) { return lo + (hi - lo) * double(next() >> 11) * 0x1.0p-53; }
	double logUniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
	int integer(int lo, int hi) { return lo + int(next() % uint64_t(hi - lo + 1)); }  ///< in [lo, hi]
	bool chance(double p) { return uniform(0, 1) < p; }
	btVector3 direction()
	{
		const double z = uniform(-1, 1), a = uniform(0, 2 * M_PI), r = std::sqrt(1 - z * z);
		return btVector3(btScalar(r * std::cos(a)), btScalar(z), btScalar(r * std::sin(a)));
	}
};

namespace
{
const char* kMeshFiles[] = {"ball.vtk", "banana.vtk", "boot.vtk", "bread.vtk", "bunny.node", "cube.node", "paper_roll.vtk", "torus.vtk", "tube.vtk"};

void bodyBounds(const btFemBody& body, btVector3& lo, btVector3& hi) { body.getAabb(lo, hi); }

/// Moves the body so its AABB's bottom centre sits at `base`.
void placeBottomAt(btFemBody& body, const btVector3& base)
{
	btVector3 lo, hi;
	bodyBounds(body, lo, hi);
	const btVector3 bottom(0.5f * (lo.x() + hi.x()), lo.y(), 0.5f * (lo.z() + hi.z()));
	body.transform(btTransform(btQuaternion::getIdentity(), base - bottom));
}
}  // namespace

std::unique_ptr<btFemBody> StressScenario::makeBody(Rng& rng, const std::string& name, double size)
{
	const int kind = rng.integer(0, 9);  // 0-3 box, 4-6 sphere, 7-9 a shipped mesh
	btFemTetMesh mesh = btFemTetMesh::box(btVector3(0.5f, 0.5f, 0.5f), 1);
	std::ostringstream what;
	if (kind <= 3)
	{
		const btVector3 half(btScalar(size * rng.uniform(0.15, 0.5)), btScalar(size * rng.uniform(0.15, 0.5)), btScalar(size * rng.uniform(0.15, 0.5)));
		const std::array<int, 3> cells{{rng.integer(1, 4), rng.integer(1, 4), rng.integer(1, 4)}};
		mesh = btFemTetMesh::box(half, cells);
		what << "box" << cells[0] << "x" << cells[1] << "x" << cells[2];
	}
	else if (kind <= 6)
	{
		const int resolution = rng.integer(2, 4);
		mesh = btFemTetMesh::sphere(btScalar(0.5 * size), resolution);
		what << "sphere" << resolution;
	}
	else
	{
		const char* file = kMeshFiles[rng.integer(0, int(sizeof(kMeshFiles) / sizeof(kMeshFiles[0])) - 1)];
		mesh = btFemTetMesh::load(m_meshDir + "/" + file);
		btVector3 lo = mesh.getNode(0), hi = lo;
		for (const btVector3& p : mesh.getNodes()) lo.setMin(p), hi.setMax(p);
		const btScalar s = btScalar(size / (hi - lo).length());
		mesh.translate(-0.5f * (lo + hi));
		mesh.scale(btVector3(s, s, s));
		what << file;
	}
	btFemMaterial material(btScalar(rng.logUniform(1e3, 1e8)), btScalar(rng.uniform(0, 0.49)), btScalar(rng.uniform(100, 3000)),
						   btScalar(rng.chance(0.5) ? rng.uniform(0, 2) : 0), btScalar(rng.chance(0.5) ? rng.logUniform(1e-5, 1e-2) : 0));
	if (m_modelMix)
	{
		// Drawn only in the model mix, so that the other cases keep their random streams.
		const btFemMaterialModel models[] = {btFemMaterialModel::Corotational, btFemMaterialModel::StableNeoHookean, btFemMaterialModel::FixedCorotated};
		material.m_model = models[rng.integer(0, 2)];
	}
	// Drawn only in the toughness mix, after the model, so that the other mixes keep their streams.
	if (m_toughnessMix && rng.chance(0.5)) material.m_toughness = btScalar(double(material.m_youngsModulus) * rng.logUniform(1e-3, 0.3));
	std::unique_ptr<btFemBody> body(new btFemBody(mesh, material));
	body->setName(name);
	what << " E=" << material.m_youngsModulus << " nu=" << material.m_poissonRatio << " rho=" << material.m_density;
	if (m_modelMix) what << " " << btFemMaterialModelName(material.m_model);
	if (material.m_toughness > 0) what << " toughness=" << material.m_toughness;
	if (material.m_massDamping > 0 || material.m_stiffnessDamping > 0) what << " alpha=" << material.m_massDamping << " beta=" << material.m_stiffnessDamping;
	std::string deformation;
	deform(rng, *body, deformation);
	what << " " << deformation;
	if (rng.chance(0.3))
	{
		body->setVolumeConstraint(true, rng.integer(1, 3), 1e-3);
		what << " volume";
	}
	m_description += " [" + name + ": " + what.str() + "]";
	return body;
}

void StressScenario::deform(Rng& rng, btFemBody& body, std::string& what)
{
	Eigen::VectorXd x = body.getPositions();
	const int n = body.getNumNodes();
	Eigen::Vector3d c = Eigen::Vector3d::Zero();
	for (int i = 0; i < n; ++i) c += x.segment<3>(3 * i) / n;
	const int axis = rng.integer(0, 2);
	btVector3 lo, hi;
	body.getAabb(lo, hi);
	const double extent = double((hi - lo).length());
	switch (rng.integer(0, 5))
	{
	case 0:
		what = "undeformed";
		break;
	case 1:
	{
		const double a = rng.uniform(0.01, 0.15) * extent;
		for (int k = 0; k < 3 * n; ++k) x[k] += rng.uniform(-a, a);
		what = "noise";
		break;
	}
	case 2:
	{
		const double f = rng.uniform(0.0, 0.3);  // down to completely flat elements
		for (int i = 0; i < n; ++i) x[3 * i + axis] = c[axis] + f * (x[3 * i + axis] - c[axis]);
		what = "flattened";
		break;
	}
	case 3:
		for (int i = 0; i < n; ++i) x[3 * i + axis] = 2 * c[axis] - x[3 * i + axis];  // mirror: every tet inverted
		what = "inverted";
		break;
	case 4:
		// Fold one half over: the tets of that half are inverted, those at the fold flat.
		for (int i = 0; i < n; ++i)
			if (x[3 * i + axis] > c[axis]) x[3 * i + axis] = c[axis] - rng.uniform(0.2, 0.6) * (x[3 * i + axis] - c[axis]);
		what = "folded";
		break;
	default:
	{
		const double f = rng.uniform(1.2, 2.0);
		for (int i = 0; i < n; ++i) x[3 * i + axis] = c[axis] + f * (x[3 * i + axis] - c[axis]);
		what = "stretched";
		break;
	}
	}
	body.setPositions(x);
	if (rng.chance(0.5))
	{
		// A rigid launch plus a spin (velocity field w x r).
		const btVector3 v = rng.direction() * btScalar(rng.uniform(0, 2)), w = rng.direction() * btScalar(rng.uniform(0, 6));
		Eigen::VectorXd vel(3 * n);
		for (int i = 0; i < n; ++i)
		{
			const btVector3 r(btScalar(x[3 * i] - c[0]), btScalar(x[3 * i + 1] - c[1]), btScalar(x[3 * i + 2] - c[2]));
			const btVector3 vi = v + w.cross(r);
			vel.segment<3>(3 * i) = Eigen::Vector3d(vi.x(), vi.y(), vi.z());
		}
		body.setVelocities(vel);
		what += "+moving";
	}
}

btRigidBody* StressScenario::addRigid(btCollisionShape* shape, double mass, const btVector3& position, const btQuaternion& rotation)
{
	m_shapes.emplace_back(shape);
	btVector3 inertia(0, 0, 0);
	if (mass > 0) shape->calculateLocalInertia(btScalar(mass), inertia);
	m_motions.emplace_back(new btDefaultMotionState(btTransform(rotation, position)));
	m_rigidOwned.emplace_back(new btRigidBody(btRigidBody::btRigidBodyConstructionInfo(btScalar(mass), m_motions.back().get(), shape, inertia)));
	btRigidBody* body = m_rigidOwned.back().get();
	body->setActivationState(DISABLE_DEACTIVATION);  // sleeping would hide motion from the energy check
	m_world->addRigidBody(body);
	if (mass > 0) m_rigid.push_back(body);
	return body;
}

btCollisionShape* StressScenario::randomShape(Rng& rng, double s, std::string& what)
{
	const btScalar r = btScalar(s);
	switch (rng.integer(0, 6))
	{
		case 0: what += "box"; return new btBoxShape(btVector3(r, btScalar(rng.uniform(0.4, 1)) * r, btScalar(rng.uniform(0.4, 1)) * r));
		case 1: what += "sphere"; return new btSphereShape(r);
		case 2: what += "capsule"; return new btCapsuleShape(btScalar(0.5) * r, btScalar(rng.uniform(0.5, 2)) * r);
		case 3: what += "cylinder"; return new btCylinderShape(btVector3(r, btScalar(rng.uniform(0.3, 1)) * r, r));
		case 4: what += "cone"; return new btConeShape(r, btScalar(rng.uniform(1, 2)) * r);
		case 5:
		{
			what += "hull";
			btConvexHullShape* hull = new btConvexHullShape();
			const int n = rng.integer(6, 14);
			for (int i = 0; i < n; ++i) hull->addPoint(rng.direction() * r * btScalar(rng.uniform(0.6, 1)), false);
			hull->recalcLocalAabb();
			return hull;
		}
		default:
		{
			what += "compound";
			btCompoundShape* compound = new btCompoundShape();
			btBoxShape* a = new btBoxShape(btVector3(r, btScalar(0.4) * r, btScalar(0.4) * r));
			btBoxShape* b = new btBoxShape(btVector3(btScalar(0.4) * r, r, btScalar(0.4) * r));
			m_shapes.emplace_back(a);
			m_shapes.emplace_back(b);
			compound->addChildShape(btTransform(btQuaternion::getIdentity(), btVector3(0, -btScalar(0.6) * r, 0)), a);
			compound->addChildShape(btTransform(btQuaternion::getIdentity(), btVector3(0, btScalar(0.2) * r, 0)), b);
			return compound;
		}
	}
}

void StressScenario::addRigidMix(Rng& rng, btScalar y, bool gravity)
{
	// Everything is placed above what is already there (a cursor `y`), so no case starts with
	// two bodies overlapping; the tool comes in from the side, below the drops.
	btVector3 lo(0, 0, 0), hi(0, 0, 0);
	if (!m_bodies.empty()) m_bodies.front()->getAabb(lo, hi);
	for (const auto& body : m_bodies)
	{
		btVector3 l, h;
		body->getAabb(l, h);
		lo.setMin(l);
		hi.setMax(h);
	}
	std::string what;
	// Bottom of a shape's box at pose (q, origin 0): where to put its origin so it sits at y + gap.
	auto dropAt = [&](btCollisionShape* shape, const btQuaternion& q, btScalar x, btScalar z, btScalar gap) {
		btVector3 l, h;
		shape->getAabb(btTransform(q, btVector3(0, 0, 0)), l, h);
		const btVector3 p(x, y + gap - l.y(), z);
		y = p.y() + h.y();
		return p;
	};
	if (gravity && !m_bodies.empty() && rng.chance(0.3))
	{
		// The top FEM body hung by its top from a dynamic box hinged to the world (1:100..100:1).
		btFemBody& body = *m_bodies.back();
		btVector3 l, h;
		body.getAabb(l, h);
		const btVector3 half(0.5f * (h.x() - l.x()) + 0.01f, 0.02f, 0.5f * (h.z() - l.z()) + 0.01f);
		const btScalar cut = h.y() - 0.1f * (h.y() - l.y());
		const btVector3 centre(0.5f * (l.x() + h.x()), cut + half.y(), 0.5f * (l.z() + h.z()));
		const double ratio = rng.logUniform(0.01, 100);
		btRigidBody* holder = addRigid(new btBoxShape(half), double(body.getTotalMass()) * ratio, centre);
		y = std::max(y, centre.y() + half.y() + 0.005f);
		try
		{
			body.attachNodesInAabbToRigidBody(btVector3(l.x() - 1, cut, l.z() - 1), btVector3(h.x() + 1, h.y() + 1, h.z() + 1), holder);
			m_joints.emplace_back(new btHingeConstraint(*holder, btVector3(0, half.y(), 0), btVector3(0, 0, 1)));
			m_world->addConstraint(m_joints.back().get(), true);
			std::ostringstream out;
			out << " hung(1:" << ratio << ")";
			what += out.str();
		}
		catch (const btFemError&)
		{
			what += " hung(no node)";
		}
	}
	// Dynamic bodies of every shape, turned at random, dropped on the FEM bodies.
	const int numRigid = rng.integer(1, 3);
	for (int r = 0; r < numRigid; ++r)
	{
		const double s = rng.uniform(0.03, 0.1), mass = rng.logUniform(0.05, 20);
		what += r ? "," : " rigid=";
		btCollisionShape* shape = randomShape(rng, s, what);
		const btQuaternion q(rng.direction(), btScalar(rng.uniform(0, M_PI)));
		const btScalar x = btScalar(rng.uniform(-0.05, 0.05)), z = btScalar(rng.uniform(-0.05, 0.05));
		addRigid(shape, mass, dropAt(shape, q, x, z, btScalar(rng.uniform(0.005, 0.03))), q);
	}
	if (rng.chance(0.35))
	{
		// Two boxes, one 5 mm above the other, dropped together.
		const double a = rng.uniform(0.03, 0.06), b = rng.uniform(0.02, 0.05);
		const btScalar x = btScalar(rng.uniform(-0.5, 0.5)) * (hi.x() - lo.x());
		btBoxShape* lower = new btBoxShape(btVector3(btScalar(a), btScalar(0.7 * a), btScalar(a)));
		btBoxShape* upper = new btBoxShape(btVector3(btScalar(b), btScalar(0.7 * b), btScalar(b)));
		addRigid(lower, rng.logUniform(0.1, 5), dropAt(lower, btQuaternion::getIdentity(), x, 0, 0.01f));
		addRigid(upper, rng.logUniform(0.1, 5), dropAt(upper, btQuaternion::getIdentity(), x + btScalar(rng.uniform(-0.3, 0.3) * a), 0, 0.005f));
		what += " stack";
	}
	if (rng.chance(0.35))
	{
		// A kinematic tool sweeping through the FEM bodies along +x, a box or a capsule.
		const double s = rng.uniform(0.02, 0.05), speed = rng.uniform(0.1, 0.6);
		btCollisionShape* shape = rng.chance(0.5) ? static_cast<btCollisionShape*>(new btBoxShape(btVector3(btScalar(s), btScalar(s), btScalar(3 * s))))
												  : new btCapsuleShape(btScalar(s), btScalar(4 * s));
		const btQuaternion q = shape->getShapeType() == CAPSULE_SHAPE_PROXYTYPE ? btQuaternion(btVector3(1, 0, 0), btScalar(M_PI / 2)) : btQuaternion::getIdentity();
		btVector3 l, h;
		shape->getAabb(btTransform(q, btVector3(0, 0, 0)), l, h);
		const btScalar height = lo.y() + btScalar(rng.uniform(0.3, 0.8)) * (hi.y() - lo.y());
		const btVector3 p(lo.x() - h.x() - 0.01f, std::max(height, -l.y() + 0.002f), 0);
		btRigidBody* tool = addRigid(shape, 0, p, q);
		tool->setCollisionFlags(tool->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
		m_kinematic.push_back({tool, btTransform(q, p), btVector3(btScalar(speed), 0, 0)});
		what += " kinematic";
	}
	m_description += what;
}

void StressScenario::moveKinematicBodies(int step)
{
	for (const KinematicTool& t : m_kinematic)
	{
		btTransform T = t.m_start;
		T.setOrigin(T.getOrigin() + t.m_velocity * btScalar((step + 1) * m_h));
		t.m_body->setWorldTransform(T);
	}
}

StressScenario::StressScenario(uint64_t seed, const std::string& meshDir, bool rigidMix, bool modelMix, bool toughnessMix)
	: m_meshDir(meshDir), m_modelMix(modelMix), m_toughnessMix(toughnessMix)
{
	Rng rng(seed);
	m_world.reset(new btFemDynamicsWorld(&m_dispatcher, &m_broadphase, &m_solver, &m_configuration));
	m_world->setFaultPolicy(btFemFaultPolicy::Throw);
	m_h = 1.0 / rng.uniform(30, 240);
	m_steps = std::clamp(int(std::lround(0.3 / m_h)), 12, 50);
	const bool gravity = rng.chance(0.7);
	m_world->setGravity(gravity ? btVector3(0, -9.81f, 0) : btVector3(0, 0, 0));
	const char* kinds[] = {"single", "ground", "pair", "stack", "rigid"};
	const int kind = rigidMix ? 4 : rng.integer(0, 4);
	std::ostringstream head;
	head << kinds[kind] << " h=1/" << 1 / m_h << " steps=" << m_steps << (gravity ? " g" : " no-g");
	m_description = head.str();
	m_smallestSize = 1e9;

	const bool ground = kind != 0 && (gravity || kind != 2);
	if (ground) addRigid(new btStaticPlaneShape(btVector3(0, 1, 0), 0), 0, btVector3(0, 0, 0));
	const int numFem = kind <= 1 ? 1 : (kind == 3 ? rng.integer(2, 3) : (kind == 2 ? 2 : rng.integer(1, 2)));
	btScalar y = btScalar(rng.uniform(0.005, 0.1));  // first gap above the ground
	for (int b = 0; b < numFem; ++b)
	{
		const double size = rng.uniform(0.1, 0.4);
		std::unique_ptr<btFemBody> body = makeBody(rng, "fem" + std::to_string(b), size);
		btVector3 lo, hi;
		body->getAabb(lo, hi);
		if (kind == 2 && !gravity)
		{
			// Two bodies flying at each other along x.
			placeBottomAt(*body, btVector3(btScalar(b == 0 ? -0.6 * size - 0.01 : 0.6 * size + 0.01) + (b == 0 ? -1 : 1) * 0.5f * (hi.x() - lo.x()), y, 0));
			body->setLinearVelocity(btVector3(btScalar(b == 0 ? 1.5 : -1.5), 0, 0));
		}
		else
			placeBottomAt(*body, btVector3(btScalar(rng.uniform(-0.2, 0.2) * size), y, btScalar(rng.uniform(-0.2, 0.2) * size)));
		body->getAabb(lo, hi);
		y = hi.y() + btScalar(rng.uniform(0.002, 0.05));
		if (!ground && rng.chance(0.3))
		{
			// Clamp the -x end (after any launch: fixNode zeroes a clamped node's velocity).
			const int fixed = body->fixNodesInAabb(lo - btVector3(1, 1, 1), btVector3(lo.x() + 0.1f * (hi.x() - lo.x()), hi.y() + 1, hi.z() + 1));
			m_description += " fixed=" + std::to_string(fixed);
		}
		if (rng.chance(0.3))
		{
			const int node = rng.integer(0, body->getNumNodes() - 1);
			const btVector3 f = rng.direction() * btScalar(body->getTotalMass() * rng.uniform(0, 20));
			m_forces.push_back({body.get(), node, f});
			m_description += " force";
		}
		m_world->addFemBody(body.get());
		m_bodies.push_back(std::move(body));
	}
	if (kind == 4 && rigidMix)
		addRigidMix(rng, y, gravity);
	else if (kind == 4)
	{
		// Rigid bodies dropped on (or placed beside) the FEM bodies.
		const int numRigid = rng.integer(1, 3);
		for (int r = 0; r < numRigid; ++r)
		{
			const double s = rng.uniform(0.03, 0.12), mass = rng.logUniform(0.05, 20);
			btCollisionShape* shape = rng.chance(0.5) ? static_cast<btCollisionShape*>(new btBoxShape(btVector3(btScalar(s), btScalar(s), btScalar(s))))
													  : new btSphereShape(btScalar(s));
			addRigid(shape, mass, btVector3(btScalar(rng.uniform(-0.05, 0.05)), y + btScalar(s + 0.01), btScalar(rng.uniform(-0.05, 0.05))));
			y += btScalar(2 * s + 0.02);
		}
		m_description += " rigid=" + std::to_string(numRigid);
	}
	for (const auto& body : m_bodies)
	{
		btVector3 lo, hi;
		body->getAabb(lo, hi);
		m_smallestSize = std::min(m_smallestSize, double((hi - lo).length()));
	}
}

StressScenario::~StressScenario()
{
	for (auto& joint : m_joints) m_world->removeConstraint(joint.get());
	for (auto& body : m_bodies)
		for (auto& rigid : m_rigidOwned) body->detachFromRigidBody(rigid.get());
	for (auto& body : m_rigidOwned) m_world->removeRigidBody(body.get());
	for (auto& body : m_bodies) m_world->removeFemBody(body.get());
}

void StressScenario::applyForces()
{
	for (const StressNodeForce& f : m_forces) f.m_body->addNodeForce(f.m_node, f.m_force);
}

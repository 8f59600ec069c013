// rigid_bodies in scene files (issue 13): checked with key paths, built where the file says,
// coupled with the FEM bodies, moved when kinematic, written to ParaView.
#include "scene/SceneDescription.h"
#include "scene/SceneRunner.h"
#include "scene/SceneWorld.h"
#include "RigidSurfaceTestUtil.h"

#include "ReleasePassOnly.h"

#include <gtest/gtest.h>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace
{
const char* kScene = R"({
  "name": "rigid", "bounds": {"min": [-1, -0.2, -1], "max": [1, 1, 1]}, "gravity": [0, -9.81, 0], "duration": 1,
  "bodies": [{"name": "ball", "robot": true, "mesh": {"generator": "sphere", "radius": 0.08, "resolution": 3}, "position": [0, 0.09, 0],
              "material": {"youngs_modulus": 1e5, "poisson_ratio": 0.3, "density": 1000, "mass_damping": 1}}],
  "rigid_bodies": [{"name": "ground", "shape": {"type": "plane", "normal": [0, 1, 0], "offset": 0}},
                   {"name": "post", "shape": {"type": "box", "half_extents": [0.05, 0.2, 0.05]}, "position": [0.5, 0.2, 0], "rotation_deg": [0, 45, 0]},
                   {"name": "pusher", "shape": {"type": "capsule", "radius": 0.03, "height": 0.1}, "position": [-0.5, 0.1, 0.5],
                    "kinematic": {"velocity": [0.2, 0, 0]}}],
  "goal": [0, 0.09, -0.3]
})";

std::string with(const std::string& from, const std::string& to)
{
	std::string text = kScene;
	const size_t at = text.find(from);
	if (at == std::string::npos) throw std::runtime_error("test scene has no '" + from + "'");
	return text.replace(at, from.size(), to);
}

void expectError(const std::string& text, const std::string& fragment)
{
	try
	{
		SceneWorld world(parseScene(text, "rigid.json"));
		FAIL() << "expected an error containing: " << fragment;
	}
	catch (const btFemError& e)
	{
		EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
		EXPECT_NE(std::string(e.what()).find("rigid.json"), std::string::npos) << e.what();
	}
}

std::string readFile(const std::string& path)
{
	std::ifstream in(path);
	std::ostringstream text;
	text << in.rdbuf();
	return text.str();
}
}  // namespace

TEST(SceneRigidBodies, ErrorsNameTheKeyPath)
{
	expectError(with("\"type\": \"plane\"", "\"type\": \"cone\""), "rigid_bodies[0].shape.type: unknown shape type 'cone'");
	expectError(with("\"offset\": 0}}", "\"offset\": 0}, \"mass\": 2}"), "rigid_bodies[0].mass: a plane is static");
	expectError(with("\"normal\": [0, 1, 0]", "\"normal\": [0, 0, 0]"), "rigid_bodies[0].shape.normal: must not be zero");
	expectError(with("\"half_extents\": [0.05, 0.2, 0.05]", "\"half_extents\": [0.05, -0.2, 0.05]"), "rigid_bodies[1].shape.half_extents: must all be > 0");
	expectError(with("\"height\": 0.1", "\"hieght\": 0.1"), "rigid_bodies[2].shape.height: missing required key");
	expectError(with("\"kinematic\": {", "\"mass\": 1, \"kinematic\": {"), "rigid_bodies[2].mass: a kinematic body has mass 0");
	expectError(with("\"velocity\": [0.2, 0, 0]", "\"velocity\": [0.2, 0]"), "rigid_bodies[2].kinematic.velocity: expected an array of 3 numbers");
	expectError(with("\"position\": [0.5, 0.2, 0]", "\"position\": [0.5, 0.2, 0], \"colour\": [1, 0, 0]"), "rigid_bodies[1].colour: unknown key");
	expectError(with("\"name\": \"post\"", "\"name\": \"ball\""), "rigid_bodies[1].name: duplicate body name 'ball'");
	expectError(with("\"type\": \"box\", \"half_extents\": [0.05, 0.2, 0.05]", "\"type\": \"mesh\", \"file\": \"nowhere.obj\""), "rigid_bodies[1].shape.file: ");
}

TEST(SceneRigidBodies, BuiltWhereTheFileSaysAndKinematicOnesMove)
{
	SceneWorld world(parseScene(kScene, "rigid.json"));
	ASSERT_EQ(world.getNumRigidBodies(), 3);
	const btRigidBody& post = world.rigidBody(1);
	EXPECT_TRUE(post.isStaticObject());
	EXPECT_NEAR(post.getWorldTransform().getOrigin().distance(btVector3(0.5f, 0.2f, 0)), 0, 1e-6);
	// 45 degrees about y: the box's local x axis points along (cos 45, 0, -sin 45).
	const btVector3 localX = post.getWorldTransform().getBasis().getColumn(0);
	EXPECT_NEAR(localX.x(), std::sqrt(0.5), 1e-6);
	EXPECT_NEAR(localX.z(), -std::sqrt(0.5), 1e-6);
	btRigidBody& pusher = world.rigidBody(2);
	EXPECT_TRUE(pusher.isKinematicObject());
	const double h = 1.0 / 60;
	for (int step = 1; step <= 30; ++step)
	{
		world.moveKinematicBodies(step * h);
		world.world().stepSimulation(btScalar(h), 1, btScalar(h));
	}
	EXPECT_NEAR(pusher.getWorldTransform().getOrigin().x(), -0.5 + 0.2 * 30 * h, 1e-5);
	EXPECT_NEAR(pusher.getLinearVelocity().x(), 0.2, 1e-3);  // Bullet sees the motion as a velocity (contacts, friction)
}

TEST(SceneRigidBodies, AnFemBallRestsOnTheScenesGroundPlane)
{
	SceneWorld world(parseScene(with("\"position\": [0, 0.09, 0]", "\"position\": [0, 0.2, 0]"), "rigid.json"));
	const double h = 1.0 / 60;
	double worst = 0;
	for (int step = 1; step <= 120; ++step)
	{
		world.moveKinematicBodies(step * h);
		world.world().stepSimulation(btScalar(h), 1, btScalar(h));
		worst = std::max(worst, btFemMeasurePenetration(world.world()).m_depth);
	}
	btVector3 lo, hi;
	world.robot().getAabb(lo, hi);
	EXPECT_NEAR(lo.y(), 0, 3e-3) << "the ball fell 0.12 m and must rest on the plane y = 0";
	EXPECT_LT(worst, 1e-4);
	EXPECT_LT(world.robot().getKineticEnergy(), 1e-4);
}

TEST(SceneRigidBodies, VtkOutputHoldsEveryBodyAndThePath)
{
	char dir[] = "/tmp/bulletfem_vtk_XXXXXX";
	ASSERT_NE(mkdtemp(dir), nullptr);
	SceneRunOptions options;
	options.m_outDir = dir;
	options.m_render = false;
	options.m_quiet = true;
	options.m_writeVtk = true;
	options.m_duration = 0.2;
	const SceneDescription scene = parseScene(kScene, "rigid.json");
	const nlohmann::json m = runScene(scene, options);
	ASSERT_TRUE(m["planning"]["found"].get<bool>()) << m["planning"]["error"];
	const std::string pvd = readFile(std::string(dir) + "/vtk/series.pvd");
	// 30 frames a second over 0.2 s: t = 0 and 6 more.
	size_t frames = 0;
	for (size_t at = 0; (at = pvd.find("<DataSet", at)) != std::string::npos; ++at) ++frames;
	EXPECT_EQ(frames, 7u) << pvd;
	const std::string vtu = readFile(std::string(dir) + "/vtk/series_data/frame_000006.vtu");
	for (const char* part : {"part 0: ball", "part 1: ground", "part 2: post", "part 3: pusher", "part 4: guide path"})
		EXPECT_NE(vtu.find(part), std::string::npos) << part;
	for (const char* array : {"Name=\"velocity\"", "Name=\"fixed\"", "Name=\"strain_energy_density\"", "Name=\"part\""})
		EXPECT_NE(vtu.find(array), std::string::npos) << array;
	// Cell types: tets (10) for the ball, triangles (5) for the rigid bodies, one polyline (4).
	const size_t types = vtu.find("Name=\"types\"");
	ASSERT_NE(types, std::string::npos);
	std::istringstream cells(vtu.substr(vtu.find('>', types) + 1));
	int tets = 0, triangles = 0, lines = 0;
	for (int type; cells >> type;) (type == 10 ? tets : type == 5 ? triangles : type == 4 ? lines : tets) += 1;
	const SceneWorld world(scene);
	EXPECT_EQ(tets, world.totalTets());
	EXPECT_EQ(lines, 1);
	EXPECT_GE(triangles, 2 + 12 + 100);  // plane square, box, capsule
	std::system((std::string("rm -rf '") + dir + "'").c_str());
}

TEST(SceneRigidBodies, AMeshIsItsConvexHullScaledAndPlaced)
{
	const std::string file = std::string(BULLETFEM_SOURCE_DIR) + "/data/meshes/bullet3/bunny.node";
	std::string text = with("\"type\": \"box\", \"half_extents\": [0.05, 0.2, 0.05]", "\"type\": \"mesh\", \"file\": \"" + file + "\", \"scale\": 0.05");
	text.replace(text.find("\"rotation_deg\": [0, 45, 0]"), 26, "\"rotation_deg\": [0, 0, 0]");
	SceneWorld world(parseScene(text, "rigid.json"));
	const btFemTetMesh bunny = btFemTetMesh::load(file);
	btVector3 lo = bunny.getNode(0), hi = lo;
	for (int i = 1; i < bunny.getNumNodes(); ++i) lo.setMin(bunny.getNode(i)), hi.setMax(bunny.getNode(i));
	btVector3 hullLo, hullHi;
	world.rigidBody(1).getCollisionShape()->getAabb(world.rigidBody(1).getWorldTransform(), hullLo, hullHi);
	const btVector3 at(0.5f, 0.2f, 0);
	EXPECT_LT((hullLo - (at + btScalar(0.05) * lo)).length(), 1e-5);  // margin 0: the hull's box is the mesh's box
	EXPECT_LT((hullHi - (at + btScalar(0.05) * hi)).length(), 1e-5);
}

// Defect 7 with a rigid body: a robot that starts inside one is an error naming both.
TEST(SceneRigidBodies, RobotStartingInsideARigidBodyIsAnErrorNamingBoth)
{
	for (const std::string& position : {"[0.5, 0.2, 0]", "[0, 0.05, 0]"})  // in the post; half below the ground
	{
		const SceneDescription scene = parseScene(with("\"position\": [0, 0.09, 0]", "\"position\": " + position), "rigid.json");
		SceneRunOptions options;
		options.m_render = false;
		options.m_quiet = true;
		try
		{
			runScene(scene, options);
			FAIL() << "robot at " << position << " was accepted";
		}
		catch (const btFemError& e)
		{
			const std::string what = e.what();
			EXPECT_NE(what.find("robot 'ball' starts inside"), std::string::npos) << what;
			EXPECT_NE(what.find(position == "[0.5, 0.2, 0]" ? "'post'" : "'ground'"), std::string::npos) << what;
		}
	}
}

// Issue 32, item 5: data/scenes/slit.json. The ball, held by the slit's jaws below v_max, pushes
// with its whole m a (the blocked push of btFemPathFollower) and gets through; with the push of a
// speed cap that predicts free motion (m v_max / h = 4.4 N) it stalled for good.
TEST(SceneRigidBodies, ABlockedBallPushesThroughARigidSlitNarrowerThanItself)
{
	const SceneDescription scene = loadSceneFile(std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/slit.json");
	SceneRunOptions options;
	options.m_render = false;
	options.m_quiet = true;
	const nlohmann::json m = runScene(scene, options);
	ASSERT_TRUE(m["planning"]["found"].get<bool>()) << m["planning"]["error"];
	EXPECT_TRUE(m["outcome"]["goal_reached"].get<bool>()) << m["outcome"].dump();
	EXPECT_TRUE(m["passed"].get<bool>()) << m["failures"];
	const SceneBody& ball = scene.m_bodies[size_t(scene.robotIndices()[0])];
	const double volume = 4.0 / 3.0 * M_PI * 0.05 * 0.05 * 0.05, mass = double(ball.m_material.m_density) * volume;
	const double a = scene.followerOf(scene.robotIndices()[0]).m_acceleration, vMax = scene.followerOf(scene.robotIndices()[0]).m_maxSpeed;
	const double peak = m["outcome"]["robots"]["ball"]["peak_force_N"].get<double>();
	EXPECT_GT(peak, 2 * mass * vMax * 60);  // far more than the predicted-speed cap leaves
	EXPECT_LT(peak, 1.01 * mass * a);       // never more than m a (the mesh's volume is a little less than the sphere's)
}

namespace
{
/// Deepest FEM node inside a sphere, capsule or box rigid body (analytic, in its frame).
double nodeDepthInRigid(const btFemBody& body, const btRigidBody& rigid)
{
	const btTransform inv = rigid.getWorldTransform().inverse();
	const btCollisionShape* shape = rigid.getCollisionShape();
	double deepest = 0;
	for (int i = 0; i < body.getNumNodes(); ++i)
	{
		const btVector3 p = inv * body.getNodePosition(i);
		double depth = 0;
		if (shape->getShapeType() == SPHERE_SHAPE_PROXYTYPE)
			depth = static_cast<const btSphereShape*>(shape)->getRadius() - p.length();
		else if (shape->getShapeType() == CAPSULE_SHAPE_PROXYTYPE)
		{
			const btCapsuleShape* c = static_cast<const btCapsuleShape*>(shape);
			btVector3 q(0, 0, 0);
			q[c->getUpAxis()] = std::max(-c->getHalfHeight(), std::min(c->getHalfHeight(), p[c->getUpAxis()]));
			depth = c->getRadius() - (p - q).length();
		}
		else if (shape->getShapeType() == BOX_SHAPE_PROXYTYPE)
		{
			const btVector3 e = static_cast<const btBoxShape*>(shape)->getHalfExtentsWithMargin();
			depth = std::min({e.x() - std::abs(p.x()), e.y() - std::abs(p.y()), e.z() - std::abs(p.z())});
		}
		deepest = std::max(deepest, depth);
	}
	return deepest;
}

struct RigidSceneRun
{
	double m_depth = 0;         ///< deepest node in a rigid shape or rigid surface point in an FEM body (m)
	double m_smallestSize = 1e9; ///< smallest body's size (m)
	double m_finalRigidSpeed = 0, m_finalNodeSpeed = 0; ///< at the end (m/s)
	double m_lowestRigid = 1e9; ///< lowest centre of a dynamic rigid body at the end (m)
	std::string m_worst;        ///< which pair was deepest
	double m_attachmentOffset = 0; ///< largest distance of an attached node from its point on its rigid body (m)
	double m_hingeError = 0;    ///< largest distance of a hinged rigid body's pivot point from the world pivot (m)
	double m_boxOverlap = 0;    ///< deepest surface sample of a dynamic box inside another dynamic box (m)
};

/// Deepest sample of box a's surface inside box b (0: none).
double boxInBox(const btRigidBody& a, const btRigidBody& b)
{
	const btVector3 eb = static_cast<const btBoxShape*>(b.getCollisionShape())->getHalfExtentsWithMargin();
	const btTransform toB = b.getCenterOfMassTransform().inverse() * a.getCenterOfMassTransform();
	double deepest = 0;
	for (const Eigen::Vector3d& s : sampleRigidSurface(*a.getCollisionShape(), 0.002))
	{
		const btVector3 p = toB * btVector3(btScalar(s.x()), btScalar(s.y()), btScalar(s.z()));
		deepest = std::max(deepest, double(std::min({eb.x() - std::abs(p.x()), eb.y() - std::abs(p.y()), eb.z() - std::abs(p.z())})));
	}
	return deepest;
}

/// Steps a shipped scene for its duration (as femplan does: kinematic bodies placed before each
/// step) and measures penetration both ways independently of the solver.
RigidSceneRun runRigidScene(const std::string& name)
{
	SceneWorld world(loadSceneFile(std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/" + name));
	const SceneDescription& scene = world.scene();
	RigidSceneRun r;
	for (int i = 0; i < world.getNumBodies(); ++i)
	{
		btVector3 lo, hi;
		world.body(i).getAabb(lo, hi);
		r.m_smallestSize = std::min(r.m_smallestSize, double((hi - lo)[(hi - lo).minAxis()]));
	}
	for (int k = 0; k < world.getNumRigidBodies(); ++k)
	{
		const btRigidBody& rb = world.rigidBody(k);
		if (rb.isStaticObject()) continue;
		btVector3 lo, hi;
		rb.getAabb(lo, hi);
		r.m_smallestSize = std::min(r.m_smallestSize, double((hi - lo)[(hi - lo).minAxis()]));
	}
	std::vector<btVector3> localPivot(size_t(world.getNumRigidBodies()));
	for (int k = 0; k < world.getNumRigidBodies(); ++k) localPivot[size_t(k)] = world.rigidBody(k).getCenterOfMassTransform().inverse() * world.rigidDescription(k).m_hingePivot;
	const double h = scene.m_timeStep;
	const int steps = int(scene.m_duration / h + 0.5);
	for (int step = 1; step <= steps; ++step)
	{
		world.moveKinematicBodies(step * h);
		world.world().stepSimulation(btScalar(h), 1, btScalar(h));
		for (int i = 0; i < world.getNumBodies(); ++i)
			for (int k = 0; k < world.getNumRigidBodies(); ++k)
			{
				const btRigidBody& rb = world.rigidBody(k);
				if (!world.body(i).checkCollideWith(&rb)) continue;  // attached to each other: not meant to collide
				const double depth = std::max(nodeDepthInRigid(world.body(i), rb), rigidDepthInFemBody(rb, world.body(i), 0.002));
				if (depth > r.m_depth)
				{
					r.m_depth = depth;
					r.m_worst = world.rigidDescription(k).m_name + " / " + world.body(i).getName() + " at step " + std::to_string(step);
				}
			}
		for (int i = 0; i < world.getNumBodies(); ++i)
			for (const btFemAttachment& a : world.body(i).getAttachments())
				r.m_attachmentOffset = std::max(r.m_attachmentOffset, double((a.m_rigidBody->getCenterOfMassTransform() * a.m_localPoint - world.body(i).getNodePosition(a.m_node)).length()));
		for (int k = 0; k < world.getNumRigidBodies(); ++k)
			for (int l = 0; l < world.getNumRigidBodies(); ++l)
			{
				const btRigidBody& a = world.rigidBody(k);
				const btRigidBody& b = world.rigidBody(l);
				if (k == l || a.isStaticOrKinematicObject() || b.isStaticOrKinematicObject() || a.getCollisionShape()->getShapeType() != BOX_SHAPE_PROXYTYPE ||
					b.getCollisionShape()->getShapeType() != BOX_SHAPE_PROXYTYPE)
					continue;
				r.m_boxOverlap = std::max(r.m_boxOverlap, boxInBox(a, b));
			}
		for (int k = 0; k < world.getNumRigidBodies(); ++k)
			if (world.rigidDescription(k).m_hinged)
				r.m_hingeError = std::max(r.m_hingeError, double((world.rigidBody(k).getCenterOfMassTransform() * localPivot[size_t(k)] - world.rigidDescription(k).m_hingePivot).length()));
	}
	for (int k = 0; k < world.getNumRigidBodies(); ++k)
		if (!world.rigidBody(k).isStaticOrKinematicObject())
		{
			const btVector3 x = world.rigidBody(k).getCenterOfMassPosition();
			std::printf("  %s at %.4f %.4f %.4f, %.3g m/s\n", world.rigidDescription(k).m_name.c_str(), x.x(), x.y(), x.z(), world.rigidBody(k).getLinearVelocity().length());
			r.m_lowestRigid = std::min(r.m_lowestRigid, double(x.y()));
		}
	for (int k = 0; k < world.getNumRigidBodies(); ++k)
		if (!world.rigidBody(k).isStaticOrKinematicObject())
			r.m_finalRigidSpeed = std::max(r.m_finalRigidSpeed, double(world.rigidBody(k).getLinearVelocity().length()));
	for (int i = 0; i < world.getNumBodies(); ++i)
		for (int n = 0; n < world.body(i).getNumNodes(); ++n) r.m_finalNodeSpeed = std::max(r.m_finalNodeSpeed, double(world.body(i).getNodeVelocity(n).length()));
	std::printf("%s: deepest %.3g m (%s), limit %.3g m; at the end rigid bodies %.3g m/s, nodes %.3g m/s\n", name.c_str(), r.m_depth, r.m_worst.c_str(), 1e-3 * r.m_smallestSize,
				r.m_finalRigidSpeed, r.m_finalNodeSpeed);
	return r;
}
}  // namespace

TEST(SceneRigidBodies, RigidBodiesDroppedOnTissueRestOnItWithoutSinking)
{
	const RigidSceneRun r = runRigidScene("rigid_on_tissue.json");
	EXPECT_LT(r.m_depth, 1e-3 * r.m_smallestSize) << r.m_worst;
	std::printf("deepest box in box %.3g m\n", r.m_boxOverlap);
	EXPECT_LT(r.m_boxOverlap, 1e-3 * r.m_smallestSize) << "the stacked boxes";
	EXPECT_GT(r.m_lowestRigid, 0.02);  // every body rests on the slab (top at y = 0; the lowest centre is 2.5 cm above it unloaded)
	// Resting: the slab quiet; the ball may still roll to and fro across the 5 cm mesh (issue 32 notes it), so the speeds are bounded, not zero.
	EXPECT_LT(r.m_finalNodeSpeed, 0.01);
	EXPECT_LT(r.m_finalRigidSpeed, 0.05);
}

TEST(SceneRigidBodies, ASoftBallOnAHingedLightArmSwingsIntoASoftWallAndComesToRest)
{
	// anchored.json: a 0.9 kg soft ball attached to a 0.05 kg hinged arm (18:1) strikes a soft
	// wall from 45 degrees and comes to rest leaning on it.
	const RigidSceneRun r = runRigidScene("anchored.json");
	std::printf("anchored: attachment offset %.3g m, hinge error %.3g m\n", r.m_attachmentOffset, r.m_hingeError);
	EXPECT_LT(r.m_depth, 1e-3 * r.m_smallestSize) << r.m_worst;
	EXPECT_LT(r.m_attachmentOffset, 1e-3 * r.m_smallestSize);
	EXPECT_LT(r.m_hingeError, 1e-3 * r.m_smallestSize);
	EXPECT_LT(r.m_finalNodeSpeed, 0.01);
	EXPECT_LT(r.m_finalRigidSpeed, 0.01);
	EXPECT_GT(r.m_lowestRigid, 0.29);  // the arm hangs from its hinge (its centre 0.15 m below the pivot at 0.45 m)
}

TEST(SceneRigidBodies, AKinematicInstrumentPressesAndSlidesOverTissueWithoutCutting)
{
	BULLETFEM_RELEASE_PASS_ONLY("FemContactKinematic.PaddleDrivenBySetWorldTransformPushesCubesWithoutCuttingIn (the same sweep) and SceneRigidBodies.RigidBodiesDroppedOnTissueRestOnItWithoutSinking (the scene path)");
	const RigidSceneRun r = runRigidScene("instrument.json");
	EXPECT_LT(r.m_depth, 1e-3 * r.m_smallestSize) << r.m_worst;
	EXPECT_LT(r.m_finalNodeSpeed, 0.2);  // the tissue is dragged along at about the instrument's 0.1 m/s, not thrown
}

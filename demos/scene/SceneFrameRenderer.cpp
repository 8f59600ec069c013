// One picture of a scene run: FEM bodies, rigid bodies, shrunk obstacles, guide path, legend.
#include "SceneFrameRenderer.h"
#include "SceneRigidShape.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace
{
Eigen::Vector3f toEigen(const btVector3& v) { return Eigen::Vector3f(v.x(), v.y(), v.z()); }
Rgb toRgb(const btVector3& v) { return Rgb{v.x(), v.y(), v.z()}; }

/// Blue -> red colour ramp of a normalised value.
Eigen::Vector3f heat(double t)
{
	t = std::min(1.0, std::max(0.0, t));
	return Eigen::Vector3f(float(0.2 + 0.8 * t), float(0.3 + 0.5 * (1 - std::abs(2 * t - 1))), float(0.9 - 0.8 * t));
}

const Eigen::Vector3f kSolidMaterial(0.75f, 0.1f, 0.1f), kSolidCentreSpace(0.95f, 0.6f, 0.1f);

/// The surface of tets [first, end) of a solid: the faces no other of them shares. Each triangle
/// gets corners of its own, so it is shaded flat: a solid of cells has sharp edges. The shader is
/// two-sided, so the faces' orientation does not matter.
RenderMesh solidSurface(const SceneSolid& solid, int first, int end, const Eigen::Vector3f& color)
{
	std::map<std::array<int, 3>, int> faceCount;  // sorted corners -> tets having the face
	for (int t = first; t < end; ++t)
		for (int k = 0; k < 4; ++k)
		{
			const std::array<int, 4>& c = solid.m_tets[size_t(t)];
			std::array<int, 3> face = {c[size_t((k + 1) % 4)], c[size_t((k + 2) % 4)], c[size_t((k + 3) % 4)]};
			std::sort(face.begin(), face.end());
			++faceCount[face];
		}
	std::vector<Eigen::Vector3f> positions;
	std::vector<std::array<int, 3>> triangles;
	for (const auto& [face, count] : faceCount)
	{
		if (count != 1) continue;
		const int base = int(positions.size());
		for (int n : face) positions.push_back(solid.m_nodes[size_t(n)].cast<float>());
		triangles.push_back({base, base + 1, base + 2});
	}
	return SceneRenderer::makeSurface(positions, triangles, {color});
}
}  // namespace

SceneFrameRenderer::SceneFrameRenderer(const SceneDescription& scene, SceneWorld& world, const std::vector<std::vector<btVector3>>& guidePaths,
									   const std::vector<std::vector<Eigen::Vector3d>>& shrunk)
	: m_scene(scene), m_world(world), m_guidePaths(guidePaths), m_shrunk(shrunk), m_renderer(scene.m_render.m_width, scene.m_render.m_height, scene.m_render.m_msaa)
{
}

void SceneFrameRenderer::renderFrame(const SceneFrameInfo& info, const std::string& pngPath)
{
	const SceneRender& settings = m_scene.m_render;
	m_renderer.clear();
	addFemMeshes();
	const bool hasGround = addRigidMeshes();
	addShrunkMeshes();
	addSolidMeshes();
	const Eigen::Vector3f boundsMin = toEigen(m_scene.m_boundsMin), boundsMax = toEigen(m_scene.m_boundsMax);
	const float size = (boundsMax - boundsMin).norm();
	for (size_t k = 0; k < m_guidePaths.size(); ++k)
	{
		std::vector<Eigen::Vector3f> tube;
		for (const btVector3& p : m_guidePaths[k]) tube.push_back(toEigen(p));
		if (!tube.empty()) m_renderer.addMesh(SceneRenderer::makeTube(tube, 0.004f * size, pathColor(k)));
	}
	const Eigen::Vector3f up = toEigen(settings.m_up).normalized();
	if (!hasGround)  // a backdrop at the bottom of the bounds; a scene's ground plane replaces it
	{
		Eigen::Vector3f floorCenter = 0.5f * (boundsMin + boundsMax);
		floorCenter -= up * (up.dot(floorCenter - boundsMin));
		m_renderer.addMesh(SceneRenderer::makeFloor(floorCenter, up, size, Eigen::Vector3f(0.85f, 0.85f, 0.85f)));
	}
	RenderCamera camera;
	camera.m_eye = toEigen(settings.m_eye);
	camera.m_target = toEigen(settings.m_target);
	camera.m_up = up;
	camera.m_fovYDegrees = float(settings.m_fovDegrees);
	Image image(settings.m_width, settings.m_height);
	m_renderer.render(camera, toEigen(settings.m_toLight), boundsMin, boundsMax, image);
	drawLegend(image, info);
	image.writePng(pngPath);
}

std::vector<double> SceneFrameRenderer::nodeEnergyDensity(const btFemBody& body)
{
	std::vector<double> tetEnergy;
	body.computeTetEnergies(tetEnergy);
	std::vector<double> density(size_t(body.getNumNodes()), 0), volume(size_t(body.getNumNodes()), 0);
	for (int e = 0; e < body.getNumTets(); ++e)
		for (int n : body.getSharedSettings().m_tets[size_t(e)].m_nodes)
		{
			density[size_t(n)] += tetEnergy[size_t(e)];
			volume[size_t(n)] += body.getSharedSettings().m_tets[size_t(e)].m_volume;
		}
	for (size_t n = 0; n < density.size(); ++n) density[n] /= std::max(1e-30, volume[n]);
	return density;
}

void SceneFrameRenderer::addFemMeshes()
{
	const bool byStrain = m_scene.m_render.m_colorByStrain;
	double maxDensity = 1e-12;  // one colour scale for all bodies
	std::vector<std::vector<double>> densities(size_t(m_world.getNumBodies()));
	for (int i = 0; byStrain && i < m_world.getNumBodies(); ++i)
	{
		densities[size_t(i)] = nodeEnergyDensity(m_world.body(i));
		for (double d : densities[size_t(i)]) maxDensity = std::max(maxDensity, d);
	}
	for (int i = 0; i < m_world.getNumBodies(); ++i)
	{
		btFemBody& body = m_world.body(i);
		std::vector<Eigen::Vector3f> positions(size_t(body.getNumNodes())), colors;
		for (int n = 0; n < body.getNumNodes(); ++n) positions[size_t(n)] = toEigen(body.getNodePosition(n));
		if (byStrain)
			for (double d : densities[size_t(i)]) colors.push_back(heat(std::sqrt(d / maxDensity)));
		else
			colors.push_back(toEigen(m_world.bodyDescription(i).m_color));
		RenderMesh mesh = SceneRenderer::makeSurface(positions, body.getMesh().getBoundaryTriangles(), colors);
		if (!m_solids.empty() && !m_world.isRobot(i)) mesh.m_alpha = 0.3f;  // the solid inside shows through
		m_renderer.addMesh(std::move(mesh));
	}
}

void SceneFrameRenderer::addShrunkMeshes()
{
	int shrunkIndex = 0;
	for (int i = 0; i < m_world.getNumBodies() && !m_shrunk.empty(); ++i)
	{
		if (m_world.isRobot(i)) continue;
		std::vector<Eigen::Vector3f> positions;
		for (const Eigen::Vector3d& p : m_shrunk[size_t(shrunkIndex++)]) positions.push_back(p.cast<float>());
		// A physical core is a set of probe cells, not the body's nodes moved: not drawn this way.
		if (positions.size() != size_t(m_world.body(i).getNumNodes())) continue;
		RenderMesh mesh = SceneRenderer::makeSurface(positions, m_world.body(i).getMesh().getBoundaryTriangles(), {Eigen::Vector3f(0.3f, 0.3f, 0.3f)});
		mesh.m_alpha = 0.35f;
		mesh.m_castsShadow = false;
		m_renderer.addMesh(std::move(mesh));
	}
}

void SceneFrameRenderer::addSolidMeshes()
{
	for (const SceneSolid& solid : m_solids)
	{
		const int numTets = int(solid.m_tets.size()), centre = std::min(solid.m_numCentreSpaceTets, numTets);
		// Translucent too, though barely: an opaque solid that is the obstacle's own shape (a stiff
		// obstacle hardly shrinks) fights with its surface for the depth buffer, in speckles.
		RenderMesh material = solidSurface(solid, centre, numTets, kSolidMaterial);
		material.m_alpha = 0.8f;
		m_renderer.addMesh(std::move(material));
		// The probe cells reach past the material by the robot's radius: translucent, so that
		// the obstacle and the material inside them show.
		RenderMesh cells = solidSurface(solid, 0, centre, kSolidCentreSpace);
		cells.m_alpha = 0.35f;
		cells.m_castsShadow = false;
		m_renderer.addMesh(std::move(cells));
	}
}

std::vector<std::pair<std::string, Eigen::Vector3f>> SceneFrameRenderer::solidLegend() const
{
	bool material = false, centreSpace = false;
	for (const SceneSolid& solid : m_solids)
	{
		centreSpace = centreSpace || solid.m_numCentreSpaceTets > 0;
		material = material || int(solid.m_tets.size()) > solid.m_numCentreSpaceTets;
	}
	const bool heuristic = m_scene.m_planner.m_shrinkMethod == "heuristic";
	std::vector<std::pair<std::string, Eigen::Vector3f>> rows;
	if (material) rows.emplace_back(heuristic ? "solid: the obstacles shrunk" : "solid: immovable material", kSolidMaterial);
	if (centreSpace) rows.emplace_back("solid: no place for the robot's centre (probe cells)", kSolidCentreSpace);
	return rows;
}

bool SceneFrameRenderer::addRigidMeshes()
{
	bool ground = false;
	for (int i = 0; i < m_world.getNumRigidBodies(); ++i)
	{
		const btRigidBody& body = m_world.rigidBody(i);
		const SceneRigidSurface surface = rigidSurface(*body.getCollisionShape(), body.getWorldTransform(), m_scene);
		std::vector<Eigen::Vector3f> positions;
		for (const btVector3& v : surface.m_vertices) positions.push_back(toEigen(v));
		RenderMesh mesh = SceneRenderer::makeSurface(positions, surface.m_triangles, {toEigen(m_world.rigidDescription(i).m_color)});
		const bool plane = body.getCollisionShape()->getShapeType() == STATIC_PLANE_PROXYTYPE;
		mesh.m_castsShadow = !plane;
		ground = ground || plane;
		m_renderer.addMesh(std::move(mesh));
	}
	return ground;
}

Eigen::Vector3f SceneFrameRenderer::pathColor(size_t k) const
{
	if (m_world.robotIndices().size() == 1) return Eigen::Vector3f(0.1f, 0.45f, 0.95f);
	// The robot's own colour, a little darker so that the tube shows against the robot.
	return 0.8f * toEigen(m_world.bodyDescription(m_world.robotIndices()[k]).m_color);
}

void SceneFrameRenderer::drawLegend(Image& image, const SceneFrameInfo& r)
{
	const Rgb ink{0.1f, 0.1f, 0.1f};
	const std::vector<std::pair<std::string, Eigen::Vector3f>> solidRows = solidLegend();
	const int rows = m_world.getNumBodies() + m_world.getNumRigidBodies() + int(m_guidePaths.size() + solidRows.size()) + 1;
	image.fillRect(8, 8, 400, 40 + 20 * rows, {1, 1, 1}, 0.75f);
	image.drawText(18, 32, m_scene.m_name, ink, 18);
	char line[128];
	if (std::isfinite(r.m_distanceToGoal)) std::snprintf(line, sizeof line, "t = %.2f s   frame %d   goal distance %.3f m", r.m_time, r.m_index, r.m_distanceToGoal);
	else std::snprintf(line, sizeof line, "t = %.2f s   frame %d", r.m_time, r.m_index);  // no robot
	image.drawText(18, 54, line, ink, 13);
	int y = 76;
	for (int i = 0; i < m_world.getNumBodies(); ++i, y += 20)
	{
		const SceneBody& d = m_world.bodyDescription(i);
		image.fillRect(18, y - 11, 32, y + 1, toRgb(d.m_color));
		const std::vector<int>& robots = m_world.robotIndices();
		const size_t k = size_t(std::find(robots.begin(), robots.end(), i) - robots.begin());
		const char* state = robots.size() < 2 || k >= robots.size() || k >= r.m_arrived.size() ? "" : r.m_arrived[k] ? "  robot, arrived" : "  robot, on its way";
		std::snprintf(line, sizeof line, "%s  E = %.3g Pa  W = %.3g J%s", d.m_name.c_str(), double(d.m_material.m_youngsModulus), r.m_elastic[size_t(i)], state);
		image.drawText(40, y, line, ink, 13);
	}
	for (int i = 0; i < m_world.getNumRigidBodies(); ++i, y += 20)
	{
		const SceneRigidBody& d = m_world.rigidDescription(i);
		image.fillRect(18, y - 11, 32, y + 1, toRgb(d.m_color));
		std::snprintf(line, sizeof line, "%s  rigid %s, %s", d.m_name.c_str(), d.m_shape.m_type.c_str(),
					  d.m_kinematic ? "kinematic" : d.m_mass > 0 ? "dynamic" : "static");
		image.drawText(40, y, line, ink, 13);
	}
	for (size_t k = 0; k < m_guidePaths.size(); ++k, y += 20)
	{
		const Eigen::Vector3f c = pathColor(k);
		image.fillRect(18, y - 7, 32, y - 3, {c.x(), c.y(), c.z()});
		const std::string label = m_guidePaths.size() == 1 ? "guide path" : "guide path of " + m_world.bodyDescription(m_world.robotIndices()[k]).m_name;
		image.drawText(40, y, label, ink, 13);
	}
	for (const auto& [label, c] : solidRows)
	{
		image.fillRect(18, y - 11, 32, y + 1, {c.x(), c.y(), c.z()});
		image.drawText(40, y, label, ink, 13);
		y += 20;
	}
}

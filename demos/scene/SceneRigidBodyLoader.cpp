// rigid_bodies[i] of a scene file -> SceneRigidBody (schema: docs/scene-format.md).
#include "SceneRigidBodyLoader.h"

namespace
{
SceneRigidShape readShape(JsonReader r)
{
	SceneRigidShape s;
	s.m_type = r.string("type");
	if (s.m_type == "plane")
	{
		const btVector3 n = r.vector3("normal", s.m_normal);
		if (!(n.length() > 1e-6f)) r.fail("normal", "must not be zero");
		s.m_normal = n.normalized();
		s.m_offset = r.number("offset", 0);
	}
	else if (s.m_type == "box")
	{
		s.m_halfExtents = r.vector3("half_extents");
		if (!(s.m_halfExtents.x() > 0 && s.m_halfExtents.y() > 0 && s.m_halfExtents.z() > 0)) r.fail("half_extents", "must all be > 0");
	}
	else if (s.m_type == "sphere")
		s.m_radius = r.positive("radius");
	else if (s.m_type == "capsule")
	{
		s.m_radius = r.positive("radius");
		s.m_height = r.nonNegative("height", -1);
		if (s.m_height < 0) r.fail("height", "missing required key");
	}
	else if (s.m_type == "mesh")
	{
		s.m_file = r.string("file");
		if (s.m_file.empty()) r.fail("file", "must not be empty");
		s.m_scale = r.positive("scale", 1.0);
	}
	else
		r.fail("type", "unknown shape type '" + s.m_type + "' (expected \"plane\", \"box\", \"sphere\", \"capsule\" or \"mesh\")");
	r.finish();
	return s;
}
}  // namespace

SceneRigidBody readRigidBody(JsonReader r)
{
	SceneRigidBody b;
	b.m_name = r.string("name");
	if (b.m_name.empty()) r.fail("name", "must not be empty");
	b.m_shape = readShape(r.child("shape"));
	b.m_mass = r.nonNegative("mass", 0);
	b.m_position = r.vector3("position", b.m_position);
	b.m_rotationDegrees = r.vector3("rotation_deg", b.m_rotationDegrees);
	b.m_friction = r.nonNegative("friction", b.m_friction);
	b.m_restitution = r.nonNegative("restitution", b.m_restitution);
	if (b.m_restitution > 1) r.fail("restitution", "must be in [0, 1]");
	b.m_color = r.vector3("color", b.m_color);
	if (r.has("kinematic"))
	{
		JsonReader k = r.child("kinematic");
		b.m_kinematic = true;
		b.m_velocity = k.vector3("velocity");
		k.finish();
		// Bullet moves a kinematic body by its pose alone: a mass would mean nothing.
		if (b.m_mass != 0) r.fail("mass", "a kinematic body has mass 0 (its motion is prescribed)");
	}
	if (r.has("hinge"))
	{
		JsonReader h = r.child("hinge");
		b.m_hinged = true;
		b.m_hingePivot = h.vector3("pivot");
		b.m_hingeAxis = h.vector3("axis");
		if (!(b.m_hingeAxis.length2() > 0)) h.fail("axis", "must not be zero");
		b.m_hingeAxis.normalize();
		h.finish();
		if (!(b.m_mass > 0)) r.fail("hinge", "only a dynamic body (mass > 0) can swing on a hinge");
	}
	// Bullet's static plane is infinite: it can only be static.
	if (b.m_shape.m_type == "plane" && b.m_mass != 0) r.fail("mass", "a plane is static: mass must be 0");
	if (b.m_shape.m_type == "plane" && b.m_kinematic) r.fail("kinematic", "a plane is static: it cannot be kinematic");
	r.finish();
	return b;
}

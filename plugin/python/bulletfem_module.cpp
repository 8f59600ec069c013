// The bulletfem Python module (issue 15): BulletFEM's FEM world, planner and scene runner.
#include "PyBindings.h"

#include <BulletFEM/btFemError.h>

namespace py = pybind11;

PYBIND11_MODULE(bulletfem, m)
{
	m.doc() = R"doc(BulletFEM: corotational tetrahedral FEM bodies in a Bullet world, an OMPL guide-path
planner and a path follower (docs/python.md).

Classes: TetMesh (rest geometry), Material (E, nu, density, damping), World (the dynamics world),
Body (an FEM body of a world), RigidBody, Follower. Functions: plan_guide_path, run_scene,
describe_scene, available_planners. Every error of the C++ library arrives as bulletfem.Error
(a RuntimeError) with the library's message; wrong-shape or wrong-dtype arrays raise ValueError.
Units: metres, seconds, kilograms, pascals. btScalar is float in Debian's Bullet: values that
pass through Bullet's API (forces, rigid poses) are rounded to float; FEM state is double.)doc";

	// btFemError -> bulletfem.Error, a RuntimeError subclass carrying the same message.
	py::register_exception<btFemError>(m, "Error", PyExc_RuntimeError);
	m.attr("Error").attr("__doc__") = "Raised for every btFemError of BulletFEM (invalid mesh, material, argument, scene file, "
									  "non-finite state), with the C++ message. A subclass of RuntimeError.";

	bulletfem_py::bindMesh(m);
	bulletfem_py::bindMaterial(m);
	bulletfem_py::bindBody(m);
	bulletfem_py::bindWorld(m);
	bulletfem_py::bindPlanner(m);
	bulletfem_py::bindScene(m);
#ifdef BULLETFEM_VERSION
	m.attr("__version__") = BULLETFEM_VERSION;
#endif
}

# The bulletfem Python module (issue 15, docs/python.md), built with pybind11 against the
# project's static libraries (position-independent: CMAKE_POSITION_INDEPENDENT_CODE is ON).
if(NOT TARGET BulletFEMSceneRunner OR NOT TARGET BulletFEM::Planner)
  message(FATAL_ERROR "BULLETFEM_BUILD_PYTHON needs the planner and the demos (run_scene uses femplan's scene runner): "
                      "configure with -DBULLETFEM_BUILD_PLANNER=ON -DBULLETFEM_BUILD_DEMOS=ON, or -DBULLETFEM_BUILD_PYTHON=OFF")
endif()

pybind11_add_module(bulletfem
  bulletfem_module.cpp PyArrays.cpp PyMesh.cpp PyBody.cpp PyWorld.cpp PyWorldCore.cpp PyPlanner.cpp PyScene.cpp)
target_link_libraries(bulletfem PRIVATE BulletFEM::BulletFEM BulletFEM::Planner BulletFEMScene BulletFEMSceneRunner)
target_compile_definitions(bulletfem PRIVATE BULLETFEM_VERSION="${PROJECT_VERSION}")
target_compile_options(bulletfem PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra>)
# The module in build/python/ alone, so PYTHONPATH=build/python imports it (tests, benchmark).
set_target_properties(bulletfem PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/python")

# Installed only by `cmake --install build --component python` (tools/run-demo.sh does it): a full
# `cmake --install --prefix P` (the package tests) must not write into the system's Python.
# Default: the interpreter's site directory for local packages, on Debian
# /usr/local/lib/python3.11/dist-packages (on sys.path of /usr/bin/python3, no PYTHONPATH needed).
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import sysconfig; print(sysconfig.get_path('platlib'))"
                OUTPUT_VARIABLE _bulletfem_platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
set(BULLETFEM_PYTHON_INSTALL_DIR "${_bulletfem_platlib}" CACHE PATH
    "Where `cmake --install build --component python` puts the bulletfem module (a venv: VENV/lib/python3.X/site-packages)")
install(TARGETS bulletfem LIBRARY DESTINATION "${BULLETFEM_PYTHON_INSTALL_DIR}" COMPONENT python EXCLUDE_FROM_ALL)
message(STATUS "bulletfem Python module: ${Python3_EXECUTABLE}, installs to ${BULLETFEM_PYTHON_INSTALL_DIR} (cmake --install build --component python)")

# The installed femplan (cmake -P, from tests/CMakeLists.txt): `cmake --install` puts
# bin/femplan and share/BulletFEM/{scenes,meshes} in place, and femplan finds the installed
# scenes by name from a folder outside both trees. BUILD_DIR: the build tree.
set(prefix "${BUILD_DIR}/installed-femplan-prefix")
set(work "${BUILD_DIR}/installed-femplan-work")
file(REMOVE_RECURSE "${prefix}" "${work}")
file(MAKE_DIRECTORY "${work}")
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${prefix}" RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
foreach(file IN ITEMS bin/femplan share/BulletFEM/scenes/spheres.json share/BulletFEM/scenes/parallel_plates.json
                      share/BulletFEM/meshes/bullet3/bunny.node share/BulletFEM/meshes/bullet3/surfaces/bunny.obj)
  if(NOT EXISTS "${prefix}/${file}")
    message(FATAL_ERROR "not installed: ${file}")
  endif()
endforeach()

execute_process(COMMAND "${prefix}/bin/femplan" run spheres --out out --no-render --duration 0.05
                WORKING_DIRECTORY "${work}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
message("${out}")
if(NOT EXISTS "${work}/out/metrics.json")
  message(FATAL_ERROR "the installed femplan did not run the installed scene 'spheres' (exit ${rc})")
endif()
file(READ "${work}/out/metrics.json" metrics)
string(JSON scene GET "${metrics}" scene)
if(NOT scene STREQUAL "spheres")
  message(FATAL_ERROR "metrics.json names scene '${scene}'")
endif()
# The scene search must have used the install, not the source tree this prefix came from.
execute_process(COMMAND "${prefix}/bin/femplan" run no_such_scene --out out
                WORKING_DIRECTORY "${work}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT out MATCHES "installed-femplan-prefix/share/BulletFEM/scenes/no_such_scene.json" OR out MATCHES "data/scenes")
  message(FATAL_ERROR "the installed femplan searched elsewhere:\n${out}")
endif()

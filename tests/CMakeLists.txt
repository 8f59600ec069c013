find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per unit, Bullet style: plain TEST(Suite, Case) with physical assertions.
function(bulletfem_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE BulletFEM::BulletFEM GTest::gtest_main ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/plugin/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE BULLETFEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             BULLETFEM_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

file(GLOB BULLETFEM_TEST_SOURCES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/Test*.cpp)
foreach(src ${BULLETFEM_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "^TestScene")
    # Scene files and runs (issue 6) need the demo libraries.
    if(TARGET BulletFEMSceneRunner)
      bulletfem_test(${name} BulletFEMSceneRunner)
    endif()
  elseif(name MATCHES "^TestFemplan")
    # The femplan executable, run as a user would (issue 13).
    if(TARGET femplan)
      bulletfem_test(${name} BulletFEMScene)  # for its nlohmann_json
      target_compile_definitions(${name} PRIVATE FEMPLAN_EXE="$<TARGET_FILE:femplan>")
      add_dependencies(${name} femplan)
      if(name STREQUAL "TestFemplanSweep")
        target_link_libraries(${name} PRIVATE BulletFEMSweep)  # its parts, unit-tested (issue 16)
      endif()
    endif()
  elseif(name MATCHES "^TestPlanner")
    # The guide-path planner and follower tests need BulletFEM::Planner (skipped when it is not built).
    if(TARGET BulletFEM::Planner)
      bulletfem_test(${name} BulletFEM::Planner)
    endif()
  elseif(name STREQUAL "TestFemContactOverload")
    bulletfem_test(${name} BulletFEMStress)  # replays a stress case (tests/stress)
  else()
    bulletfem_test(${name})
  endif()
endforeach()
add_subdirectory(bench)
add_subdirectory(stress)

# Downstream projects against the package installed into a scratch prefix
# (tests/downstream/run_downstream.cmake). no_asan: the sanitizer pass (tools/run-tests.sh) skips
# them; their downstream builds link without -fsanitize.
function(bulletfem_downstream_test name)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DNAME=${name} ${ARGN}
                                -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/run_downstream.cmake)
  set_tests_properties(${name} PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS no_asan)
endfunction()

# find_package(BulletFEM) gives BulletFEM::BulletFEM with Bullet and Eigen, and needs nothing
# else: OMPL and assimp's CMake package are made unfindable.
bulletfem_downstream_test(FemPackage.DownstreamFindPackage -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/downstream
                          -DDISABLE_PACKAGES=ompl,assimp)
# The README's "Use BulletFEM in your Bullet application" example, exactly as printed there: the
# cube falls onto the ground plane and rests there: centre 0.1 m above it give or take its sag,
# less than 1 cm sideways.
bulletfem_downstream_test(FemPackage.ReadmeSnippet -DREADME=${PROJECT_SOURCE_DIR}/README.md -DPROGRAM=hello_fem
                          "-DEXPECT_OUTPUT=cube at -?0\\.00[0-9]* 0\\.(09|10)[0-9]* -?0\\.00[0-9]*")

# find_package(BulletFEM COMPONENTS Planner): BulletFEM::Planner, bringing OMPL along; without
# OMPL, a readable error saying what is missing.
if(TARGET BulletFEM::Planner)
  bulletfem_downstream_test(PlannerPackage.DownstreamFindPackage -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/planner/downstream)
  bulletfem_downstream_test(PlannerPackage.MissingOmplIsAReadableError -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/planner/downstream
                            -DDISABLE_PACKAGES=ompl "-DEXPECT_CONFIGURE_ERROR=component Planner: it needs OMPL >= 1\\.5.*libompl-dev")
endif()

# cmake --install puts bin/femplan and share/BulletFEM/{scenes,meshes} in place; the installed
# femplan finds the installed scenes by name.
if(TARGET femplan)
  add_test(NAME FemplanPackage.InstalledFemplanFindsItsScenes
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/run_installed_femplan.cmake)
  set_tests_properties(FemplanPackage.InstalledFemplanFindsItsScenes PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS no_asan)
endif()

# Mesh I/O (issue 5): libFuzzer over every tet reader, built with clang in its own tree and run
# for a fixed number of executions. Slow: excluded from the default run (ctest -LE slow).
find_program(BULLETFEM_CLANGXX NAMES clang++ clang++-14)
if(BULLETFEM_CLANGXX)
  add_test(NAME FemMeshIO.FuzzReaders
           COMMAND ${CMAKE_COMMAND} -DCLANGXX=${BULLETFEM_CLANGXX} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DBUILD_DIR=${CMAKE_CURRENT_BINARY_DIR}/fuzz -DRUNS=200000 -P ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.cmake)
  set_tests_properties(FemMeshIO.FuzzReaders PROPERTIES LABELS slow TIMEOUT 1800)
else()
  message(STATUS "clang++ not found: the mesh reader fuzzer (FemMeshIO.FuzzReaders) is not built")
endif()

# Scene files (issue 8): libFuzzer over the scene JSON loader (parseScene), same scheme as above.
if(BULLETFEM_CLANGXX AND TARGET BulletFEMScene)
  add_test(NAME SceneFiles.FuzzParseScene
           COMMAND ${CMAKE_COMMAND} -DCLANGXX=${BULLETFEM_CLANGXX} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DBUILD_DIR=${CMAKE_CURRENT_BINARY_DIR}/fuzz-scene -DRUNS=100000 -P ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/scene/run_scene_fuzz.cmake)
  set_tests_properties(SceneFiles.FuzzParseScene PROPERTIES LABELS slow TIMEOUT 1800)
endif()

# The bulletfem Python module (issue 15): the pytest suite in tests/python, against the module in
# build/python and the C++ demos it compares with (beam_sag, femplan). no_asan: the sanitizer
# build has no Python module (an extension under ASan needs the runtime preloaded).
if(TARGET bulletfem)
  add_test(NAME Python.Pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.Pytest PROPERTIES TIMEOUT 300 LABELS no_asan
    ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:bulletfem>;BULLETFEM_BUILD_DIR=${PROJECT_BINARY_DIR};MPLBACKEND=Agg;OMP_NUM_THREADS=1")
endif()

# Sweeps (issue 16): the emitted Slurm job array, run by a one-node Slurm started on localhost
# (tests/slurm/run_slurm_sweep_test.sh), gives the same summary as GNU parallel. Exit 77 (skipped,
# with the reason) when the Slurm daemons cannot start here. no_asan: it runs the Release femplan
# only. Not RUN_SERIAL: of its ~15 s, about 3 s are CPU (eight short runs), the rest is waiting for
# the daemons and the scheduler, which other tests can use.
if(TARGET femplan)
  add_test(NAME FemplanSweep.SlurmArrayMatchesParallel
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/run_slurm_sweep_test.sh $<TARGET_FILE:femplan> ${PROJECT_SOURCE_DIR})
  set_tests_properties(FemplanSweep.SlurmArrayMatchesParallel PROPERTIES LABELS "slurm;no_asan" SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

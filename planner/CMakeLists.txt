# BulletFEM::Planner: the OMPL guide path among shrunk FEM obstacles and the path follower
# (paper sections III.A and III.B). OMPL stays out of the public headers.
include(BulletFEMPlannerDependencies)
if(NOT TARGET BulletFEM::OMPL)
  message(FATAL_ERROR "BulletFEM::Planner needs OMPL >= 1.5 (Debian: libompl-dev, see tools/install-deps.sh); "
                      "or configure with -DBULLETFEM_BUILD_PLANNER=OFF")
endif()
include(GNUInstallDirs)

file(GLOB BULLETFEM_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(BulletFEMPlanner ${BULLETFEM_PLANNER_SOURCES})
add_library(BulletFEM::Planner ALIAS BulletFEMPlanner)
target_include_directories(BulletFEMPlanner
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
  # btFemRigidObstacle uses the rigid contact's signed distance (plugin/src/contact, not public).
          ${PROJECT_SOURCE_DIR}/plugin/src)
target_link_libraries(BulletFEMPlanner PUBLIC BulletFEM::BulletFEM PRIVATE BulletFEM::OMPL)
target_compile_options(BulletFEMPlanner PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra>)
set_target_properties(BulletFEMPlanner PROPERTIES EXPORT_NAME Planner)

# Its own export set: find_package(BulletFEM COMPONENTS Planner) loads it (and OMPL) on demand.
install(TARGETS BulletFEMPlanner EXPORT BulletFEMPlannerTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/BulletFEM DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT BulletFEMPlannerTargets NAMESPACE BulletFEM:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/BulletFEM)
install(FILES ${PROJECT_SOURCE_DIR}/cmake/BulletFEMPlannerDependencies.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/BulletFEM)

if(BULLETFEM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# find_package(BulletFEM COMPONENTS Planner): BulletFEM::Planner and the OMPL it links.
# Sets BulletFEM_Planner_FOUND, and _bulletfem_why (the reason) when it is not found.
set(BulletFEM_Planner_FOUND FALSE)
if(NOT EXISTS "${CMAKE_CURRENT_LIST_DIR}/BulletFEMPlannerTargets.cmake")
  set(_bulletfem_why "this BulletFEM was built without it (configure BulletFEM with -DBULLETFEM_BUILD_PLANNER=ON)")
  return()
endif()
include("${CMAKE_CURRENT_LIST_DIR}/BulletFEMPlannerDependencies.cmake")
if(NOT TARGET BulletFEM::OMPL)
  set(_bulletfem_why "it needs OMPL >= 1.5, which was not found (Debian: apt-get install libompl-dev; or set ompl_DIR)")
  return()
endif()
include("${CMAKE_CURRENT_LIST_DIR}/BulletFEMPlannerTargets.cmake")
set(BulletFEM_Planner_FOUND TRUE)

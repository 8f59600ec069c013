# Finds OMPL for the guide-path planner (BulletFEM::Planner) and wraps it as the imported target
# BulletFEM::OMPL; leaves it undefined when OMPL is missing, for the caller to say so (the build:
# planner/CMakeLists.txt; an installed package: BulletFEMPlannerComponent.cmake).
#
# Debian 12's OMPL 1.5.2 ships an omplConfig.cmake that only sets OMPL_INCLUDE_DIRS and
# OMPL_LIBRARIES (no ompl::ompl target); OMPL_LIBRARIES already lists what libompl links
# (boost serialization/filesystem/system and ode).
if(NOT TARGET BulletFEM::OMPL)
  find_package(ompl 1.5 QUIET)
  if(ompl_FOUND OR OMPL_FOUND)
    # /usr/include in an imported target's (SYSTEM) include path breaks libstdc++'s #include_next.
    set(_bf_ompl_inc "${OMPL_INCLUDE_DIRS}")
    list(REMOVE_ITEM _bf_ompl_inc "/usr/include" "/usr/local/include")
    add_library(BulletFEM::OMPL INTERFACE IMPORTED)
    set_target_properties(BulletFEM::OMPL PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${_bf_ompl_inc}"
      INTERFACE_LINK_LIBRARIES "${OMPL_LIBRARIES}")
    unset(_bf_ompl_inc)
  endif()
endif()

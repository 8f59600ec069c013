# Finds the plugin's public dependencies and wraps them as imported targets.
# Used both by the build and by an installed BulletFEMConfig.cmake, so a downstream
# find_package(BulletFEM) gets Bullet and Eigen transitively.
#
# Precision: Debian's libbullet-dev is built in single precision (float btScalar). The
# application, this plugin and Bullet must agree; BT_USE_DOUBLE_PRECISION is forwarded
# if Bullet's config defines it.
include(CMakeFindDependencyMacro)

if(NOT TARGET Eigen3::Eigen)
  find_dependency(Eigen3 3.3 NO_MODULE)
endif()

# OpenMP is optional: the solver runs single-threaded without it. Found here so that an
# installed BulletFEM that was built with it gets OpenMP::OpenMP_CXX defined again.
if(NOT TARGET OpenMP::OpenMP_CXX)
  find_package(OpenMP QUIET COMPONENTS CXX)
endif()

if(NOT TARGET BulletFEM::Bullet)
  find_package(Bullet CONFIG QUIET)
  if(NOT BULLET_FOUND)
    find_package(Bullet MODULE REQUIRED)
  endif()
  add_library(BulletFEM::Bullet INTERFACE IMPORTED)
  set(_bt_inc "${BULLET_INCLUDE_DIRS}")
  set(_bt_libs "")
  if(BULLET_ROOT_DIR AND NOT IS_ABSOLUTE "${BULLET_INCLUDE_DIR}")
    # Debian's BulletConfig.cmake gives paths relative to BULLET_ROOT_DIR.
    set(_bt_inc "${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR}")
    foreach(_lib IN ITEMS BulletSoftBody BulletDynamics BulletCollision LinearMath)
      find_library(_bt_${_lib} NAMES ${_lib} PATHS "${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS}" REQUIRED)
      list(APPEND _bt_libs "${_bt_${_lib}}")
    endforeach()
  else()
    set(_bt_libs "${BULLET_LIBRARIES}")
  endif()
  set_target_properties(BulletFEM::Bullet PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${_bt_inc}"
    INTERFACE_LINK_LIBRARIES "${_bt_libs}"
    INTERFACE_COMPILE_DEFINITIONS "${BULLET_DEFINITIONS}")
endif()

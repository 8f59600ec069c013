# Links BulletFEM to assimp (surface mesh import/export) so that a downstream
# find_package(BulletFEM) never has to find assimp's CMake package:
# - the build links the assimp::assimp target, PRIVATE;
# - a shared BulletFEM records libassimp itself (DT_NEEDED): nothing is exported;
# - a static BulletFEM's consumers must link libassimp: the installed package names assimp's
#   shared library file (a runtime dependency of BulletFEM anyway), not the assimp::assimp target.
find_package(assimp QUIET)
if(NOT TARGET assimp::assimp)
  message(FATAL_ERROR "BulletFEM needs assimp for surface mesh import (Debian: libassimp-dev, see tools/install-deps.sh)")
endif()
target_link_libraries(BulletFEM PRIVATE $<BUILD_INTERFACE:assimp::assimp>)

get_target_property(_bf_type BulletFEM TYPE)
get_target_property(_bf_assimp_type assimp::assimp TYPE)
if(_bf_type STREQUAL "STATIC_LIBRARY")
  if(NOT _bf_assimp_type STREQUAL "SHARED_LIBRARY")
    message(FATAL_ERROR "a static BulletFEM needs a shared assimp library (found a ${_bf_assimp_type}); "
                        "configure with -DBUILD_SHARED_LIBS=ON or use the distribution's libassimp")
  endif()
  # The file of the first imported configuration (Debian's assimp has only NONE).
  get_target_property(_bf_assimp_file assimp::assimp IMPORTED_LOCATION)
  get_target_property(_bf_assimp_configs assimp::assimp IMPORTED_CONFIGURATIONS)
  foreach(_bf_config IN LISTS _bf_assimp_configs)
    if(NOT _bf_assimp_file)
      get_target_property(_bf_assimp_file assimp::assimp IMPORTED_LOCATION_${_bf_config})
    endif()
  endforeach()
  if(NOT _bf_assimp_file)
    message(FATAL_ERROR "cannot tell the library file of assimp::assimp (no IMPORTED_LOCATION)")
  endif()
  target_link_libraries(BulletFEM INTERFACE "$<INSTALL_INTERFACE:$<LINK_ONLY:${_bf_assimp_file}>>")
  unset(_bf_assimp_file)
  unset(_bf_assimp_configs)
  unset(_bf_config)
endif()
unset(_bf_type)
unset(_bf_assimp_type)

# BulletFEM: the world extension (FEM bodies, solver, world).
# Every .cpp under src/ (one concept a file; subfolders per module: io/, contact/, ...).
# GNUInstallDirs before the first use of CMAKE_INSTALL_INCLUDEDIR below: included later, the
# INSTALL_INTERFACE include directory is empty and an installed BulletFEM has no include path.
include(GNUInstallDirs)
file(GLOB_RECURSE BULLETFEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(BulletFEM ${BULLETFEM_SOURCES})
add_library(BulletFEM::BulletFEM ALIAS BulletFEM)
target_include_directories(BulletFEM
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(BulletFEM PUBLIC BulletFEM::Bullet Eigen3::Eigen)
# Surface import/export (io/, issue 5), through assimp: no assimp header is public.
include(BulletFEMAssimpLink)
# OpenMP (g++'s libgomp) runs the solver stages on several threads; without it they run on one.
if(TARGET OpenMP::OpenMP_CXX)
  target_link_libraries(BulletFEM PUBLIC OpenMP::OpenMP_CXX)
endif()
target_compile_options(BulletFEM PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra>)
set_target_properties(BulletFEM PROPERTIES EXPORT_NAME BulletFEM)
# The sanitizer build runs at -O1 (tools/run-tests.sh). The block factorisation's 3x3 kernels are
# Eigen fixed-size products that only inline at -O2: at -O1 they were 57 % of an ASan test that
# then ran past its 600 s limit (FemDeterminism, a 2,500-node slab in contact). Still instrumented.
if(BULLETFEM_SANITIZE)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/btFemBlockLdlt.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/contact/btFemBvh.cpp
                              PROPERTIES COMPILE_OPTIONS "-O2")
endif()

include(GNUInstallDirs)
install(TARGETS BulletFEM EXPORT BulletFEMTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/BulletFEM DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

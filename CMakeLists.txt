cmake_minimum_required(VERSION 3.16)
project(BulletFEM VERSION 0.1.0 LANGUAGES CXX)

# Release unless the user asks otherwise: FEM solves are 10-50x slower unoptimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(BULLETFEM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(BULLETFEM_BUILD_DEMOS "Build the headless demo executables" ON)
option(BULLETFEM_BUILD_PLANNER "Build the OMPL guide-path planner library" ON)
option(BULLETFEM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(BULLETFEM_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
# The bulletfem Python module (plugin/python, docs/python.md): on by default when pybind11 and
# Python 3 are found (Debian: pybind11-dev python3-dev), off in the sanitizer build (an extension
# under ASan needs the runtime preloaded into the interpreter).
include(BulletFEMPython)

if(BULLETFEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Where `cmake --install` puts the shipped scenes and meshes (femplan looks there too).
include(GNUInstallDirs)
set(BULLETFEM_DATA_DIR "${CMAKE_INSTALL_DATADIR}/BulletFEM")

# Bullet, Eigen: the plugin's public dependencies (see cmake/BulletFEMDependencies.cmake).
include(BulletFEMDependencies)

add_subdirectory(plugin)
if(BULLETFEM_BUILD_PLANNER AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/planner/CMakeLists.txt")
  add_subdirectory(planner)
endif()
if(BULLETFEM_BUILD_DEMOS)
  add_subdirectory(demos)
endif()
if(BULLETFEM_BUILD_PYTHON)
  add_subdirectory(plugin/python)
endif()
if(BULLETFEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# ---- install / export ----
# find_package(BulletFEM) gives BulletFEM::BulletFEM; COMPONENTS Planner adds BulletFEM::Planner
# (cmake/BulletFEMConfig.cmake.in). Each has its own export set, so the core never needs OMPL.
include(CMakePackageConfigHelpers)
include(GNUInstallDirs)
set(BULLETFEM_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/BulletFEM")
install(EXPORT BulletFEMTargets NAMESPACE BulletFEM:: DESTINATION "${BULLETFEM_CMAKE_DIR}")
configure_package_config_file(cmake/BulletFEMConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/BulletFEMConfig.cmake" INSTALL_DESTINATION "${BULLETFEM_CMAKE_DIR}")
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/BulletFEMConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/BulletFEMConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/BulletFEMConfigVersion.cmake"
              cmake/BulletFEMDependencies.cmake
              cmake/BulletFEMPlannerComponent.cmake
        DESTINATION "${BULLETFEM_CMAKE_DIR}")
# The shipped scenes and meshes, for femplan (bin/femplan finds ../share/BulletFEM/scenes) and
# for applications: scenes name their meshes relative to themselves (../meshes/...).
install(DIRECTORY data/scenes data/meshes data/sweeps DESTINATION "${BULLETFEM_DATA_DIR}")

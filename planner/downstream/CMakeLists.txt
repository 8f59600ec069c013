# A downstream project: finds an installed BulletFEM and builds against BulletFEM::Planner
# (the component must bring OMPL along through BulletFEMPlannerDependencies.cmake).
cmake_minimum_required(VERSION 3.16)
project(BulletFEMPlannerDownstream CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(BulletFEM REQUIRED COMPONENTS Planner)
if(NOT TARGET BulletFEM::Planner)
  message(FATAL_ERROR "find_package(BulletFEM COMPONENTS Planner) did not give BulletFEM::Planner")
endif()
add_executable(downstream main.cpp)
target_link_libraries(downstream PRIVATE BulletFEM::Planner)

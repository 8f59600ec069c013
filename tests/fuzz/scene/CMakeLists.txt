# Stand-alone build of the scene-file fuzzer (clang + libFuzzer + ASan/UBSan), configured and run
# by run_scene_fuzz.cmake from the slow CTest SceneFiles.FuzzParseScene. Only the JSON reader,
# the scene loader and the material check are compiled: no solver, renderer or planner.
cmake_minimum_required(VERSION 3.16)
project(BulletFEMSceneFuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
get_filename_component(ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../../.." ABSOLUTE)
include(${ROOT}/cmake/BulletFEMDependencies.cmake)
find_package(nlohmann_json 3 REQUIRED)
add_executable(FuzzParseScene FuzzParseScene.cpp
  ${ROOT}/demos/scene/JsonReader.cpp ${ROOT}/demos/scene/SceneLoader.cpp ${ROOT}/demos/scene/SceneRigidBodyLoader.cpp
  ${ROOT}/plugin/src/btFemMaterial.cpp)
target_include_directories(FuzzParseScene PRIVATE ${ROOT}/plugin/include ${ROOT}/demos)
target_link_libraries(FuzzParseScene PRIVATE BulletFEM::Bullet nlohmann_json::nlohmann_json)
target_compile_options(FuzzParseScene PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(FuzzParseScene PRIVATE -fsanitize=fuzzer,address,undefined)

# Benchmarks: not part of the CTest run.
#
# bench_fem_step (Google Benchmark): step time of a BulletFEM cantilever, e.g.
#   ./build/tests/bench/bench_fem_step --benchmark_repetitions=5 --benchmark_out=out.json
# bench_vs_bullet: BulletFEM vs Bullet 3.24's deformable world, same scenes, JSON + markdown +
# scaling plot (issue 7, docs/benchmarks.md), e.g.
#   ./build/tests/bench/bench_vs_bullet --out bench-out
find_package(benchmark REQUIRED)
add_executable(bench_fem_step bench_fem_step.cpp)
target_link_libraries(bench_fem_step PRIVATE BulletFEM::BulletFEM benchmark::benchmark)

find_package(nlohmann_json 3 REQUIRED)
find_package(OpenMP COMPONENTS CXX)
add_executable(bench_vs_bullet bench_vs_bullet.cpp BenchScene.cpp BenchRunFem.cpp BenchRunBullet.cpp BenchRunCommon.cpp BenchTriad.cpp BenchPlot.cpp)
target_link_libraries(bench_vs_bullet PRIVATE BulletFEM::BulletFEM nlohmann_json::nlohmann_json)
if(TARGET OpenMP::OpenMP_CXX)
  target_link_libraries(bench_vs_bullet PRIVATE OpenMP::OpenMP_CXX)
endif()
target_compile_definitions(bench_vs_bullet PRIVATE BULLETFEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The chart uses the demos' small image writer (libpng + FreeType) when both are installed.
find_package(PNG QUIET)
find_package(Freetype QUIET)
if(PNG_FOUND AND FREETYPE_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/demos/render/Image.cpp")
  target_sources(bench_vs_bullet PRIVATE "${PROJECT_SOURCE_DIR}/demos/render/Image.cpp")
  target_include_directories(bench_vs_bullet PRIVATE "${PROJECT_SOURCE_DIR}/demos")
  target_link_libraries(bench_vs_bullet PRIVATE PNG::PNG Freetype::Freetype)
  target_compile_definitions(bench_vs_bullet PRIVATE BENCH_HAVE_IMAGE)
endif()
# Contact stage vs FEM solve per step on a spheres-like scene (issue 3).
add_executable(bench_fem_contact bench_fem_contact.cpp)
target_link_libraries(bench_fem_contact PRIVATE BulletFEM::BulletFEM benchmark::benchmark)
# The C++ reference of the Python binding overhead benchmark (issue 15): steps a scene world as
# femplan does; tests/bench/python/bench_binding_overhead.py runs it beside the same from Python.
if(TARGET BulletFEMScene AND TARGET BulletFEM::Planner)
  add_executable(bench_scene_step bench_scene_step.cpp)
  target_link_libraries(bench_scene_step PRIVATE BulletFEMScene BulletFEM::Planner)
endif()
# Planning time of the physical shrink, cached and uncached, beside the heuristic (issue 14):
#   ./build/tests/bench/bench_physical_shrink data/scenes/parallel_plates.json data/scenes/ring.json
if(TARGET BulletFEMSceneRunner)
  add_executable(bench_physical_shrink bench_physical_shrink.cpp)
  target_link_libraries(bench_physical_shrink PRIVATE BulletFEMSceneRunner)
endif()

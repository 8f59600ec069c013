# Headless demo executables.
add_executable(beam_sag beam_sag.cpp)
target_link_libraries(beam_sag PRIVATE BulletFEM::BulletFEM)

# Headless renderer: OpenGL 3.3 core through EGL/glvnd (GPU when present, llvmpipe otherwise),
# PNG through libpng, text through FreeType.
set(OpenGL_GL_PREFERENCE GLVND)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(PNG REQUIRED)
find_package(Freetype REQUIRED)
add_library(BulletFEMRender STATIC render/EglContext.cpp render/Image.cpp render/Plot.cpp render/SceneRenderer.cpp)
target_include_directories(BulletFEMRender PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(BulletFEMRender PUBLIC GL_GLEXT_PROTOTYPES)
target_link_libraries(BulletFEMRender PUBLIC OpenGL::OpenGL OpenGL::EGL PNG::PNG Freetype::Freetype Eigen3::Eigen)

add_executable(render_smoke render/render_smoke.cpp)
target_link_libraries(render_smoke PRIVATE BulletFEMRender BulletFEM::BulletFEM)

# Scene files (JSON, docs/scene-format.md) -> a live btFemDynamicsWorld.
find_package(nlohmann_json 3 REQUIRED)
add_library(BulletFEMScene STATIC scene/JsonReader.cpp scene/SceneLoader.cpp scene/SceneRigidBodyLoader.cpp scene/SceneRigidShape.cpp
            scene/SceneWorld.cpp)
target_include_directories(BulletFEMScene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(BulletFEMScene PUBLIC BulletFEM::BulletFEM nlohmann_json::nlohmann_json)

if(TARGET BulletFEM::Planner)
  # A scene run (femplan run / table1) and a scene's plan (femplan plan): planner, follower, metrics, frames, plots.
  add_library(BulletFEMSceneRunner STATIC scene/SceneRunner.cpp scene/SceneProfile.cpp scene/ScenePlanning.cpp scene/SceneOutputFolder.cpp scene/SceneBodyVolume.cpp
              scene/SceneFrameRenderer.cpp scene/SceneStartCheck.cpp scene/SceneVtkOutput.cpp)
  target_link_libraries(BulletFEMSceneRunner PUBLIC BulletFEMScene BulletFEMRender BulletFEM::Planner)

  # Sweeps (femplan sweep, issue 16): SWEEP.json, variants, job lists for GNU parallel / Slurm,
  # summaries. A library of its own so that tests/TestFemplanSweep.cpp can test its parts.
  add_library(BulletFEMSweep STATIC sweep/SweepKeyPath.cpp sweep/SweepSpec.cpp sweep/SweepVariants.cpp sweep/SweepJobs.cpp
              sweep/SweepCollect.cpp sweep/SweepPlot.cpp)
  target_link_libraries(BulletFEMSweep PUBLIC BulletFEMScene BulletFEMRender)

  # femplan: the command-line tool (mesh-info, convert, run, plan, table1, sweep), options parsed by CLI11.
  find_package(CLI11 2 REQUIRED)
  add_executable(femplan femplan.cpp FemplanMesh.cpp FemplanPlan.cpp FemplanRun.cpp FemplanSceneSearch.cpp FemplanSweep.cpp)
  target_link_libraries(femplan PRIVATE BulletFEMSceneRunner BulletFEMSweep BulletFEM::BulletFEM CLI11::CLI11)
  # Scene search (FemplanSceneSearch.h): the source tree's scenes for the build tree's femplan,
  # PREFIX/share/BulletFEM/scenes for an installed PREFIX/bin/femplan.
  file(RELATIVE_PATH _femplan_scenes_from_bin "/${CMAKE_INSTALL_BINDIR}" "/${BULLETFEM_DATA_DIR}/scenes")
  target_compile_definitions(femplan PRIVATE BULLETFEM_BUILD_TREE_EXE_DIR="$<TARGET_FILE_DIR:femplan>"
                                             BULLETFEM_SOURCE_SCENES_DIR="${PROJECT_SOURCE_DIR}/data/scenes"
                                             BULLETFEM_INSTALLED_SCENES_FROM_BIN="${_femplan_scenes_from_bin}")
  install(TARGETS femplan RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
else()
  message(STATUS "BULLETFEM_BUILD_PLANNER is off: femplan (which plans guide paths) is not built")
endif()

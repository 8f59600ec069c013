# Randomized stress (issue 8, docs/robustness.md). femstress runs N random cases from a seed and
# checks the invariants after every step; a failure prints its seed and a command reproducing it.
# The scenarios and the monitor, a library: femstress runs them, and tests replay single cases
# (TestFemContactOverload).
add_library(BulletFEMStress STATIC StressScenario.cpp StressMonitor.cpp)
target_link_libraries(BulletFEMStress PUBLIC BulletFEM::BulletFEM)
target_include_directories(BulletFEMStress PUBLIC ${PROJECT_SOURCE_DIR}/plugin/src)
add_executable(femstress femstress.cpp)
target_link_libraries(femstress PRIVATE BulletFEMStress)
target_compile_definitions(femstress PRIVATE BULLETFEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# CI: a fixed seed and a bounded count (fewer under the sanitizers, which run these cases
# 20-25x slower: seed 5, 5.6 s in Release, takes 135 s under ASan; 30 cases ran past 600 s on
# 17 Dec once the step re-linearises where rotations lag). The sanitizer pass looks for memory
# and UB errors; the physics bounds are the Release pass's 200 cases. Seeds in
# known_failures.txt are skipped there (each has a note in that file and in docs/robustness.md).
# The cases run as four tests of a quarter each, FemStress.RandomCases.1 .. .4, so that CTest's
# -j2 runs them side by side (one 200-case test was the Release pass's critical path, 380 s).
if(BULLETFEM_SANITIZE)
  set(BULLETFEM_STRESS_CASES 10)
  set(BULLETFEM_STRESS_PARTS 2)
else()
  set(BULLETFEM_STRESS_CASES 200)
  set(BULLETFEM_STRESS_PARTS 4)
endif()
math(EXPR part_cases "${BULLETFEM_STRESS_CASES} / ${BULLETFEM_STRESS_PARTS}")
foreach(part RANGE 1 ${BULLETFEM_STRESS_PARTS})
  math(EXPR first_seed "1 + (${part} - 1) * ${part_cases}")
  add_test(NAME FemStress.RandomCases.${part}
           COMMAND femstress --seed ${first_seed} --cases ${part_cases} --known ${CMAKE_CURRENT_SOURCE_DIR}/known_failures.txt)
  # COST: the longest tests of the suite start first, so a fresh clone (no CTest timing history)
  # does not leave them to run alone at the end of the pass.
  set_tests_properties(FemStress.RandomCases.${part} PROPERTIES LABELS stress TIMEOUT 900 COST 1000)
endforeach()
# The long run is a command, not a test (it meets the open known failures beyond seed 200):
#   ./build/tests/stress/femstress --seed 1 --cases 1000

# Issue 32: the rigid mix (femstress --rigid-mix: every rigid shape, stacks, kinematic tools,
# hinged attachments), 50 seeds in the Release pass (about 2 min), 5 under the sanitizers.
# Seeds that fail for a documented reason are in known_failures_rigid_mix.txt (docs/robustness.md).
if(BULLETFEM_SANITIZE)
  set(BULLETFEM_RIGID_MIX_CASES 5)
else()
  set(BULLETFEM_RIGID_MIX_CASES 50)
endif()
add_test(NAME FemStress.RigidMix
         COMMAND femstress --seed 20001 --cases ${BULLETFEM_RIGID_MIX_CASES} --rigid-mix --known ${CMAKE_CURRENT_SOURCE_DIR}/known_failures_rigid_mix.txt)
set_tests_properties(FemStress.RigidMix PROPERTIES LABELS stress TIMEOUT 900 COST 900)

# Issue 35: the model mix (femstress --model-mix: each FEM body's material model drawn from the
# corotational, stable neo-Hookean and fixed corotated ones), 50 seeds from 30001 in the Release
# pass, 5 under the sanitizers. 1,000 seeds (30001..31000) are measured in docs/robustness.md.
if(BULLETFEM_SANITIZE)
  set(BULLETFEM_MODEL_MIX_CASES 5)
else()
  set(BULLETFEM_MODEL_MIX_CASES 50)
endif()
add_test(NAME FemStress.ModelMix COMMAND femstress --seed 30001 --cases ${BULLETFEM_MODEL_MIX_CASES} --model-mix)
set_tests_properties(FemStress.ModelMix PROPERTIES LABELS stress TIMEOUT 900 COST 900)

# Issue 36: the toughness mix (femstress --model-mix --toughness-mix: half the FEM bodies can
# fracture, toughness 1e-3 to 0.3 E), 50 seeds from 40001 in the Release pass, 5 under the
# sanitizers. 1,000 seeds (40001..41000) are measured in docs/robustness.md.
if(BULLETFEM_SANITIZE)
  set(BULLETFEM_TOUGHNESS_MIX_CASES 5)
else()
  set(BULLETFEM_TOUGHNESS_MIX_CASES 50)
endif()
add_test(NAME FemStress.ToughnessMix COMMAND femstress --seed 40001 --cases ${BULLETFEM_TOUGHNESS_MIX_CASES} --model-mix --toughness-mix)
set_tests_properties(FemStress.ToughnessMix PROPERTIES LABELS stress TIMEOUT 900 COST 900)

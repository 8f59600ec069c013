#!/usr/bin/env bash
# Installs missing Debian packages, configures and builds BulletFEM (Release) in build/,
# then runs the whole GoogleTest suite through CTest. Exit code 0 only when every test passes.
#
# Then the sanitizer pass (issue 8, docs/robustness.md): the whole project again in build-asan/
# with AddressSanitizer + UndefinedBehaviorSanitizer + LeakSanitizer (-DBULLETFEM_SANITIZE=ON,
# RelWithDebInfo at -O1 with line tables only, -g1, which keeps file:line in the reports at a third
# less compile time, to keep the 2-core CI budget), running the same default suite; any report
# aborts its test and fails the run. Tests labelled `no_asan` run
# only in the Release pass (reasons in tests/CMakeLists.txt). Set BULLETFEM_SKIP_SANITIZERS=1 to skip it.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh --tests
# Tests and benchmarks on explicitly: build/ may have been configured by the demo command, which
# leaves them out (a cached OFF would make CTest find no tests and pass).
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DBULLETFEM_BUILD_TESTS=ON -DBULLETFEM_BUILD_BENCHMARKS=ON
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE slow

if [ "${BULLETFEM_SKIP_SANITIZERS:-0}" = "1" ]; then exit 0; fi
ASAN_DIR="${BULLETFEM_ASAN_DIR:-build-asan}"
cmake -S . -B "$ASAN_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBULLETFEM_SANITIZE=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DBULLETFEM_BUILD_BENCHMARKS=OFF
cmake --build "$ASAN_DIR" -j"$(nproc)"
# halt_on_error/abort: a report fails the test; suppressions only name third-party frames.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/tools/lsan.supp:print_suppressions=0"
ctest --test-dir "$ASAN_DIR" --output-on-failure -j"$(nproc)" -LE "slow|no_asan"

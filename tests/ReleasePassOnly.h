// Tests that the sanitizer pass (tools/run-tests.sh, ASan + UBSan + LSan at -O1, 10-25x slower)
// leaves to the Release pass: the whole-scene runs and fine variants, and tests whose length is
// physics (a 30 s settle, a large deflection in many load steps). Only where a shorter test runs
// the same code under the sanitizers: they look for memory and UB errors along code paths, and a
// long run walks the same paths again. Each use names the test that covers it.
#pragma once

#include <gtest/gtest.h>

#if defined(__SANITIZE_ADDRESS__)
#define BULLETFEM_RELEASE_PASS_ONLY(coveredBy) GTEST_SKIP() << "Release pass only; the sanitizer pass runs its code in " << coveredBy
#else
#define BULLETFEM_RELEASE_PASS_ONLY(coveredBy) (void)0
#endif

#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer: builds the library and its
# test binary (no LibTorch target) into build-asan/ and runs every test that needs neither the
# CLI binary nor the networks' trainer. Any report fails the run. ../shared/data is used when
# present, as in the normal run.
#   scripts/sanitize.sh        all of psp_tests (~17 min here with training beside it)
#   scripts/sanitize.sh --ci   what CI runs: psp_core_tests, the tests of the layers up to the
#                              runtime (readers, retargeting, synthesis, QP, physics, calibration),
#                              without the shared data, so CI stays well under 30 minutes
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
# -O1 -g1: quick to build, fast enough to run, line numbers in the reports
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DPSP_SANITIZE=ON \
  -DPSP_BUILD_BENCHMARKS=OFF > /dev/null
target=psp_tests
[ "${1:-}" = "--ci" ] && target=psp_core_tests && export PSP_DATA_DIR=none
cmake --build build-asan -j"$(nproc)" --target $target
# tests that run the psp binary (not built here) are left to the normal run
SKIP='BodyFile.*:SmplNpz.ExportUsesTheWearerTheResultNames:Import.*:LiveEndToEnd.AKilledSessionIsRecoveredFromItsJournal'
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:fast_unwind_on_malloc=0
export LSAN_OPTIONS=suppressions=$(pwd)/tests/lsan.supp  # third-party process-lifetime caches only
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
build-asan/tests/$target --gtest_filter="-$SKIP" --gtest_brief=1
echo "sanitize: $target, no reports"

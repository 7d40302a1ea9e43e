#!/usr/bin/env bash
# The test command of the README quick start: set up, build, run the whole suite; then the
# same suite again on an AddressSanitizer + UndefinedBehaviorSanitizer build (build-asan/);
# then the libFuzzer targets for a fixed, seeded number of runs (scripts/fuzz.sh).
#   SUSPFTC_SANITIZERS=0 ./scripts/test.sh   skips the sanitizer and fuzzing passes (quicker)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
(cd "${BUILD_DIR:-$root/build}" && ctest --output-on-failure -j"$(nproc)" "$@")
if [[ "${SUSPFTC_SANITIZERS:-1}" != 0 ]]; then
  echo "== the suite under AddressSanitizer + UndefinedBehaviorSanitizer"
  BUILD_DIR="$root/build-asan" BUILD_TYPE=RelWithDebInfo \
    CMAKE_ARGS="-DSUSPFTC_SANITIZE=ON -DSUSPFTC_BUILD_BENCHMARKS=OFF" "$root/scripts/build.sh"
  (cd "$root/build-asan" &&
    LSAN_OPTIONS="suppressions=$root/tests/lsan.supp:print_suppressions=0" \
      ctest --output-on-failure -j"$(nproc)" "$@")
  echo "== libFuzzer: the scenario parser and the message conversion"
  "$root/scripts/fuzz.sh"
fi

#!/usr/bin/env bash
# libFuzzer (clang 14 from Debian) on the scenario parser and the message conversion, with
# AddressSanitizer and UBSan, for a bounded, reproducible number of runs each (fixed seed):
#   scripts/fuzz.sh [RUNS_SCENARIO] [RUNS_MESSAGES]    (default 20000 and 200000)
# Builds into build-fuzz/ (needs build/idl/suspftc.h from the main build). Exits non-zero on
# any finding; the crashing input is left in build-fuzz/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
runs_scenario=${1:-20000}
runs_messages=${2:-200000}
out="$root/build-fuzz"
mkdir -p "$out"
gen="${BUILD_DIR:-$root/build}/idl"
[[ -f "$gen/suspftc.h" ]] || { echo "fuzz: $gen/suspftc.h missing: build the project first" >&2; exit 2; }
cxx=${CXX_FUZZ:-clang++-14}
# libmatio and the HDF5 it writes with, for the io module's MAT recorder (pkg-config, as
# common/CMakeLists.txt finds them).
read -r -a matio_cflags <<<"$(pkg-config --cflags matio)"
read -r -a matio_libs <<<"$(pkg-config --libs matio)"
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -I"$root/common/include" -I"$root/common/src" -I/usr/include/eigen3 -I"$gen"
       "${matio_cflags[@]}")
# The domain modules' sources, whatever they are (the DDS layer's dds/*.cpp need Cyclone;
# fuzz_messages adds the one it tests): a new source file cannot leave the targets unlinked.
srcs=()
for s in "$root"/common/src/*/*.cpp; do [[ $s == */common/src/dds/* ]] || srcs+=("$s"); done
libs=(-lyaml-cpp -lsundials_cvode -lsundials_nvecserial -lsundials_sunmatrixdense -lsundials_sunlinsoldense -lfmt
      "${matio_libs[@]}")
echo "fuzz: building the targets with $cxx"
"$cxx" "${flags[@]}" "$root/tests/fuzz/fuzz_scenario.cpp" "${srcs[@]}" "${libs[@]}" -o "$out/fuzz_scenario" &
first=$!
# The wire conversion: the state topics' messages and the command topics' (no Cyclone entity).
wire=("$root/common/src/dds/messages.cpp" "$root/common/src/dds/command_messages.cpp")
"$cxx" "${flags[@]}" "$root/tests/fuzz/fuzz_messages.cpp" "${wire[@]}" "${srcs[@]}" "${libs[@]}" \
  -o "$out/fuzz_messages"
wait "$first"
mkdir -p "$out/corpus_scenario" "$out/corpus_messages"
cp "$root"/scenarios/paper/*.yaml "$out/corpus_scenario/"
# The fleet files without their comments (which say "file": fuzzed text with it is skipped).
for f in "$root"/scenarios/fleets/*.yaml; do sed 's/#.*//' "$f" >"$out/corpus_scenario/fleet_$(basename "$f")"; done
for t in scenario messages; do
  runs=$runs_scenario
  [[ $t == messages ]] && runs=$runs_messages
  echo "fuzz: $t, $runs runs (seed 1)"
  rm -rf "$out/work_$t" && cp -r "$out/corpus_$t" "$out/work_$t"
  (cd "$out" && ASAN_OPTIONS=detect_leaks=1 "./fuzz_$t" -seed=1 -runs="$runs" -max_len=4096 -rss_limit_mb=2048 \
    "work_$t" >"fuzz_$t.log" 2>&1) || { tail -n 30 "$out/fuzz_$t.log"; echo "fuzz: FINDING in $t" >&2; exit 1; }
  tail -n 1 "$out/fuzz_$t.log"
done
echo "fuzz: no findings"

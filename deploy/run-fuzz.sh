#!/usr/bin/env bash
# Builds the libFuzzer target for scene parsing and admission
# (tests/fuzz/fuzz_scene.cpp) with clang in build-fuzz/ and runs it for
# SECONDS (default 60) on a copy of tests/fuzz/corpus. Fails, printing the
# reproducer, if libFuzzer finds a crash, a leak, a timeout, an allocation
# past the limit or a failed property.
# Usage: deploy/run-fuzz.sh [SECONDS]
# Reproduce a finding: build-fuzz/tests/fuzz/sonodem_fuzz_scene FILE
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
if ! [[ $seconds =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "run-fuzz.sh: SECONDS must be a whole number >= 1, not '$seconds'" >&2
  exit 2
fi

bash deploy/install-deps.sh  # clang and libclang-rt-14-dev (libFuzzer's runtime) among them

# Only the target and what it links (solver, scene codec, protobuf
# messages): no tests, benchmarks, server or CLI are built here. -O1 -g with
# assertions on (no NDEBUG), as fuzzing wants.
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_C_FLAGS_RELEASE="-O1 -g" -DCMAKE_CXX_FLAGS_RELEASE="-O1 -g" \
  -DSONODEM_FUZZ=ON -DSONODEM_BUILD_TESTS=OFF -DSONODEM_BUILD_BENCH=OFF
cmake --build build-fuzz -j"$(nproc)" --target sonodem_fuzz_scene
fuzzer=build-fuzz/tests/fuzz/sonodem_fuzz_scene

# A copy: what libFuzzer adds stays in build-fuzz/, and tests/fuzz/corpus
# changes only when a person merges inputs into it (README, "## Tests").
work=build-fuzz/fuzz-run
rm -rf "$work"
mkdir -p "$work/corpus" "$work/artifacts"
cp tests/fuzz/corpus/* "$work/corpus/"

# A dictionary: the scene's field names, from the .proto (so it cannot fall
# behind it), the effects' keywords, and JSON tokens libFuzzer would take
# long to guess.
dict=$work/scene.dict
{
  grep -oE '[a-z][a-z_0-9]*\s*=\s*[0-9]+\s*;' proto/sonodem/v1/scene.proto | sed -E 's/\s*=.*//' | sort -u |
    sed -E 's/(.*)/"\\"\1\\":"/'
  for word in off on auto none linear nonlinear finite rayleigh_plesset keller_miksis jkr dmt hertz \
    thornton_yin frictionless leapfrog rk4 random fcc drag buoyancy magnus saffman pressure_gradient acoustic_flow; do
    printf '"\\"%s\\""\n' "$word"
  done
  printf '%s\n' '"{"' '"}"' '"["' '"]"' '"null"' '"true"' '"false"' '"\"NaN\""' '"\"Infinity\""' \
    '"\"-Infinity\""' '"1e308"' '"-0"' '"-0.0"' '"5e-324"' '"2147483647"' '"\"9223372036854775807\""'
} > "$dict"

echo "run-fuzz.sh: fuzzing scene parsing and admission for ${seconds} s ($(ls "$work/corpus" | wc -l) seeds)"
status=0
"$fuzzer" "$work/corpus" -dict="$dict" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 \
  -max_len=65536 -artifact_prefix="$work/artifacts/" -print_final_stats=1 || status=$?
found=$(find "$work/artifacts" -type f | sort)
if [ "$status" -ne 0 ] || [ -n "$found" ]; then
  echo "run-fuzz.sh: libFuzzer found a problem (exit status $status). Reproducer(s):" >&2
  for f in $found; do echo "  $f   (run: $fuzzer $f)" >&2; done
  exit 1
fi
echo "run-fuzz.sh: no crash, leak, timeout or failed property in ${seconds} s"

#!/usr/bin/env bash
# Rewrites the stored regression records (tests/regression/data/*.txt) from
# the current build. Run it only when a change of results is intended, and
# say why in the commit that carries the new records.
#   tests/regression/regenerate.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
cmake --build "$build" --target sonodem_regression_tests -j"$(nproc)"
SONODEM_REGRESSION_REGENERATE=1 "$build/tests/sonodem_regression_tests"
git status --short tests/regression/data

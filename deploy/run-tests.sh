#!/usr/bin/env bash
# The README's second command (and what CI runs): install, build, run every
# test suite (physics, regression, units, service through a real server,
# CLI, Python), then build the solver alone (SONODEM_SOLVER_ONLY: no gRPC,
# Protobuf, HDF5, SQLite or CLI11 found or linked) and run its tests there,
# which proves the layering.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh
ctest --test-dir build -j"$(nproc)" --output-on-failure --timeout 600
cmake -S . -B build-solver-only -DCMAKE_BUILD_TYPE=Release -DSONODEM_SOLVER_ONLY=ON -DSONODEM_BUILD_BENCH=OFF
cmake --build build-solver-only -j"$(nproc)"
ctest --test-dir build-solver-only -j"$(nproc)" --output-on-failure --timeout 600

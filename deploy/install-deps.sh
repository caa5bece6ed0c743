#!/usr/bin/env bash
# Installs every build, test and run dependency of SonoDEM from Debian 12
# packages. Idempotent: packages already present are left alone, and apt's
# index is refreshed only when something is actually missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  clang libclang-rt-14-dev
  libgrpc++-dev libgrpc-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto
  libeigen3-dev
  libhdf5-dev hdf5-tools
  libsqlite3-dev sqlite3
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  libcli11-dev libfmt-dev
  libssl-dev openssl
  gnuplot-nox
  python3 python3-grpcio python3-protobuf python3-h5py python3-numpy
)

bash "$(dirname "$0")/apt-install-missing.sh" install-deps "${PACKAGES[@]}"

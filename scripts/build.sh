#!/usr/bin/env bash
# Configures and builds ddc-drive into ${DDC_BUILD_DIR:-build} (Release, tests and benchmarks on).
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${DDC_BUILD_DIR:-build}
jobs=${DDC_JOBS:-$(nproc)}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build_dir" -j "$jobs"

#!/usr/bin/env bash
# Configures and builds ddc-drive into ${DDC_BUILD_DIR:-build} (Release, tests and benchmarks on).
# DDC_BUILD_TARGETS="a b" builds only those targets.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${DDC_BUILD_DIR:-build}
jobs=${DDC_JOBS:-$(nproc)}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
targets=()
for t in ${DDC_BUILD_TARGETS:-}; do targets+=(--target "$t"); done
cmake --build "$build_dir" -j "$jobs" "${targets[@]}"

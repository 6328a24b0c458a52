#!/usr/bin/env bash
# Builds everything and runs every test (unit, integration over loopback DDS, static
# checks, and a short run of every fuzzer). Exit status is non-zero if anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${DDC_BUILD_DIR:-build}
scripts/build.sh
ctest --test-dir "$build_dir" --output-on-failure -j "${DDC_JOBS:-$(nproc)}" --timeout 300
if [[ -x scripts/fuzz.sh ]]; then
  scripts/fuzz.sh
fi

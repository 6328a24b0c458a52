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
# Sanitizers (issue 15): a cheap subset in CI — the DDS-free parser and core unit tests under
# ASan + UBSan, the core (parameters, lifecycle, logging: their locks and callbacks) under TSan.
# The whole ctest under each: scripts/sanitize.sh asan|tsan with no filter.
if [[ -x scripts/sanitize.sh && ${DDC_CI_SANITIZE:-1} == 1 ]]; then
  parser_and_core_tests='^(Lifecycle|Logger|Parameter|ParseYamlValue|CanFrame|Candump|MalformedCandump|Cannelloni|CheckConfig|ComsCodec|Constructs|Dbc|MalformedDbc|PhysicalToRaw|RawValue|RealDbc|Tesla|Toyota|VwMqb|LogReplay|UdpTransport|ExecResolver|Parser|SplitCommand|Substitution)'
  DDC_SANITIZE_TARGETS="test_core test_can test_launch_core" DDC_SANITIZE_TESTS="$parser_and_core_tests" \
    scripts/sanitize.sh asan
  DDC_SANITIZE_TARGETS="test_core" DDC_SANITIZE_TESTS='^(Lifecycle|Logger|Parameter|ParseYamlValue)' \
    scripts/sanitize.sh tsan
fi

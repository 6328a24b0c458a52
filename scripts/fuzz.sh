#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) in build-fuzz and runs each for a short,
# bounded time from the seed corpus in fuzz/corpus/<fuzzer> (plus config/coms.dbc for the DBC
# parser, config/controller.yaml for the parameter file loader). Exits non-zero on any crash,
# leak or sanitizer report; the crashing input is kept in $build_dir/fuzz-artifacts/.
#   DDC_FUZZ_SECONDS   run time per fuzzer (default 10: ten fuzzers, ~2 min of runs in CI)
#   DDC_FUZZ_RUNS      run each fuzzer for this many executions instead (e.g. 1000000)
#   DDC_FUZZERS        the fuzzers to run (default: all, the list below)
#   DDC_FUZZ_BUILD_DIR build directory (default build-fuzz)
#   DDC_FUZZ_SEED      libFuzzer's -seed (default 1: the same inputs in the same order on every
#                      run, so a CI failure reproduces; 0 = a random seed, for exploring runs)
#   --seeds            rewrite the binary seeds (models, ensembles, CDR requests) of fuzz/corpus
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${DDC_FUZZ_BUILD_DIR:-build-fuzz}
seconds=${DDC_FUZZ_SECONDS:-10}
all_fuzzers=(fuzz_dbc_parse fuzz_can_decode fuzz_cannelloni fuzz_candump fuzz_parameter_file
  fuzz_launch_file fuzz_model_file fuzz_ensemble_file fuzz_stream_csv fuzz_service_requests
  fuzz_foxglove_client_message)
read -r -a fuzzers <<<"${DDC_FUZZERS:-${all_fuzzers[*]}}"

CXX=clang++ cmake -S . -B "$build_dir" -DDDC_BUILD_FUZZERS=ON -DDDC_BUILD_TESTS=OFF \
  -DDDC_BUILD_BENCHMARKS=OFF >/dev/null
if [[ ${1:-} == --seeds ]]; then
  cmake --build "$build_dir" -j "${DDC_JOBS:-$(nproc)}" --target fuzz_make_seeds
  "$build_dir/fuzz/fuzz_make_seeds" fuzz/corpus
  exit 0
fi
targets=()
for f in "${fuzzers[@]}"; do targets+=(--target "$f"); done
cmake --build "$build_dir" -j "${DDC_JOBS:-$(nproc)}" "${targets[@]}"

artifacts="$build_dir/fuzz-artifacts"
mkdir -p "$artifacts"
# On tmpfs when there is one: the file loaders write every input to a scratch file.
if [[ -d /dev/shm && -w /dev/shm ]]; then work=$(mktemp -d /dev/shm/ddc-fuzz-XXXXXX); else work=$(mktemp -d); fi
trap 'rm -rf "$work"' EXIT
if [[ -n ${DDC_FUZZ_RUNS:-} ]]; then bound=(-runs="$DDC_FUZZ_RUNS"); else bound=(-max_total_time="$seconds"); fi
for f in "${fuzzers[@]}"; do
  # New inputs go to a scratch corpus; the committed seeds stay read-only.
  mkdir -p "$work/$f"
  case $f in
    fuzz_dbc_parse) cp config/coms.dbc "$work/$f/" ;;
    fuzz_parameter_file) cp config/controller.yaml "$work/$f/" ;;
  esac
  echo "== $f (${DDC_FUZZ_RUNS:+$DDC_FUZZ_RUNS runs}${DDC_FUZZ_RUNS:-$seconds s})"
  # TMPDIR: the loaders' scratch files (fuzz/fuzz_support.hpp) stay inside the run's directory.
  TMPDIR="$work" "$build_dir/fuzz/$f" "${bound[@]}" -seed="${DDC_FUZZ_SEED:-1}" -timeout=30 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$artifacts/$f-" "$work/$f" "fuzz/corpus/$f"
done

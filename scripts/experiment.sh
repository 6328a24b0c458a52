#!/usr/bin/env bash
# Builds ddc-drive and runs the paper's whole experiment in simulation (DESIGN §5):
# 60 s of random exploration -> stream CSV -> DDC-Net training -> PID1, PID2 and DDC at
# 5 and 10 km/h. Prints the T_conv table and the paths of results and plots.
# Extra arguments go to ddc_experiment (e.g. --seed 3, --plant FILE, --set coms.delay=0.6).
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${DDC_BUILD_DIR:-build}
out_dir=${DDC_OUT_DIR:-out/experiment}
DDC_BUILD_TARGETS=ddc_experiment scripts/build.sh
"$build_dir/tools/ddc_experiment/ddc_experiment" run --out "$out_dir" "$@"

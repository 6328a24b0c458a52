#!/usr/bin/env bash
# Runs a command in its own network namespace (a private loopback) and with its own /dev/shm,
# so the DDS traffic of test runs started side by side never meets, whatever their domain ids.
# Needs root (or CAP_SYS_ADMIN + CAP_NET_ADMIN) and util-linux's unshare, iproute2's ip.
#   scripts/isolated.sh ctest --test-dir build -L faults
#   nice -n 10 scripts/isolated.sh env DDC_JOBS=2 scripts/sanitize.sh tsan
set -euo pipefail
if [[ $# -eq 0 ]]; then
  echo "usage: $0 COMMAND [ARG...]" >&2
  exit 2
fi
exec unshare --net --mount --propagation private bash -c \
  'set -e; ip link set lo up; mount -t tmpfs -o size=2g tmpfs /dev/shm; exec "$@"' _ "$@"

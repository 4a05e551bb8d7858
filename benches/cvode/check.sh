#!/usr/bin/env bash
# Validates the CVODE peer against the Rust model (and optionally prints the timing table).
#
#   benches/cvode/check.sh           # build the peer, export the road, run the check
#   benches/cvode/check.sh table     # ... then the first timing table (REPEAT=7 by default)
#
# Exit status: 0 agreement (or skipped: SUNDIALS unavailable, message printed), 1 disagreement
# or a build error.
set -uo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
cd "$repo"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}"
CARGO="${CARGO:-cargo}"

bin="$("$here/build.sh")"
status=$?
if [ "$status" = 3 ]; then
    exit 0 # skipped, build.sh printed why
elif [ "$status" != 0 ]; then
    exit 1
fi
road="$CARGO_TARGET_DIR/cvode/road.bin"
set -e
"$CARGO" run --release -q -p qcar-vehicle --example export_road -- scenarios/iso_c_20ms.json "$road"
"$CARGO" build --release -q -p qcar-bench --example cvode_peer
check="$CARGO_TARGET_DIR/release/examples/cvode_peer"
"$check" check --bin "$bin" --road "$road"
if [ "${1:-}" = table ]; then
    "$check" table --bin "$bin" --road "$road" --repeat "${REPEAT:-7}"
fi

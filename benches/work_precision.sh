#!/usr/bin/env bash
# `make bench`: the work-precision benchmark of the solvers against SUNDIALS CVODE.
#
# Builds the CVODE peer (benches/cvode/build.sh; when SUNDIALS is unavailable it exits 3 and
# the report says CVODE was skipped and why), exports the quarter car's road, then runs
# crates/bench/examples/work_precision.rs, which writes docs/performance.md, docs/perf/*.svg
# and docs/perf/work_precision.csv. Extra arguments go to the example (e.g. --repeat 21).
set -uo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/.." && pwd)"
cd "$repo"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}"
CARGO="${CARGO:-cargo}"

err="$(mktemp)"
bin="$("$here/cvode/build.sh" 2> "$err")"
status=$?
cat "$err" >&2
args=()
case "$status" in
    0)
        road="$CARGO_TARGET_DIR/cvode/road.bin"
        "$CARGO" run --release -q -p qcar-vehicle --example export_road -- \
            scenarios/iso_c_20ms.json "$road" || exit 1
        args=(--bin "$bin" --road "$road")
        ;;
    3)
        reason="$(sed -n 's/^CVODE benchmark skipped: //p' "$err" | tail -1)"
        args=(--cvode-skipped "${reason:-SUNDIALS unavailable}")
        ;;
    *)
        echo "benches/cvode/build.sh failed (status $status)" >&2
        exit 1
        ;;
esac
rm -f "$err"
# The default settings' accuracy (every shipped ODE scenario and the rig over a sweep of rtol,
# about three minutes on 2 cores): target/bench/defaults.md, which the report includes.
"$CARGO" run --release -q -p qcar-bench --features diffsol --example default_accuracy -- \
    --out "$CARGO_TARGET_DIR/bench/defaults.md" >/dev/null || exit 1
# Where the time goes in the runs users make (perf; the section says so when perf is missing):
# target/bench/profile.md, which the report includes.
"$here/profile.sh" "$CARGO_TARGET_DIR/bench/profile.md" || exit 1
"$CARGO" build --release -q -p qcar-bench --features diffsol --example work_precision || exit 1
exec "$CARGO_TARGET_DIR/release/examples/work_precision" "${args[@]}" "$@"

#!/usr/bin/env bash
# Where the time goes in the runs the performance targets are about: a perf profile (self
# time per function) of
#   - the quarter car on scenarios/iso_c_20ms.json at its own settings (`qcar run --no-mcap`:
#     simulation and every metric),
#   - the EUSAMA sweep of scenarios/eusama.json at its own settings (half of a tune study's
#     time), and
#   - the rapier kerb (`qcar run scenarios/kerb_strike.json --no-mcap`: the obstacle path), and
#   - the rig's whole run at rtol 1e-4 (`qcar rig --amplitude 0.05 --frequency 2 --rtol 1e-4`),
# each repeated in one process (crates/bench/examples/user_runs.rs) so that the process start
# does not count. Writes a markdown section to target/bench/profile.md (or $1), which
# `make bench` puts into docs/performance.md. Needs `perf` (linux-perf); without it the section
# says so and the script exits 0.
set -uo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/.." && pwd)"
cd "$repo"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}"
CARGO="${CARGO:-cargo}"
out="${1:-$CARGO_TARGET_DIR/bench/profile.md}"
mkdir -p "$(dirname "$out")"

"$CARGO" build --release -q -p qcar-bench --features diffsol --example user_runs || exit 1
bin="$CARGO_TARGET_DIR/release/examples/user_runs"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# sampling rate [Hz]; the kernel may cap it (perf_event_max_sample_rate) on a busy machine
rate="${PROFILE_RATE:-4000}"

{
  echo "### Profiles of the runs users make"
  echo
  echo "\`benches/profile.sh\` (perf, self time per function, sampled at $rate Hz, all the run's"
  echo "functions down to 1 %): each run repeated in one process"
  echo "(\`crates/bench/examples/user_runs.rs\`), so the process start does not count. Shares"
  echo "of the whole profile; \`libm\` is the C library's maths (\`atan\`: the valve openings, eq."
  echo "(2.9); \`pow\`, \`exp\`: the gas and the density, eqs. (2.7), (2.12)–(2.15); \`sincos\`: the rig's"
  echo "stroke and the EUSAMA plate; \`core::ops::try_trait::Wrapped<…>::call_mut\`: the closures"
  echo "that \`std::array::from_fn\` builds the twin-tube's four channel flows with, eqs. (2.5)–(2.9),"
  echo "in \`TwinTube::derivatives\` and \`flows_with_derivatives\`)."
  echo
} > "$out"

no_profile() {  # why
  echo "No profile: $1." >> "$out"
  echo "profile.sh: $1; wrote the note to $out" >&2
  exit 0
}
command -v perf >/dev/null 2>&1 || no_profile "perf is not installed (apt-get install linux-perf)"
perf record -q -F "$rate" -o "$tmp/probe" true >/dev/null 2>"$tmp/err" \
  || no_profile "perf cannot record at $rate Hz here ($(head -c 300 "$tmp/err" | tr '\n' ' '); perf_event_paranoid <= 2 is needed, or a lower PROFILE_RATE)"

profile() {  # title, args of user_runs
  local title="$1"; shift
  local timing
  # the run's own failure is an error; perf's (after the probe passed) a note
  if ! timing="$(perf record -q -F "$rate" -o "$tmp/perf.data" "$bin" "$@" 2>"$tmp/err")"; then
    if "$bin" "$@" >/dev/null 2>&1; then
      no_profile "perf record failed on \`user_runs $*\` ($(head -c 300 "$tmp/err" | tr '\n' ' '))"
    fi
    cat "$tmp/err" >&2
    return 1
  fi
  perf report -q -i "$tmp/perf.data" --no-children --sort dso,symbol --stdio \
    >"$tmp/report" 2>"$tmp/err" \
    || no_profile "perf report failed ($(head -c 300 "$tmp/err" | tr '\n' ' '))"
  {
    echo "#### $title"
    echo
    echo "\`user_runs $*\`: $timing."
    echo
    echo "| self time | function |"
    echo "|---|---|"
    awk -F'  +' 'NF >= 3 && $2+0 >= 1.0 {
          pct=$2; dso=$3; sym=$4
          gsub(/^\[[.k]\] /, "", sym)
          gsub(/\|/, "\\|", sym)
          printf "| %s | `%s` (%s) |\n", pct, sym, dso
        }' "$tmp/report"
    echo
  } >> "$out"
}

profile "Quarter car, \`scenarios/iso_c_20ms.json\` at its settings (default method, rtol 1e-6)" iso 30 \
  || { echo "profile.sh: the ISO run failed" >&2; exit 1; }
profile "EUSAMA rig, \`scenarios/eusama.json\` at its settings (the 20 s sweep, default method, rtol 1e-6)" eusama 10 \
  || { echo "profile.sh: the EUSAMA run failed" >&2; exit 1; }
profile "Rapier kerb, \`scenarios/kerb_strike.json\` (the obstacle path, fixed step)" kerb 10 \
  || { echo "profile.sh: the kerb run failed" >&2; exit 1; }
profile "Rig, the whole run at rtol 1e-4 (regularised law, default method)" rig 1e-4 400 \
  || { echo "profile.sh: the rig run failed" >&2; exit 1; }
# The floor of one attempted step (crates/bench/examples/step_floor.rs): each operation of an
# attempt timed alone on the run's own states, against the whole run's cost per attempt.
"$CARGO" build --release -q -p qcar-bench --example step_floor || exit 1
{
  echo "### How far an attempted step is from its floor"
  echo
  echo "\`crates/bench/examples/step_floor.rs\`: the run's counts, each operation of an attempt"
  echo "timed alone on the run's own states, and what is left for the rest of the run."
  echo
  for sc in scenarios/iso_c_20ms.json scenarios/eusama.json; do
    "$CARGO_TARGET_DIR/release/examples/step_floor" "$sc" || exit 1
  done
} >> "$out"
echo "wrote $out" >&2

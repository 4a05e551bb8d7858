#!/usr/bin/env bash
# The CPU time of each phase of `make test` on a fresh clone, and the rustc CPU of each phase
# by crate (docs/build.md, "What it costs now"). Run from the repository:
#
#   tools/ci_phases.sh [DIR]     # DIR: where the clone goes (default: a new temporary folder)
#
# It clones HEAD into DIR, then runs the phases of `make test` one after another (the lints
# inside the test build: tools/lint_in_build.sh) with every rustc timed by
# /usr/bin/time (this script is its own RUSTC_WRAPPER), and prints per phase its wall and CPU
# time and the rustc CPU of its ten most expensive crates. Run it on a quiet machine, in the
# foreground.
set -euo pipefail

if [ -n "${QCAR_RUSTC_TIME_LOG:-}" ]; then
  # as RUSTC_WRAPPER: `$0 rustc ARGS…`; log "crate user sys"
  name="?"; prev=""
  for a in "$@"; do [ "$prev" = "--crate-name" ] && name="$a"; prev="$a"; done
  t=$(mktemp)
  rc=0
  /usr/bin/time -f "%U %S" -o "$t" "$@" || rc=$?
  echo "$name $(tail -1 "$t")" >> "$QCAR_RUSTC_TIME_LOG"
  rm -f "$t"
  exit $rc
fi

command -v /usr/bin/time >/dev/null || { echo "needs /usr/bin/time (apt-get install time)" >&2; exit 1; }
self=$(cd "$(dirname "$0")" && pwd)/$(basename "$0")
dir=${1:-$(mktemp -d)/qcar}
git clone -q "$(git rev-parse --show-toplevel)" "$dir"
cd "$dir"
export CARGO_INCREMENTAL=0 RUSTC_WRAPPER="$self"
phase() {
  local name=$1; shift
  export QCAR_RUSTC_TIME_LOG="$dir/../rustc-$name.log"
  : > "$QCAR_RUSTC_TIME_LOG"
  /usr/bin/time -f "%e %U %S" -o "$dir/../time-$name" "$@" > "$dir/../out-$name.log" 2>&1 \
    || { echo "== $name failed: $dir/../out-$name.log"; return 1; }
  python3 - "$dir/../time-$name" "$QCAR_RUSTC_TIME_LOG" "$name" <<'PY'
import collections, sys
wall, user, sys_ = open(sys.argv[1]).read().split()[-3:]
cpu = collections.Counter()
for line in open(sys.argv[2]):
    f = line.split()
    if len(f) == 3:
        cpu[f[0]] += float(f[1]) + float(f[2])
most = ", ".join(f"{c} {t:.1f}" for c, t in cpu.most_common(10))
print(f"== {sys.argv[3]}: wall {float(wall):.0f} s, CPU {float(user) + float(sys_):.0f} s "
      f"(rustc {sum(cpu.values()):.0f} s; most: {most})")
PY
}
phase fmt cargo fmt --all -- --check
linted="RUSTC_WORKSPACE_WRAPPER=$dir/tools/lint_in_build.sh"
phase test-build env "$linted" cargo test --workspace --all-targets --all-features --no-run
phase tests env "$linted" cargo test --workspace --lib --bins --tests --examples --all-features
phase doc-tests env "$linted" cargo test --workspace --doc --all-features
echo "logs: $(cd "$dir/.." && pwd)/{out,rustc,time}-*"

#!/bin/bash
# Compares qcar's error corpus of two binaries: before a refactor of error handling or
# messages, every error message, help text and exit code of the old and the new binary
# (~450 cases, ~25 s per binary, ~50 s in all; see run.sh). Runs run.sh with OLD_BIN and with
# NEW_BIN into two temporary folders (on one set of inputs, built from the repository's
# scenarios/), prints the unified diff of each case that differs, then "N cases, K differ" as
# the last line. Exit 0 when every case is the same, 1 when any differs, 2 on a usage error or
# a failed run. Nothing is written in the repository; the temporary folders are removed.
#
#   tools/error_corpus/compare.sh OLD_BIN NEW_BIN
#
# e.g., from the repository, the working tree's changes against HEAD:
#   git stash; cargo build --release -p qcar; cp target/release/qcar /tmp/qcar_old
#   git stash pop; cargo build --release -p qcar
#   tools/error_corpus/compare.sh /tmp/qcar_old target/release/qcar
#
# Needs python3, prlimit, flock and timeout. Masked (by run.sh): the temporary paths (as /RUN
# and /IN), timings and rates, the interrupted batch's time, pids and random characters in
# temporary-file names.
set -u
if [ $# -ne 2 ]; then
    echo "usage: $0 OLD_BIN NEW_BIN" >&2
    exit 2
fi
for bin in "$1" "$2"; do
    if [ ! -f "$bin" ] || [ ! -x "$bin" ]; then
        echo "$0: $bin is not an executable" >&2
        exit 2
    fi
done
HERE=$(dirname "$(readlink -f "$0")")
WORK=$(mktemp -d "${TMPDIR:-/tmp}/qcar-errcorpus-compare.XXXXXX") || exit 2
trap 'rm -rf "$WORK"' EXIT
# one set of inputs for both runs: built by the first, reused by the second
export QCAR_ERRCORPUS_INPUTS=$WORK/inputs
"$HERE/run.sh" "$1" "$WORK/old" || { echo "$0: run.sh $1 failed" >&2; exit 2; }
"$HERE/run.sh" "$2" "$WORK/new" || { echo "$0: run.sh $2 failed" >&2; exit 2; }

n=0
k=0
differ=()
while IFS= read -r f; do
    n=$((n + 1))
    old=$WORK/old/$f new=$WORK/new/$f
    [ -e "$old" ] || old=/dev/null
    [ -e "$new" ] || new=/dev/null
    if ! cmp -s "$old" "$new"; then
        k=$((k + 1))
        differ+=("${f%.txt}")
        diff -u --label "old/$f" --label "new/$f" "$old" "$new"
    fi
done < <({ ls "$WORK/old"; ls "$WORK/new"; } | sort -u)
[ "$k" -eq 0 ] || echo "differing: ${differ[*]}"
echo "$n cases, $k differ"
[ "$k" -eq 0 ]

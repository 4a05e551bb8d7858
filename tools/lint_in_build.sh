#!/usr/bin/env bash
# The lints of `make lint` inside the test build, for `make test` (CI): cargo runs this script
# as its RUSTC_WORKSPACE_WRAPPER, so that it compiles each of the workspace's crates
#
#   1. with clippy's driver and `-D warnings` (what `cargo clippy --all-targets -- -D warnings`
#      runs, on the same crates, in the same profile), and then
#   2. for a library or a binary (not a test harness, an example, a benchmark or a build
#      script), documents it with rustdoc and `-D warnings` (what `cargo doc --no-deps` runs),
#      against the dependencies the build has just compiled.
#
# `cargo clippy` and `cargo doc` each check every dependency again (Cargo shares no unit
# between a check and a build): here the dependencies are compiled once, for the tests
# (docs/build.md, "The lints inside the test build"). Dependencies are not passed through this
# script (cargo calls it for the workspace's members only).
#
# Cargo fingerprints the wrapper's path, not its content: after editing this script, `cargo
# clean` (or touch the sources) before relying on a local `make test`; a fresh clone is not
# affected. `make test` lints with every feature on; code only compiled without a feature
# (one match arm in crates/damper/src/ode/mod.rs) is linted by `make lint`, not here.
#
# Usage (the Makefile's `test` target): RUSTC_WORKSPACE_WRAPPER=$PWD/tools/lint_in_build.sh
# cargo test ... ; cargo calls it as `lint_in_build.sh RUSTC ARGS...`.
set -euo pipefail

rustc=$1
shift
sysroot_bin=$(dirname "$rustc")
clippy=$sysroot_bin/clippy-driver
rustdoc=$sysroot_bin/rustdoc
[ -x "$clippy" ] || clippy=$(command -v clippy-driver) || {
  echo "tools/lint_in_build.sh: no clippy-driver beside $rustc or on PATH (rustup component add clippy)" >&2
  exit 1
}
[ -x "$rustdoc" ] || rustdoc=$(command -v rustdoc) || {
  echo "tools/lint_in_build.sh: no rustdoc beside $rustc or on PATH" >&2
  exit 1
}

# cargo's queries (`rustc -vV`, `--print ...`) and anything without a source file: plain rustc.
case " $* " in
  *" --crate-name "*) ;;
  *) exec "$rustc" "$@" ;;
esac

# 1. build and lint: clippy's driver compiles the crate like rustc, and lints it.
"$clippy" "$rustc" "$@" -D warnings

# 2. document a library or a binary, as `cargo doc --no-deps` would.
name="" kinds=" " src="" out="" extra="" test=0 prev=""
for a in "$@"; do
  case "$prev" in
    --crate-name) name=$a ;;
    --crate-type) kinds="$kinds${a//,/ } " ;;
    --out-dir) out=$a ;;
  esac
  case "$a" in
    --test) test=1 ;;
    extra-filename=*) extra=${a#extra-filename=} ;;
    *.rs) [ -z "$src" ] && src=$a ;;
  esac
  prev=$a
done
case "$name" in build_script_*) exit 0 ;; esac
[ "$test" = 1 ] && exit 0
# a target of any library kind (a crate may name several: the FMU's is cdylib and rlib) or a
# binary; cargo passes none to a test harness
case "$kinds" in
  *" lib "* | *" rlib "* | *" dylib "* | *" cdylib "* | *" staticlib "* | *" proc-macro "* | *" bin "*) ;;
  *) exit 0 ;;
esac
case "$src" in */examples/* | */benches/* | examples/* | benches/*) exit 0 ;; esac
[ -n "$out" ] || exit 0

# rustc's arguments that rustdoc takes: the crate, its cfgs and lints, its dependencies. The
# build's output and codegen options are left out; JSON diagnostics stay (cargo renders them),
# without the artifact notices, which are the build's.
args=()
argv=("$@")
for ((i = 0; i < ${#argv[@]}; i++)); do
  a=${argv[i]}
  case "$a" in
    --out-dir | --emit) i=$((i + 1)) ;;
    --emit=*) ;;
    --json=*)
      # cargo's choice of rendering, without the artifact notices (the build's, not rustdoc's)
      json=",${a#--json=},"
      json=${json//,artifacts,/,}
      json=${json#,}
      json=${json%,}
      if [ -n "$json" ]; then args+=("--json=$json"); fi ;;
    -C)
      i=$((i + 1))
      case "${argv[i]:-}" in metadata=*) args+=(-C "${argv[i]}") ;; esac ;;
    -C*) case "$a" in -Cmetadata=*) args+=("$a") ;; esac ;;
    *) args+=("$a") ;;
  esac
done
# cargo documents a binary's private items too, as it does here
case "$kinds" in *" bin "*) args+=(--document-private-items -Arustdoc::private-intra-doc-links) ;; esac
doc_dir="$out/../lint-doc/$name$extra"
mkdir -p "$doc_dir"
exec "$rustdoc" "${args[@]}" -o "$doc_dir" -D warnings

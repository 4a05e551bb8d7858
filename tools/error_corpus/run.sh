#!/bin/bash
# qcar's error corpus: runs BIN on ~450 cases (every error message, help text and exit code of
# the CLI, and a few successes; ~25 s) and writes OUT/<case>.txt for each: the command line, its
# exit code, stdout and stderr, normalised so that two runs compare with diff -r. For a refactor
# of error handling or messages: compare.sh runs this with the old and the new binary and
# diffs the two (see there); run it alone to keep one binary's corpus.
#
#   tools/error_corpus/run.sh BIN OUT     (OUT is replaced; OUT.times: wall time per case)
#
# Old against new (from the repository; compare.sh does the runs and the diff):
#   git stash; cargo build --release -p qcar; cp target/release/qcar /tmp/qcar_old
#   git stash pop; cargo build --release -p qcar
#   tools/error_corpus/compare.sh /tmp/qcar_old target/release/qcar
#
# Needs python3, prlimit, flock and timeout (util-linux, coreutils). The inputs are built by
# make_inputs.py from the repository's scenarios/ into a temporary folder of this run, or, if
# QCAR_ERRCORPUS_INPUTS=DIR is set, into DIR (reused when DIR/misc/done exists: delete DIR to
# rebuild). Nothing is written in the repository. Every case runs in its own fresh scratch
# folder with a clean environment (env -i: PATH, HOME and TMPDIR there, LC_ALL=C,
# RAYON_NUM_THREADS=2, no QCAR_FMU_LIBRARY), stdin /dev/null, under a timeout of 30 s. BIN is
# hard-linked (or copied) to RUN/bin/qcar so that clap's usage line says `qcar` and `qcar fmu`'s
# "not beside <exe>" names the same path for every binary.
#
# Masked in the outputs: the scratch root (as /RUN) and the inputs folder (as /IN); tune's
# `time: ...` and rig's `time of N runs` lines (deleted); "N cases in X s on N threads",
# "(R evaluations/s)", "in X s; undamped natural", "W s wall", "at t = T s of" (the interrupted
# batch); the pid of $TMPDIR/qcar-<batch>-PID.results|shard files and the six random characters
# of .qcar-tmp.*XXXXXX.tmp|.fmu temporary files.
#
# The SETUP snippets of the cases are in single quotes on purpose: they are eval'd in the
# scratch folder.
# shellcheck disable=SC2016
set -u
if [ $# -ne 2 ]; then
    echo "usage: $0 BIN OUT" >&2
    exit 2
fi
BIN=$(readlink -f "$1")
OUT=$2
if [ ! -f "$BIN" ] || [ ! -x "$BIN" ]; then
    echo "$0: $1 is not an executable" >&2
    exit 2
fi
HERE=$(dirname "$(readlink -f "$0")")
REPO=$(cd "$HERE/../.." && pwd -P)
for tool in python3 prlimit flock timeout; do
    command -v "$tool" >/dev/null || { echo "$0: needs $tool" >&2; exit 2; }
done
# OUT is removed and rewritten: refuse a folder that does not look like an earlier output
if [ -e "$OUT" ] && { [ ! -d "$OUT" ] || [ -n "$(find "$OUT" -mindepth 1 ! -name '*.txt' -print -quit)" ]; }; then
    echo "$0: $OUT exists and is not an earlier output of run.sh (only <case>.txt files)" >&2
    exit 2
fi

WORK=$(mktemp -d "${TMPDIR:-/tmp}/qcar-errcorpus.XXXXXX") || exit 2
WORK=$(readlink -f "$WORK")
trap 'rm -rf "$WORK"' EXIT
if [ -n "${QCAR_ERRCORPUS_INPUTS:-}" ]; then
    mkdir -p "$QCAR_ERRCORPUS_INPUTS" || exit 2
    IN=$(readlink -f "$QCAR_ERRCORPUS_INPUTS")
else
    IN=$WORK/inputs
fi
# the setup snippets and CENV/PRE are split on blanks, and sed masks these paths with s#...#
case "$WORK$IN" in
*[[:space:]#]*)
    echo "$0: the temporary or inputs folder ($WORK, $IN) has a blank or a '#'" >&2
    exit 2
    ;;
esac
SC=$IN/sc
TINY=$IN/tiny
MISC=$IN/misc
T=$TINY/tiny.json
if [ ! -f "$MISC/done" ]; then
    python3 "$HERE/make_inputs.py" "$IN" "$REPO/scenarios" || { echo "$0: make_inputs.py failed" >&2; exit 2; }
fi

RUN=$WORK/run
mkdir -p "$RUN/bin" "$RUN/s" "$RUN/o"
ln "$BIN" "$RUN/bin/qcar" 2>/dev/null || cp "$BIN" "$RUN/bin/qcar"
Q=$RUN/bin/qcar
rm -rf "$OUT"
mkdir -p "$OUT"
START=$(date +%s%N)
N=0
# the wall time of each case (setup included), beside OUT (not in it: it varies)
TIMES=${OUT%/}.times
: >"$TIMES"

# qcar in the clean environment of the current scratch folder (for setups)
q() {
    env -i PATH=/usr/bin:/bin HOME="$PWD" TMPDIR="$PWD/tmp" LC_ALL=C RAYON_NUM_THREADS=2 "$Q" "$@"
}

# edits the JSON file $1 with the python statement $2 (on `d`)
jmod() {
    python3 -c 'import json,sys
p=sys.argv[1]
d=json.load(open(p))
exec(sys.argv[2])
json.dump(d,open(p,"w"),indent=2)' "$1" "$2"
}

normalise() {
    sed -E \
        -e "s#$RUN#/RUN#g" \
        -e "s#$IN#/IN#g" \
        -e '/^time: [0-9.]+ s on [0-9]+ threads?;/d' \
        -e '/^time of [0-9]+ runs \(median, min - max\)/d' \
        -e 's/^([0-9]+ cases) in [0-9.]+ s on [0-9]+ threads$/\1 in X s on N threads/' \
        -e 's/ \([0-9.]+ evaluations\/s\)/ (R evaluations\/s)/g' \
        -e 's/ in [0-9.]+ s; undamped natural/ in X s; undamped natural/' \
        -e 's/ at t = [0-9.]+ s of / at t = T s of /' \
        -e 's/ rhs evaluations, [0-9.]+ s wall$/ rhs evaluations, W s wall/' \
        -e 's/(\/qcar-[A-Za-z0-9_.-]+)-[0-9]+\.(results|shard)/\1-PID.\2/g' \
        -e 's/(\.qcar-tmp\.[A-Za-z0-9_.-]*)[A-Za-z0-9]{6}(\.tmp|\.fmu)/\1XXXXXX\2/g'
}

# run_case NAME SETUP ARGS...: runs `qcar ARGS` in the fresh scratch folder RUN/s/NAME after
# the shell snippet SETUP (run there; its output is not recorded). $CENV (extra environment
# assignments), $PRE (a command prefix, e.g. flock) and $LIMIT (the options of the timeout that
# runs qcar, instead of 30) apply to this case only.
run_case() {
    local name=$1 setup=$2
    shift 2
    local dir=$RUN/s/$name
    if [ -e "$OUT/$name.txt" ] || [ -e "$dir" ]; then
        echo "$0: case $name twice" >&2
        exit 2
    fi
    mkdir -p "$dir/tmp"
    local t0
    t0=$(date +%s%N)
    if [ -n "$setup" ]; then
        (cd "$dir" && eval "$setup") >"$RUN/o/$name.setup" 2>&1
    fi
    # CENV, PRE and LIMIT are split into words on purpose
    # shellcheck disable=SC2086
    (
        cd "$dir" &&
            exec env -i PATH=/usr/bin:/bin HOME="$dir" TMPDIR="$dir/tmp" LC_ALL=C RAYON_NUM_THREADS=2 \
                ${CENV:-} ${PRE:-} timeout ${LIMIT:-30} "$Q" "$@"
    ) </dev/null >"$RUN/o/$name.out" 2>"$RUN/o/$name.err"
    local rc=$?
    {
        printf '# %s' "${CENV:+$CENV }${PRE:+$PRE }${LIMIT:+timeout $LIMIT }qcar"
        printf ' %q' "$@"
        printf '\nexit: %s\n--- stdout\n' "$rc"
        cat "$RUN/o/$name.out"
        printf -- '--- stderr\n'
        cat "$RUN/o/$name.err"
    } | normalise >"$OUT/$name.txt"
    CENV=
    PRE=
    LIMIT=
    N=$((N + 1))
    echo "$(( ($(date +%s%N) - t0) / 1000000 )) ms $name" >>"$TIMES"
}
c() { local name=$1; shift; run_case "$name" "" "$@"; }  # c NAME ARGS...
s() { run_case "$@"; }                                   # s NAME SETUP ARGS...

CENV=
PRE=
LIMIT=

# ============================================================== help and version (CLI changes)
c help --help
c version --version
for sub in rig run fv fmu response schema check batch merge paper fit tune recover; do
    c "help_$sub" "$sub" --help
done
c no_command
c unknown_command frobnicate
c schema_tune schema tune
c schema_batch schema batch

# ============================================================== tune: study files (tune/spec.rs)
# validation errors come before anything runs: `qcar tune FILE --out out` (the files that
# would run, i.e. pass every check, are only ever given to `qcar check`)
for n in unknown_field missing_name wrong_type bad_mode bad_aggregate opt_unknown opt_pop_negative \
    name_bad name_long name_empty desc_ctrl rtol rtol_small rob_tol rob_tol_small rob_corners \
    rel_count rel_range rel_twice vars_empty vars_many var_name var_noparams var_bounds \
    var_bounds_equal var_log var_scale var_param_twice var_dup_name var_owner var_owner_same \
    scen_empty scen_many scen_label scen_kind scen_weight scen_dup \
    load_many load_name load_name_bad load_payload load_weight load_dup load_collide \
    obj_empty obj_many obj_name obj_metric_unknown obj_metric_text obj_metric_warning \
    obj_metric_steps obj_metric_rhs obj_scen_empty obj_scen_unknown obj_scen_twice \
    obj_load_none obj_load_empty obj_load_unknown obj_load_twice obj_dup \
    con_many con_metric con_metric_text con_name_ctrl con_name_empty con_name_long con_nobound \
    con_minmax con_scen_unknown con_scen_empty con_load_unknown con_load_twice \
    ref_many ref_label_bad ref_base ref_dup \
    opt_pop_odd opt_pop_small opt_pop_big opt_gen opt_cxp opt_mutp opt_cxeta opt_muteta budget \
    bom notjson array dupkey text_vars; do
    c "tune_spec_$n" tune "$SC/t_$n.json" --out out
done
c tune_missing_file tune "$SC/nope.json" --out out
c tune_dir tune "$SC/dampers" --out out
c tune_empty_file tune "$MISC/empty.json" --out out
# the same checks through `qcar check` (its one line per file, numbers shortened)
for n in var_bounds load_payload scen_weight con_minmax opt_cxp rel_range budget missing_name; do
    c "check_study_$n" check "$SC/t_$n.json"
done

# ============================================================== tune: the files a study names (tune/study.rs)
for n in base_missing base_dir base_notjson base_array base_dupkey base_tt_invalid base_tt_unknown \
    base_lin_missing base_bad_model base_file base_map_nocsv ref_missing \
    var_unknown_param var_other_param var_map_param var_bound_invalid var_bound_invalid_min \
    vehicle_payload scen_file_missing scen_file_notjson scen_file_bom scen_file_array \
    scen_set_vehicle scen_set_notlist scen_set_badpath scen_set_index scen_payload \
    scen_vehicle_string scen_invalid scen_invalid_noload scen_inline_invalid scen_beyond \
    release_fast eusama_metric_road eusama_con_road pressure_linear obstacle_metric \
    obstacle_metric_con each_name each_many reserved reserved_obj reserved_con colname_dup \
    colname_dup_con max_cases; do
    c "tune_study_$n" tune "$SC/t_$n.json" --out out
done
c check_study_ok check "$SC/tune_golden_car.json"
c check_study_text_vars check "$SC/t_text_vars.json"
c check_study_ok_min0 check "$SC/t_var_log_default.json"
c check_study_base_missing check "$SC/t_base_missing.json"
c check_study_scen_invalid check "$SC/t_scen_invalid.json"
c check_study_no_objectives check "$SC/t_no_objectives.json"

# ============================================================== tune: runs, --resume, --ask, --tell, --seeds (tune/mod.rs, state.rs, report.rs, cli/tune.rs)
c tune_tiny_ok tune "$T" --out out
c tune_tiny_default_out tune "$T"
s tune_already 'q tune $T --out out --ask' tune "$T" --out out
s tune_already_corrupt 'q tune $T --out out --ask; echo garbage > out/state.json' tune "$T" --out out
c tune_resume_none tune "$T" --out out --resume
s tune_resume_corrupt 'mkdir out; echo "{" > out/state.json' tune "$T" --out out --resume
s tune_resume_format 'q tune $T --out out --ask; jmod out/state.json "d[\"format\"] = 99"' tune "$T" --out out --resume
s tune_resume_digest 'q tune $T --out out --ask' tune "$TINY/tiny_other.json" --out out --resume
s tune_resume_state_dir 'mkdir -p out/state.json' tune "$T" --out out --resume
s tune_resume_more 'q tune $T --out out' tune "$TINY/tiny_g1.json" --out out --resume
s tune_resume_complete 'q tune $T --out out' tune "$T" --out out --resume
s tune_resume_pareto_file 'q tune $T --out out; rm -r out/pareto; touch out/pareto' tune "$T" --out out --resume
PRE="prlimit --fsize=2048" run_case tune_file_too_large '' tune "$T" --out out
s tune_pareto_symlink 'mkdir out; ln -s nowhere out/pareto' tune "$T" --out out
s tune_foreign 'mkdir out; touch out/pareto.csv' tune "$T" --out out
s tune_foreign_many 'mkdir -p out/generations out/pareto; touch out/summary.md out/front.png' tune "$T" --out out
s tune_foreign_ask 'mkdir out; touch out/evaluations.csv' tune "$T" --out out --ask
s tune_output_is_input 'cp $TINY/tiny_base_in_out.json study.json; cp $SC/dampers/medium.json pareto.json' tune study.json --out .
s tune_output_is_input_summary 'cp $TINY/tiny_abs.json summary.md' tune summary.md --out .
s tune_out_file 'touch outfile' tune "$T" --out outfile
s tune_out_under_file 'touch outfile' tune "$T" --out outfile/sub
s tune_seeds_folder 'mkdir out; touch out/seeds.json' tune "$T" --out out
s tune_seeds_folder_md 'mkdir out; touch out/seeds.md' tune "$T" --out out --ask
c tune_tell_nostate tune "$T" --out out --tell out/generations/g0000
PRE="flock out/.qcar-tune.lock" run_case tune_lock_held 'mkdir out' tune "$T" --out out
s tune_lock_dir 'mkdir -p out/.qcar-tune.lock' tune "$T" --out out
c tune_seeds_one tune "$T" --out out --seeds 1
c tune_seeds_nine tune "$T" --out out --seeds 1,2,3,4,5,6,7,8,9
c tune_seeds_twice tune "$T" --out out --seeds 1,2,1
c tune_seeds_not_number tune "$T" --out out --seeds 1,x
c tune_seeds_ask tune "$T" --out out --seeds 1,2 --ask
c tune_resume_ask tune "$T" --out out --resume --ask
c tune_ask_tell tune "$T" --out out --ask --tell x
s tune_seeds_own_state 'q tune $T --out out --ask' tune "$T" --out out --seeds 1,2
s tune_seeds_started 'mkdir out; q tune $T --out out/seed-1 --ask' tune "$T" --out out --seeds 1,2
s tune_seeds_resume_corrupt 'mkdir -p out/seed-2; echo x > out/seed-2/state.json' tune "$T" --out out --seeds 1,2 --resume
s tune_seeds_resume_foreign 'mkdir out; q tune $TINY/tiny_other.json --out out/seed-1 --ask' tune "$T" --out out --seeds 1,2 --resume
s tune_seeds_out_file 'touch outfile' tune "$T" --out outfile --seeds 1,2
s tune_seeds_sub_file 'mkdir out; touch out/seed-2' tune "$T" --out out --seeds 1,2
c tune_seeds_ok tune "$T" --out out --seeds 1,2
c tune_ask_ok tune "$T" --out out --ask
s tune_ask_twice 'q tune $T --out out --ask' tune "$T" --out out --ask
s tune_ask_complete 'q tune $T --out out' tune "$T" --out out --ask
s tune_ask_gen_file 'q tune $T --out out --ask; rm -r out/generations; touch out/generations' tune "$T" --out out --ask
s tune_ask_batch_dir 'q tune $T --out out --ask; rm out/generations/g0000/batch.json; mkdir out/generations/g0000/batch.json' tune "$T" --out out --ask
s tune_ask_state_corrupt 'q tune $T --out out --ask; echo "[]" > out/state.json' tune "$T" --out out --ask
s tune_ask_digest 'q tune $T --out out --ask' tune "$TINY/tiny_other.json" --out out --ask
s tune_tell_complete 'q tune $T --out out' tune "$T" --out out --tell out
s tune_tell_noresults 'q tune $T --out out --ask' tune "$T" --out out --tell out/generations/g0000
s tune_tell_noresults_file 'q tune $T --out out --ask' tune "$T" --out out --tell out/generations/g0000/nope.json
s tune_tell_notresults 'q tune $T --out out --ask; echo "{}" > out/generations/g0000/results.json' tune "$T" --out out --tell out/generations/g0000
s tune_tell_notjson 'q tune $T --out out --ask; echo "{" > out/generations/g0000/results.json' tune "$T" --out out --tell out/generations/g0000
# the asked generation run as a batch, then its results or folder changed
ASKED='q tune $T --out out --ask && q batch out/generations/g0000/batch.json --out out/generations/g0000'
G=out/generations/g0000
s tune_tell_ok "$ASKED" tune "$T" --out out --tell $G
s tune_tell_ok_file "$ASKED" tune "$T" --out out --tell $G/results.json
s tune_tell_more "q tune $TINY/tiny_g1.json --out out --ask && q batch $G/batch.json --out $G" tune "$TINY/tiny_g1.json" --out out --tell $G
s tune_tell_batchname "$ASKED; jmod $G/results.json 'd[\"batch\"] = \"other\"'" tune "$T" --out out --tell $G
s tune_tell_description "$ASKED; jmod $G/results.json 'd[\"description\"] += \" (edited)\"'" tune "$T" --out out --tell $G
s tune_tell_shard "$ASKED; jmod $G/results.json 'd[\"shard\"] = {\"index\": 0, \"count\": 1}'" tune "$T" --out out --tell $G
s tune_tell_rowcount "$ASKED; jmod $G/results.json 'd[\"results\"].pop()'" tune "$T" --out out --tell $G
s tune_tell_total "$ASKED; jmod $G/results.json 'd[\"cases_total\"] = 9'" tune "$T" --out out --tell $G
s tune_tell_row_index "$ASKED; jmod $G/results.json 'd[\"results\"][1][\"index\"] = 7'" tune "$T" --out out --tell $G
s tune_tell_row_params "$ASKED; jmod $G/results.json 'd[\"results\"][2][\"params\"] = {\"damper\": \"x\"}'" tune "$T" --out out --tell $G
s tune_tell_row_interrupted "$ASKED; jmod $G/results.json 'd[\"results\"][2][\"error\"] = \"case \`c0001-bump\`: not run: the batch was interrupted by SIGINT\"'" tune "$T" --out out --tell $G
s tune_tell_row_failed "$ASKED; jmod $G/results.json 'd[\"results\"][2][\"error\"] = \"case \`c0001-bump\`: the damper broke\"; d[\"results\"][2][\"metrics\"] = None'" tune "$T" --out out --tell $G
s tune_tell_row_unknown_field "$ASKED; jmod $G/results.json 'd[\"results\"][0][\"colour\"] = 1'" tune "$T" --out out --tell $G
s tune_tell_batch_edited "$ASKED; echo >> $G/batch.json" tune "$T" --out out --tell $G
s tune_tell_batch_missing "$ASKED; rm $G/batch.json" tune "$T" --out out --tell $G
s tune_tell_shard_bad "$ASKED; echo '[]' > $G/results.shard-0-of-2.json" tune "$T" --out out --tell $G
s tune_tell_shard_dir "$ASKED; mkdir $G/results.shard-0-of-1.json" tune "$T" --out out --tell $G
s tune_tell_shard_digest "$ASKED; cp $G/results.json $G/results.shard-0-of-1.json; jmod $G/results.shard-0-of-1.json 'd[\"cases_digest\"] = \"0123456789abcdef\"'" tune "$T" --out out --tell $G
s tune_tell_shard_nodigest "$ASKED; rm $G/batch.json; cp $G/results.json $G/results.shard-0-of-1.json" tune "$T" --out out --tell $G
s tune_tell_elsewhere "$ASKED; mkdir elsewhere; cp $G/results.json elsewhere/" tune "$T" --out out --tell elsewhere
s tune_tell_digest "$ASKED" tune "$TINY/tiny_other.json" --out out --tell $G

# ============================================================== batch files (batch/spec.rs; `qcar check` and `qcar batch`)
for n in unknown_field missing_mode bad_mode variants_obj name_ctrl base_missing base_notjson \
    base_bom base_number base_array_file base_array_inline cross_empty cross_badpath \
    cross_badpath_index cross_nopath cross_values_empty cross_labelled_extra \
    cross_labelled_nolabel_value cross_case_extra cross_case_badpath cross_case_nested \
    cross_unlabelled cross_axis_extra cross_huge overlap_same overlap_inside overlap_replaces \
    collide_case collide_same label_ctrl cannot_set invalid_cases invalid_damper_file \
    cases_empty cases_badpath cases_nested cases_extra cases_noset cases_set_list \
    cases_cannot_set cases_collide cases_many cases_bigbase small; do
    c "check_batch_$n" check "$SC/b_$n.json"
done
c check_batch_ok check "$SC/batch_hard_vs_soft.json"
for n in notjson bom array unknown_field cross_empty overlap_inside cases_collide; do
    c "batch_spec_$n" batch "$SC/b_$n.json" --out out
done
c batch_missing_file batch "$SC/nope.json" --out out
c batch_dir batch "$SC/dampers" --out out
c batch_empty_file batch "$MISC/empty.json" --out out
c batch_small batch "$SC/b_small.json" --out out
c batch_small_default_out batch "$SC/b_small.json"
c batch_small_shard batch "$SC/b_small.json" --out out --shard 1/2
c batch_one_ok batch "$MISC/b_one.json" --out out
c batch_shard_out_of_range batch "$MISC/b_one.json" --out out --shard 4/4
c batch_shard_zero batch "$MISC/b_one.json" --out out --shard 0/0
c batch_shard_syntax batch "$MISC/b_one.json" --out out --shard x
c batch_shard_huge batch "$MISC/b_one.json" --out out --shard 0/100001
# output folders (batch/report.rs check_writable and keep_results, batch/run.rs)
s batch_out_file 'touch outfile' batch "$MISC/b_one.json" --out outfile
s batch_out_cases_file 'mkdir out; touch out/cases' batch "$MISC/b_one.json" --out out
s batch_out_results_dir 'mkdir -p out/results.json' batch "$MISC/b_one.json" --out out
s batch_output_is_input 'cp $MISC/b_base_in_out.json b.json; cp $MISC/short.json results.csv' batch b.json --out .
s batch_output_is_input_summary 'cp $MISC/b_one.json summary.md' batch summary.md --out .
s batch_case_symlink 'mkdir -p out/cases elsewhere; ln -s ../../elsewhere out/cases/ok' batch "$MISC/b_one.json" --out out
s batch_cases_symlink 'mkdir -p out elsewhere; ln -s ../elsewhere out/cases' batch "$MISC/b_one.json" --out out
s batch_keep_results 'mkdir -p out/results.csv' batch "$MISC/b_one.json" --out out
s batch_keep_tradeoff 'mkdir -p out/tradeoff.svg' batch "$MISC/b_one.json" --out out
s batch_keep_summary 'mkdir -p out/summary.md' batch "$SC/b_small.json" --out out
CENV="TMPDIR=/nonexistent/tmp" run_case batch_keep_results_lost 'mkdir -p out/results.csv' batch "$MISC/b_one.json" --out out
s batch_keep_shard 'mkdir -p out/results.shard-0-of-2.json' batch "$SC/b_small.json" --out out --shard 0/2
PRE="prlimit --fsize=2048" run_case batch_file_too_large '' batch "$SC/b_small.json" --out out
# SIGINT after 1 s: the running case is interrupted, the next one not run (batch/run.rs). One
# SIGINT only: a timeout without --foreground signals its child and then its process group (qcar
# again), and a second SIGINT makes qcar exit at once, so the output would depend on timing.
CENV="RAYON_NUM_THREADS=1" LIMIT="--foreground --preserve-status -s INT -k 30 1" run_case batch_interrupted '' batch "$MISC/b_long.json" --out out
c merge_missing merge nope
s merge_empty 'mkdir shards' merge shards
s merge_ok 'q batch $SC/b_small.json --out out --shard 0/2; q batch $SC/b_small.json --out out --shard 1/2' merge out

# ============================================================== qcar check (check.rs): scenarios, several files, fit files
for n in unknown_field bad_speed bad_preset missing_damper_file bad_damper_param bad_road_class \
    wrong_type bump_beyond array notjson bom; do
    c "check_scenario_$n" check "$SC/s_$n.json"
done
c check_missing_file check "$SC/nope.json"
c check_dir check "$SC/dampers"
c check_empty_file check "$MISC/empty.json"
c check_dupkey check "$MISC/dupkey.json"
c check_many check "$SC/iso_c_20ms.json" "$SC/s_bad_speed.json" "$SC/b_small.json" "$SC/t_var_bounds.json" "$SC/eusama.json"
c check_all_ok check "$SC/iso_c_20ms.json" "$SC/eusama.json" "$SC/batch_hard_vs_soft.json" "$SC/tune_golden_car.json" "$SC/dyno/fit_hard.json"
c check_fit_unknown_free check "$SC/dyno/f_unknown_free.json"
c check_fit_unknown_field check "$SC/dyno/f_unknown_field.json"
c check_none check
c run_missing_file run "$SC/nope.json" --out out --no-mcap
c run_invalid run "$SC/s_bad_speed.json" --out out --no-mcap
c run_bad_set run "$SC/s_short.json" --out out --no-mcap --set road..x=1
c run_short_ok run "$SC/s_short.json" --out out --no-mcap

# ============================================================== qcar fmu (fmu.rs, cli/fmu.rs)
FAKE=$MISC/fake_fmu.so
c fmu_not_beside fmu "$SC/dampers/hard.json" --out x.fmu
c fmu_library_missing fmu "$SC/dampers/hard.json" --out x.fmu --library nope.so
c fmu_library_dir fmu "$SC/dampers/hard.json" --out x.fmu --library "$MISC"
c fmu_library_not_elf fmu "$SC/dampers/hard.json" --out x.fmu --library "$SC/dampers/soft.json"
CENV="QCAR_FMU_LIBRARY=nope.so" run_case fmu_env_missing '' fmu "$SC/dampers/hard.json" --out x.fmu
CENV="QCAR_FMU_LIBRARY=$FAKE" run_case fmu_env_ok '' fmu "$SC/dampers/hard.json" --out x.fmu
c fmu_file_damper fmu "$SC/dampers/d_file.json" --out x.fmu --library "$FAKE"
c fmu_damper_missing fmu "$SC/dampers/nope.json" --out x.fmu --library "$FAKE"
c fmu_damper_invalid fmu "$SC/dampers/d_tt_invalid.json" --out x.fmu --library "$FAKE"
c fmu_rtol fmu "$SC/dampers/hard.json" --out x.fmu --library "$FAKE" --rtol 0
s fmu_out_dir 'mkdir x.fmu' fmu "$SC/dampers/hard.json" --out x.fmu --library "$FAKE"
c fmu_out_slash fmu "$SC/dampers/hard.json" --out newdir/ --library "$FAKE"
s fmu_out_symlink 'ln -s target.fmu link.fmu' fmu "$SC/dampers/hard.json" --out link.fmu --library "$FAKE"
s fmu_out_is_damper 'cp $SC/dampers/hard.json hard.json' fmu hard.json --out hard.json --library "$FAKE"
s fmu_out_is_library 'cp $FAKE lib.so' fmu "$SC/dampers/hard.json" --out lib.so --library lib.so
s fmu_out_under_file 'touch file' fmu "$SC/dampers/hard.json" --out file/x.fmu --library "$FAKE"
c fmu_out_unwritable fmu "$SC/dampers/hard.json" --out /proc/qcar-errcorpus.fmu --library "$FAKE"
PRE="prlimit --fsize=2048" run_case fmu_file_too_large '' fmu "$SC/dampers/hard.json" --out x.fmu --library "$FAKE"
c fmu_ok fmu "$SC/dampers/hard.json" --out x.fmu --library "$FAKE"
c fmu_ok_linear fmu "$SC/dampers/hard_linear.json" --library "$FAKE"
c fmu_ok_map fmu "$SC/dampers/d_map.json" --out m.fmu --library "$FAKE"

# ============================================================== qcar fv (fv.rs, cli/fv.rs)
H=$SC/dampers/hard.json
c fv_amplitude_big fv "$H" --amplitude 2 --out out
c fv_amplitude_small fv "$H" --amplitude 0.00001 --out out
c fv_amplitude_nan fv "$H" --amplitude nan --out out
c fv_velocities_many fv "$H" --velocities "$(seq -s, 1 201 | sed -E 's/([0-9]+)/0.00\1/g')" --out out
c fv_velocities_order fv "$H" --velocities 0.5,0.1 --out out
c fv_velocities_twice fv "$H" --velocities 0.1,0.1 --out out
c fv_velocities_empty fv "$H" --velocities "" --out out
c fv_velocities_text fv "$H" --velocities 0.1,fast --out out
c fv_velocity_big fv "$H" --velocities 0.1,30 --out out
c fv_velocity_small fv "$H" --velocities 0.00001 --out out
c fv_velocity_slow_test fv "$H" --amplitude 1 --velocities 0.0001 --out out
c fv_frequency_high fv "$H" --amplitude 0.0001 --velocities 1 --out out
c fv_cycles_one fv "$H" --cycles 1 --out out
c fv_cycles_many fv "$H" --cycles 101 --out out
c fv_rtol fv "$H" --rtol 0 --out out
MANY=()
for _ in $(seq 51); do MANY+=("$H"); done
c fv_dampers_many fv "${MANY[@]}" --out out
c fv_damper_missing fv "$SC/dampers/nope.json" --out out
c fv_damper_invalid fv "$SC/dampers/d_tt_unknown.json" --out out
s fv_out_file 'touch outfile' fv "$H" --velocities 0.1 --out outfile
s fv_out_under_file 'touch outfile' fv "$H" --velocities 0.1 --out outfile/sub
c fv_tests_fail fv "$H" --amplitude 1 --out out
c fv_tests_fail_export fv "$H" --amplitude 1 --export map,chrono --out out
c fv_export_bad fv "$H" --export gif --out out
c fv_ok_linear fv "$SC/dampers/hard_linear.json" "$SC/dampers/d_map.json" --velocities 0.1,0.5 --cycles 2 --export map,csv,chrono --out out

# ============================================================== qcar response (response.rs, cli/response.rs)
E=$SC/eusama.json
c response_frequencies_many response "$E" --frequencies "$(seq -s, 1 401 | sed -E 's/([0-9]+)/0.1\1/g')" --out out
c response_frequencies_empty response "$E" --frequencies "" --out out
c response_amplitudes_many response "$E" --amplitudes "$(seq -s, 1 21 | sed -E 's/([0-9]+)/0.00\1/g')" --out out
c response_frequency_low response "$E" --frequencies 0.05,1 --out out
c response_frequency_high response "$E" --frequencies 1,200 --out out
c response_frequency_nan response "$E" --frequencies nan --out out
c response_frequencies_order response "$E" --frequencies 2,1 --out out
c response_frequencies_twice response "$E" --frequencies 2,2 --out out
c response_amplitude_zero response "$E" --amplitudes 0 --out out
c response_amplitude_big response "$E" --amplitudes 0.001,0.3 --out out
c response_amplitude_text response "$E" --amplitudes big --out out
MANY=()
for _ in $(seq 21); do MANY+=(--damper "$H"); done
c response_dampers_many response "$E" "${MANY[@]}" --frequencies 1 --out out
c response_scenario_missing response "$SC/nope.json" --out out
c response_scenario_invalid response "$SC/s_bad_speed.json" --out out
c response_damper_missing response "$E" --damper "$SC/dampers/nope.json" --out out
s response_out_file 'touch outfile' response "$E" --damper "$SC/dampers/hard_linear.json" --frequencies 1 --amplitudes 0.001 --out outfile

# ============================================================== qcar rig (rig.rs, cli/rig.rs)
c rig_repeat_zero rig --amplitude 0.05 --frequency 2 --repeat 0
s rig_csv_under_file 'touch file' rig --amplitude 0.05 --frequency 2 --csv file/x.csv
s rig_csv_dir 'mkdir series.csv' rig --amplitude 0.05 --frequency 2 --csv series.csv
c rig_csv_missing_dir rig --amplitude 0.05 --frequency 2 --csv nodir/x.csv
s rig_csv_is_input 'cp $SC/dampers/hard.json hard.json' rig --amplitude 0.05 --frequency 2 --damper hard.json --csv hard.json
PRE="prlimit --fsize=2048" run_case rig_csv_too_large '' rig --amplitude 0.05 --frequency 2 --csv series.csv
c rig_plot_ext rig --amplitude 0.05 --frequency 2 --plot loops.gif
s rig_plot_dir 'mkdir loops.svg' rig --amplitude 0.05 --frequency 2 --plot loops.svg
c rig_no_amplitude rig --frequency 2
c rig_amplitude_big rig --amplitude 2 --frequency 2
c rig_frequency_zero rig --amplitude 0.05 --frequency 0
c rig_frequency_high rig --amplitude 0.05 --frequency 1e300
c rig_cycles_zero rig --amplitude 0.05 --frequency 2 --cycles 0
c rig_cycles_huge rig --amplitude 0.05 --frequency 2 --cycles 4000000000
c rig_samples_few rig --amplitude 0.05 --frequency 2 --samples 4
c rig_samples_many rig --amplitude 0.05 --frequency 2 --cycles 1000 --samples 100000000
c rig_set_unknown rig --amplitude 0.05 --frequency 2 --set pkk=1
c rig_set_bad rig --amplitude 0.05 --frequency 2 --set pk=-1
c rig_set_syntax rig --amplitude 0.05 --frequency 2 --set pk
c rig_damper_missing rig --amplitude 0.05 --frequency 2 --damper "$SC/dampers/nope.json"
c rig_stroke_missing rig --stroke nope.csv --frequency 2
c rig_stroke_bad rig --stroke "$MISC/stroke_bad.csv" --frequency 2
c rig_stroke_decreasing rig --stroke "$MISC/stroke_decreasing.csv" --frequency 2
c rig_stroke_period rig --stroke "$MISC/stroke_ok.csv" --frequency 0.5
c rig_stroke_samples_few rig --stroke "$MISC/stroke_ok.csv" --frequency 5 --samples 10
c rig_stroke_samples_many rig --stroke "$MISC/stroke_ok.csv" --frequency 5 --samples 100000000
c rig_stroke_amplitude rig --stroke "$MISC/stroke_ok.csv" --amplitude 0.1
c rig_ok rig --amplitude 0.05 --frequency 2 --samples 200
c rig_ok_linear rig --amplitude 0.05 --frequency 2 --damper "$SC/dampers/hard_linear.json"

# ============================================================== qcar paper (paper/mod.rs): refusals before the figures run
s paper_out_under_file 'touch file' paper --out file/sub
s paper_out_file 'touch file' paper --out file
c paper_dp_t paper --out out --dp-t=-1
c paper_rtol_zero paper --out out --rtol 0
c paper_rtol_text paper --out out --rtol fine

# ============================================================== fit and recover (the other commands' argument errors)
c fit_missing fit "$SC/nope.json"
c fit_unknown_free fit "$SC/dyno/f_unknown_free.json" --out out
c fit_starts_zero fit "$SC/dyno/fit_hard.json" --out out --starts 0
c recover_missing recover nope.mcap.partial

MS=$(( ($(date +%s%N) - START) / 1000000 ))
printf '%s: %d cases into %s in %d.%d s (per case: %s)\n' "$(basename "$0")" "$N" "$OUT" $((MS / 1000)) $((MS % 1000 / 100)) "$TIMES" >&2

#!/usr/bin/env python3
"""Builds the input files of qcar's error corpus (tools/error_corpus/run.sh) in OUT.

    tools/error_corpus/make_inputs.py OUT [SCENARIOS]

What for: before a refactor of error handling or messages, every message, help text and
exit code of the old and the new binary compared (~450 cases, ~25 s per binary): run.sh runs
one binary on the cases, compare.sh runs both and diffs them, e.g. from the repository

    git stash; cargo build --release -p qcar; cp target/release/qcar /tmp/qcar_old
    git stash pop; cargo build --release -p qcar
    tools/error_corpus/compare.sh /tmp/qcar_old target/release/qcar

This writes the files those cases read. run.sh calls it itself (into a temporary folder per
run); run it by hand only to keep a set of inputs (QCAR_ERRCORPUS_INPUTS=OUT run.sh ... then
reuses it). Needs python3 only; what the outputs mask is in run.sh's header.

OUT must not exist, be empty, or be an earlier output of this script (it is then rebuilt).
SCENARIOS defaults to the repository's scenarios/ (found from this file's location); nothing
is written there. Deterministic: the same files every time. `sc/` is a copy of SCENARIOS (the
shipped scenarios, studies and dampers); the mutated study files (t_*.json), batch files
(b_*.json), scenario files (s_*.json) and damper files (d_*.json) are written beside them,
so that their relative paths (`dampers/medium.json`, `iso_c_20ms.json`) resolve as in the
shipped files. `tiny/` holds a tiny study that runs in well under a second (for the
--ask/--tell/--resume cases) and `misc/` odd files. A few files hold absolute paths into OUT
(none that a digest in the outputs hashes), so keep OUT where it was built.
"""

import copy
import json
import os
import shutil
import sys

if len(sys.argv) not in (2, 3):
    sys.exit(f"usage: {sys.argv[0]} OUT [SCENARIOS]")
ROOT = os.path.abspath(sys.argv[1])
HERE = os.path.dirname(os.path.abspath(__file__))
SRC = sys.argv[2] if len(sys.argv) > 2 else os.path.join(HERE, "..", "..", "scenarios")
SRC = os.path.realpath(SRC)
SC = os.path.join(ROOT, "sc")
TINY = os.path.join(ROOT, "tiny")
MISC = os.path.join(ROOT, "misc")

if not os.path.isfile(os.path.join(SRC, "tune_golden_car.json")):
    sys.exit(f"{sys.argv[0]}: {SRC} is not qcar's scenarios folder (no tune_golden_car.json)")
if os.path.commonpath([SRC, os.path.realpath(ROOT)]) == SRC:
    sys.exit(f"{sys.argv[0]}: {ROOT} is inside {SRC}")
if os.path.exists(ROOT):
    if not os.path.isdir(ROOT):
        sys.exit(f"{sys.argv[0]}: {ROOT} is not a folder")
    if os.listdir(ROOT) and not os.path.isfile(os.path.join(MISC, "done")):
        sys.exit(f"{sys.argv[0]}: {ROOT} is not empty and not an earlier output of this script")
    shutil.rmtree(ROOT)
shutil.copytree(SRC, SC)
os.makedirs(TINY)
os.makedirs(MISC)


def load(name):
    with open(os.path.join(SC, name)) as f:
        return json.load(f)


def dump(path, value):
    with open(path, "w") as f:
        json.dump(value, f, indent=1, ensure_ascii=False)
        f.write("\n")


def text(path, t, mode="w"):
    with open(path, mode) as f:
        f.write(t)


GOLDEN = load("tune_golden_car.json")
BATCH = load("batch_hard_vs_soft.json")


def study(name, fn):
    s = copy.deepcopy(GOLDEN)
    fn(s)
    dump(os.path.join(SC, f"t_{name}.json"), s)


def setp(**kv):
    """A mutation setting top-level fields."""
    def f(s):
        for k, v in kv.items():
            s[k] = v
    return f


def at(path, value):
    """A mutation setting s[path...] (a list of keys/indices); value None deletes."""
    def f(s):
        here = s
        for k in path[:-1]:
            here = here[k]
        if value is None:
            del here[path[-1]]
        else:
            here[path[-1]] = value
    return f


def chain(*fns):
    def f(s):
        for g in fns:
            g(s)
    return f


def no_loads(s):
    s.pop("load_cases", None)
    for c in s["constraints"]:
        c.pop("load_cases", None)


# ---------------------------------------------------------------- misc files
text(os.path.join(MISC, "notjson.json"), "{ this is not json ]\n")
text(os.path.join(MISC, "array.json"), "[1, 2, 3]\n")
text(os.path.join(MISC, "empty.json"), "")
text(os.path.join(MISC, "dupkey.json"), '{"pk": 1e6, "pk": 2e6}\n')
with open(os.path.join(SC, "tune_golden_car.json"), encoding="utf-8") as f:
    golden_text = f.read()
text(os.path.join(SC, "t_bom.json"), "\ufeff" + golden_text)
text(os.path.join(SC, "t_notjson.json"), golden_text[: len(golden_text) // 2])
text(os.path.join(SC, "t_array.json"), "[" + golden_text + "]\n")
text(os.path.join(SC, "t_dupkey.json"), golden_text.replace('"name": "tune_golden_car",', '"name": "a", "name": "b",', 1))
text(os.path.join(SC, "t_text_vars.json"), '{"variables": 1, "objectives": 2, \n')

# damper files
dump(os.path.join(SC, "dampers", "d_tt_invalid.json"), {"pk": -5})
dump(os.path.join(SC, "dampers", "d_tt_unknown.json"), {"pkk": 1e6})
dump(os.path.join(SC, "dampers", "d_lin_missing.json"), {"model": "linear"})
dump(os.path.join(SC, "dampers", "d_lin_negative.json"), {"model": "linear", "c_n_s_m": -5})
dump(os.path.join(SC, "dampers", "d_file.json"), {"model": "file", "path": "hard.json"})
dump(os.path.join(SC, "dampers", "d_map_nocsv.json"), {"model": "map", "file": "nope.csv"})
dump(os.path.join(SC, "dampers", "d_bad_model.json"), {"model": "magic"})
text(os.path.join(SC, "dampers", "d_map.csv"), "v_m_s,force_n\n-1,-1500\n-0.1,-300\n0,0\n0.1,500\n1,2500\n")
dump(os.path.join(SC, "dampers", "d_map.json"), {"model": "map", "file": "d_map.csv"})
text(os.path.join(SC, "dampers", "d_notjson.json"), "{ nope\n")
text(os.path.join(SC, "dampers", "d_array.json"), "[]\n")

# scenario files
dump(os.path.join(SC, "s_array.json"), [1])
text(os.path.join(SC, "s_notjson.json"), '{"name": "x",\n')
text(os.path.join(SC, "s_bom.json"), "\ufeff" + open(os.path.join(SC, "iso_c_20ms.json")).read())
iso = load("iso_c_20ms.json")
bump = load("speed_bump_10ms.json")
for name, fn in {
    "unknown_field": lambda s: s.update(colour="red"),
    "bad_speed": lambda s: s.update(speed_m_s=-5),
    "bad_preset": lambda s: s.update(vehicle={"preset": "tractor"}),
    "missing_damper_file": lambda s: s.update(damper={"model": "file", "path": "dampers/nope.json"}),
    "bad_damper_param": lambda s: s.update(damper={"model": "twin_tube", "params": {"pk": -1}}),
    "bad_road_class": lambda s: s["road"].update({"class": "Z"}),
    "wrong_type": lambda s: s.update(duration_s="long"),
}.items():
    s = copy.deepcopy(iso)
    fn(s)
    dump(os.path.join(SC, f"s_{name}.json"), s)
s = copy.deepcopy(bump)
s["duration_s"] = 0.2
dump(os.path.join(SC, "s_bump_beyond.json"), s)  # session::validate: the bump lies beyond the drive
s = copy.deepcopy(bump)
s.update(duration_s=0.3)
s["road"].update(position_m=0.5, length_m=1)
s["damper"] = {"model": "linear", "c_n_s_m": 1500}
dump(os.path.join(SC, "s_short.json"), s)  # a valid case that runs in milliseconds

# ---------------------------------------------------------------- study files (spec.rs)
studies = {
    "unknown_field": setp(colour="red"),
    "missing_name": at(["name"], None),
    "wrong_type": at(["variables", 0, "min"], "small"),
    "bad_mode": at(["variables", 0, "mode"], "double"),
    "bad_aggregate": at(["objectives", 0, "aggregate"], "median"),
    "opt_unknown": at(["optimiser", "speed"], 1),
    "name_bad": setp(name=".bad"),
    "name_long": setp(name="n" * 65),
    "name_empty": setp(name=""),
    "desc_ctrl": setp(description="line\u0007bell"),
    "rtol": setp(solver_rtol=1.0),
    "rtol_small": setp(solver_rtol=1e-12),
    "rob_tol": setp(robustness={"tolerance": 0.6}),
    "rob_tol_small": setp(robustness={"tolerance": 1e-5}),
    "rob_corners": setp(robustness={"corners": 65}),
    "rel_count": setp(release={"speed_factors": [0.5, 0.6, 0.7, 0.8, 0.9, 1, 1.1]}),
    "rel_range": setp(release={"speed_factors": [0.05]}),
    "rel_twice": setp(release={"speed_factors": [1, 0.5, 1]}),
    "vars_empty": setp(variables=[]),
    "vars_many": lambda s: s.update(variables=[{"name": f"v{i}", "params": ["pk"], "min": 1e6, "max": 2e6} for i in range(17)]),
    "var_name": at(["variables", 0, "name"], "rebound valve"),
    "var_noparams": at(["variables", 0, "params"], []),
    "var_bounds": chain(at(["variables", 3, "min"], 5e6), at(["variables", 3, "max"], 1e6)),
    "var_bounds_equal": chain(at(["variables", 3, "min"], 5e6), at(["variables", 3, "max"], 5e6)),
    "var_log": chain(at(["variables", 4, "min"], -0.1), at(["variables", 4, "spacing"], "log")),
    "var_log_default": chain(at(["variables", 3, "min"], 0)),  # min 0: linear by default: passes spec
    "var_scale": at(["variables", 0, "min"], 1e-7),
    "var_param_twice": at(["variables", 0, "params"], ["a_max_ab", "a_max_ab"]),
    "var_dup_name": at(["variables", 1, "name"], "Rebound_valve"),
    "var_owner": at(["variables", 3, "params"], ["pk", "delta2"]),
    "var_owner_same": at(["variables", 1, "params"], ["a_max_ba", "a_max_ab"]),
    "scen_empty": setp(scenarios=[]),
    "scen_many": lambda s: s.update(scenarios=[{"label": f"s{i}", "scenario": "iso_c_20ms.json"} for i in range(17)]),
    "scen_label": at(["scenarios", 0, "label"], "iso c"),
    "scen_kind": at(["scenarios", 0, "scenario"], 5),
    "scen_weight": at(["scenarios", 0, "weight"], 0),
    "scen_dup": at(["scenarios", 1, "label"], "ISO_C"),
    "load_many": setp(load_cases=[{"name": f"l{i}", "payload_kg": i} for i in range(5)]),
    "load_name": at(["load_cases", 0, "name"], "d" * 33),
    "load_name_bad": at(["load_cases", 0, "name"], ".driver"),
    "load_payload": at(["load_cases", 1, "payload_kg"], 2e4),
    "load_weight": at(["load_cases", 1, "weight"], 1e7),
    "load_dup": at(["load_cases", 1, "name"], "Driver"),
    "load_collide": chain(
        at(["scenarios", 0, "label"], "a"),
        at(["scenarios", 1, "label"], "a-b"),
        setp(load_cases=[{"name": "b-c", "payload_kg": 0}, {"name": "c", "payload_kg": 40}]),
    ),
    "obj_empty": setp(objectives=[]),
    "obj_many": lambda s: s.update(objectives=[{"name": f"o{i}", "metric": "accel_wk_rms_m_s2"} for i in range(5)]),
    "obj_name": at(["objectives", 0, "name"], "comfort/2"),
    "obj_metric_unknown": at(["objectives", 0, "metric"], "comfort_index"),
    "obj_metric_text": at(["objectives", 0, "metric"], "eusama_rating"),
    "obj_metric_warning": at(["objectives", 0, "metric"], "warning"),
    "obj_metric_steps": at(["objectives", 0, "metric"], "steps"),
    "obj_metric_rhs": at(["objectives", 0, "metric"], "rhs_evals"),
    "obj_scen_empty": at(["objectives", 0, "scenarios"], []),
    "obj_scen_unknown": at(["objectives", 0, "scenarios"], ["iso_c", "gravel"]),
    "obj_scen_twice": at(["objectives", 0, "scenarios"], ["iso_c", "bump", "iso_c"]),
    "obj_load_none": chain(no_loads, at(["objectives", 0, "load_cases"], ["driver"])),
    "obj_load_empty": at(["objectives", 0, "load_cases"], []),
    "obj_load_unknown": at(["objectives", 0, "load_cases"], ["towing"]),
    "obj_load_twice": at(["objectives", 0, "load_cases"], ["laden", "laden"]),
    "obj_dup": at(["objectives", 1, "name"], "COMFORT"),
    "con_many": lambda s: s.update(constraints=[{"metric": "bump_stop_s", "max": 0.1 + i} for i in range(33)]),
    "con_metric": at(["constraints", 0, "metric"], "eusama"),
    "con_metric_text": at(["constraints", 0, "metric"], "phase_rating"),
    "con_name_ctrl": at(["constraints", 0, "name"], "eusama\nlimit"),
    "con_name_empty": at(["constraints", 0, "name"], ""),
    "con_name_long": at(["constraints", 0, "name"], "c" * 65),
    "con_nobound": at(["constraints", 0, "min"], None),
    "con_minmax": at(["constraints", 0, "max"], 10),
    "con_scen_unknown": at(["constraints", 0, "scenarios"], ["eusama_rig"]),
    "con_scen_empty": at(["constraints", 0, "scenarios"], []),
    "con_load_unknown": at(["constraints", 2, "load_cases"], ["solo"]),
    "con_load_twice": at(["constraints", 2, "load_cases"], ["driver", "driver"]),
    "ref_many": lambda s: s.update(references=[{"label": f"r{i}", "damper": "dampers/hard.json"} for i in range(9)]),
    "ref_label_bad": at(["references", 0, "label"], "hard!"),
    "ref_base": at(["references", 0, "label"], "Base"),
    "ref_dup": at(["references", 1, "label"], "HARD"),
    "opt_pop_odd": at(["optimiser", "population"], 25),
    "opt_pop_small": at(["optimiser", "population"], 2),
    "opt_pop_big": at(["optimiser", "population"], 2002),
    "opt_gen": at(["optimiser", "generations"], 10001),
    "opt_cxp": at(["optimiser", "crossover_probability"], 1.5),
    "opt_mutp": at(["optimiser", "mutation_probability"], -0.1),
    "opt_cxeta": at(["optimiser", "crossover_eta"], 2000),
    "opt_muteta": at(["optimiser", "mutation_eta"], -1),
    "opt_pop_negative": at(["optimiser", "population"], -4),
    "budget": chain(at(["optimiser", "population"], 2000), at(["optimiser", "generations"], 100)),
    # ---------------------------------------------------------- study.rs
    "base_missing": setp(base_damper="dampers/nope.json"),
    "base_dir": setp(base_damper="dampers"),
    "base_notjson": setp(base_damper="dampers/d_notjson.json"),
    "base_array": setp(base_damper="dampers/d_array.json"),
    "base_dupkey": setp(base_damper="../misc/dupkey.json"),
    "base_tt_invalid": setp(base_damper="dampers/d_tt_invalid.json"),
    "base_tt_unknown": setp(base_damper="dampers/d_tt_unknown.json"),
    "base_lin_missing": setp(base_damper="dampers/d_lin_missing.json"),
    "base_bad_model": setp(base_damper="dampers/d_bad_model.json"),
    "base_file": setp(base_damper="dampers/d_file.json"),
    "base_map_nocsv": setp(base_damper="dampers/d_map_nocsv.json"),
    "ref_missing": at(["references", 1, "damper"], "dampers/nope.json"),
    "var_unknown_param": at(["variables", 3, "params"], ["pkk"]),
    "var_other_param": setp(base_damper="dampers/hard_linear.json"),
    "var_map_param": setp(base_damper="dampers/d_map.json"),
    "var_bound_invalid": at(["variables", 4, "max"], 1.2),
    "var_bound_invalid_min": at(["variables", 4, "min"], -0.1),
    "vehicle_payload": setp(vehicle={"preset": "golden_car", "payload_kg": 10}),
    "scen_file_missing": at(["scenarios", 1, "scenario"], "nope.json"),
    "scen_file_notjson": at(["scenarios", 1, "scenario"], "s_notjson.json"),
    "scen_file_bom": at(["scenarios", 1, "scenario"], "s_bom.json"),
    "scen_file_array": at(["scenarios", 1, "scenario"], "s_array.json"),
    "scen_set_vehicle": at(["scenarios", 0, "set"], {"vehicle.sprung_mass_kg": 300}),
    "scen_set_notlist": at(["scenarios", 1, "set"], {"road.height_m[0]": 1}),
    "scen_set_badpath": at(["scenarios", 1, "set"], {"road..height_m": 1}),
    "scen_set_index": chain(at(["scenarios", 1, "set"], {"road": {"type": "sequence", "sections": []}, })),
    "scen_payload": chain(at(["vehicle"], None), at(["scenarios", 0, "set"], {"vehicle.payload_kg": 5})),
    "scen_vehicle_string": chain(at(["vehicle"], None), at(["scenarios", 0, "set"], {"vehicle": "golden_car"})),
    "scen_invalid": at(["scenarios", 1, "set"], {"speed_m_s": -5}),
    "scen_invalid_noload": chain(no_loads, at(["scenarios", 1, "set"], {"speed_m_s": -5})),
    "scen_inline_invalid": chain(no_loads, at(["scenarios", 1, "scenario"], {"name": "inline", "road": {"type": "flat"}})),
    "scen_beyond": chain(no_loads, at(["scenarios", 1, "set"], {"duration_s": 0.2})),
    "release_invalid": setp(release={"speed_factors": [0.1, 1]}),
    "release_fast": chain(at(["scenarios", 0, "set"], {"speed_m_s": 40, "duration_s": 5}), setp(release={"speed_factors": [1, 4]})),
    "eusama_metric_road": at(["objectives", 0, "metric"], "eusama_percent"),
    "eusama_con_road": at(["constraints", 1, "scenarios"], ["eusama", "bump"]),
    "pressure_linear": chain(
        setp(base_damper="dampers/hard_linear.json"),
        setp(variables=[{"name": "c", "params": ["c_n_s_m"], "min": 500, "max": 5000}]),
        at(["objectives", 0, "metric"], "pressure_min_pa"),
    ),
    "obstacle_metric": at(["objectives", 1, "metric"], "contacts_max"),
    "obstacle_metric_con": at(["constraints", 3, "metric"], "hub_force_x_min_n"),
    "each_name": chain(at(["objectives", 0, "aggregate"], "each"), at(["objectives", 0, "name"], "c" * 60)),
    "each_many": at(["objectives", 0, "aggregate"], "each"),
    "reserved": at(["variables", 3, "name"], "error"),
    "reserved_obj": at(["objectives", 1, "name"], "Pareto"),
    "reserved_con": at(["constraints", 0, "name"], "feasible"),
    "colname_dup": at(["objectives", 1, "name"], "pk"),
    "colname_dup_con": at(["constraints", 0, "name"], "comfort"),
    "max_cases": chain(
        setp(scenarios=[{"label": f"s{i}", "scenario": "iso_c_20ms.json"} for i in range(16)]),
        setp(load_cases=[{"name": f"l{i}", "payload_kg": 10 * i} for i in range(4)]),
        setp(objectives=[{"name": "comfort", "metric": "accel_wk_rms_m_s2"}]),
        setp(constraints=[], references=[], release={"speed_factors": []}),
        at(["optimiser", "population"], 2000),
        at(["optimiser", "generations"], 0),
    ),
}
for name, fn in studies.items():
    study(name, fn)

# the check of `qcar check` on a study that lacks its keys: a scenario error
s = copy.deepcopy(GOLDEN)
del s["objectives"]
dump(os.path.join(SC, "t_no_objectives.json"), s)

# ---------------------------------------------------------------- tiny study (runs in < 1 s)
# its paths are relative (to tiny/): the study digest, which some messages print, hashes them
tiny = {
    "name": "tiny",
    "base_damper": "../sc/dampers/medium.json",
    "variables": [{"name": "pk", "params": ["pk"], "min": 1.0e6, "max": 5.0e6}],
    "scenarios": [
        {
            "label": "bump",
            "scenario": "../sc/speed_bump_10ms.json",
            "set": {"duration_s": 0.3, "road.position_m": 0.5, "road.length_m": 1},
        }
    ],
    "objectives": [
        {"name": "comfort", "metric": "accel_wk_rms_m_s2"},
        {"name": "road_holding", "metric": "tyre_load_rms_ratio"},
    ],
    "optimiser": {"population": 4, "generations": 0, "seed": 1},
    "robustness": {"tolerance": 0},
    "release": {"speed_factors": []},
}
dump(os.path.join(TINY, "tiny.json"), tiny)
t = copy.deepcopy(tiny)
t["variables"][0]["max"] = 6.0e6
dump(os.path.join(TINY, "tiny_other.json"), t)  # same name, another digest
t = copy.deepcopy(tiny)
t["optimiser"]["generations"] = 1
dump(os.path.join(TINY, "tiny_g1.json"), t)  # same digest, one more generation
t = copy.deepcopy(tiny)
t["base_damper"] = f"{SC}/dampers/medium.json"
t["scenarios"][0]["scenario"] = f"{SC}/speed_bump_10ms.json"
dump(os.path.join(TINY, "tiny_abs.json"), t)  # tiny with absolute paths: copied elsewhere
t = copy.deepcopy(t)
t["base_damper"] = "pareto.json"
dump(os.path.join(TINY, "tiny_base_in_out.json"), t)  # copied into the scratch folder

# ---------------------------------------------------------------- batch files (spec.rs)
def batch(name, fn, base=None):
    b = copy.deepcopy(base if base is not None else BATCH)
    fn(b)
    dump(os.path.join(SC, f"b_{name}.json"), b)


SHORT = {"name": "short", "vehicle": {"preset": "hrovat"},
         "damper": {"model": "linear", "c_n_s_m": 1500},
         "road": {"type": "cosine_bump", "height_m": 0.05, "length_m": 1, "position_m": 0.5},
         "speed_m_s": 10, "duration_s": 0.3}
SMALL = {"name": "small", "base": SHORT, "mode": "cases",
         "variants": [{"label": "ok", "set": {}},
                      {"label": "bad", "set": {"speed_m_s": -5}}]}

batches = {
    "unknown_field": lambda b: b.update(colour="red"),
    "missing_mode": lambda b: b.pop("mode"),
    "bad_mode": lambda b: b.update(mode="zip"),
    "variants_obj": lambda b: b.update(variants={"path": "damper"}),
    "name_ctrl": lambda b: b.update(name="hard\tsoft"),
    "base_missing": lambda b: b.update(base="nope.json"),
    "base_notjson": lambda b: b.update(base="s_notjson.json"),
    "base_bom": lambda b: b.update(base="s_bom.json"),
    "base_number": lambda b: b.update(base=5),
    "base_array_file": lambda b: b.update(base="s_array.json"),
    "base_array_inline": lambda b: b.update(base=[1]),
    "cross_empty": lambda b: b.update(variants=[]),
    "cross_badpath": lambda b: b["variants"][0].update(path="damper..x"),
    "cross_badpath_index": lambda b: b["variants"][0].update(path="road.sections[x]"),
    "cross_nopath": lambda b: b["variants"][0].pop("path"),
    "cross_values_empty": lambda b: b["variants"][1].update(values=[]),
    "cross_labelled_extra": lambda b: b["variants"][0]["values"][0].update(colour="red"),
    "cross_labelled_nolabel_value": lambda b: b["variants"][0]["values"][0].update(value=None) or b["variants"][0]["values"][0].pop("value"),
    "cross_case_extra": lambda b: b["variants"][1]["values"][0].update(colour="red"),
    "cross_case_badpath": lambda b: b["variants"][1]["values"][1]["set"].update({"road.[0]": 1}),
    "cross_case_nested": lambda b: b["variants"][1]["values"][1]["set"].update({"road.height_m": 0.1}),
    "cross_unlabelled": lambda b: b["variants"][1]["values"].append(5),
    "cross_axis_extra": lambda b: b["variants"][0].update(colour="red"),
    "cross_huge": lambda b: b.update(variants=[{"path": p, "values": list(range(1000))} for p in ["speed_m_s", "duration_s", "road.seed"]]),
    "overlap_same": lambda b: b["variants"].append({"path": "damper", "values": [{"label": "x", "value": {"model": "linear", "c_n_s_m": 1000}}]}),
    "overlap_inside": lambda b: b["variants"].append({"path": "damper.c_n_s_m", "values": [1000, 2000]}),
    "overlap_replaces": lambda b: b["variants"].insert(0, {"path": "damper.c_n_s_m", "values": [1000, 2000]}),
    "collide_case": lambda b: b["variants"][0]["values"][1].update(label="HARD"),
    "collide_same": lambda b: b["variants"][0]["values"][1].update(label="hard"),
    "label_ctrl": lambda b: b["variants"][0]["values"][0].update(label="ha\u0001rd"),
    "cannot_set": lambda b: b["variants"][1]["values"][0]["set"].update({"sample_rate_hz.x": 1}),
    "invalid_cases": lambda b: b["variants"][0]["values"].append({"label": "broken", "value": {"model": "linear", "c_n_s_m": -5}}),
    "invalid_damper_file": lambda b: b["variants"][0]["values"].append({"label": "nofile", "value": {"model": "file", "path": "dampers/nope.json"}}),
}
for name, fn in batches.items():
    batch(name, fn)
# listed cases
cases_batches = {
    "cases_empty": lambda b: b.update(variants=[]),
    "cases_badpath": lambda b: b["variants"][0]["set"].update({"road.": 1}),
    "cases_nested": lambda b: b["variants"][0]["set"].update({"road": {"type": "flat"}, "road.height_m": 1}),
    "cases_extra": lambda b: b["variants"][0].update(colour="red"),
    "cases_noset": lambda b: b["variants"][0].pop("set"),
    "cases_set_list": lambda b: b["variants"][0].update(set=[1]),
    "cases_cannot_set": lambda b: b["variants"][0]["set"].update({"speed_m_s[0]": 1}),
    "cases_collide": lambda b: b["variants"][1].update(label="OK"),
    "small": lambda b: None,
    "small_ok": lambda b: b["variants"].pop(),
    "cases_many": lambda b: b.update(variants=[{"label": "c", "set": {}}] * 100001),
    "cases_bigbase": lambda b: b.update(base=dict(SHORT, pad="x" * (1 << 20)), variants=[{"label": f"c{i}", "set": {}} for i in range(300)]),
}
for name, fn in cases_batches.items():
    batch(name, fn, SMALL)
# a batch whose base is the `results.csv` of its own output folder (copied into a scratch folder)
b = copy.deepcopy(SMALL)
b["base"] = "results.csv"
b["variants"] = [{"label": "ok", "set": {}}]
dump(os.path.join(MISC, "b_base_in_out.json"), b)
dump(os.path.join(MISC, "short.json"), SHORT)
b = copy.deepcopy(SMALL)
b["variants"] = [{"label": "ok", "set": {}}]
b["base"] = f"{SC}/s_short.json"
dump(os.path.join(MISC, "b_one.json"), b)
text(os.path.join(SC, "b_notjson.json"), '{"name": "x", "base": ')
text(os.path.join(SC, "b_bom.json"), "\ufeff" + json.dumps(SMALL))
dump(os.path.join(SC, "b_array.json"), [SMALL])

# a batch of two long cases (1000 s of ISO road, about 6 s each): SIGINT after 1 s
# interrupts the first and leaves the second not run (with one rayon thread)
dump(os.path.join(MISC, "b_long.json"), {"name": "long", "base": f"{SC}/iso_c_20ms.json", "mode": "cases",
     "variants": [{"label": l, "set": {"duration_s": 1000, "road.length_m": 22000}} for l in ("a", "b")]})
# rig stroke files
text(os.path.join(MISC, "stroke_ok.csv"), "".join(f"{i * 0.001:.3f},{0.01 * ((i % 100) - 50) / 50:.5f}\n" for i in range(1001)))
text(os.path.join(MISC, "stroke_bad.csv"), "0,0\n0.1,abc\n")
text(os.path.join(MISC, "stroke_decreasing.csv"), "0,0\n0.2,0.01\n0.1,0.02\n")
# fit files
fit = load("dyno/fit_hard.json")
f2 = copy.deepcopy(fit)
f2["free"] = ["pkk"]
dump(os.path.join(SC, "dyno", "f_unknown_free.json"), f2)
f2 = copy.deepcopy(fit)
f2["colour"] = 1
dump(os.path.join(SC, "dyno", "f_unknown_field.json"), f2)
# a fake ELF "shared object" for qcar fmu (only its magic is checked before packing)
text(os.path.join(MISC, "fake_fmu.so"), "\x7fELF fake shared object\n")
text(os.path.join(MISC, "done"), "ok\n")

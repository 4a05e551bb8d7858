#!/usr/bin/env python3
"""The rerun recording of shipped scenarios, read back with rerun's own reader.

    python3 tests/viewers/rerun_check.py QCAR_BINARY OUT_DIR

runs `qcar run` on scenarios/iso_c_20ms.json (a road, twin-tube damper),
scenarios/kerb_strike.json (an obstacle course) and the speed bump with the linear
scenarios/dampers/soft_linear.json (no pressures: no pressure entities, no pressure view),
converts each log with
tools/mcap_to_rrd.py and checks, with `rerun.chunk.RrdReader` of rerun-sdk:

- one recording and one blueprint in the file, the only timeline `sim_time` as a duration
  whose range is the run's, 0 to the scenario's duration [s];
- every entity path of the recording, its archetype, and its row count (one per sample for
  the signals, 10 Hz for the running Wk RMS and the road, 2 for the reference lines), and
  the values of the reference lines (static wheel load from the scenario's masses, 10 kPa);
- the blueprint's views (kind, name, origin), each resolving to recording entities with
  rows; the time panel on `sim_time`; the 3D view looking through a camera that moves with the wheel.

Prints `N passed, M failed` at the end; exit 1 on any failure. Skipped (exit 0, with a
message saying why) only when rerun-sdk cannot be imported.
"""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

try:
    import pyarrow as pa
    import rerun
    from rerun.chunk import RrdReader
except ImportError as e:
    print(
        f"SKIPPED tests/viewers/rerun_check.py: rerun-sdk is not installed ({e}); "
        "`python3 -m pip install rerun-sdk==0.46.1` to run it"
    )
    sys.exit(0)

import mcap_to_rrd  # noqa: E402

PASSED = 0
FAILED = []


def check(cond, what):
    global PASSED
    if cond:
        PASSED += 1
    else:
        FAILED.append(what)
        print(f"FAIL {what}", file=sys.stderr)


def ints(col):
    if pa.types.is_timestamp(col.type) or pa.types.is_duration(col.type):
        col = col.cast(pa.int64())
    return col.to_pylist()


def read_recording(path: Path):
    """Entity -> (archetypes, rows, [min, max] sim_time [ns]), the timelines, the views (by
    blueprint path) and every blueprint entity's components (by path)."""
    r = RrdReader(str(path))
    recs, bps = r.recordings(), r.blueprints()
    check(len(recs) == 1, f"{path.name}: one recording (found {len(recs)})")
    check(len(bps) == 1, f"{path.name}: one blueprint (found {len(bps)})")
    store = r.store(store=recs[0])
    schema = store.schema()
    timelines = sorted(str(c).split("timeline:")[1].rstrip(")") for c in schema.index_columns())
    entities = {}
    for c in schema.component_columns():
        e = entities.setdefault(c.entity_path, {"archetypes": set(), "rows": 0, "t": [], "values": []})
        e["archetypes"].add(c.archetype)
    for c in store.stream().to_chunks():
        if c.is_static:
            continue
        rb = c.to_record_batch()
        e = entities[c.entity_path]
        e["rows"] += c.num_rows
        t = ints(rb.column("sim_time"))
        e["t"].extend([min(t), max(t)])
        if "Scalars:scalars" in rb.schema.names:
            e["values"].extend(v[0] for v in rb.column("Scalars:scalars").to_pylist())
    views, rows = {}, {}
    for c in r.store(store=bps[0]).stream().to_chunks():
        rb = c.to_record_batch()
        row = {n: rb.column(n).to_pylist()[0] for n in rb.schema.names if ":" in n}
        p = c.entity_path
        rows.setdefault(p, {}).update(row)
        if "ViewBlueprint:class_identifier" in row:
            v = views.setdefault(p, {})
            v["kind"] = row["ViewBlueprint:class_identifier"][0]
            v["name"] = row["ViewBlueprint:display_name"][0]
            v["origin"] = row["ViewBlueprint:space_origin"][0]
        if p.endswith("/ViewContents"):
            views.setdefault(p.rsplit("/", 1)[0], {})["query"] = row["ViewContents:query"]
    return entities, timelines, views, rows


def resolve(view, entities):
    """The recording entities a view shows (its queries, `$origin/**` or exact paths)."""
    shown = []
    for q in view.get("query", ["$origin/**"]):
        q = q.replace("$origin", view["origin"].rstrip("/"))
        if q.endswith("/**"):
            base = q[:-3]
            shown += [p for p in entities if p == base or p.startswith(base + "/")]
        else:
            shown += [p for p in entities if p == q]
    return shown


def run(qcar: str, scenario: str, out: Path):
    """`qcar run` of a scenario into its own folder: its log, and its resolved scenario."""
    folder = out / Path(scenario).stem
    path = Path(scenario) if Path(scenario).is_absolute() else ROOT / "scenarios" / scenario
    subprocess.run(
        [qcar, "run", str(path), "--out", str(folder)],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    resolved = json.loads((folder / "scenario.resolved.json").read_text())
    return folder / f"{Path(scenario).stem}.mcap", resolved


def killed_and_recovered(qcar: str, out: Path):
    """A long ISO road run killed with SIGKILL once its partial log holds about 4 MB (a few
    chunks), then `qcar recover`ed: the log a user gets back from a crash."""
    base = json.loads((ROOT / "scenarios" / "iso_c_20ms.json").read_text())
    base.update(name="killed", duration_s=600.0)
    base["road"]["length_m"] = 12_100.0
    folder = out / "killed"
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    (folder / "killed.json").write_text(json.dumps(base))
    partial = folder / "o" / "killed.mcap.partial"
    child = subprocess.Popen(
        [qcar, "run", "killed.json", "--out", "o"], cwd=folder, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        start = time.monotonic()
        while not (partial.exists() and partial.stat().st_size > 4_000_000):
            if child.poll() is not None or time.monotonic() - start > 120:
                raise RuntimeError(f"{partial}: no 4 MB partial log after {time.monotonic() - start:.0f} s")
            time.sleep(0.05)
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    done = subprocess.run(
        [qcar, "recover", str(partial)], check=True, capture_output=True, text=True
    )
    print(f"     recovered: {done.stdout.splitlines()[0]}")
    # a killed run writes no resolved scenario: the ISO road run's (checked first) has the same
    # vehicle and sample rate
    resolved = json.loads((out / "iso_c_20ms" / "scenario.resolved.json").read_text())
    return folder / "o" / "killed.mcap", resolved


SIGNALS = {
    "/plots/body/accel_m_s2",
    "/plots/tyre/force_kn",
    "/plots/suspension/travel_mm",
    "/plots/damper/force_kn",
    "/plots/damper/velocity_m_s",
    "/plots/pressure/p_a_bar",
    "/plots/pressure/p_b_bar",
    "/plots/pressure/p_c_bar",
}
# rerun's PanelState: Hidden 1, Collapsed 2, Expanded 3
PANEL_COLLAPSED = 2


def check_log(name, log, kind: str, samples: int, dt_s: float):
    """What both viewers draw, checked on the MCAP log itself (`log`: its topics, transforms
    and /log entries, read with rerun's McapReader, not qcar's reader): the road ahead of the
    wheel in every /scene update, the EUSAMA plate at the plate's height, the course
    frame-locked, and the run's summary (or its recovered status) as the last /log entry at
    the last sample."""
    topics, transforms, logs = log
    scene = topics["/scene"]
    rows = scene.rows()
    wheel_x = {int(t): p[0] for t, p in transforms["wheel"]}
    check(len(rows) >= 2, f"{name}: /scene has updates ({len(rows)})")
    road_ok, plate_ok, ahead_min = 0, 0, float("inf")
    road_h = dict(zip(topics["/road"].time_ns.tolist(), topics["/road"].field("height_m").tolist()))
    times = scene.time_ns.tolist()
    course = topics.get("/scene/course")
    course_xs = []
    if kind == "course" and course is not None and len(course):
        course_xs = [p["x"] for e in course.rows()[0]["entities"] for p in e["lines"][0]["points"]]
    for i, (ns, row) in enumerate(zip(times, rows)):
        by_id = {e["id"]: e for e in row["entities"]}
        x = wheel_x[int(ns)]
        # where the wheel is at the next update (the road must reach past it and the 3D
        # view's half-width, 1.25 m, beyond)
        x_next = wheel_x[int(times[min(i + 1, len(times) - 1)])]
        if kind == "eusama":
            plate = by_id.get("plate")
            if plate and plate["frame_id"] == "road" and plate["cubes"] and "road" not in by_id:
                c = plate["cubes"][0]
                top = c["pose"]["position"]["z"] + 0.5 * c["size"]["z"]
                under = abs(c["pose"]["position"]["x"] - x) < 1e-9
                plate_ok += abs(top - road_h[int(ns)]) < 1e-12 and under
        else:
            # a road run draws its road in every update; an obstacle course is drawn once, on
            # /scene/course, from its start to its end
            road = by_id.get("road")
            xs = course_xs or ([p["x"] for p in road["lines"][0]["points"]] if road and road["lines"] else [])
            if xs:
                ahead_min = min(ahead_min, xs[-1] - x_next)
                # (a course begins where the car starts: nothing of it lies behind its start)
                behind = kind == "course" or xs[0] <= x - 1.25
                road_ok += behind and xs[-1] >= x_next + 1.25
    if kind == "eusama":
        check(plate_ok == len(rows), f"{name}: the plate under the wheel at the plate's height in every /scene update ({plate_ok} of {len(rows)})")
    else:
        check(
            road_ok == len(rows),
            f"{name}: the road (or the course) from 1.25 m behind the wheel to 1.25 m past where "
            f"it is at the next update, in every /scene update ({road_ok} of {len(rows)}; least reach past it {ahead_min:.2f} m)",
        )
    if kind == "course":
        rows_c = course.rows() if course is not None else []
        ent = [e for r in rows_c for e in r["entities"]]
        check(
            len(rows_c) == 1 and len(ent) == 1 and ent[0]["frame_locked"] and ent[0]["frame_id"] == "road",
            f"{name}: /scene/course is one update of one frame-locked entity in frame road ({[(e['frame_id'], e['frame_locked']) for e in ent]})",
        )
    else:
        check(course is None or len(course) == 0, f"{name}: no /scene/course without a course")
    # the run's end, as the last /log entry at the last sample
    t_end = int(topics["/quarter_car/state"].time_ns[-1])
    last_t, last_text, last_level = logs[-1]
    check(int(last_t) == t_end, f"{name}: the last /log entry is at the last sample, {t_end / 1e9} s ({last_t / 1e9} s)")
    end_s = f"{t_end / 1e9:.3f} s"
    if kind == "recovered":
        check(
            last_level == "WARN" and last_text.startswith(f"run killed: this log was recovered by qcar recover and ends at t = {end_s}"),
            f"{name}: the last /log entry says the run was killed and recovered: {last_text[:120]!r} ({last_level})",
        )
    else:
        words = [f"run complete at t = {end_s}: a_w ", " m/s²", "tyre load RMS"]
        words += ["EUSAMA ", " %", "φ_min "] if kind == "eusama" else [" mm", " kN"]
        missing = [w for w in words if w not in last_text]
        check(
            last_level == "INFO" and not missing,
            f"{name}: the last /log entry is the run's summary (missing {missing}): {last_text[:160]!r}",
        )
    # every sample in the log (a recovered log: up to where it ends)
    check(len(topics["/quarter_car/state"]) == samples, f"{name}: {samples} samples logged ({len(topics['/quarter_car/state'])})")
    return topics


def check_run(qcar: str, scenario: str, out: Path, kind: str, pressures: bool = True):
    """`kind`: "road", "course" (an obstacle course), "eusama" (the plate) or "recovered"."""
    if kind == "recovered":
        mcap, resolved = killed_and_recovered(qcar, out)
    else:
        mcap, resolved = run(qcar, scenario, out)
    rrd = mcap.with_suffix(".rrd")
    counts = mcap_to_rrd.convert(mcap, rrd)
    # convert verified the log (rerun's reader in a child process); read it once for the checks
    log = mcap_to_rrd.read_log(mcap, verified=True)
    name = rrd.name
    entities, timelines, views, blueprint_rows = read_recording(rrd)
    rate = resolved["sample_rate_hz"]
    dt_s = 1.0 / rate
    if kind == "recovered":
        # the recovered log's length: its last sample (a whole number of chunks of samples)
        t_all = [x for e in entities.values() for x in e["t"]]
        duration_s = max(t_all) / 1e9
    else:
        duration_s = resolved["duration_s"] or resolved["eusama"]["duration_s"]
    samples = round(duration_s * rate) + 1
    decimated = round(duration_s * 10) + 1
    check_log(name, log, kind, samples, dt_s)

    signals = {p for p in SIGNALS if pressures or "/pressure/" not in p}
    expected = {p: ("rerun.archetypes.Scalars", samples) for p in signals}
    expected |= {
        "/plots/body/accel_wk_rms_1s_m_s2": ("rerun.archetypes.Scalars", decimated),
        "/plots/tyre/static_load_kn": ("rerun.archetypes.Scalars", 2),
        "/force_velocity/damper": ("rerun.archetypes.Points2D", samples),
        "/world/wheel": ("rerun.archetypes.Transform3D", samples),
        "/world/wheel/body": ("rerun.archetypes.Transform3D", samples),
        "/world/follow": ("rerun.archetypes.Transform3D", samples),
        "/log": ("rerun.archetypes.TextLog", None),
    }
    if kind == "eusama":
        expected["/world/plate"] = ("rerun.archetypes.Boxes3D", decimated)
    else:
        expected["/world/road"] = ("rerun.archetypes.LineStrips3D", decimated)
    if pressures:
        expected["/plots/pressure/cavitation_limit_bar"] = ("rerun.archetypes.Scalars", 2)
    statics = {
        "/world": "rerun.archetypes.ViewCoordinates",
        "/world/wheel": "rerun.archetypes.Cylinders3D",
        "/world/wheel/body": "rerun.archetypes.Boxes3D",
        "/force_velocity": "rerun.archetypes.ViewCoordinates",
    }
    if kind == "course":
        statics["/world/course"] = "rerun.archetypes.LineStrips3D"
    recorded = {p for p in entities if not p.startswith("/__")}
    check(
        recorded == set(expected) | set(statics),
        f"{name}: entity paths {sorted(recorded ^ (set(expected) | set(statics)))} differ",
    )
    for p, (arch, rows) in expected.items():
        e = entities.get(p)
        if e is None:
            continue
        check(arch in e["archetypes"], f"{name}: {p} is {arch} (has {sorted(e['archetypes'])})")
        if rows is None:
            check(e["rows"] >= 1, f"{name}: {p} has rows")
        else:
            check(e["rows"] == rows, f"{name}: {p} has {rows} rows (has {e['rows']})")
            check(counts.get(p) == rows, f"{name}: the converter reports {rows} rows for {p}")
    for p, arch in statics.items():
        check(
            p in entities and arch in entities[p]["archetypes"],
            f"{name}: {p} has a static {arch}",
        )

    # Only the simulation time, in seconds: 0 to the duration.
    check(timelines == ["sim_time"], f"{name}: the only timeline is sim_time (has {timelines})")
    t = [x for e in entities.values() for x in e["t"]]
    check(min(t) == 0, f"{name}: sim_time starts at 0 (starts at {min(t)} ns)")
    check(
        abs(max(t) / 1e9 - duration_s) < 1e-9,
        f"{name}: sim_time ends at {duration_s} s (ends at {max(t) / 1e9} s)",
    )

    # The reference lines, in the plots' units (kN, bar).
    v = resolved["vehicle"]
    load = (v["sprung_mass_kg"] + v["unsprung_mass_kg"]) * v["gravity_m_s2"] / 1e3
    static = entities["/plots/tyre/static_load_kn"]["values"]
    check(
        all(abs(x - load) <= 1e-9 * load for x in static),
        f"{name}: static load line at {load} kN (is {static})",
    )
    if pressures:
        cav = entities["/plots/pressure/cavitation_limit_bar"]["values"]
        check(cav == [0.1, 0.1], f"{name}: cavitation line at 0.1 bar = 10 kPa (is {cav})")
        # the pressures in bar are the log's in Pa / 1e5
        topics = log[0]
        pa_max = float(topics["/damper/state"].field("p_a_pa").max())
        bar_max = max(entities["/plots/pressure/p_a_bar"]["values"])
        check(abs(bar_max - pa_max / 1e5) <= 1e-12 * pa_max, f"{name}: p_A in bar is the log's Pa / 1e5 ({bar_max} vs {pa_max})")

    check_blueprint(name, views, blueprint_rows, entities, expected, duration_s, pressures)


def check_blueprint(name, views, rows, entities, expected, duration_s, pressures):
    """The blueprint: the views a damper engineer reads, each with data, laid out to be read."""
    kinds = sorted((v.get("kind"), v.get("origin")) for v in views.values())
    want = sorted(
        [("TimeSeries", "/plots/body"), ("TimeSeries", "/plots/tyre"),
         ("TimeSeries", "/plots/suspension"), ("TimeSeries", "/plots/damper"),
         ("TimeSeries", "/plots/damper"), ("3D", "/world/follow"), ("2D", "/force_velocity"),
         ("TextLog", "/log")] + ([("TimeSeries", "/plots/pressure")] if pressures else [])
    )
    check(kinds == want, f"{name}: blueprint views {kinds}")
    for view in views.values():
        shown = [p for p in resolve(view, entities) if entities[p]["rows"] > 0]
        check(shown, f"{name}: view {view.get('name')!r} shows entities with data")
    series = {p for view in views.values() if view.get("kind") == "TimeSeries" for p in resolve(view, entities)}
    check(
        {p for p in expected if p.startswith("/plots/")} <= series,
        f"{name}: every scalar is in a time-series view",
    )
    # every time series opens on the whole run (not a window around the cursor), each on its
    # own axis; a legend only where a plot has more than one series
    whole = {"start": 0, "end": round(duration_s * mcap_to_rrd.TIME_AXIS_MARGIN * 1e9)}
    for path, view in views.items():
        if view.get("kind") != "TimeSeries":
            continue
        axis = rows.get(f"{path}/TimeAxis", {})
        check(
            axis.get("TimeAxis:view_range") == [whole] and axis.get("TimeAxis:link") == [1],
            f"{name}: {view['name']!r} opens on the whole run, 0 to {duration_s} s and 2 % ({axis})",
        )
        n_series = len(resolve(view, entities))
        legend = rows.get(f"{path}/PlotLegend", {}).get("PlotLegend:visible")
        check(legend == [n_series > 1], f"{name}: {view['name']!r}: legend {legend} with {n_series} series")
    # the plots' heights: no container holds more than three views one above the other (each
    # view at least a third of the height), the time panel is collapsed to its bar
    for path, row in rows.items():
        if row.get("ContainerBlueprint:container_kind") == [3]:  # vertical
            n = len(row["ContainerBlueprint:contents"])
            shares = row.get("ContainerBlueprint:row_shares") or [1.0] * n
            check(
                min(shares) / sum(shares) >= 0.25 - 1e-9,
                f"{name}: every view of a column gets at least a quarter of its height ({shares})",
            )
    check(
        rows.get("/time_panel", {}).get("TimePanelBlueprint:state") == [PANEL_COLLAPSED],
        f"{name}: the time panel is collapsed to its bar ({rows.get('/time_panel')})",
    )
    check(
        rows.get("/time_panel", {}).get("TimePanelBlueprint:timeline") == ["sim_time"],
        f"{name}: the time panel opens on sim_time",
    )
    # the 3D view: a fixed eye in the frame that follows the wheel (no camera entity, whose
    # frustum was drawn, no tracking, which lagged after a seek)
    eye = next((r for p, r in rows.items() if p.endswith("/EyeControls3D")), {})
    check(
        "EyeControls3D:position" in eye and "EyeControls3D:tracking_entity" not in eye,
        f"{name}: the 3D view's eye is fixed in /world/follow ({eye})",
    )
    rulers = next((r for p, r in rows.items() if p.endswith("/Rulers")), {})
    check(
        rulers.get("Rulers:visible") == [True]
        and rulers.get("Rulers:name_x") == ["velocity [m/s]"]
        and rulers.get("Rulers:name_y") == ["force [kN]"],
        f"{name}: the force-velocity view has labelled axes ({rulers})",
    )


def main():
    qcar, out = str(Path(sys.argv[1]).resolve()), Path(sys.argv[2]).resolve()
    out.mkdir(parents=True, exist_ok=True)
    print(f"rerun-sdk {rerun.__version__} (converter tested with {mcap_to_rrd.TESTED_RERUN_SDK})")
    check_run(qcar, "iso_c_20ms.json", out, kind="road")
    check_run(qcar, "kerb_strike.json", out, kind="course")
    check_run(qcar, "eusama.json", out, kind="eusama")
    check_run(qcar, "", out, kind="recovered")
    # A linear damper has no pressures: no pressure entities, no pressure view.
    bump = json.loads((ROOT / "scenarios" / "speed_bump_10ms.json").read_text())
    bump["name"] = "bump_linear"
    bump["damper"] = {"model": "file", "path": str(ROOT / "scenarios/dampers/soft_linear.json")}
    linear = out / "bump_linear.json"
    linear.write_text(json.dumps(bump))
    check_run(qcar, str(linear), out, kind="road", pressures=False)

    # A damaged log is refused, naming the file, not converted with what rerun's reader made
    # of it (a chunk whose CRC fails, a log cut short), and no .rrd is written.
    kerb = out / "kerb_strike" / "kerb_strike.mcap"
    plain = out / "plain"
    subprocess.run(
        [qcar, "run", str(ROOT / "scenarios" / "kerb_strike.json"), "--out", str(plain),
         "--mcap-compression", "none"],
        check=True, stdout=subprocess.DEVNULL,
    )
    raw = bytearray((plain / "kerb_strike.mcap").read_bytes())
    # one bit in the records of the third chunk (uncompressed: a message's bytes), whose CRC
    # then fails; records: opcode (1 byte), length (8), content
    at, seen = 8, 0
    while raw[at] != 0x06 or seen < 2:
        seen += raw[at] == 0x06
        at += 9 + int.from_bytes(raw[at + 1 : at + 9], "little")
    raw[at + 9 + 8 + 8 + 8 + 4 + 4 + 8 + 200] ^= 0x01
    for what, data in (("a flipped bit", bytes(raw)), ("a log cut short", kerb.read_bytes()[: 400_000])):
        bad = out / "bad.mcap"
        bad.write_bytes(data)
        (out / "bad.rrd").unlink(missing_ok=True)
        try:
            mcap_to_rrd.convert(bad, out / "bad.rrd")
            check(False, f"{what}: the damaged log is refused")
        except mcap_to_rrd.ConvertError as e:
            check(str(bad) in str(e) and ("damaged" in str(e)), f"{what}: refused, naming the file: {e}")
        check(not (out / "bad.rrd").exists(), f"{what}: no .rrd written")

    # An error names the file and leaves no .rrd.
    missing = out / "missing.mcap"
    try:
        mcap_to_rrd.convert(missing, out / "missing.rrd")
        check(False, "a missing log is refused")
    except mcap_to_rrd.ConvertError as e:
        check(str(missing) in str(e), f"the error names the file: {e}")
    check(not (out / "missing.rrd").exists(), "no .rrd after an error")
    check(not list(out.glob("**/.*.tmp")), "no temporary file is left")

    print(f"rerun_check: {PASSED} passed, {len(FAILED)} failed")
    return 1 if FAILED else 0


if __name__ == "__main__":
    sys.exit(main())

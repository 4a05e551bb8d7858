#!/usr/bin/env python3
"""A qcar MCAP log as a rerun recording that opens on a ready blueprint.

    python3 tools/mcap_to_rrd.py out/iso_c_20ms/iso_c_20ms.mcap [--out FILE.rrd] [--view]

writes `FILE.rrd` (default: the log's path with `.rrd`) holding one recording and its default
blueprint, and with `--view` opens it in the rerun viewer. Needs only `rerun-sdk` (PyPI; it
brings the viewer, pyarrow and numpy): the log is read with rerun's own MCAP reader
(`rerun.chunk.McapReader`), so the recording is written by the SDK of the viewer that shows
it. docs/viewing.md, section *rerun*, says what the blueprint shows and which versions were
tested; why this is a converter and not a Rust writer is measured there too.

Everything is on one timeline, `sim_time`: the simulation time as a duration in seconds
from 0 (the MCAP log time, not a wall-clock date). The plots are in the units they are read
in (forces in kN, travel in mm, pressures in bar; the MCAP log keeps SI units); each entity's
last path part and its view's title carry the unit.

Entities (archetype, rows for a 10 s run at 1 kHz):

    /plots/body/accel_m_s2             Scalars  every sample
    /plots/body/accel_wk_rms_1s_m_s2   Scalars  10 Hz (running 1 s RMS of the Wk-weighted
                                                acceleration, ISO 2631-1)
    /plots/tyre/force_kn               Scalars  every sample
    /plots/tyre/static_load_kn         Scalars  2 (first and last time: a line)
    /plots/suspension/travel_mm        Scalars  every sample
    /plots/damper/force_kn             Scalars  every sample
    /plots/damper/velocity_m_s         Scalars  every sample
    /plots/pressure/p_a_bar, p_b_bar, p_c_bar   Scalars  every sample (dampers with pressures)
    /plots/pressure/cavitation_limit_bar        Scalars  2 (a line at 0.1 bar = 10 kPa absolute)
    /force_velocity                    ViewCoordinates static (RUB: the 2D view's y points up)
    /force_velocity/damper             Points2D every sample: x = velocity [m/s], y = force
                                                [kN] (rebound, positive force, up)
    /world/road                        LineStrips3D  10 Hz (the road behind and ahead of the wheel)
    /world/plate                       Boxes3D       10 Hz (the EUSAMA plate, at its height)
    /world/course                      LineStrips3D  static (obstacle courses only)
    /world/wheel                       Transform3D every sample, Cylinders3D static
    /world/wheel/body                  Transform3D every sample, Boxes3D static
    /world/follow                      Transform3D every sample: the wheel's distance along
                                                the road (x only), the 3D view's frame
    /log                               TextLog  on events

The static wheel load and the cavitation limit come from the log's channel metadata
(`/metrics` `static_wheel_load_n`, `/damper/state` `cavitation_pa`), the drawn body box and
wheel from its first `/scene` update, the course from `/scene/course`, the positions from
`/tf`: nothing of the simulator is repeated here.

A damaged log is refused, not converted: rerun's MCAP reader reads on past a chunk whose CRC
fails, drops a damaged compressed chunk's messages, and may abort or spin on other damage, so
the log is first read whole in a child process with a time bound, and any error it reports,
its death or its timeout refuses the file (`verify_log`).

The file is written as a temporary file in the target's folder and renamed over the target
when complete; an error, Ctrl-C, SIGTERM or SIGHUP leaves no `.rrd` behind. Errors name the file. Exit codes:
0 written, 1 an error, 2 bad arguments (argparse).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

# The rerun-sdk version this converter and its test (tests/viewers/rerun_check.py) were
# checked with; .ci/run installs exactly this one.
TESTED_RERUN_SDK = "0.46.1"

TIMELINE = "sim_time"
# The plots' time axis runs from 0 to this many times the run's length.
TIME_AXIS_MARGIN = 1.02

# The 3D view's frame: an entity that moves along the road with the wheel (x only), and the
# view's eye in it, 3.2 m on the -y side of the wheel and 0.25 m above the wheel centre's
# static height, looking along +y (the car drives to the right).
FOLLOW = "/world/follow"
EYE_DISTANCE_M = 3.2
EYE_ABOVE_WHEEL_M = 0.25


class ConvertError(Exception):
    """An error a user can act on; the message names the file."""


def _import_rerun():
    try:
        import numpy as np
        import pyarrow as pa
        import pyarrow.compute as pc
        import rerun as rr
        import rerun.blueprint as rrb
        from rerun.chunk import McapReader
    except ImportError as e:
        raise ConvertError(
            f"rerun-sdk is not installed ({e}); install it with "
            f"`python3 -m pip install rerun-sdk=={TESTED_RERUN_SDK}` (it brings the viewer)"
        ) from e
    return np, pa, pc, rr, rrb, McapReader


class Topic:
    """The messages of one MCAP topic: log times [ns] and the decoded protobuf structs."""

    def __init__(self, np, pa, pc):
        self._np, self._pa, self._pc = np, pa, pc
        self.times = []
        self.structs = []
        self.metadata = {}

    def add(self, rb, column):
        pc = self._pc
        self.times.append(rb.column("message_log_time").cast(self._pa.int64()).to_numpy())
        self.structs.append(pc.list_flatten(rb.column(column)))

    def finish(self):
        np, pa = self._np, self._pa
        self.time_ns = np.concatenate(self.times) if self.times else np.zeros(0, np.int64)
        arrays = [a for s in self.structs for a in (s.chunks if hasattr(s, "chunks") else [s])]
        self.struct = pa.chunked_array(arrays) if arrays else None
        return self

    def __len__(self):
        return len(self.time_ns)

    def field(self, name):
        """One field as a float64 numpy array (NaN where absent: an optional field)."""
        col = self._pc.struct_field(self.struct, name)
        return col.to_numpy(zero_copy_only=False).astype("float64")

    def has(self, name):
        if self.struct is None or name not in [f.name for f in self.struct.type]:
            return False
        return self._pc.struct_field(self.struct, name).null_count < len(self)

    def rows(self):
        return self.struct.to_pylist()


MCAP_MAGIC = b"\x89MCAP0\r\n"

# The reading pass in a child process may take this long per MB of log, and at least
# VERIFY_MIN_S: rerun's reader converts a 13 MB EUSAMA log in about 2 s here.
VERIFY_S_PER_MB = 2.0
VERIFY_MIN_S = 20.0

_VERIFY = """
import sys
from rerun.chunk import McapReader
n = 0
for c in McapReader(sys.argv[1]).stream().to_chunks():
    n += c.num_rows
print(n)
"""


def verify_log(path: Path):
    """Reads the whole log once in a child process and refuses it on any sign of damage.

    rerun's MCAP reader does not stop on a damaged log: a chunk whose CRC fails is read
    anyway (a flipped bit became a 113 355 kN damper force), a damaged compressed chunk loses
    its messages, some damage aborts the process (an allocation of 4.8e18 bytes) or makes it
    spin. It says so on stderr (`re_mcap` ERROR lines), so the child's ERROR lines, its death
    or its running past a time bound are damage here, named with the reader's first words."""
    if not path.exists():
        raise ConvertError(f"{path}: no such file (give the .mcap log of a `qcar run`)")
    if not path.is_file():
        raise ConvertError(f"{path}: is not a regular file (give the .mcap log of a `qcar run`)")
    with open(path, "rb") as f:
        head = f.read(len(MCAP_MAGIC))
    if head != MCAP_MAGIC:
        raise ConvertError(
            f"{path}: is not an MCAP file (it does not start with the MCAP magic bytes; "
            f"give the .mcap log of a `qcar run`)"
        )
    limit = max(VERIFY_MIN_S, VERIFY_S_PER_MB * path.stat().st_size / 1e6)
    try:
        done = subprocess.run(
            [sys.executable, "-c", _VERIFY, str(path)],
            capture_output=True,
            text=True,
            timeout=limit,
        )
    except subprocess.TimeoutExpired:
        raise ConvertError(
            f"{path}: is damaged (rerun's MCAP reader did not finish it in {limit:.0f} s); "
            f"a killed run's log: `qcar recover` it first"
        ) from None
    errors = [l for l in done.stderr.splitlines() if "ERROR" in l or "panicked" in l]
    if done.returncode != 0 or errors:
        first = (errors or done.stderr.strip().splitlines()[-1:] or [f"exit {done.returncode}"])[0]
        # drop the logger's timestamp and colour codes
        first = re.sub(r"\x1b\[[0-9;]*m", "", first)
        first = first.split(" ERROR ", 1)[-1].strip()
        # the reader's advice is for its own API, not this tool
        first = first.replace("; try reopening it with recovery enabled", "")
        raise ConvertError(
            f"{path}: is damaged or incomplete (rerun's MCAP reader: {first[:200]}); "
            f"nothing was written. A killed run's log (`NAME.mcap.partial`): `qcar recover` it first"
        )


def read_log(path: Path, verified: bool = False):
    """Reads the topics the recording needs from a qcar MCAP log (checked by `verify_log`
    first, unless the caller has)."""
    np, pa, pc, _rr, _rrb, McapReader = _import_rerun()
    if not verified:
        verify_log(path)
    try:
        chunks = McapReader(str(path)).stream().to_chunks()
    except Exception as e:  # the reader's own exception types are not public
        raise ConvertError(
            f"{path}: cannot read it as an MCAP file: {e} (a killed run's log: `qcar recover` it first)"
        ) from e
    topics = {}
    transforms = {"wheel": [], "body": []}
    logs = []
    for c in chunks:
        rb = c.to_record_batch()
        names = rb.schema.names
        topic = topics.setdefault(c.entity_path, Topic(np, pa, pc))
        if "McapChannel:metadata" in names:
            for row in rb.column("McapChannel:metadata").to_pylist():
                for pairs in row or []:
                    topic.metadata.update({p["first"]: p["second"] for p in pairs})
        if "message_log_time" not in names:
            continue
        if c.entity_path == "/tf":
            t = rb.column("message_log_time").cast(pa.int64()).to_numpy()
            child = [v[0] for v in rb.column("Transform3D:child_frame").to_pylist()]
            xyz = [v[0] for v in rb.column("Transform3D:translation").to_pylist()]
            for ti, ch, p in zip(t, child, xyz):
                if ch in transforms:
                    transforms[ch].append((ti, p))
        elif c.entity_path == "/log":
            t = rb.column("message_log_time").cast(pa.int64()).to_numpy()
            text = [v[0] for v in rb.column("TextLog:text").to_pylist()]
            level = [v[0] for v in rb.column("TextLog:level").to_pylist()]
            logs.extend(zip(t, text, level))
        else:
            message = [n for n in names if n.endswith(":message")]
            if message:
                topic.add(rb, message[0])
    for t in topics.values():
        t.finish()
    for needed in ("/quarter_car/state", "/damper/state", "/metrics", "/scene", "/tf"):
        if needed not in topics or (needed != "/tf" and len(topics[needed]) == 0):
            raise ConvertError(
                f"{path}: has no {needed} messages; is it the log of a `qcar run`?"
            )
    return topics, transforms, logs


def meta_number(path, topics, topic, key):
    value = topics[topic].metadata.get(key)
    if value is None:
        raise ConvertError(
            f"{path}: channel {topic} has no metadata `{key}`: the log was written by a qcar "
            f"older than this converter; run the scenario again"
        )
    try:
        return float(value)
    except ValueError as e:
        raise ConvertError(f"{path}: channel {topic} metadata `{key}` = {value!r} is not a number") from e


def blueprint(rrb, pressures: bool, fv_bounds, duration_s: float, eye_z_m: float):
    """The layout the recording opens on.

    `fv_bounds` is the force-velocity view's range `([v_min, v_max], [F_min, F_max])` (the
    whole run's, so the view does not zoom while the loop grows); `duration_s` the run's
    length (every time series opens on the whole run, 0 to `duration_s`, whatever its length);
    `eye_z_m` the height of the 3D view's eye above the road's datum.
    """
    everything = rrb.VisibleTimeRange(
        TIMELINE,
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    whole_run = rrb.TimeAxis(
        link="Independent",
        view_range=rrb.TimeRange(
            start=rrb.TimeRangeBoundary.absolute(seconds=0.0),
            # 2 % past the end, so that the last tick's label is not cut off
            end=rrb.TimeRangeBoundary.absolute(seconds=duration_s * TIME_AXIS_MARGIN),
        ),
    )

    def plot(name, origin, contents="$origin/**", legend=True):
        # a legend only where a plot has more than one series (the title names a single one),
        # in the top right corner, away from the start of the run
        return rrb.TimeSeriesView(
            name=name,
            origin=origin,
            contents=contents,
            axis_x=whole_run,
            plot_legend=rrb.PlotLegend(corner="RightTop", visible=legend),
        )

    plots = [
        plot("body acceleration [m/s²]", "/plots/body"),
        plot("tyre force [kN]", "/plots/tyre"),
        plot(
            "suspension travel [mm] (0: static ride height, + extension)",
            "/plots/suspension",
            legend=False,
        ),
        plot(
            "damper force [kN] (+ rebound)",
            "/plots/damper",
            "/plots/damper/force_kn",
            legend=False,
        ),
        plot(
            "damper velocity [m/s] (+ extension)",
            "/plots/damper",
            "/plots/damper/velocity_m_s",
            legend=False,
        ),
    ]
    if pressures:
        plots.append(plot("chamber pressures [bar] (absolute)", "/plots/pressure"))
    side = [
        rrb.Spatial3DView(
            name="car (to scale, side view, following the wheel)",
            # the view's frame is /world/follow, which moves along the road with the wheel
            # (and only along it), so a fixed eye in it follows the car with no lag and the
            # wheel's and body's motions show against a still horizon
            origin=FOLLOW,
            contents="/world/**",
            eye_controls=rrb.EyeControls3D(
                kind="Orbital",
                position=[0.0, -EYE_DISTANCE_M, eye_z_m],
                look_target=[0.0, 0.0, eye_z_m],
                eye_up=[0.0, 0.0, 1.0],
            ),
        ),
        rrb.Spatial2DView(
            name="damper force [kN] (+ rebound) over velocity [m/s] (+ extension)",
            origin="/force_velocity",
            time_ranges=everything,
            visual_bounds=rrb.VisualBounds2D(x_range=fv_bounds[0], y_range=fv_bounds[1]),
            rulers=rrb.Rulers(True, name_x="velocity [m/s]", name_y="force [kN]"),
        ),
        rrb.TextLogView(name="events", origin="/log"),
    ]
    # plots in two columns of three, each about a third of the height: tall enough for the
    # value axis to carry labelled ticks
    half = (len(plots) + 1) // 2
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(*plots[:half]),
            rrb.Vertical(*plots[half:]),
            rrb.Vertical(*side, row_shares=[3, 3, 2]),
            column_shares=[1, 1, 1],
        ),
        # the timeline bar only: the streams tree would take a quarter of the height
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
        collapse_panels=True,
    )


def bounds(np, xy):
    """The range of the points with a 5 % margin (at least 0.01 wide) on each axis."""
    out = []
    for k in range(2):
        lo, hi = float(np.nanmin(xy[:, k])), float(np.nanmax(xy[:, k]))
        pad = max(0.05 * (hi - lo), 0.005)
        out.append([lo - pad, hi + pad])
    return out


def convert(mcap: Path, out: Path) -> dict:
    """Writes the recording of `mcap` to `out`; returns the entity paths and their row counts."""
    np, _pa, _pc, rr, rrb, _ = _import_rerun()
    verify_log(mcap)
    if out.resolve() == mcap.resolve():
        raise ConvertError(f"{out}: the output would overwrite the input log")
    if out.exists() and not out.is_file():
        raise ConvertError(f"{out}: exists and is not a regular file")
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise ConvertError(f"{out}: its folder {folder} does not exist")
    topics, transforms, logs = read_log(mcap, verified=True)
    static_load = meta_number(mcap, topics, "/metrics", "static_wheel_load_n")
    cavitation = meta_number(mcap, topics, "/damper/state", "cavitation_pa")

    q = topics["/quarter_car/state"]
    d = topics["/damper/state"]
    m = topics["/metrics"]
    scene = topics["/scene"].rows()
    pressures = [n for n in ("p_a_pa", "p_b_pa", "p_c_pa") if d.has(n)]
    name = mcap.stem
    counts = {}

    folder = out.parent if str(out.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=folder)
    os.close(fd)
    try:
        rec = rr.RecordingStream("qcar", send_properties=True)
        # only the simulation time: no wall-clock `log_time`, no `log_tick`
        rec.set_log_time_enabled(False)
        rec.set_log_tick_enabled(False)
        # Force over velocity: x velocity [m/s], y force [kN] (the view's y points up).
        xy = np.stack([d.field("velocity_m_s"), d.field("force_n") / 1e3], axis=1)
        wheel = transforms["wheel"]
        eye_z = (float(wheel[0][1][2]) if wheel else 0.0) + EYE_ABOVE_WHEEL_M
        duration_s = float(q.time_ns[-1] - q.time_ns[0]) / 1e9
        fv = bounds(np, xy)
        rec.save(tmp, default_blueprint=blueprint(rrb, bool(pressures), fv, duration_s, eye_z))
        rec.send_recording_name(name)

        def secs(ns):
            return np.asarray(ns, dtype="int64").astype("timedelta64[ns]")

        def series(path, label, time_ns, values, color=None, width=None):
            rec.log(
                path,
                rr.SeriesLines(names=label, colors=color, widths=width),
                static=True,
            )
            rec.send_columns(
                path,
                indexes=[rr.TimeColumn(TIMELINE, duration=secs(time_ns))],
                columns=rr.Scalars.columns(scalars=np.asarray(values, dtype="float64")),
            )
            counts[path] = len(values)

        t = q.time_ns
        ends = [int(t[0]), int(t[-1])]
        series("/plots/body/accel_m_s2", "body acceleration", t, q.field("body_a_m_s2"))
        series(
            "/plots/body/accel_wk_rms_1s_m_s2",
            "Wk-weighted RMS, last 1 s",
            m.time_ns,
            m.field("accel_wk_rms_1s_m_s2"),
            color=[220, 60, 40],
            width=2.0,
        )
        # forces in kN, travel in mm, pressures in bar: the units the plots are read in (the
        # MCAP keeps SI; the entity's last path part names the unit)
        series("/plots/tyre/force_kn", "tyre force", t, q.field("tyre_force_n") / 1e3)
        series(
            "/plots/tyre/static_load_kn",
            "static wheel load",
            ends,
            [static_load / 1e3, static_load / 1e3],
            color=[128, 128, 128],
        )
        series(
            "/plots/suspension/travel_mm",
            "suspension travel [mm] (0: static ride height, + extension)",
            t,
            q.field("suspension_travel_m") * 1e3,
        )
        series(
            "/plots/damper/force_kn",
            "damper force [kN] (+ rebound)",
            d.time_ns,
            d.field("force_n") / 1e3,
        )
        series(
            "/plots/damper/velocity_m_s",
            "damper velocity [m/s] (+ extension)",
            d.time_ns,
            d.field("velocity_m_s"),
        )
        colors = {"p_a_pa": [40, 100, 220], "p_b_pa": [40, 170, 60], "p_c_pa": [230, 140, 20]}
        labels = {
            "p_a_pa": "p_A rebound chamber",
            "p_b_pa": "p_B compression chamber",
            "p_c_pa": "p_C reservoir",
        }
        for p in pressures:
            bar = p.replace("_pa", "_bar")
            series(f"/plots/pressure/{bar}", labels[p], d.time_ns, d.field(p) / 1e5, color=colors[p])
        if pressures:
            series(
                "/plots/pressure/cavitation_limit_bar",
                f"cavitation limit ({cavitation / 1e5:g} bar = {cavitation / 1e3:g} kPa)",
                ends,
                [cavitation / 1e5, cavitation / 1e5],
                color=[200, 0, 0],
            )

        # Force over velocity: one point per sample, the view shows all up to the cursor;
        # radii < 0 are in UI points, the same size at any zoom.
        # y up (a 2D view draws y down by default), so the rulers read the force itself
        rec.log("/force_velocity", rr.ViewCoordinates.RUB, static=True)
        rec.log("/force_velocity/damper", rr.Points2D.from_fields(radii=-1.5), static=True)
        rec.send_columns(
            "/force_velocity/damper",
            indexes=[rr.TimeColumn(TIMELINE, duration=secs(d.time_ns))],
            columns=rr.Points2D.columns(positions=xy),
        )
        counts["/force_velocity/damper"] = len(xy)

        # The 3D scene: the car as the MCAP's /scene draws it, positions from /tf.
        first = scene[0]["entities"] if scene[0] else []
        by_id = {e["id"]: e for e in first}
        rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for frame, path in (("wheel", "/world/wheel"), ("body", "/world/wheel/body")):
            rows = transforms[frame]
            if not rows:
                raise ConvertError(f"{mcap}: /tf has no transform to frame `{frame}`")
            rec.send_columns(
                path,
                indexes=[rr.TimeColumn(TIMELINE, duration=secs([r[0] for r in rows]))],
                columns=rr.Transform3D.columns(
                    translation=np.array([r[1] for r in rows], dtype="float32")
                ),
            )
            counts[path] = len(rows)
        if "wheel" in by_id and by_id["wheel"]["cylinders"]:
            cyl = by_id["wheel"]["cylinders"][0]
            size, o = cyl["size"], cyl["pose"]["orientation"]
            rec.log(
                "/world/wheel",
                rr.Cylinders3D(
                    lengths=[size["z"]],
                    radii=[size["x"] / 2.0],
                    quaternions=[rr.Quaternion(xyzw=[o["x"], o["y"], o["z"], o["w"]])],
                    colors=[[110, 110, 110]],
                    fill_mode="solid",
                ),
                static=True,
            )
        if "body" in by_id and by_id["body"]["cubes"]:
            size = by_id["body"]["cubes"][0]["size"]
            rec.log(
                "/world/wheel/body",
                rr.Boxes3D(
                    half_sizes=[[size["x"] / 2.0, size["y"] / 2.0, size["z"] / 2.0]],
                    colors=[[50, 100, 200, 230]],
                    fill_mode="solid",
                ),
                static=True,
            )
        # the view's frame: the wheel's position along the road, at the road's datum
        rec.send_columns(
            FOLLOW,
            indexes=[rr.TimeColumn(TIMELINE, duration=secs([r[0] for r in wheel]))],
            columns=rr.Transform3D.columns(
                translation=np.array([[r[1][0], 0.0, 0.0] for r in wheel], dtype="float32")
            ),
        )
        counts[FOLLOW] = len(wheel)
        n_road = 0
        n_plate = 0
        for ns, row in zip(topics["/scene"].time_ns, scene):
            for e in (row or {}).get("entities", []):
                if e["id"] == "road" and e["lines"]:
                    pts = [[p["x"], p["y"], p["z"]] for p in e["lines"][0]["points"]]
                    rec.set_time(TIMELINE, duration=np.timedelta64(int(ns), "ns"))
                    rec.log(
                        "/world/road",
                        rr.LineStrips3D([pts], radii=0.01, colors=[[128, 128, 128]]),
                    )
                    n_road += 1
                elif e["id"] == "plate" and e["cubes"]:
                    # the EUSAMA plate, at its height in this update
                    c = e["cubes"][0]
                    pos, size = c["pose"]["position"], c["size"]
                    rec.set_time(TIMELINE, duration=np.timedelta64(int(ns), "ns"))
                    rec.log(
                        "/world/plate",
                        rr.Boxes3D(
                            centers=[[pos["x"], pos["y"], pos["z"]]],
                            half_sizes=[[size["x"] / 2.0, size["y"] / 2.0, size["z"] / 2.0]],
                            colors=[[140, 140, 155]],
                            fill_mode="solid",
                        ),
                    )
                    n_plate += 1
        counts["/world/road"] = n_road
        if n_plate:
            counts["/world/plate"] = n_plate
        course = topics.get("/scene/course")
        if course is not None and len(course):
            for e in course.rows()[0]["entities"]:
                if e["id"] == "course" and e["lines"]:
                    pts = [[p["x"], p["y"], p["z"]] for p in e["lines"][0]["points"]]
                    rec.log(
                        "/world/course",
                        rr.LineStrips3D([pts], radii=0.01, colors=[[150, 110, 60]]),
                        static=True,
                    )
                    counts["/world/course"] = 1
        for ns, text, level in logs:
            rec.set_time(TIMELINE, duration=np.timedelta64(int(ns), "ns"))
            rec.log("/log", rr.TextLog(text, level=level))
        counts["/log"] = len(logs)
        rec.flush()
        rec.disconnect()
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, out)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return counts


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description="A qcar MCAP log as a rerun recording (.rrd) with its blueprint."
    )
    ap.add_argument("mcap", type=Path, help="the .mcap log of a `qcar run`")
    ap.add_argument("--out", type=Path, help="the .rrd to write (default: the log's path with .rrd)")
    ap.add_argument("--view", action="store_true", help="open the recording in the rerun viewer")
    args = ap.parse_args(argv)
    out = args.out or args.mcap.with_suffix(".rrd")

    # SIGTERM and SIGHUP end the conversion like Ctrl-C: the temporary file is removed
    def interrupt(signum, _frame):
        raise KeyboardInterrupt(signal.Signals(signum).name)

    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, interrupt)
    try:
        counts = convert(args.mcap, out)
    except ConvertError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"error: cannot write {out}: {e}", file=sys.stderr)
        return 1
    except RuntimeError as e:
        # rerun's file writer: e.g. the disk is full ("File-writer thread shut down prematurely")
        free = shutil.disk_usage(out.parent if str(out.parent) else ".").free
        print(
            f"error: cannot write {out}: {e} (is its disk full? {free / 1e6:.1f} MB free "
            f"once the partial file was removed)",
            file=sys.stderr,
        )
        return 1
    except KeyboardInterrupt as e:
        print(f"interrupted ({e or 'SIGINT'}): no {out} written", file=sys.stderr)
        return 130
    print(f"rrd:     {out} ({len(counts)} entities, sim_time in seconds)")
    if args.view:
        return subprocess.call([sys.executable, "-m", "rerun", str(out)])
    print(f"view:    rerun {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

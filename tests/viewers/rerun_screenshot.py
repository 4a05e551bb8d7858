#!/usr/bin/env python3
"""A recording opened in the real rerun viewer as a user opens it: screenshots and checks.

    python3 tests/viewers/rerun_screenshot.py FILE.rrd OUT_PREFIX [SEEK_S]

spawns the viewer of the installed rerun-sdk headless (1920x1080; no window, so no X server
is needed, but a Vulkan adapter is: Debian's `mesa-vulkan-drivers` gives the llvmpipe
software rasterizer), opens FILE.rrd on its own blueprint and saves what the viewer painted
three times, as a user sees it:

    OUT_PREFIX_open.png   once the file is loaded (the viewer plays a file from its start)
    OUT_PREFIX_play.png   after playing on for 2 s and pausing
    OUT_PREFIX_seek.png   after a seek back to SEEK_S (default: a quarter of the run), paused

and checks with the viewer's own state (`Viewer.get_state`): one recording whose `sim_time`
timeline spans the file's; every view of the blueprint present and visible with no report
(the viewer's per-view problems: a missing entity, a visualizer error); the time after the
seek is SEEK_S. Prints `N passed, M failed`; exit 1 on a failure. Used by
`make test-viewers-rerun`; docs/figures/rerun_*.png were made with it.
"""

import sys
import time
from pathlib import Path

import rerun as rr
from rerun.chunk import RrdReader

FAILED = []
PASSED = 0


def check(ok, what):
    global PASSED
    print(f"{'ok  ' if ok else 'FAIL'} {what}")
    if ok:
        PASSED += 1
    else:
        FAILED.append(what)


def state(viewer):
    s = viewer.get_state()
    rec = s.recordings[0] if s.recordings else None
    return s, rec


def wait(viewer, what, ok, timeout_s=60.0):
    """Polls the viewer's state until `ok(state, recording)` holds."""
    start = time.monotonic()
    while True:
        s, rec = state(viewer)
        if rec is not None and ok(s, rec):
            return s, rec
        if time.monotonic() - start > timeout_s:
            check(False, f"timed out after {timeout_s:.0f} s waiting for {what}")
            return s, rec
        time.sleep(0.25)


def views_of_blueprint(rrd):
    """The view names the file's blueprint defines (read with rerun's own reader)."""
    r = RrdReader(str(rrd))
    names = set()
    for c in r.store(store=r.blueprints()[0]).stream().to_chunks():
        rb = c.to_record_batch()
        if "ViewBlueprint:display_name" in rb.schema.names:
            names.add(rb.column("ViewBlueprint:display_name").to_pylist()[0][0])
    return names


def main():
    rrd, prefix = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve()
    want_views = views_of_blueprint(rrd)
    viewer = rr.Viewer.spawn(headless=True, port=9897, hide_welcome_screen=True, detach_process=False)
    try:
        viewer.open(str(rrd))
        s, rec = wait(viewer, "the recording to load", lambda s, rec: not s.loading and s.views)
        tl = {t.name: t for t in rec.timelines}
        check(list(tl) == ["sim_time"], f"one timeline, sim_time ({list(tl)})")
        span = tl["sim_time"]
        end_s = span.end / 1e9
        seek_s = float(sys.argv[3]) if len(sys.argv) > 3 else round(end_s / 4, 3)
        shown = {v.name: v for v in s.views}
        check(set(shown) == want_views, f"every view of the blueprint is shown ({sorted(set(shown) ^ want_views)} differ)")
        for v in s.views:
            check(v.visible and not v.reports, f"view {v.name!r} visible, no report ({v.reports})")
        time.sleep(1.5)  # a few frames painted
        viewer.save_screenshot(f"{prefix}_open.png")
        _, rec = state(viewer)
        print(f"     open: sim_time {rec.current_time / 1e9:.3f} s of {end_s:.3f} s")

        viewer.set_time("sim_time", play_state="playing")
        time.sleep(2.0)
        viewer.set_time("sim_time", play_state="paused")
        time.sleep(1.0)
        viewer.save_screenshot(f"{prefix}_play.png")
        _, rec = state(viewer)
        print(f"     after play: sim_time {rec.current_time / 1e9:.3f} s")

        viewer.set_time("sim_time", duration=seek_s, play_state="paused")
        s, rec = wait(viewer, f"the time to read {seek_s} s", lambda s, rec: abs(rec.current_time / 1e9 - seek_s) < 1e-6)
        time.sleep(1.5)
        viewer.save_screenshot(f"{prefix}_seek.png")
        check(abs(rec.current_time / 1e9 - seek_s) < 1e-6, f"after the seek back, sim_time {rec.current_time / 1e9:.3f} s = {seek_s} s")
        for v in s.views:
            check(not v.reports, f"after the seek, view {v.name!r} has no report ({v.reports})")
    finally:
        viewer.quit()
    for k in ("open", "play", "seek"):
        p = Path(f"{prefix}_{k}.png")
        check(p.is_file() and p.stat().st_size > 10_000, f"screenshot {p.name} written")
    print(f"rerun viewer: {PASSED} passed, {len(FAILED)} failed")
    return 1 if FAILED else 0


if __name__ == "__main__":
    sys.exit(main())

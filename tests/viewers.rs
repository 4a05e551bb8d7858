//! The viewers' own readers on a real run: the rerun recording that `tools/mcap_to_rrd.py`
//! writes from a qcar MCAP log, read back with rerun-sdk's `RrdReader`
//! (`tests/viewers/rerun_check.py` says what it checks). `make test-viewers` runs only these.

use std::process::Command;

/// Runs `tests/viewers/rerun_check.py` on this build's `qcar`; skipped (with a message) only
/// when python3 or rerun-sdk is missing (`.ci/run` installs the pinned rerun-sdk).
#[test]
fn viewers_rerun_recording_reads_back_with_rerun_sdk() {
    let probe = Command::new("python3")
        .args(["-c", "import rerun.chunk"])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        eprintln!(
            "SKIPPED viewers_rerun_recording_reads_back_with_rerun_sdk: python3 with rerun-sdk \
             is not installed (`python3 -m pip install rerun-sdk==0.46.1`)"
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new("python3")
        .arg(qcar_testkit::repo_path("tests/viewers/rerun_check.py"))
        .arg(env!("CARGO_BIN_EXE_qcar"))
        .arg(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprint!("{stdout}");
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains(" passed, 0 failed"), "{stdout}\n{stderr}");
    assert!(!stdout.contains("SKIPPED"), "{stdout}");
}

/// The Foxglove layout's frame labels sit above their frames' geometry, not on the next one
/// ("wheel" was written on the body, 0.5 m above the wheel's centre): the 3D panel puts a
/// frame's label `AXIS_LENGTH · axisScale + 1.5 · labelSize · labelScaleFactor` above the
/// frame (foxglove/studio 1.48, `ThreeDeeRender/renderables/FrameAxes.ts`; `AXIS_LENGTH` =
/// 0.2 m, the defaults 1, 0.2 m and 1), so the `wheel` label must lie between the wheel's
/// top and the body box's bottom at rest for every preset, and the `body` label above the
/// box.
#[test]
fn the_foxglove_frame_labels_sit_above_their_frames() {
    let text =
        std::fs::read_to_string(qcar_testkit::repo_path("docs/foxglove-layout.json")).unwrap();
    let layout: serde_json::Value = serde_json::from_str(&text).unwrap();
    let t = &layout["configById"]["3D!car"]["scene"]["transforms"];
    let axis_scale = t["axisScale"].as_f64().unwrap_or(1.0);
    let label_size = t["labelSize"].as_f64().unwrap_or(0.2);
    let scale = layout["configById"]["3D!car"]["scene"]["labelScaleFactor"]
        .as_f64()
        .unwrap_or(1.0);
    let offset = 0.2 * axis_scale + 1.5 * label_size * scale;
    for preset in [vehicle::Preset::Hrovat, vehicle::Preset::Mathworks] {
        let p = preset.params();
        let r = p.wheel_radius_m;
        let body_bottom = r + p.bump_stop.clearance_m + qcar_log::mcap::VISIBLE_GAP_M;
        // the label's text, `label_size` tall, is centred on its point
        assert!(
            offset - label_size / 2.0 > r && offset + label_size / 2.0 < body_bottom,
            "{preset:?}: the wheel label at {offset} m, the wheel's top {r} m, the body {body_bottom} m"
        );
        assert!(offset > qcar_log::mcap::BODY_SIZE_M[2] / 2.0);
    }
}

//! Issue 11, bounded input and no silently wrong numbers: inputs that panicked, aborted on
//! allocation or gave numbers of another test are refused with a message naming the field,
//! by `qcar check` as by `qcar run`; and property tests that feed hostile JSON to the
//! scenario and batch parsers and random bytes to the CSV reader (no panic: an error or a
//! valid result); issue 27, the same over every other reader: study and fit files, dyno
//! CSVs, and logs damaged at random for `qcar recover`.

use std::path::Path;

use proptest::prelude::*;
use serde_json::{Value, json};

use crate::util::{qcar, qcar_err, qcar_ok, read_json, with, with_at};

/// A small valid scenario on a cosine bump (runs in well under a second): the shared
/// [`crate::util::bump`] (linear damper of 1500 N·s/m, 10 m/s) with the `mathworks` car on a
/// 2 cm × 1 m bump at 1 m, for 0.3 s at 1000 Hz.
fn bump() -> Value {
    with(
        crate::util::bump("bump"),
        json!({
            "vehicle": { "preset": "mathworks" },
            "road": { "type": "cosine_bump", "height_m": 0.02, "length_m": 1.0, "position_m": 1.0 },
            "duration_s": 0.3,
            "sample_rate_hz": 1000
        }),
    )
}

/// Writes `value` as `name` in `dir` and returns the file name.
fn write(dir: &Path, name: &str, value: &Value) -> String {
    std::fs::write(dir.join(name), serde_json::to_string_pretty(value).unwrap()).unwrap();
    name.to_string()
}

/// `qcar check` and `qcar run` both refuse `scenario` (exit 1, not a panic's 101), and
/// their messages contain `needle`.
fn both_refuse(scenario: &Value, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "s.json", scenario);
    for cmd in ["check", "run"] {
        let out = qcar(
            dir.path(),
            &[cmd, &f, "--no-mcap"][..if cmd == "run" { 3 } else { 2 }],
        );
        let err = text(&out);
        assert_eq!(out.status.code(), Some(1), "qcar {cmd}: {err}");
        assert!(err.contains(needle), "qcar {cmd}: {err}");
    }
}

/// What a command printed, stdout and stderr (`qcar check` reports each file on stdout).
fn text(out: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// `qcar args` fails (exit 1); what it printed.
fn fails(dir: &Path, args: &[&str]) -> String {
    let out = qcar(dir, args);
    assert_eq!(out.status.code(), Some(1), "qcar {args:?}: {}", text(&out));
    text(&out)
}

#[test]
fn huge_sample_rates_are_refused_by_check_and_run() {
    // issue 11: 1e10, 1e19 and 1e308 panicked; 1e9 took 1.45 GB after 0.2 s simulated
    for rate in [1e7, 1e10, 1e19, 1e308] {
        both_refuse(
            &with_at(bump(), &["sample_rate_hz"], json!(rate)),
            "`sample_rate_hz`",
        );
    }
    // samples = duration × rate
    both_refuse(
        &with_at(bump(), &["duration_s"], json!(2e5)),
        "allowed are at most 1e8 samples",
    );
}

#[test]
fn subnormal_positives_are_refused() {
    // issue 11: 1e-320 as gravity or tyre stiffness passed `> 0` into null metrics
    both_refuse(
        &with_at(bump(), &["vehicle", "gravity_m_s2"], json!(1e-320)),
        "`vehicle.gravity_m_s2` = 1e-320: allowed is a finite value > 0 [m/s²], a normal number",
    );
    both_refuse(
        &with_at(bump(), &["vehicle", "tyre_stiffness_n_m"], json!(1e-320)),
        "`vehicle.tyre_stiffness_n_m` = 1e-320",
    );
    both_refuse(
        &with_at(bump(), &["damper", "c_n_s_m"], json!(5e-324)),
        "a normal number",
    );
    for field in ["speed_m_s", "duration_s"] {
        both_refuse(
            &with_at(bump(), &[field], json!(1e-320)),
            &format!("`{field}` = 1e-320: allowed is a finite"),
        );
    }
}

#[test]
fn a_drive_longer_than_its_road_is_refused() {
    // issue 11: 60 s on the 220 m shipped ISO road went on on a flat road (a_w 0.41, not 0.95)
    let iso = json!({ "type": "iso8608", "class": "C", "length_m": 220, "seed": 1 });
    let s = with_at(with_at(bump(), &["road"], iso), &["speed_m_s"], json!(20));
    both_refuse(
        &with_at(s.clone(), &["duration_s"], json!(60)),
        "`speed_m_s` = 20 m/s × `duration_s` = 60 s = 1200 m, but the road's data end at \
         `road.length_m` = 220 m",
    );
    let measured = json!({ "type": "measured", "points": [[0, 0], [10, 0.01], [20, 0]] });
    let s = with_at(
        with_at(bump(), &["road"], measured),
        &["duration_s"],
        json!(3),
    );
    both_refuse(&s, "`road.points` = 20 m");
    let seq = json!({ "type": "sequence", "sections": [
        { "type": "cosine_bump", "height_m": 0.02, "length_m": 1.0, "position_m": 1.0 },
        { "type": "measured", "points": [[0, 0], [2, 0]] }
    ] });
    both_refuse(
        &with_at(bump(), &["road"], seq),
        "`road.sections[1].points` = 2 m",
    );
    // exactly as long is fine
    let dir = tempfile::tempdir().unwrap();
    let ok = with_at(
        bump(),
        &["road"],
        json!({ "type": "measured", "points": [[0, 0], [3, 0.01]] }),
    );
    let f = write(dir.path(), "ok.json", &ok);
    qcar_ok(dir.path(), &["check", &f]);
}

#[test]
fn eusama_runs_that_are_not_the_test_are_refused() {
    let plate = json!({
        "name": "plate",
        "vehicle": { "preset": "golden_car" },
        "damper": { "model": "linear", "c_n_s_m": 1500 },
        "eusama": { "f_start_hz": 25, "f_end_hz": 2, "duration_s": 20 },
        "sample_rate_hz": 1000
    });
    // issue 11: a duration shorter than the sweep turned "poor" (11 %) into "good" (59 %)
    both_refuse(
        &with_at(plate.clone(), &["duration_s"], json!(5)),
        "`duration_s` = 5: the EUSAMA test needs its whole sweep, `eusama.duration_s` = 20 s",
    );
    // upward sweeps were accepted
    both_refuse(
        &with_at(plate, &["eusama", "f_end_hz"], json!(30)),
        "`eusama.f_end_hz` = 30: allowed is at most f_start_hz = 25 [Hz]",
    );
}

/// `qcar run s.json --no-mcap --out out` in `dir` succeeds; its `metrics.json`.
fn run_metrics(dir: &Path, scenario: &Value) -> Value {
    let f = write(dir, "s.json", scenario);
    qcar_ok(dir, &["run", &f, "--no-mcap", "--out", "out"]);
    let text = std::fs::read_to_string(dir.join("out/metrics.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn eusama_is_rated_on_the_test_amplitude_only() {
    // hostile pass, finding 8: 0.5 mm, 6 mm and 20 mm plates each got a EUSAMA band and a
    // phase-shift pass/fail; the test is ±3 mm (2.5–3.5 mm accepted)
    let plate = json!({
        "name": "plate",
        "vehicle": { "preset": "golden_car" },
        "damper": { "model": "linear", "c_n_s_m": 1500 },
        "eusama": { "f_start_hz": 25, "f_end_hz": 5, "duration_s": 10 },
        "sample_rate_hz": 1000
    });
    let dir = tempfile::tempdir().unwrap();
    for amplitude in [0.0005, 0.006, 0.02] {
        let m = run_metrics(
            dir.path(),
            &with_at(plate.clone(), &["eusama", "amplitude_m"], json!(amplitude)),
        );
        let want = "not rated (not the EUSAMA test: amplitude_m outside 2.5–3.5 mm";
        for key in ["eusama_rating", "phase_rating"] {
            let r = m[key].as_str().unwrap_or_default();
            assert!(r.starts_with(want), "{amplitude} m, {key}: {m}");
        }
        // the result is still computed
        assert!(m["eusama_percent"].as_f64().unwrap().is_finite(), "{m}");
        assert!(m["phase_min_deg"].as_f64().is_some(), "{m}");
    }
    for amplitude in [0.0025, 0.003, 0.0035] {
        let m = run_metrics(
            dir.path(),
            &with_at(plate.clone(), &["eusama", "amplitude_m"], json!(amplitude)),
        );
        let band = m["eusama_rating"].as_str().unwrap();
        assert!(
            ["good", "acceptable", "poor"].contains(&band),
            "{amplitude} m: {m}"
        );
        let phase = m["phase_rating"].as_str().unwrap();
        assert!(["pass", "fail"].contains(&phase), "{amplitude} m: {m}");
    }
    // and a sweep that is not the test's gets no phase pass/fail either
    let m = run_metrics(
        dir.path(),
        &with_at(plate, &["eusama", "f_start_hz"], json!(20)),
    );
    assert_eq!(m["phase_rating"], "not rated (not the EUSAMA sweep)", "{m}");
}

#[test]
fn vehicle_parameters_have_a_physical_range() {
    // hostile pass, finding 7: a sprung or unsprung mass of 1e308 ran at exit 0 with a NaN
    // tyre load RMS (`null` in metrics.json); 1e-300 kg gave a_w = inf
    let speed_bump = json!({
        "name": "speed_bump",
        "vehicle": { "preset": "hrovat" },
        "damper": { "model": "linear", "c_n_s_m": 1500 },
        "road": { "type": "cosine_bump", "height_m": 0.05, "length_m": 2.0, "position_m": 2.0 },
        "speed_m_s": 10,
        "duration_s": 0.5,
        "sample_rate_hz": 1000
    });
    let cases: &[(&[&str], Value, &str)] = &[
        (
            &["vehicle", "sprung_mass_kg"],
            json!(1e308),
            "`vehicle.sprung_mass_kg` = 1e308: allowed is a mass [kg] from 1 to 1e5",
        ),
        (
            &["vehicle", "sprung_mass_kg"],
            json!(1e-300),
            "`vehicle.sprung_mass_kg` = 1e-300: allowed is a mass [kg] from 1 to 1e5",
        ),
        (
            &["vehicle", "unsprung_mass_kg"],
            json!(1e308),
            "`vehicle.unsprung_mass_kg` = 1e308: allowed is a mass [kg] from 0.1 to 1e4",
        ),
        (
            &["vehicle", "spring_rate_n_m"],
            json!(1e12),
            "`vehicle.spring_rate_n_m` = 1000000000000: allowed is a wheel rate [N/m] from 1 to 1e8",
        ),
        (
            &["vehicle", "tyre_stiffness_n_m"],
            json!(1e-3),
            "`vehicle.tyre_stiffness_n_m` = 0.001",
        ),
        (
            &["vehicle", "tyre_damping_n_s_m"],
            json!(1e300),
            "`vehicle.tyre_damping_n_s_m` = 1e300",
        ),
        (
            &["vehicle", "gravity_m_s2"],
            json!(1e5),
            "`vehicle.gravity_m_s2` = 100000",
        ),
        (
            &["vehicle", "motion_ratio"],
            json!(1e-9),
            "`vehicle.motion_ratio` = 1e-9",
        ),
        (
            &["vehicle", "bump_stop", "k_cubic_n_m3"],
            json!(1e300),
            "`vehicle.bump_stop.k_cubic_n_m3` = 1e300",
        ),
    ];
    for (path, value, needle) in cases {
        both_refuse(&with_at(speed_bump.clone(), path, value.clone()), needle);
    }
    // the presets and the edges of the ranges run
    let dir = tempfile::tempdir().unwrap();
    for (field, value) in [("sprung_mass_kg", 1.0), ("sprung_mass_kg", 1e5)] {
        let f = write(
            dir.path(),
            "ok.json",
            &with_at(speed_bump.clone(), &["vehicle", field], json!(value)),
        );
        qcar_ok(dir.path(), &["check", &f]);
    }
}

#[test]
fn a_feature_beyond_the_drive_and_absurd_features_are_refused() {
    // hostile pass, finding 9: a bump at 1e300 m (or 1e6 m) ran at exit 0, every metric 0,
    // "not uncomfortable"; the drive here is 10 m/s × 0.3 s = 3 m
    // (1e300 m is beyond any road: refused as a distance, naming the field)
    both_refuse(
        &with_at(bump(), &["road", "position_m"], json!(1e300)),
        "`road.position_m` = 1e300: allowed is a distance from 0 to 1e7 m",
    );
    for (position, shown) in [(1e6, "1000000"), (3.0, "3")] {
        both_refuse(
            &with_at(bump(), &["road", "position_m"], json!(position)),
            &format!(
                "`road.position_m` = {shown} m lies beyond the drive: `speed_m_s` = 10 m/s × \
                 `duration_s` = 0.3 s = 3 m ends before it"
            ),
        );
    }
    let with_distance = with_at(
        with_at(bump(), &["road", "position_m"], json!(50)),
        &["distance_m"],
        json!(20),
    );
    let mut with_distance = with_distance;
    with_distance.as_object_mut().unwrap().remove("duration_s");
    both_refuse(
        &with_distance,
        "`road.position_m` = 50 m lies beyond the drive: `distance_m` = 20 m",
    );
    let seq = json!({ "type": "sequence", "sections": [
        { "type": "cosine_bump", "height_m": 0.02, "length_m": 1.0, "position_m": 1.0 },
        { "type": "pothole", "depth_m": 0.05, "length_m": 0.6, "position_m": 1e6 }
    ] });
    both_refuse(
        &with_at(bump(), &["road"], seq),
        "`road.sections[1].position_m` = 1000000 m lies beyond the drive",
    );
    // heights and plate frequencies that failed inside the integrator, unnamed
    for (h, shown) in [(1e9, "1000000000"), (1e308, "1e308")] {
        both_refuse(
            &with_at(bump(), &["road", "height_m"], json!(h)),
            &format!("`road.height_m` = {shown}: allowed is a feature height [m]"),
        );
    }
    let plate = json!({
        "name": "plate",
        "vehicle": { "preset": "golden_car" },
        "damper": { "model": "linear", "c_n_s_m": 1500 },
        "eusama": { "f_start_hz": 1e6, "f_end_hz": 2, "duration_s": 20 },
        "sample_rate_hz": 1000
    });
    both_refuse(
        &plate,
        "`eusama.f_start_hz` = 1000000: allowed is a plate frequency of at most 100 [Hz]",
    );
    // a bump inside the drive runs, as before
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "ok.json",
        &with_at(bump(), &["road", "position_m"], json!(2.9)),
    );
    qcar_ok(dir.path(), &["check", &f]);
}

#[test]
fn shard_counts_are_bounded_and_shard_files_checked() {
    // issue 11: 2^64 − 1 and 1e12 shards were accepted by `batch --shard` and fatal in
    // `merge`; shard files with index ≥ count or count 0 panicked `merge`
    let dir = tempfile::tempdir().unwrap();
    let base = write(dir.path(), "base.json", &bump());
    let batch = json!({
        "name": "b", "base": base, "mode": "cross",
        "variants": [{ "path": "damper.c_n_s_m", "values": [1000, 2000] }]
    });
    let f = write(dir.path(), "batch.json", &batch);
    for shard in ["0/18446744073709551615", "0/1000000000000", "0/0", "3/2"] {
        let err = qcar_err(dir.path(), &["batch", &f, "--shard", shard]);
        assert!(err.contains("0 <= I < N <= 100000"), "{shard}: {err}");
    }
    qcar_ok(dir.path(), &["batch", &f, "--shard", "0/2", "--out", "o"]);
    let shard_file = dir.path().join("o/results.shard-0-of-2.json");
    let text = std::fs::read_to_string(&shard_file).unwrap();
    let good: Value = serde_json::from_str(&text).unwrap();
    for (shard, needle) in [
        (
            json!({ "index": 5, "count": 2 }),
            "shard index 5 of 2 shards",
        ),
        (json!({ "index": 0, "count": 0 }), "shard count 0"),
        (
            json!({ "index": 0, "count": 18446744073709551615_u64 }),
            "shard count 18446744073709551615",
        ),
    ] {
        let bad = with_at(good.clone(), &["shard"], shard);
        std::fs::write(&shard_file, serde_json::to_string(&bad).unwrap()).unwrap();
        let out = qcar(dir.path(), &["merge", "o"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains(needle) && err.contains("at `shard`"), "{err}");
    }
}

#[test]
fn a_huge_cross_product_is_refused_by_check_and_batch() {
    // issue 11: 10¹² cases made `check` and `batch` allocate until abort
    let dir = tempfile::tempdir().unwrap();
    let base = write(dir.path(), "base.json", &bump());
    let values: Vec<Value> = (0..1000).map(|k| json!(1000 + k)).collect();
    let axis = |p: &str| json!({ "path": p, "values": values });
    let batch = json!({
        "name": "huge", "base": base, "mode": "cross",
        "variants": [axis("damper.c_n_s_m"), axis("speed_m_s"), axis("road.height_m"),
                     axis("sample_rate_hz")]
    });
    let f = write(dir.path(), "huge.json", &batch);
    for cmd in ["check", "batch"] {
        let err = fails(dir.path(), &[cmd, &f]);
        assert!(err.contains("more than 100000 cases"), "{cmd}: {err}");
    }
}

#[test]
fn non_regular_and_oversized_input_files_are_refused() {
    // issue 11: /dev/zero or a FIFO as damper file read forever (or blocked)
    let dir = tempfile::tempdir().unwrap();
    let err = qcar_err(
        dir.path(),
        &[
            "rig",
            "--amplitude",
            "0.05",
            "--frequency",
            "2",
            "--damper",
            "/dev/zero",
        ],
    );
    assert!(err.contains("not a regular file"), "{err}");
    let fifo = dir.path().join("fifo.json");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(
        made.is_ok_and(|s| s.success()),
        "mkfifo is needed for this test"
    );
    let s = with_at(
        bump(),
        &["damper"],
        json!({ "model": "file", "path": "fifo.json" }),
    );
    let f = write(dir.path(), "s.json", &s);
    for cmd in ["check", "run"] {
        let err = fails(dir.path(), &[cmd, &f]);
        assert!(err.contains("not a regular file"), "{cmd}: {err}");
    }
    let err = fails(dir.path(), &["check", "/dev/zero"]);
    assert!(err.contains("not a regular file"), "{err}");
    // a stroke file of one endless line is refused at its first line, not read whole
    let big = dir.path().join("big.csv");
    std::fs::write(&big, vec![b'1'; 4 << 20]).unwrap();
    let err = qcar_err(dir.path(), &["rig", "--stroke", "big.csv"]);
    assert!(err.contains("line 1: longer than 1024 bytes"), "{err}");
}

#[test]
fn a_rig_window_needs_eight_samples() {
    // issue 11: `--samples 1` reported a compression peak of +348.69 N and 0 J
    let dir = tempfile::tempdir().unwrap();
    let rows: Vec<String> = (0..=200)
        .map(|k| {
            let t = f64::from(k) * 0.01;
            format!("{t},{}", 0.01 * (std::f64::consts::TAU * t).sin())
        })
        .collect();
    std::fs::write(dir.path().join("s.csv"), rows.join("\n")).unwrap();
    let err = qcar_err(
        dir.path(),
        &[
            "rig",
            "--stroke",
            "s.csv",
            "--frequency",
            "2",
            "--samples",
            "1",
        ],
    );
    assert!(
        err.contains("--samples 1: the analysed window of 0.5 s holds")
            && err.contains("give --samples 16 or more"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------------------------
// property tests

/// Numbers a hostile user types: zeros of both signs, subnormals, the largest floats and
/// integers, and a few ordinary values so that some trees get past the first check.
fn hostile_number() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(json!(0)),
        Just(json!(-0.0)),
        Just(json!(5e-324)),
        Just(json!(1e-320)),
        Just(json!(2.2250738585072014e-308)),
        Just(json!(1e308)),
        Just(json!(-1e308)),
        Just(json!(u64::MAX)),
        Just(json!(i64::MIN)),
        Just(json!(1e19)),
        Just(json!(0.5)),
        Just(json!(3)),
        Just(json!(20)),
        Just(json!(1000)),
        (-1e3..1e3_f64).prop_map(|v| json!(v)),
    ]
}

/// Strings: words of the format (so that tags match), NaN-ish words, paths.
fn hostile_string() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just("NaN"),
        Just("inf"),
        Just("-Infinity"),
        Just(""),
        Just("../../x"),
        Just("/dev/zero"),
        Just("iso8608"),
        Just("measured"),
        Just("cosine_bump"),
        Just("sequence"),
        Just("twin_tube"),
        Just("linear"),
        Just("file"),
        Just("C"),
        Just("mathworks"),
        Just("cross"),
        Just("cases"),
    ]
    .prop_map(|s| json!(s))
}

/// Keys of scenario and batch files (and a stranger), so that trees reach the validation.
const KEYS: &[&str] = &[
    "name",
    "type",
    "road",
    "points",
    "sections",
    "class",
    "length_m",
    "height_m",
    "position_m",
    "speed_m_s",
    "duration_s",
    "distance_m",
    "sample_rate_hz",
    "vehicle",
    "gravity_m_s2",
    "damper",
    "model",
    "c_n_s_m",
    "eusama",
    "f_end_hz",
    "solver",
    "rtol",
    "base",
    "mode",
    "variants",
    "path",
    "values",
    "label",
    "set",
    "zzz",
];

/// JSON trees with hostile leaves, at most 4 deep and 6 wide.
fn json_tree() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        hostile_number(),
        hostile_string(),
    ];
    leaf.prop_recursive(4, 64, 6, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            proptest::collection::vec((proptest::sample::select(KEYS), inner), 0..6).prop_map(
                |kv| Value::Object(kv.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
            ),
        ]
    })
}

/// Fields of the small scenario to overwrite with hostile values.
const PATHS: &[&[&str]] = &[
    &["road"],
    &["road", "length_m"],
    &["road", "height_m"],
    &["road", "type"],
    &["road", "points"],
    &["speed_m_s"],
    &["duration_s"],
    &["distance_m"],
    &["sample_rate_hz"],
    &["vehicle", "gravity_m_s2"],
    &["vehicle", "sprung_mass_kg"],
    &["damper"],
    &["damper", "c_n_s_m"],
    &["eusama"],
    &["solver", "rtol"],
    &["name"],
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    /// Any JSON is an error or a valid scenario; a valid one also passes the run's checks
    /// or fails them with an error.
    #[test]
    fn arbitrary_json_scenarios_never_panic(v in json_tree()) {
        if let Ok(s) = qcar_core::scenario::parse_value(&qcar_core::Env::default(), v, Path::new(".")) {
            let _ = qcar_core::session::validate(&s);
        }
    }

    /// The small scenario with hostile values at its fields: an error or a valid scenario.
    #[test]
    fn hostile_fields_never_panic(
        edits in proptest::collection::vec((proptest::sample::select(PATHS), json_tree()), 1..4)
    ) {
        let mut s = bump();
        for (path, v) in edits {
            if s.pointer(&format!("/{}", path[..path.len() - 1].join("/"))).is_some_and(Value::is_object)
                || path.len() == 1
            {
                s = with_at(s, path, v);
            }
        }
        if let Ok(s) = qcar_core::scenario::parse_value(&qcar_core::Env::default(), s, Path::new(".")) {
            prop_assert!(s.duration_s * s.sample_rate_hz <= qcar_core::scenario::MAX_SAMPLES);
            let _ = qcar_core::session::validate(&s);
        }
    }

    /// Any JSON as a batch file: an error or a batch of at most `MAX_CASES` cases.
    #[test]
    fn arbitrary_json_batches_never_panic(v in json_tree(), variants in json_tree()) {
        let mut v = v;
        if let Some(o) = v.as_object_mut() {
            o.insert("variants".into(), variants);
        }
        let text = serde_json::to_string(&v).unwrap();
        if let Ok(b) = qcar::batch::parse(&qcar_core::Env::default(), &text, Path::new(".")) {
            prop_assert!(b.cases.len() <= qcar::batch::spec::MAX_CASES);
        }
    }

    /// Random bytes as a stroke CSV: an error or a valid stroke table.
    #[test]
    fn random_bytes_as_a_stroke_csv_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let _ = qcar_core::formats::table_csv::parse_reader(&bytes[..], "t, x");
        let _ = qcar_core::formats::stroke_csv::parse(&String::from_utf8_lossy(&bytes));
    }

    /// Lines of hostile numbers as a stroke CSV: an error, or a table whose stroke stays
    /// within its samples' range.
    #[test]
    fn hostile_rows_as_a_stroke_csv_never_panic(
        rows in proptest::collection::vec(
            (prop_oneof![Just("0".to_string()), Just("1e-320".to_string()), Just("1e308".to_string()),
                         Just("NaN".to_string()), (0.0..10.0_f64).prop_map(|v| v.to_string())],
             prop_oneof![Just("-0".to_string()), Just("1e308".to_string()), Just("inf".to_string()),
                         (-0.1..0.1_f64).prop_map(|v| v.to_string())]),
            0..40)
    ) {
        let text: String = rows.iter().map(|(t, x)| format!("{t},{x}\n")).collect();
        if let Ok(table) = qcar_core::formats::stroke_csv::parse(&text) {
            let xs: Vec<f64> = rows.iter().filter_map(|r| r.1.parse().ok()).collect();
            let (lo, hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
            let end = table.end_time();
            // within the samples' range up to rounding: 1e-15 m, or a few ulps of a huge
            // stroke (a table at 1e308 m interpolated 1e308 · (1 + 2⁻⁵²) once)
            let tol = 1e-15_f64.max(4.0 * f64::EPSILON * lo.abs().max(hi.abs()));
            for k in 0..=100 {
                let (x, v) = table.at(end * f64::from(k) / 100.0);
                prop_assert!(x >= lo - tol && x <= hi + tol && v.is_finite(), "x = {x}, v = {v}");
            }
        }
    }

    /// Random points as a measured road: an error, or a road whose profile is finite and
    /// within the points' heights.
    #[test]
    fn random_measured_roads_never_panic(
        points in proptest::collection::vec(
            (prop_oneof![Just(0.0), Just(1e-7), Just(1e308), Just(-1e308), Just(5e-324), -1e3..1e3_f64],
             prop_oneof![Just(0.0), Just(1e5), Just(-1e-320), -1.0..1.0_f64]),
            0..30)
    ) {
        let mut points = points;
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        if let Ok(road) = (vehicle::RoadSpec::Measured { points: points.clone() }).build() {
            let lo = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let hi = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let (a, b) = (points[0].0, points[points.len() - 1].0);
            for k in 0..=200 {
                let (h, slope) = road.profile(a + (b - a) * f64::from(k) / 200.0);
                prop_assert!(h >= lo - 1e-12 && h <= hi + 1e-12 && slope.is_finite(), "h = {h}, slope = {slope}");
            }
        }
    }
}

/// `value` with `v` at the JSON pointer `pointer` when its parent exists (an object key or
/// an array index), else `value` unchanged.
fn set_at(mut value: Value, pointer: &str, v: Value) -> Value {
    let (parent, key) = pointer.rsplit_once('/').unwrap();
    match value.pointer_mut(parent) {
        Some(Value::Object(o)) => {
            o.insert(key.to_string(), v);
        }
        Some(Value::Array(a)) => {
            if let Some(slot) = key.parse::<usize>().ok().and_then(|i| a.get_mut(i)) {
                *slot = v;
            }
        }
        _ => {}
    }
    value
}

/// The shipped file `scenarios/{name}`, parsed.
fn shipped(name: &str) -> Value {
    read_json(&qcar_testkit::repo_path("scenarios").join(name))
}

/// Fields of the shipped study that hostile values go to.
const STUDY_POINTERS: &[&str] = &[
    "/name",
    "/base_damper",
    "/variables",
    "/variables/0/min",
    "/variables/0/max",
    "/variables/0/params",
    "/variables/0/mode",
    "/variables/3/min",
    "/variables/4/spacing",
    "/scenarios",
    "/scenarios/0/weight",
    "/scenarios/1/scenario",
    "/load_cases",
    "/load_cases/1/payload_kg",
    "/objectives",
    "/objectives/0/aggregate",
    "/constraints",
    "/constraints/0/max",
    "/optimiser",
    "/optimiser/population",
    "/optimiser/generations",
    "/release",
    "/release/speed_factors",
    "/references",
];

/// Fields of the shipped fit file that hostile values go to.
const FIT_POINTERS: &[&str] = &[
    "/name",
    "/start",
    "/free",
    "/free/0/min",
    "/free/0/max",
    "/free/0/name",
    "/runs",
    "/runs/0/file",
    "/runs/0/weight",
    "/runs/0/stroke",
    "/runs/0/window_start_s",
    "/peaks",
    "/solver",
    "/solver/max_points_per_run",
    "/starts",
];

use qcar_testkit::small_mcap;

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    /// Any JSON as a study file, and the shipped study with hostile values at its fields:
    /// an error or a study within its limits; a study that parses also resolves (its
    /// scenarios and dampers read and checked) or fails with an error.
    #[test]
    fn hostile_studies_never_panic(
        v in json_tree(),
        edits in proptest::collection::vec((proptest::sample::select(STUDY_POINTERS), json_tree()), 1..4)
    ) {
        let _ = qcar::tune::spec::parse(&v.to_string());
        let mut s = shipped("tune_golden_car.json");
        for (pointer, v) in edits {
            s = set_at(s, pointer, v);
        }
        if let Ok(f) = qcar::tune::spec::parse(&s.to_string()) {
            prop_assert!(f.variables.len() <= qcar::tune::spec::MAX_VARIABLES);
            let dir = qcar_testkit::repo_path("scenarios");
            let _ = qcar::tune::study::Study::resolve(&qcar_core::Env::default(), f, &dir);
        }
    }

    /// Any JSON as a fit file, and the shipped fit file with hostile values at its fields:
    /// an error or a fit file; one that parses also reads its data or fails with an error.
    #[test]
    fn hostile_fit_files_never_panic(
        v in json_tree(),
        edits in proptest::collection::vec((proptest::sample::select(FIT_POINTERS), json_tree()), 1..4)
    ) {
        let _ = qcar_fit::spec::parse(&v.to_string());
        let mut s = shipped("dyno/fit_hard.json");
        for (pointer, v) in edits {
            s = set_at(s, pointer, v);
        }
        if let Ok(f) = qcar_fit::spec::parse(&s.to_string()) {
            let dir = qcar_testkit::repo_path("scenarios/dyno");
            let _ = qcar_fit::data::read_all(&qcar_core::formats::files::Files::new(), &f, &dir, None);
        }
    }

    /// Random bytes and hostile rows as a dyno run CSV: an error, or a run whose samples are
    /// finite and within the force bound.
    #[test]
    fn hostile_dyno_csvs_never_panic(
        bytes in proptest::collection::vec(any::<u8>(), 0..1024),
        rows in proptest::collection::vec(
            (prop_oneof![Just("0".to_string()), Just("1e-320".to_string()), Just("1e308".to_string()),
                         Just("NaN".to_string()), (0.0..10.0_f64).prop_map(|v| v.to_string())],
             prop_oneof![Just("-0".to_string()), Just("1e308".to_string()), Just("0.5".to_string()),
                         (-0.05..0.05_f64).prop_map(|v| v.to_string())],
             prop_oneof![Just("0".to_string()), Just("1e7".to_string()), Just("-inf".to_string()),
                         (-3000.0..3000.0_f64).prop_map(|v| v.to_string())]),
            0..64)
    ) {
        let dir = tempfile::tempdir().unwrap();
        let spec: qcar_fit::spec::RunSpec =
            serde_json::from_value(json!({"name": "r", "file": "r.csv"})).unwrap();
        let files = qcar_core::formats::files::Files::new();
        std::fs::write(dir.path().join("r.csv"), &bytes).unwrap();
        let _ = qcar_fit::data::read_run(&files, &spec, dir.path(), (1, 4000), Some(0.195));
        let mut text = "t,x,F\n".to_string();
        let mut t = 0.0;
        for (k, (dt, x, f)) in rows.iter().enumerate() {
            // increasing times from 0 most of the time, so that the later checks are reached
            let time = if k % 7 == 3 { dt.clone() } else { t += 0.001; format!("{}", t - 0.001) };
            text.push_str(&format!("{time},{x},{f}\n"));
        }
        std::fs::write(dir.path().join("r.csv"), text).unwrap();
        if let Ok(run) = qcar_fit::data::read_run(&files, &spec, dir.path(), (1, 4000), Some(0.195)) {
            prop_assert!(run.force.iter().all(|f| f.is_finite() && f.abs() <= 1e6));
        }
    }

    /// A log damaged at random (blocks of zeros or random bytes, a cut, at random places):
    /// `recover` never panics, writes a valid MCAP file of as many messages as it reports,
    /// never more than the log held, and keeps every message before the first damaged byte
    /// but for the chunk it falls in.
    #[test]
    fn randomly_damaged_logs_recover_what_comes_before_the_damage(
        damage in proptest::collection::vec((0.0..1.0_f64, 1usize..5000, 0u8..3, any::<u8>()), 1..3),
        cut in prop_oneof![Just(None), (0.0..1.0_f64).prop_map(Some)],
    ) {
        let whole = small_mcap(600);
        let mut bytes = whole.clone();
        let mut first = bytes.len();
        for (at, len, kind, byte) in damage {
            let at = 8 + ((bytes.len() - 8) as f64 * at) as usize;
            let end = (at + len).min(bytes.len());
            match kind {
                0 => bytes[at..end].fill(0),
                1 => bytes[at..end].iter_mut().enumerate().for_each(|(i, b)| *b ^= byte.wrapping_add(i as u8) | 1),
                _ => bytes[at] = bytes[at].wrapping_add(byte | 1),
            }
            first = first.min(at);
        }
        if let Some(c) = cut {
            let c = 8 + ((bytes.len() - 8) as f64 * c) as usize;
            bytes.truncate(c);
            first = first.min(c);
        }
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("x.mcap.partial");
        std::fs::write(&input, &bytes).unwrap();
        let out = dir.path().join("x.mcap");
        let files = qcar_core::formats::files::Files::new();
        let r = qcar_log::partial::recover(&files, &input, &out).unwrap();
        let read = std::fs::read(&out).unwrap();
        let mut n = 0u64;
        for m in mcap::MessageStream::new(&read).unwrap() {
            let m = m.unwrap();
            // a kept message is one of the log's, in order
            prop_assert_eq!(m.log_time, n * 1_000_000);
            n += 1;
        }
        prop_assert_eq!(n, r.messages);
        prop_assert!(n <= 600);
        // the messages of the chunks that end before the first damaged byte are kept: at
        // least those of the bytes before it less two chunks (~1 kB each, ~30 messages)
        let before = (first.saturating_sub(8) as f64 / whole.len() as f64 * 600.0) as u64;
        prop_assert!(n + 80 >= before, "{n} kept, damage at byte {first} of {}: {r:?}", whole.len());
    }
}

/// The schema node of the instance at `path` (keys and indices) in `instance`: follows
/// `$ref`, picks the `oneOf`/`anyOf` branch whose tag (`type` or `model` const) matches the
/// instance (or the first non-null one), descends `properties` and `items`.
fn schema_at<'a>(
    root: &'a Value,
    node: &'a Value,
    instance: &Value,
    path: &[String],
) -> Option<&'a Value> {
    let mut node = node;
    loop {
        if let Some(r) = node.get("$ref").and_then(Value::as_str) {
            node = root.pointer(r.trim_start_matches('#'))?;
            continue;
        }
        let branches = node
            .get("oneOf")
            .or_else(|| node.get("anyOf"))
            .and_then(Value::as_array);
        if let Some(branches) = branches {
            let tag = |b: &Value| -> Option<(String, Value)> {
                for key in ["type", "model", "law"] {
                    let mut b = b;
                    if let Some(r) = b.get("$ref").and_then(Value::as_str) {
                        b = root.pointer(r.trim_start_matches('#'))?;
                    }
                    if let Some(c) = b.pointer(&format!("/properties/{key}/const")) {
                        return Some((key.to_string(), c.clone()));
                    }
                }
                None
            };
            let chosen = branches
                .iter()
                .find(|b| tag(b).is_some_and(|(k, c)| instance.get(&k) == Some(&c)))
                .or_else(|| {
                    branches
                        .iter()
                        .find(|b| b.get("type") != Some(&json!("null")))
                })?;
            node = chosen;
            continue;
        }
        break;
    }
    let Some((first, rest)) = path.split_first() else {
        return Some(node);
    };
    let (child_schema, child) = match instance {
        Value::Object(o) => (
            node.pointer(&format!("/properties/{first}"))?,
            o.get(first)?,
        ),
        Value::Array(a) => {
            let i: usize = first.parse().ok()?;
            let items = node
                .get("items")
                .or_else(|| node.pointer(&format!("/prefixItems/{i}")))?;
            (items, a.get(i)?)
        }
        _ => return None,
    };
    schema_at(root, child_schema, child, rest)
}

/// Every numeric leaf of `v`, as its path.
fn numeric_leaves(v: &Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        Value::Number(_) => out.push(path.clone()),
        Value::Object(o) => {
            for (k, x) in o {
                path.push(k.clone());
                numeric_leaves(x, path, out);
                path.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(i.to_string());
                numeric_leaves(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

/// The range the published scenario schema gives a field is the range `check` allows: for
/// every numeric field of scenarios that use every road, obstacle and damper model, a value
/// just outside the schema's `minimum`/`maximum` (or at its `exclusiveMinimum`/
/// `exclusiveMaximum`) is refused by the checks a run makes, naming the field: `check`
/// never accepts what the schema calls out of range. Inside the range a field can still be refused by a limit that
/// depends on others (`a2 > a1`, a position within the drive, a stop clearance within the
/// damper's stroke): the schema's range is the outer bound. The shipped files are validated
/// against the schema by an independent implementation (python `jsonschema`).
#[test]
fn every_schema_range_is_refused_beyond_by_the_checks() {
    let schema = serde_json::to_value(qcar_core::scenario::schema::scenario_schema()).unwrap();
    let twin: serde_json::Map<String, Value> =
        serde_json::from_value(serde_json::to_value(damper::TwinTubeParams::paper()).unwrap())
            .unwrap();
    let mut twin = twin;
    for k in ["a_const_ab", "a_const_ba", "a_const_bc", "a_const_cb"] {
        twin.insert(k.into(), json!(2e-6));
    }
    let vehicle = serde_json::to_value(vehicle::Preset::Hrovat.params()).unwrap();
    let road = |r: Value| with_at(bump(), &["road"], r);
    let bases = vec![
        with_at(
            with_at(bump(), &["vehicle"], vehicle),
            &["damper"],
            json!({"model": "twin_tube", "params": twin}),
        ),
        with_at(
            road(json!({"type": "sequence", "sections": [
                {"type": "sine", "amplitude_m": 0.01, "wavelength_m": 2.0},
                {"type": "pothole", "depth_m": 0.05, "length_m": 1.0, "position_m": 1.0, "edge_m": 0.1},
                {"type": "step", "height_m": 0.02, "position_m": 2.5, "edge_m": 0.1},
                {"type": "ramp", "position_m": 2.7, "length_m": 0.2, "height_m": 0.01}]})),
            &["damper"],
            json!({"model": "piecewise_linear", "rebound_low": 3000, "rebound_high": 1400,
                   "compression_low": 1000, "compression_high": 900, "knee": 0.26}),
        ),
        with_at(
            with_at(
                road(
                    json!({"type": "iso8608", "class": "C", "length_m": 100, "waviness": 2,
                            "n_min_per_m": 0.011, "n_max_per_m": 2.83, "seed": 1}),
                ),
                &["solver"],
                json!({"rtol": 1e-6, "orifice_law": {"law": "regularized", "dp_t": 100}}),
            ),
            &["damper"],
            json!({"model": "map", "table": [[-1, -1000], [0, 0], [1, 2000]],
                   "rebound_scale": 1.0, "compression_scale": 1.0}),
        ),
        json!({"name": "iso_gd", "vehicle": {"preset": "hrovat"},
               "damper": {"model": "linear", "c_n_s_m": 1500},
               "road": {"type": "iso8608", "gd_n0_m3": 64e-6, "length_m": 100},
               "speed_m_s": 10, "duration_s": 1, "sample_rate_hz": 1000}),
        json!({"name": "eusama", "vehicle": {"preset": "hrovat"},
               "damper": {"model": "linear", "c_n_s_m": 1500},
               "eusama": {"amplitude_m": 0.003, "f_start_hz": 25, "f_end_hz": 2, "duration_s": 20},
               "duration_s": 20}),
        json!({"name": "course", "vehicle": {"preset": "hrovat"},
               "damper": {"model": "linear", "c_n_s_m": 1500},
               "course": {"length_m": 40, "width_m": 2, "obstacles": [
                   {"type": "kerb_up", "position_m": 2, "height_m": 0.05},
                   {"type": "kerb_down", "position_m": 4, "height_m": 0.05},
                   {"type": "cosine_bump", "position_m": 6, "length_m": 1, "height_m": 0.05},
                   {"type": "trapezoid_bump", "position_m": 9, "length_m": 2, "height_m": 0.05, "ramp_length_m": 0.5},
                   {"type": "pothole", "position_m": 13, "length_m": 0.5, "depth_m": 0.05},
                   {"type": "cleat", "position_m": 15, "length_m": 0.05, "height_m": 0.02},
                   {"type": "block", "position_m": 17, "length_m": 0.3, "width_m": 0.3, "height_m": 0.03}]},
               "co_simulation": {"step_s": 0.001, "damper_substeps": 4},
               "speed_m_s": 5, "duration_s": 4, "sample_rate_hz": 1000}),
    ];
    let env = qcar_core::Env::default();
    let checks = |v: &Value| -> Result<(), String> {
        let s = qcar_core::scenario::parse_value(&env, v.clone(), Path::new("."))
            .map_err(|e| format!("{e:#}"))?;
        qcar_core::session::validate(&s).map_err(|e| format!("{e:#}"))
    };
    let mut tested = 0;
    for base in &bases {
        checks(base).unwrap_or_else(|e| panic!("the base is valid: {e}\n{base}"));
        let mut leaves = Vec::new();
        numeric_leaves(base, &mut Vec::new(), &mut leaves);
        for path in leaves {
            let Some(node) = schema_at(&schema, &schema, base, &path) else {
                panic!("no schema for /{}", path.join("/"));
            };
            let pointer = format!("/{}", path.join("/"));
            let field = path.last().unwrap();
            let mut outside = Vec::new();
            if let Some(m) = node.get("maximum").and_then(Value::as_f64) {
                outside.push(if m == 0.0 { 1e-9 } else { m + m.abs() * 1e-9 });
            }
            if let Some(m) = node.get("minimum").and_then(Value::as_f64) {
                outside.push(if m == 0.0 { -1e-9 } else { m - m.abs() * 1e-9 });
            }
            for k in ["exclusiveMinimum", "exclusiveMaximum"] {
                if let Some(m) = node.get(k).and_then(Value::as_f64) {
                    outside.push(m);
                }
            }
            for x in outside {
                let v = set_at(base.clone(), &pointer, json!(x));
                let e = match checks(&v) {
                    Ok(()) => panic!("{pointer} = {x} lies outside the schema's range and passes"),
                    Err(e) => e,
                };
                // the field, by its key (an obstacle's, a table point's by its index)
                let name = if field.parse::<usize>().is_ok() {
                    path[path.len() - 2].clone()
                } else {
                    field.clone()
                };
                assert!(e.contains(&name), "{pointer} = {x}: {e}");
                tested += 1;
            }
        }
    }
    assert!(tested > 150, "{tested} bounds tested");
}

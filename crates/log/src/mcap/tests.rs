use std::collections::BTreeMap;

use super::*;
use qcar_core::session::run_scenario;

/// 1 s over a 5 cm cosine bump at 10 m/s, 1 kHz, the twin-tube damper.
const BUMP: &str = r#"{"name": "bump", "vehicle": {"preset": "hrovat"},
    "damper": {"model": "twin_tube"},
    "road": {"type": "cosine_bump", "height_m": 0.05, "length_m": 2.0, "position_m": 2},
    "speed_m_s": 10, "duration_s": 1, "sample_rate_hz": 1000}"#;

/// 1 s up an 8 cm kerb at 5 m/s on the rapier obstacle path (an obstacle course).
const KERB: &str = r#"{"name": "kerb", "vehicle": {"preset": "hrovat"},
    "damper": {"model": "twin_tube"},
    "course": {"length_m": 10, "obstacles": [
        {"type": "kerb_up", "position_m": 2.0, "height_m": 0.08}]},
    "speed_m_s": 5, "duration_s": 1}"#;

/// `/quarter_car/state` as prost reads it: field numbers in declaration order.
#[derive(Clone, PartialEq, prost::Message)]
struct StateProto {
    #[prost(double, tag = "1")]
    t_s: f64,
    #[prost(double, tag = "2")]
    distance_m: f64,
    #[prost(double, tag = "3")]
    road_height_m: f64,
    #[prost(double, tag = "4")]
    body_z_m: f64,
    #[prost(double, tag = "5")]
    body_v_m_s: f64,
    #[prost(double, tag = "6")]
    body_a_m_s2: f64,
    #[prost(double, tag = "7")]
    wheel_z_m: f64,
    #[prost(double, tag = "8")]
    wheel_v_m_s: f64,
    #[prost(double, tag = "9")]
    wheel_a_m_s2: f64,
    #[prost(double, tag = "10")]
    suspension_travel_m: f64,
    #[prost(double, tag = "11")]
    damper_stroke_m: f64,
    #[prost(double, tag = "12")]
    damper_velocity_m_s: f64,
    #[prost(double, tag = "13")]
    damper_force_n: f64,
    #[prost(double, tag = "14")]
    spring_force_n: f64,
    #[prost(double, tag = "15")]
    stop_force_n: f64,
    #[prost(double, tag = "16")]
    tyre_force_n: f64,
    #[prost(bool, tag = "17")]
    contact: bool,
}

/// The first fields of `/damper/state`.
#[derive(Clone, PartialEq, prost::Message)]
struct DamperProto {
    #[prost(double, tag = "1")]
    t_s: f64,
    #[prost(double, tag = "2")]
    stroke_m: f64,
    #[prost(double, tag = "3")]
    velocity_m_s: f64,
    #[prost(double, tag = "4")]
    force_n: f64,
    #[prost(double, optional, tag = "5")]
    p_a_pa: Option<f64>,
    #[prost(double, optional, tag = "7")]
    p_c_pa: Option<f64>,
    #[prost(double, optional, tag = "15")]
    opening_cb: Option<f64>,
}

/// Runs `text` with an MCAP sink into `dir`, returns the file and the samples.
fn run(text: &str, dir: &Path) -> (PathBuf, Vec<Sample>) {
    let s = qcar_core::scenario::parse(&qcar_core::Env::default(), text, dir).unwrap();
    let path = dir.join("run.mcap");
    let mut sink =
        McapSink::create(&Files::new(), &path, McapSetup::from_scenario(&s).unwrap()).unwrap();
    let m = run_scenario(&s, &mut sink).unwrap();
    // The same samples again, to compare with (the simulation is deterministic).
    let car = vehicle::QuarterCar::new(s.vehicle.clone(), s.damper.as_ref(), &s.input).unwrap();
    let settings = vehicle::SimSettings {
        duration_s: s.duration_s,
        sample_rate_hz: s.sample_rate_hz,
        solver: s.solver.clone(),
    };
    let mut samples = vehicle::Collect::default();
    vehicle::simulate(&car, &settings, &mut samples).unwrap();
    let samples = samples.0;
    assert_eq!(sink.samples(), samples.len() as u64);
    sink.close(&m, true).unwrap();
    (path, samples)
}

/// Runs `text` with an MCAP sink into `dir` and returns the file and the samples the sink
/// was given (on the obstacle path too, which [`run`]'s second simulation does not take).
fn run_logged(text: &str, dir: &Path) -> (PathBuf, Vec<Sample>) {
    let s = qcar_core::scenario::parse(&qcar_core::Env::default(), text, dir).unwrap();
    let path = dir.join("run.mcap");
    let mut sink =
        McapSink::create(&Files::new(), &path, McapSetup::from_scenario(&s).unwrap()).unwrap();
    let mut samples = vehicle::Collect::default();
    let m = run_scenario(&s, &mut (&mut sink, &mut samples)).unwrap();
    assert_eq!(sink.samples(), samples.0.len() as u64);
    sink.close(&m, true).unwrap();
    (path, samples.0)
}

/// Decodes a Foxglove well-known message.
fn wkt<T: foxglove::Decode>(data: &[u8]) -> T {
    T::decode(data).unwrap()
}

/// Decodes one of our derived messages with prost.
fn custom<T: prost::Message + Default>(data: &[u8]) -> T {
    T::decode(data).unwrap()
}

fn messages(bytes: &[u8], topic: &str) -> Vec<(u64, Vec<u8>)> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topic)
        .map(|m| (m.log_time, m.data.into_owned()))
        .collect()
}

/// Every message of the file as (topic, log time, data), in log-time order.
#[cfg(feature = "rapier")]
fn all_messages(bytes: &[u8]) -> Vec<(String, u64, Vec<u8>)> {
    let mut all: Vec<_> = mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .map(|m| (m.channel.topic.clone(), m.log_time, m.data.into_owned()))
        .collect();
    all.sort_by_key(|m| m.1);
    all
}

/// The SceneUpdate topics of a file.
#[cfg(feature = "rapier")]
fn scene_topics(bytes: &[u8]) -> Vec<String> {
    let summary = mcap::Summary::read(bytes).unwrap().expect("a summary");
    let mut topics: Vec<String> = (summary.channels.values())
        .filter(|c| c.schema.as_ref().unwrap().name == "foxglove.SceneUpdate")
        .map(|c| c.topic.clone())
        .collect();
    topics.sort();
    topics
}

/// What Foxglove's 3D panel draws after a seek to every sample time: it drops all
/// entities and replays, of each topic, the latest message at or before the new time
/// (`McapIndexedIterableSource.getBackfillMessages` in foxglove/studio, then
/// `Renderer.handleSeek` → `clear`). The course must be there at every time, from its
/// one message, not repeated in the 10 Hz `/scene` updates.
#[cfg(feature = "rapier")]
#[test]
fn the_course_survives_a_seek_to_any_time() {
    let dir = tempfile::tempdir().unwrap();
    let (path, samples) = run_logged(KERB, dir.path());
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(scene_topics(&bytes), ["/scene", COURSE_TOPIC]);
    let mut latest: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut seeks = 0;
    // a seek to time t replays the messages logged at t too: the samples go last
    let mut all = all_messages(&bytes);
    all.sort_by_key(|(topic, t, _)| (*t, topic == "/quarter_car/state"));
    for (topic, _, data) in all {
        if topic == "/scene" || topic == COURSE_TOPIC {
            let u = wkt::<SceneUpdate>(&data[..]);
            assert!(u.deletions.is_empty());
            let ids = u.entities.iter().map(|e| e.id.clone()).collect();
            latest.insert(topic, ids);
        } else if topic == "/quarter_car/state" {
            // a seek to this sample's time: the latest message of each scene topic
            let mut drawn: Vec<&str> = latest.values().flatten().map(|s| s.as_str()).collect();
            drawn.sort();
            assert_eq!(drawn, ["body", "course", "road", "wheel"], "seek {seeks}");
            seeks += 1;
        }
    }
    assert_eq!(seeks, samples.len());
    // once, with the whole profile (every 1 cm of the 10 m course)
    let course = messages(&bytes, COURSE_TOPIC);
    assert_eq!(course.len(), 1);
    assert_eq!(course[0].0, nanos(samples[0].t));
    let u = wkt::<SceneUpdate>(&course[0].1[..]);
    assert_eq!(u.entities[0].frame_id, "road");
    // drawn with the current transform, not the one at t = 0 (issue 28, item 4)
    assert!(u.entities[0].frame_locked);
    let line = &u.entities[0].lines[0];
    assert_eq!(line.points.len(), 1001);
    let top = line.points.iter().map(|p| p.z).fold(f64::MIN, f64::max);
    assert!((top - 0.08).abs() < 1e-9, "the kerb is drawn: {top}");
}

/// The drawn geometry is to scale and never overlaps: the wheel cylinder's radius is the
/// wheel radius (its centre, the `wheel` frame, is a radius above the wheel's road
/// contact at rest), and the body box's bottom stays above the wheel's top at every
/// sample, by the bump-stop clearance plus [`VISIBLE_GAP_M`] at rest.
#[test]
fn the_drawn_wheel_stays_below_the_drawn_body() {
    for (text, clearance) in [(BUMP, 0.07), (KERB, 0.07)] {
        if text == KERB && !cfg!(feature = "rapier") {
            continue;
        }
        let dir = tempfile::tempdir().unwrap();
        let (path, samples) = run_logged(text, dir.path());
        let bytes = std::fs::read(&path).unwrap();
        let scene = wkt::<SceneUpdate>(&messages(&bytes, "/scene")[0].1[..]);
        let entity = |id: &str| scene.entities.iter().find(|e| e.id == id).unwrap();
        let wheel = entity("wheel");
        let size = wheel.cylinders[0].size.unwrap();
        let radius = 0.5 * size.x;
        assert_eq!(
            (wheel.frame_id.as_str(), radius, size.y),
            ("wheel", 0.30, 0.60)
        );
        let body = entity("body");
        assert_eq!(body.frame_id, "body");
        let half_height = 0.5 * body.cubes[0].size.unwrap().z;
        let tf = messages(&bytes, "/tf");
        assert_eq!(tf.len(), 2 * samples.len());
        let mut min_gap = f64::INFINITY;
        for (pair, s) in tf.chunks(2).zip(&samples) {
            let wheel = wkt::<FrameTransform>(&pair[0].1[..]);
            let body = wkt::<FrameTransform>(&pair[1].1[..]);
            assert_eq!(body.child_frame_id, "body");
            // the wheel frame is the wheel's centre: a radius above its position
            let z = wheel.translation.unwrap().z;
            assert!((z - radius - s.wheel_z_m).abs() < 1e-9);
            let gap = body.translation.unwrap().z - half_height - radius;
            assert!(gap > 0.0, "the body box overlaps the wheel by {} m", -gap);
            if s.t == 0.0 {
                let at_rest = clearance + VISIBLE_GAP_M + s.suspension_travel_m;
                assert!((gap - at_rest).abs() < 1e-9, "gap at rest {gap}");
            }
            min_gap = min_gap.min(gap);
        }
        assert!(
            min_gap < clearance + VISIBLE_GAP_M,
            "the body moves: {min_gap}"
        );
    }
}

/// `docs/foxglove-layout.json`, parsed.
fn layout() -> serde_json::Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/foxglove-layout.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The layout's 3D panel shows every scene topic a log can have, follows a frame the
/// log's `/tf` publishes, and ships a camera that frames the drawn car from the side. Key
/// names and units as Foxglove's 3D panel reads them (`ThreeDeeRender.tsx`,
/// `CameraStateSettings.ts` in foxglove/studio): angles in degrees, `phi` from +z,
/// `thetaOffset` 0 puts the camera on the −y side looking along +y (x to the right).
#[test]
fn the_layout_3d_panel_follows_a_logged_frame_and_frames_the_car() {
    let layout = layout();
    let panels: Vec<_> = (layout["configById"].as_object().unwrap().iter())
        .filter(|(k, _)| k.starts_with("3D!"))
        .map(|(_, v)| v)
        .collect();
    assert_eq!(panels.len(), 1);
    let p = panels[0];
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = run_logged(BUMP, dir.path());
    let bytes = std::fs::read(&path).unwrap();
    let children: std::collections::BTreeSet<String> = (messages(&bytes, "/tf").iter())
        .map(|(_, d)| wkt::<FrameTransform>(&d[..]).child_frame_id)
        .collect();
    let follow = p["followTf"].as_str().unwrap();
    assert!(children.contains(follow), "{follow} is not in {children:?}");
    let mode = p["followMode"].as_str().unwrap();
    assert!(["follow-pose", "follow-position"].contains(&mode), "{mode}");
    for topic in ["/scene", COURSE_TOPIC] {
        assert_eq!(p["topics"][topic]["visible"], true, "{topic}");
    }

    // The car as drawn, in the followed frame [m]: the wheel's bottom to the body's top.
    let setup = McapSetup::from_scenario(
        &qcar_core::scenario::parse(&qcar_core::Env::default(), BUMP, dir.path()).unwrap(),
    )
    .unwrap();
    let body_top = setup.body_offset_m() + 0.5 * BODY_SIZE_M[2];
    let (low, high) = match follow {
        "wheel" => (-setup.wheel_radius_m, body_top),
        _ => (
            -setup.body_offset_m() - setup.wheel_radius_m,
            0.5 * BODY_SIZE_M[2],
        ),
    };
    let c = &p["cameraState"];
    let num = |k: &str| c[k].as_f64().unwrap_or_else(|| panic!("cameraState.{k}"));
    let target: Vec<f64> = (c["targetOffset"].as_array().unwrap().iter())
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(target.len(), 3);
    assert!(
        low < target[2] && target[2] < high,
        "the target {target:?} is on the car"
    );
    assert!(target[0].abs() < 0.5 * BODY_SIZE_M[0] && target[1].abs() < 0.5);
    // a side view: the camera above the road, on the y axis (thetaOffset near 0 or 180°)
    let (phi, theta) = (num("phi"), num("thetaOffset").to_radians());
    assert!((45.0..=90.0).contains(&phi), "phi {phi}");
    assert!(theta.cos().abs() > 0.95, "thetaOffset {theta} rad");
    // the car fills a quarter to 3/4 of the height the camera sees at the target
    let distance = num("distance");
    let seen = if c["perspective"].as_bool().unwrap() {
        2.0 * distance * (0.5 * num("fovy").to_radians()).tan()
    } else {
        distance
    };
    let share = (high - low) / seen;
    assert!(
        (0.25..=0.75).contains(&share),
        "the car is {share} of the view height"
    );
    assert!(num("near") < 0.5 * distance && num("far") > 10.0 * distance);
}

/// `docs/viewing.md` gives the message count of the shipped `scenarios/iso_c_20ms.json`
/// log and its messages per sample: they are what a run of it writes.
#[test]
fn the_message_count_in_viewing_md_is_a_real_run_s() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let doc = std::fs::read_to_string(format!("{root}/docs/viewing.md")).unwrap();
    let doc = doc.split_whitespace().collect::<Vec<_>>().join(" ");
    let text = std::fs::read_to_string(format!("{root}/scenarios/iso_c_20ms.json")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (path, samples) = run_logged(&text, dir.path());
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let total = summary.stats.as_ref().unwrap().message_count;
    let n = samples.len() as u64;
    let group = |v: u64| {
        let s = v.to_string();
        match s.len() {
            0..=3 => s,
            l => format!("{} {}", &s[..l - 3], &s[l - 3..]),
        }
    };
    let claim = format!(
        "(`scenarios/iso_c_20ms.json`: {} messages for {} samples, {:.2} per sample",
        group(total),
        group(n),
        total as f64 / n as f64
    );
    assert!(doc.contains(&claim), "docs/viewing.md should say {claim}");
}

/// The optional fields of [`DamperState`], in order, are the twin-tube's state and
/// diagnostic names: a rename in the damper crate fails here instead of dropping a field.
/// The reference lines a converter draws (the rerun recording) are in the channel
/// metadata, as numbers that read back to the same `f64`.
#[test]
fn the_reference_lines_are_in_the_channel_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = run(BUMP, dir.path());
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let meta = |topic: &str, key: &str| -> f64 {
        let c = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap();
        c.metadata[key].parse().unwrap()
    };
    let s = qcar_core::scenario::parse(&qcar_core::Env::default(), BUMP, dir.path()).unwrap();
    let load = meta("/metrics", "static_wheel_load_n");
    assert_eq!(load, s.vehicle.static_wheel_load());
    assert!(load > 1000.0, "{load}");
    assert_eq!(meta("/damper/state", "cavitation_pa"), CAVITATION_PA);
    assert_eq!(CAVITATION_PA, 10e3);
}

#[test]
fn damper_state_fields_are_the_twin_tube_names_in_order() {
    let names: Vec<&str> = TwinTube::STATE_NAMES
        .iter()
        .chain(&TwinTube::DIAGNOSTIC_NAMES)
        .copied()
        .collect();
    assert_eq!(names.len(), 11);
    let mut m = DamperState::default();
    for (i, name) in names.iter().enumerate() {
        assert_eq!(damper_field(name), Some(i), "{name}");
        *m.slot(i) = Some(i as f64);
    }
    let fields = [
        ("p_a_pa", m.p_a_pa),
        ("p_b_pa", m.p_b_pa),
        ("p_c_pa", m.p_c_pa),
        ("m_ab_kg_s", m.m_ab_kg_s),
        ("m_ba_kg_s", m.m_ba_kg_s),
        ("m_bc_kg_s", m.m_bc_kg_s),
        ("m_cb_kg_s", m.m_cb_kg_s),
        ("opening_ab", m.opening_ab),
        ("opening_ba", m.opening_ba),
        ("opening_bc", m.opening_bc),
        ("opening_cb", m.opening_cb),
    ];
    for (i, (field, value)) in fields.iter().enumerate() {
        assert_eq!(*field, names[i], "field {i} of DamperState");
        assert_eq!(*value, Some(i as f64), "{field} is slot {i}");
    }
    // The protobuf schema names the fields the same, in the same order (after force_n).
    let schema = <DamperState as foxglove::Encode>::get_schema().expect("a schema");
    let text = String::from_utf8_lossy(&schema.data);
    let mut at = 0;
    for name in &names {
        let found = text[at..]
            .find(name)
            .unwrap_or_else(|| panic!("{name} in the schema"));
        at += found + name.len();
    }
    assert_eq!(damper_field("p_d_pa"), None);
}

#[test]
fn a_bump_run_reads_back_with_every_sample_on_protobuf_channels() {
    let dir = tempfile::tempdir().unwrap();
    let (path, samples) = run(BUMP, dir.path());
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let mut topics: Vec<_> = summary.channels.values().map(|c| c.topic.clone()).collect();
    topics.sort();
    assert_eq!(
        topics,
        [
            "/damper/state",
            "/log",
            "/metrics",
            "/quarter_car/state",
            "/road",
            "/scene",
            "/tf"
        ]
    );
    let stats = summary.stats.as_ref().unwrap();
    let count = |topic: &str| {
        let c = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap();
        assert_eq!(c.message_encoding, "protobuf", "{topic}");
        let schema = c.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "protobuf", "{topic}");
        stats.channel_message_counts[&c.id]
    };
    let n = samples.len() as u64;
    assert_eq!(n, 1001);
    assert_eq!(count("/quarter_car/state"), n);
    assert_eq!(count("/damper/state"), n);
    assert_eq!(count("/road"), n);
    assert_eq!(count("/tf"), 2 * n);
    assert_eq!(count("/metrics"), 11);
    assert_eq!(count("/scene"), 11);
    assert!(count("/log") >= 1);
    let schema_name = |topic: &str| {
        let c = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap();
        c.schema.as_ref().unwrap().name.clone()
    };
    assert_eq!(schema_name("/tf"), "foxglove.FrameTransform");
    assert_eq!(schema_name("/scene"), "foxglove.SceneUpdate");
    assert_eq!(schema_name("/log"), "foxglove.Log");

    // The custom schema names its fields with units.
    let c = summary
        .channels
        .values()
        .find(|c| c.topic == "/quarter_car/state")
        .unwrap();
    let fds =
        custom::<foxglove::prost_types::FileDescriptorSet>(&c.schema.as_ref().unwrap().data[..]);
    let fields: Vec<_> = fds
        .file
        .iter()
        .flat_map(|f| &f.message_type)
        .flat_map(|m| &m.field)
        .filter_map(|f| f.name.clone())
        .collect();
    for name in [
        "body_a_m_s2",
        "tyre_force_n",
        "contact",
        "damper_velocity_m_s",
    ] {
        assert!(fields.iter().any(|f| f == name), "{name} in {fields:?}");
    }

    // Decoded messages equal the simulated values, at the simulation time.
    let states = messages(&bytes, "/quarter_car/state");
    assert_eq!(states.len(), samples.len());
    for ((t, data), s) in states.iter().zip(&samples) {
        let m = custom::<StateProto>(&data[..]);
        assert_eq!(*t, nanos(s.t));
        assert_eq!(m.t_s, s.t);
        assert_eq!(m.body_a_m_s2, s.body_a_m_s2);
        assert_eq!(m.tyre_force_n, s.tyre_force_n);
        assert_eq!(m.damper_force_n, s.damper_force_n);
        assert_eq!(m.road_height_m, s.road_height_m);
        assert_eq!(m.wheel_z_m, s.wheel_z_m);
        assert_eq!(m.stop_force_n, s.stop_force_n);
        assert_eq!(m.contact, s.contact);
    }
    assert!(samples.iter().any(|s| s.road_height_m > 0.04));

    let damper = messages(&bytes, "/damper/state");
    for ((_, data), s) in damper.iter().zip(&samples) {
        let m = custom::<DamperProto>(&data[..]);
        assert_eq!(m.velocity_m_s, s.damper_velocity_m_s);
        assert_eq!(m.force_n, s.damper_force_n);
        assert_eq!(m.p_a_pa, Some(s.damper_states[0]));
        assert_eq!(m.p_c_pa, Some(s.damper_states[2]));
        assert_eq!(m.opening_cb, Some(s.damper_diagnostics[7]));
    }

    let tf = messages(&bytes, "/tf");
    let wheel = wkt::<FrameTransform>(&tf[0].1[..]);
    assert_eq!(
        (
            wheel.parent_frame_id.as_str(),
            wheel.child_frame_id.as_str()
        ),
        ("road", "wheel")
    );
    let body = wkt::<FrameTransform>(&tf[1].1[..]);
    assert_eq!(
        (body.parent_frame_id.as_str(), body.child_frame_id.as_str()),
        ("wheel", "body")
    );
    let last = wkt::<FrameTransform>(&tf[tf.len() - 2].1[..]);
    let s = samples.last().unwrap();
    assert_eq!(last.translation.unwrap().x, s.distance_m);
    let scene = wkt::<SceneUpdate>(&messages(&bytes, "/scene")[0].1[..]);
    assert_eq!(scene.entities.len(), 3);
    for (_, data) in messages(&bytes, "/log") {
        assert!(!wkt::<Log>(&data[..]).message.is_empty());
    }

    // Metadata: the scenario, the tool version and the final metrics.
    let index = &summary.metadata_indexes;
    assert_eq!(index.len(), 1);
    let meta = mcap::read::metadata(&bytes, &index[0]).unwrap();
    assert_eq!(meta.name, "qcar");
    let meta: BTreeMap<_, _> = meta.metadata;
    assert_eq!(meta["tool_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(meta["status"], "complete");
    let scenario: serde_json::Value = serde_json::from_str(&meta["scenario"]).unwrap();
    assert_eq!(scenario["name"], "bump");
    let metrics: serde_json::Value = serde_json::from_str(&meta["metrics"]).unwrap();
    assert!(metrics["accel_wk_rms_m_s2"].as_f64().unwrap() > 0.0);
    assert_eq!(metrics["scenario"], "bump");
    // Only the target is left in the folder.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn a_linear_damper_has_no_pressure_fields() {
    let dir = tempfile::tempdir().unwrap();
    let text = BUMP.replace(
        r#"{"model": "twin_tube"}"#,
        r#"{"model": "linear", "c_n_s_m": 1500}"#,
    );
    let (path, samples) = run(&text, dir.path());
    let bytes = std::fs::read(&path).unwrap();
    let damper = messages(&bytes, "/damper/state");
    assert_eq!(damper.len(), samples.len());
    for ((_, data), s) in damper.iter().zip(&samples) {
        let m = custom::<DamperProto>(&data[..]);
        assert_eq!(m.force_n, s.damper_force_n);
        assert_eq!((m.p_a_pa, m.p_c_pa, m.opening_cb), (None, None, None));
    }
}

#[test]
fn a_run_that_fails_leaves_no_mcap_behind() {
    let dir = tempfile::tempdir().unwrap();
    let s = qcar_core::scenario::parse(&qcar_core::Env::default(), BUMP, dir.path()).unwrap();
    let path = dir.path().join("run.mcap");
    let mut sink =
        McapSink::create(&Files::new(), &path, McapSetup::from_scenario(&s).unwrap()).unwrap();
    let car = vehicle::QuarterCar::new(s.vehicle.clone(), s.damper.as_ref(), &s.input).unwrap();
    let settings = vehicle::SimSettings {
        duration_s: s.duration_s,
        sample_rate_hz: s.sample_rate_hz,
        solver: s.solver.clone(),
    };
    // The run stops with an error half way (after the first chunk was written).
    let mut failing = vehicle::FnSink::new(|x: &vehicle::Sample| {
        if x.t > 0.5 {
            return Err("simulated failure".into());
        }
        Ok(())
    });
    let r = vehicle::simulate(&car, &settings, &mut (&mut sink, &mut failing));
    assert!(r.is_err());
    drop(sink);
    assert!(!path.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// A run killed while its log is written loses at most one chunk: after every 100th
/// sample, the partial file on disk holds every sample up to at most [`CHUNK_SIM_S`]
/// before the last one pushed (the messages of its complete chunks, read as
/// `qcar recover` reads them).
#[test]
fn a_killed_log_loses_at_most_one_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let s = qcar_core::scenario::parse(
        &qcar_core::Env::default(),
        &BUMP.replace(r#""duration_s": 1"#, r#""duration_s": 3"#),
        dir.path(),
    )
    .unwrap();
    let path = dir.path().join("run.mcap");
    let partial = crate::partial::partial_path(&path);
    let mut sink =
        McapSink::create(&Files::new(), &path, McapSetup::from_scenario(&s).unwrap()).unwrap();
    let mut worst = 0.0_f64;
    let mut checked = 0;
    let mut n = 0u64;
    let mut probe = vehicle::FnSink::new(|x: &Sample| {
        n += 1;
        if !n.is_multiple_of(100) {
            return Ok(());
        }
        let bytes = std::fs::read(&partial).unwrap();
        let options = mcap::read::Options::IgnoreEndMagic.into();
        let last = mcap::MessageStream::new_with_options(&bytes, options)
            .unwrap()
            .map_while(|m| m.ok())
            .filter(|m| m.channel.topic == "/quarter_car/state")
            .map(|m| m.log_time as f64 * 1e-9)
            .last()
            .unwrap_or(0.0);
        worst = worst.max(x.t - last);
        checked += 1;
        Ok(())
    });
    run_scenario(&s, &mut (&mut sink, &mut probe)).unwrap();
    assert_eq!(checked, 30);
    assert!(worst <= CHUNK_SIM_S + 1e-3, "lost {worst} s");
    assert!(worst > 0.0, "the chunks are not closed after every sample");
    drop(sink);
    assert!(!partial.exists(), "dropped without close: removed");
}

/// The log ends in the run's summary, at its last sample: its key metrics in mm, kN and bar
/// and its status; a cavitation episode's end names the episode's lowest pressure.
#[test]
fn the_log_ends_in_the_runs_summary_and_status() {
    let dir = tempfile::tempdir().unwrap();
    let (path, samples) = run_logged(BUMP, dir.path());
    let bytes = std::fs::read(&path).unwrap();
    let logs = messages(&bytes, "/log");
    let (t, last) = logs.last().unwrap();
    let last = wkt::<Log>(&last[..]);
    let t_end = samples.last().unwrap().t;
    assert_eq!(*t, nanos(t_end));
    assert_eq!(last.level, foxglove::messages::log::Level::Info as i32);
    assert!(
        last.message
            .starts_with("run complete at t = 1.000 s: a_w "),
        "{}",
        last.message
    );
    for unit in [" m/s² (", "tyre load RMS ", " mm", " kN", " bar"] {
        assert!(last.message.contains(unit), "{unit}: {}", last.message);
    }
    // the same numbers as the metrics
    let s = qcar_core::scenario::parse(&qcar_core::Env::default(), BUMP, dir.path()).unwrap();
    let m = run_scenario(&s, &mut vehicle::Collect::default()).unwrap();
    let v = serde_json::to_value(&m).unwrap();
    let a = v["accel_wk_rms_m_s2"].as_f64().unwrap();
    assert!(
        last.message.contains(&format!("a_w {a:.3} m/s²")),
        "{}",
        last.message
    );

    // an interrupted run says so, as a warning
    let path = dir.path().join("cut.mcap");
    let mut sink =
        McapSink::create(&Files::new(), &path, McapSetup::from_scenario(&s).unwrap()).unwrap();
    let m = run_scenario(&s, &mut sink).unwrap();
    sink.close(&m, false).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let logs = messages(&bytes, "/log");
    let last = wkt::<Log>(&logs.last().unwrap().1[..]);
    assert_eq!(last.level, foxglove::messages::log::Level::Warning as i32);
    assert!(
        last.message.starts_with("run interrupted at t = 1.000 s"),
        "{}",
        last.message
    );
}

/// A cavitation episode's end names its lowest pressure (the warning at its start could only
/// give the first sample below the limit), the same as the run's `pressure_min_pa`.
#[test]
fn a_cavitation_episode_ends_with_its_lowest_pressure() {
    let text = BUMP
        .replace(
            r#""damper": {"model": "twin_tube"}"#,
            r#""damper": {"model": "twin_tube", "params": {"p0": 1.2e5}}"#,
        )
        .replace(
            r#""height_m": 0.05, "length_m": 2.0"#,
            r#""height_m": 0.08, "length_m": 1.0"#,
        )
        .replace(r#""speed_m_s": 10"#, r#""speed_m_s": 15"#);
    let dir = tempfile::tempdir().unwrap();
    let (path, samples) = run_logged(&text, dir.path());
    let bytes = std::fs::read(&path).unwrap();
    let logs: Vec<String> = messages(&bytes, "/log")
        .iter()
        .map(|(_, d)| wkt::<Log>(&d[..]).message)
        .collect();
    let p_min = samples
        .iter()
        .flat_map(|s| s.damper_states.iter().take(3).copied())
        .fold(f64::INFINITY, f64::min);
    assert!(p_min < -1e6, "{p_min}");
    let starts = logs
        .iter()
        .filter(|l| l.starts_with("cavitation warning"))
        .count();
    let ends: Vec<&String> = logs
        .iter()
        .filter(|l| l.contains("the episode's lowest chamber pressure was"))
        .collect();
    assert!(starts >= 1 && ends.len() == starts, "{logs:#?}");
    // the lowest of all episodes is the run's minimum, to the Pa
    assert!(
        ends.iter()
            .any(|l| l.contains(&format!("was {p_min:.0} Pa"))),
        "{p_min}: {ends:#?}"
    );
}

/// Every `/scene` update draws the road under the wheel and ahead of it, from the road
/// itself: behind to [`ROAD_NEAR_M`], ahead beyond what the wheel drives until the next
/// update and the 3D view's half-width (the trail alone ended at the wheel, and after a seek
/// the wheel floated with no road ahead), every [`ROAD_STEP_M`] near the wheel, at the
/// road's heights.
#[test]
fn every_scene_update_draws_the_road_ahead_of_the_wheel() {
    let dir = tempfile::tempdir().unwrap();
    let (path, samples) = run_logged(BUMP, dir.path());
    let s = qcar_core::scenario::parse(&qcar_core::Env::default(), BUMP, dir.path()).unwrap();
    let vehicle::Input::Road {
        road, speed_m_s, ..
    } = &s.input
    else {
        panic!("a road run")
    };
    let bytes = std::fs::read(&path).unwrap();
    let scenes = messages(&bytes, "/scene");
    assert!(scenes.len() >= 10);
    for (ns, data) in &scenes {
        let update = wkt::<SceneUpdate>(&data[..]);
        let line = &update
            .entities
            .iter()
            .find(|e| e.id == "road")
            .unwrap()
            .lines[0];
        let d = samples
            .iter()
            .find(|s| nanos(s.t) == *ns)
            .unwrap()
            .distance_m;
        let xs: Vec<f64> = line.points.iter().map(|p| p.x).collect();
        let ahead = d + speed_m_s / METRICS_RATE_HZ + 1.25;
        assert!(
            xs[0] <= d - 1.25 && *xs.last().unwrap() >= ahead,
            "{d}: {xs:?}"
        );
        for w in line.points.windows(2) {
            if w[0].x >= d - ROAD_NEAR_M {
                assert!(w[1].x - w[0].x <= ROAD_STEP_M + 1e-9, "{d}: {w:?}");
                assert_eq!(w[1].z, road.profile(w[1].x).0);
            }
        }
    }
}

/// The EUSAMA run draws its plate under the wheel, at the plate's height in every update
/// (it drew no ground: the wheel floated).
#[test]
fn the_eusama_scene_draws_the_plate_at_its_height() {
    let text = r#"{"name": "plate", "vehicle": {"preset": "hrovat"}, "damper": {"model": "twin_tube"},
        "eusama": {"amplitude_m": 0.003, "f_start_hz": 25, "f_end_hz": 20, "duration_s": 1},
        "duration_s": 1}"#;
    let dir = tempfile::tempdir().unwrap();
    let (path, samples) = run_logged(text, dir.path());
    let bytes = std::fs::read(&path).unwrap();
    let scenes = messages(&bytes, "/scene");
    assert!(scenes.len() >= 10);
    for (ns, data) in &scenes {
        let update = wkt::<SceneUpdate>(&data[..]);
        assert!(update.entities.iter().all(|e| e.id != "road"));
        let plate = update.entities.iter().find(|e| e.id == "plate").unwrap();
        assert_eq!(plate.frame_id, "road");
        let cube = &plate.cubes[0];
        let h = samples
            .iter()
            .find(|s| nanos(s.t) == *ns)
            .unwrap()
            .road_height_m;
        let top = cube.pose.as_ref().unwrap().position.as_ref().unwrap().z
            + 0.5 * cube.size.as_ref().unwrap().z;
        assert!((top - h).abs() < 1e-12, "{top} vs {h}");
    }
}

/// `/metrics` as prost reads it, up to the two constants (field numbers in declaration
/// order; the optional minimum pressure is field 8).
#[derive(Clone, PartialEq, prost::Message)]
struct MetricsProto {
    #[prost(double, tag = "1")]
    t_s: f64,
    #[prost(double, optional, tag = "8")]
    pressure_min_pa: Option<f64>,
    #[prost(double, tag = "9")]
    static_wheel_load_n: f64,
    #[prost(double, optional, tag = "10")]
    cavitation_limit_pa: Option<f64>,
    #[prost(float, tag = "11")]
    static_wheel_load_kn: f32,
    #[prost(float, optional, tag = "12")]
    cavitation_limit_bar: Option<f32>,
}

/// `/damper/state` as prost reads it: the SI fields the plot units come from and the plot
/// units (tags 16–19, after the 15 SI fields).
#[derive(Clone, PartialEq, prost::Message)]
struct DamperUnitsProto {
    #[prost(double, tag = "4")]
    force_n: f64,
    #[prost(double, optional, tag = "5")]
    p_a_pa: Option<f64>,
    #[prost(double, optional, tag = "6")]
    p_b_pa: Option<f64>,
    #[prost(double, optional, tag = "7")]
    p_c_pa: Option<f64>,
    #[prost(float, tag = "16")]
    force_kn: f32,
    #[prost(float, optional, tag = "17")]
    p_a_bar: Option<f32>,
    #[prost(float, optional, tag = "18")]
    p_b_bar: Option<f32>,
    #[prost(float, optional, tag = "19")]
    p_c_bar: Option<f32>,
}

/// `/quarter_car/state` as prost reads it: the tyre force in N and in kN (tag 18, after the
/// 17 SI fields).
#[derive(Clone, PartialEq, prost::Message)]
struct QuarterCarProto {
    #[prost(double, tag = "16")]
    tyre_force_n: f64,
    #[prost(float, tag = "18")]
    tyre_force_kn: f32,
}

/// The plot-unit fields Foxglove's layout plots (kN, bar) are the SI fields scaled, in single
/// precision, and absent where the SI field is (a damper without pressures).
#[test]
fn the_plot_units_are_the_si_fields_scaled() {
    with_both_dampers(|damper, pressures, _, _, path| {
        let bytes = std::fs::read(path).unwrap();
        let damper_msgs = messages(&bytes, "/damper/state");
        assert!(damper_msgs.len() >= 100);
        let mut moved = false;
        for (_, data) in &damper_msgs {
            let d = custom::<DamperUnitsProto>(&data[..]);
            assert_eq!(d.force_kn, (d.force_n / 1e3) as f32);
            moved |= d.force_kn.abs() > 0.1;
            for (pa, bar) in [
                (d.p_a_pa, d.p_a_bar),
                (d.p_b_pa, d.p_b_bar),
                (d.p_c_pa, d.p_c_bar),
            ] {
                assert_eq!(pa.is_some(), pressures, "{damper}");
                assert_eq!(bar, pa.map(|p| (p / 1e5) as f32));
            }
        }
        assert!(moved, "the bump moves the damper");
        for (_, data) in &messages(&bytes, "/quarter_car/state") {
            let q = custom::<QuarterCarProto>(&data[..]);
            assert_eq!(q.tyre_force_kn, (q.tyre_force_n / 1e3) as f32);
        }
    });
}

/// Runs [`BUMP`] logged with the twin-tube and with a linear damper (no chamber pressures):
/// `f(damper, has pressures, scenario text, folder, log)`.
fn with_both_dampers(f: impl Fn(&str, bool, &str, &Path, &Path)) {
    for (damper, pressures) in [
        (r#"{"model": "twin_tube"}"#, true),
        (r#"{"model": "linear", "c_n_s_m": 1500}"#, false),
    ] {
        let text = BUMP.replace(r#"{"model": "twin_tube"}"#, damper);
        let dir = tempfile::tempdir().unwrap();
        let (path, _) = run_logged(&text, dir.path());
        f(damper, pressures, &text, dir.path(), &path);
    }
}

/// Every `/metrics` message carries the reference lines Foxglove's plots draw as series (its
/// Plot panel has none of its own): the static wheel load, and the cavitation limit for a
/// damper with chamber pressures only; the same numbers as the channel metadata rerun reads.
#[test]
fn metrics_carry_the_reference_lines_as_constants() {
    with_both_dampers(|damper, pressures, text, dir, path| {
        let s = qcar_core::scenario::parse(&qcar_core::Env::default(), text, dir).unwrap();
        let bytes = std::fs::read(path).unwrap();
        let metrics = messages(&bytes, "/metrics");
        assert!(metrics.len() >= 10);
        for (_, data) in &metrics {
            let m = custom::<MetricsProto>(&data[..]);
            assert_eq!(m.static_wheel_load_n, s.vehicle.static_wheel_load());
            assert_eq!(m.static_wheel_load_kn, (m.static_wheel_load_n / 1e3) as f32);
            assert_eq!(
                m.cavitation_limit_bar,
                m.cavitation_limit_pa.map(|p| (p / 1e5) as f32)
            );
            assert_eq!(
                m.cavitation_limit_pa,
                pressures.then_some(CAVITATION_PA),
                "{damper}"
            );
            assert_eq!(m.pressure_min_pa.is_some(), pressures);
        }
    });
}

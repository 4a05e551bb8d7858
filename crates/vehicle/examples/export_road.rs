//! Exports the ISO 8608 road of a scenario for the SUNDIALS CVODE benchmark peer
//! (`benches/cvode/cvode_peer.c`), which interpolates the same table the same way.
//!
//! `cargo run --release -p qcar-vehicle --example export_road -- [SCENARIO.json] [OUT.bin]`
//! (defaults: `scenarios/iso_c_20ms.json`, `road.bin`).
//!
//! The road is built from the scenario's `road` through the same [`RoadSpec`] the runner
//! uses. The file (little endian, layout in `benches/cvode/README.md`):
//! `"QCROAD01"`, u64 points, f64 ds [m], f64 length [m], f64 end height [m],
//! f64 speed [m/s], f64 start [m], f64 duration [s], f64 sample rate [Hz],
//! f64 heights [m] × points, f64 slopes [–] × points.
//!
//! `Iso8608Road` stores its table in f32; every f32 is an f64 exactly, so the file's f64 values
//! (`f64::from`) are the very numbers the Rust interpolation uses and both solvers interpolate
//! identical tables.
//!
//! The peer hard-codes the vehicle and damper, so the scenario must use the MathWorks preset
//! without overrides and the paper's twin-tube damper; anything else is refused.
use std::io::Write;

use vehicle::{Iso8608Road, Road, RoadSpec};

fn main() {
    if let Err(e) = run() {
        eprintln!("export_road: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let scenario = args
        .next()
        .unwrap_or_else(|| "scenarios/iso_c_20ms.json".into());
    let out = args.next().unwrap_or_else(|| "road.bin".into());
    let text =
        std::fs::read_to_string(&scenario).map_err(|e| format!("cannot read {scenario}: {e}"))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{scenario}: not valid JSON: {e}"))?;

    // what the peer hard-codes: the MathWorks preset and the paper's damper
    let vehicle = value.get("vehicle");
    let mathworks = serde_json::json!({ "preset": "mathworks" });
    if vehicle.is_some_and(|v| *v != mathworks && *v != serde_json::json!({})) {
        return Err(format!(
            "{scenario}: the CVODE peer models `\"vehicle\": {mathworks}` only, got {}",
            vehicle.map_or(String::new(), ToString::to_string)
        ));
    }
    let damper = value.get("damper");
    let twin_tube = serde_json::json!({ "model": "twin_tube" });
    let paper_params = serde_json::json!({ "model": "twin_tube", "params": {} });
    if damper.is_none_or(|d| *d != twin_tube && *d != paper_params) {
        return Err(format!(
            "{scenario}: the CVODE peer models `\"damper\": {twin_tube}` (the paper's) only"
        ));
    }

    let spec: RoadSpec = serde_json::from_value(value.get("road").cloned().unwrap_or_default())
        .map_err(|e| format!("{scenario}: `road`: {e}"))?;
    let RoadSpec::Iso8608(iso) = &spec else {
        return Err(format!(
            "{scenario}: the CVODE peer reads a tabulated ISO 8608 road only (`\"type\": \"iso8608\"`)"
        ));
    };
    spec.validate()
        .map_err(|e| format!("{scenario}: `road`: {e}"))?;
    let road = Iso8608Road::new(iso).map_err(|e| format!("{scenario}: `road`: {e}"))?;

    let number = |key: &str| value.get(key).and_then(serde_json::Value::as_f64);
    let speed = number("speed_m_s").ok_or(format!("{scenario}: `speed_m_s` missing"))?;
    let duration = match (number("duration_s"), number("distance_m")) {
        (Some(d), None) => d,
        (None, Some(s)) => s / speed,
        _ => {
            return Err(format!(
                "{scenario}: give one of `duration_s`, `distance_m`"
            ));
        }
    };
    let rate = number("sample_rate_hz").unwrap_or(1000.0);
    let start = 0.0; // Input::Road { start_m: 0.0 } in the runner

    let (height, slope) = road.table();
    // s = length is inside the table: this is Iso8608Road's own end height
    let end_height = road.profile(road.length()).0;
    let mut buf = Vec::with_capacity(72 + 16 * height.len());
    buf.extend_from_slice(b"QCROAD01");
    buf.extend_from_slice(&(height.len() as u64).to_le_bytes());
    for x in [
        road.grid_spacing(),
        road.length(),
        end_height,
        speed,
        start,
        duration,
        rate,
    ] {
        buf.extend_from_slice(&x.to_le_bytes());
    }
    for &x in height.iter().chain(slope) {
        // exact: f32 → f64 loses nothing, and `Iso8608Road` interpolates `f64::from(x)` too
        buf.extend_from_slice(&f64::from(x).to_le_bytes());
    }
    std::fs::File::create(&out)
        .and_then(|mut f| f.write_all(&buf))
        .map_err(|e| format!("cannot write {out}: {e}"))?;
    eprintln!(
        "export_road: {out}: {} points, ds = {:.6} m, length {} m; speed {speed} m/s, \
         {duration} s at {rate} Hz",
        height.len(),
        road.grid_spacing(),
        road.length()
    );
    Ok(())
}

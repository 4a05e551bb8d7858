//! The run's summary line at the end of `/log`: its key metrics in the units people read
//! (mm, kN, bar), and whether the run completed, was interrupted or (written by
//! `qcar recover`) was killed, so that both viewers show the result and the status in their
//! log panels (the MCAP metadata, which neither viewer shows, holds the same).

use serde_json::Value;

/// The summary line of a run's metrics (the JSON object of `metrics.json`) at its end
/// `t_end` [s]; `complete` is false for a run stopped by a signal.
pub fn line(metrics: &Value, t_end: f64, complete: bool) -> String {
    let num = |k: &str| metrics.get(k).and_then(Value::as_f64);
    let text = |k: &str| metrics.get(k).and_then(Value::as_str);
    let mut parts = Vec::new();
    if let Some(a) = num("accel_wk_rms_m_s2") {
        let comfort = text("comfort_reaction").map_or(String::new(), |c| format!(" ({c})"));
        parts.push(format!("a_w {a:.3} m/s²{comfort}"));
    }
    if let Some(r) = num("eusama_percent") {
        let rating = text("eusama_rating").map_or(String::new(), |c| format!(" ({c})"));
        parts.push(format!("EUSAMA {r:.1} %{rating}"));
    }
    if let Some(p) = num("phase_min_deg") {
        let rating = text("phase_rating").map_or(String::new(), |c| format!(" ({c})"));
        parts.push(format!("φ_min {p:.1}°{rating}"));
    }
    if let Some(r) = num("tyre_load_rms_ratio") {
        let min = num("tyre_load_min_ratio").map_or(String::new(), |m| format!(", min {m:.3}"));
        parts.push(format!("tyre load RMS {r:.3} of static{min}"));
    }
    for (key, what) in [
        ("lift_off_s", "lift-off"),
        ("bump_stop_s", "bump stop"),
        ("rebound_stop_s", "rebound stop"),
    ] {
        if let Some(t) = num(key).filter(|t| *t > 0.0) {
            parts.push(format!("{what} {t:.3} s"));
        }
    }
    if let (Some(lo), Some(hi)) = (num("travel_min_m"), num("travel_max_m")) {
        parts.push(format!("travel {:+.1} … {:+.1} mm", lo * 1e3, hi * 1e3));
    }
    if let (Some(lo), Some(hi)) = (num("damper_force_min_n"), num("damper_force_max_n")) {
        parts.push(format!(
            "damper force {:+.2} … {:+.2} kN",
            lo * 1e-3,
            hi * 1e-3
        ));
    }
    if let (Some(lo), Some(hi)) = (num("pressure_min_pa"), num("pressure_max_pa")) {
        parts.push(format!(
            "chamber pressures {:.2} … {:.2} bar",
            lo * 1e-5,
            hi * 1e-5
        ));
    }
    let head = if complete {
        format!("run complete at t = {t_end:.3} s")
    } else {
        format!(
            "run interrupted at t = {t_end:.3} s (a signal stopped it; the metrics cover the \
             run up to here)"
        )
    };
    let mut line = if parts.is_empty() {
        head
    } else {
        format!("{head}: {}", parts.join(", "))
    };
    if let Some(w) = text("warning").filter(|w| !w.is_empty()) {
        line.push_str(&format!("; warning: {w}"));
    }
    line
}

/// The line `qcar recover` ends a recovered log with: the run was killed, where the log
/// ends, and what was kept and dropped.
pub fn recovered_line(t_end: f64, messages: u64, what: &str) -> String {
    format!(
        "run killed: this log was recovered by qcar recover and ends at t = {t_end:.3} s \
         ({messages} messages kept; {what}); it has no final metrics"
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn the_summary_names_the_key_metrics_in_the_units_people_read() {
        let m = json!({
            "accel_wk_rms_m_s2": 1.8807, "comfort_reaction": "very uncomfortable",
            "tyre_load_rms_ratio": 0.2316, "tyre_load_min_ratio": 0.1,
            "lift_off_s": 0.0, "bump_stop_s": 0.029, "rebound_stop_s": 0.0,
            "travel_min_m": -0.062, "travel_max_m": 0.0412,
            "damper_force_min_n": -2100.0, "damper_force_max_n": 2692.5,
            "pressure_min_pa": 97_000.0, "pressure_max_pa": 1.4e7,
            "warning": ""
        });
        let l = line(&m, 2.0, true);
        assert!(
            l.starts_with("run complete at t = 2.000 s: a_w 1.881 m/s² (very uncomfortable)"),
            "{l}"
        );
        assert!(
            l.contains("tyre load RMS 0.232 of static, min 0.100"),
            "{l}"
        );
        assert!(
            l.contains("bump stop 0.029 s") && !l.contains("lift-off"),
            "{l}"
        );
        assert!(l.contains("travel -62.0 … +41.2 mm"), "{l}");
        assert!(l.contains("damper force -2.10 … +2.69 kN"), "{l}");
        assert!(l.contains("chamber pressures 0.97 … 140.00 bar"), "{l}");
        let e = json!({"eusama_percent": 62.14, "eusama_rating": "good", "phase_min_deg": 48.2,
                       "phase_rating": "good", "warning": "cavitation"});
        let l = line(&e, 20.0, false);
        assert!(l.starts_with("run interrupted at t = 20.000 s"), "{l}");
        assert!(
            l.contains("EUSAMA 62.1 % (good)") && l.contains("φ_min 48.2° (good)"),
            "{l}"
        );
        assert!(l.ends_with("; warning: cavitation"), "{l}");
    }
}

//! Time histories of a run (`qcar run --plot`: `timeseries.png`/`.svg`): body acceleration
//! (raw and ISO 2631-1 Wk-weighted), dynamic tyre load over the static load, suspension
//! travel with the stops' clearances, damper force and velocity, and for a damper with
//! chamber pressures the pressures with the cavitation line.
//!
//! Memory is bounded whatever the run's length: the samples go into buckets of `k`
//! consecutive ones, each keeping the lowest and the highest value of every channel with
//! their times, so that no peak is lost to the decimation (an envelope where the figure is
//! too dense to show every sample anyway). `k` starts at 1 and doubles, the buckets merged
//! pairwise, whenever a run reaches `2 ×` [`MAX_BUCKETS`] of them: a run has between
//! [`MAX_BUCKETS`] and twice as many at any time, also one stopped early.

use std::path::{Path, PathBuf};

use qcar_core::formats::files::Files;
use qcar_core::metrics::wk_filter::WkFilter;
use qcar_plot::PlotError;
use qcar_plot::{Chart, Series};
use vehicle::{RunInfo, Sample, SampleSink, SinkError};

/// Most buckets of a run (each gives two points per channel).
pub const MAX_BUCKETS: usize = 2500;

/// The channels before the pressures.
const BASE: usize = 6;

/// A point `(t, y)`.
type Pt = (f64, f64);

/// Min/max decimation of one channel: the closed buckets' extremes and the open one's.
#[derive(Debug, Clone, Default)]
struct Channel {
    buckets: Vec<(Pt, Pt)>,
    lo: Option<Pt>,
    hi: Option<Pt>,
}

impl Channel {
    fn add(&mut self, t: f64, y: f64) {
        if self.lo.is_none_or(|(_, v)| y < v) {
            self.lo = Some((t, y));
        }
        if self.hi.is_none_or(|(_, v)| y > v) {
            self.hi = Some((t, y));
        }
    }

    /// Closes the open bucket.
    fn close(&mut self) {
        if let (Some(a), Some(b)) = (self.lo.take(), self.hi.take()) {
            self.buckets.push((a, b));
        }
    }

    /// Merges the closed buckets pairwise (a bucket twice as long).
    fn halve(&mut self) {
        let merged = self
            .buckets
            .chunks(2)
            .map(|c| {
                let lo = c
                    .iter()
                    .map(|b| b.0)
                    .fold(c[0].0, |m, p| if p.1 < m.1 { p } else { m });
                let hi = c
                    .iter()
                    .map(|b| b.1)
                    .fold(c[0].1, |m, p| if p.1 > m.1 { p } else { m });
                (lo, hi)
            })
            .collect();
        self.buckets = merged;
    }

    /// The extremes of every bucket in time order.
    fn points(&self) -> Vec<Pt> {
        let mut out = Vec::with_capacity(2 * self.buckets.len());
        for &(a, b) in &self.buckets {
            if a.0 == b.0 {
                out.push(a);
            } else if a.0 < b.0 {
                out.extend([a, b]);
            } else {
                out.extend([b, a]);
            }
        }
        out
    }
}

/// The time histories of a run, decimated ([`SampleSink`]).
#[derive(Debug)]
pub struct TimeSeries {
    per_bucket: u64,
    in_bucket: u64,
    wk: Option<WkFilter>,
    static_load: f64,
    clearances_mm: (f64, f64),
    pressure_states: Vec<usize>,
    pressure_names: Vec<String>,
    /// Channels: a, a_w [m/s²], tyre load over static [–], travel [mm], force [N],
    /// velocity [m/s], then the pressures [bar].
    channels: Vec<Channel>,
}

impl TimeSeries {
    /// A recorder of a run (its car, damper and sampling set at [`SampleSink::begin`]).
    pub fn new() -> Self {
        Self {
            per_bucket: 1,
            in_bucket: 0,
            wk: None,
            static_load: 1.0,
            clearances_mm: (0.0, 0.0),
            pressure_states: Vec::new(),
            pressure_names: Vec::new(),
            channels: Vec::new(),
        }
    }

    /// Whether a sample was recorded.
    pub fn is_empty(&self) -> bool {
        self.channels.first().is_none_or(|c| c.buckets.is_empty())
    }

    /// The panels of the figure, `label` naming the run in the legends.
    pub fn charts(&self, label: &str) -> Vec<Chart> {
        charts(&[(label.to_string(), self)])
    }
}

impl Default for TimeSeries {
    fn default() -> Self {
        Self::new()
    }
}

impl SampleSink for TimeSeries {
    fn begin(&mut self, info: &RunInfo<'_>) -> Result<(), SinkError> {
        self.per_bucket = 1;
        self.wk = WkFilter::new(info.sample_rate_hz).ok();
        self.static_load = info.params.static_wheel_load();
        self.clearances_mm = (
            -info.params.bump_stop.clearance_m * 1e3,
            info.params.rebound_stop.clearance_m * 1e3,
        );
        self.pressure_states = info.damper.pressure_states().to_vec();
        let names = info.damper.state_names();
        self.pressure_names = self
            .pressure_states
            .iter()
            .map(|&i| {
                let n = names.get(i).copied().unwrap_or("p");
                n.strip_suffix("_pa").unwrap_or(n).to_string()
            })
            .collect();
        self.channels = vec![Channel::default(); BASE + self.pressure_states.len()];
        Ok(())
    }

    fn push(&mut self, s: &Sample) -> Result<(), SinkError> {
        let a_w = self.wk.as_mut().map_or(f64::NAN, |f| f.step(s.body_a_m_s2));
        let values = [
            s.body_a_m_s2,
            a_w,
            s.tyre_force_n / self.static_load - 1.0,
            s.suspension_travel_m * 1e3,
            s.damper_force_n,
            s.damper_velocity_m_s,
        ];
        for (c, v) in self.channels.iter_mut().zip(values) {
            if v.is_finite() {
                c.add(s.t, v);
            }
        }
        for (c, &i) in self.channels[BASE..].iter_mut().zip(&self.pressure_states) {
            if let Some(p) = s.damper_states.get(i).filter(|p| p.is_finite()) {
                c.add(s.t, p / 1e5);
            }
        }
        self.in_bucket += 1;
        if self.in_bucket >= self.per_bucket {
            self.channels.iter_mut().for_each(Channel::close);
            self.in_bucket = 0;
            if self
                .channels
                .first()
                .is_some_and(|c| c.buckets.len() >= 2 * MAX_BUCKETS)
            {
                self.channels.iter_mut().for_each(Channel::halve);
                self.per_bucket *= 2;
            }
        }
        Ok(())
    }

    fn finish(&mut self, _end: &vehicle::RunEnd) -> Result<(), SinkError> {
        self.channels.iter_mut().for_each(Channel::close);
        Ok(())
    }
}

/// The panels of the time histories of several runs, overlaid (`(label, run)`): the
/// pressure panel only where a run has pressures.
pub fn charts(runs: &[(String, &TimeSeries)]) -> Vec<Chart> {
    // one run: its raw and weighted acceleration in one panel, every legend; several: the
    // weighted acceleration in a panel of its own and one legend, in the first panel (the
    // colours are the runs' in every panel)
    let single = runs.len() == 1;
    let series = |k: usize, suffix: &str, labelled: bool| -> Vec<Series> {
        runs.iter()
            .enumerate()
            .filter_map(|(i, (label, r))| {
                let c = r.channels.get(k)?;
                (!c.buckets.is_empty()).then(|| Series {
                    label: if labelled || single {
                        format!("{label}{suffix}")
                    } else {
                        String::new()
                    },
                    points: c.points(),
                    markers: false,
                    color: Some(i),
                })
            })
            .collect()
    };
    let t = "time t [s]".to_string();
    let chart = |title: &str, y: &str, series: Vec<Series>| Chart {
        title: title.into(),
        x_label: t.clone(),
        y_label: y.into(),
        series,
    };
    let mut accel = series(0, "", true);
    let weighted = series(1, if single { " (Wk-weighted)" } else { "" }, false);
    let weighted_panel = if single {
        // the weighted acceleration in the colour after the raw one's
        accel.extend(weighted.into_iter().map(|mut s| {
            s.color = Some(1);
            s
        }));
        None
    } else {
        Some(weighted)
    };
    let mut travel = series(3, "", false);
    let mut travel_label = "z_s − z_u [mm] (+ extension)".to_string();
    if let Some((_, first)) = runs.first() {
        let (lo, hi) = first.clearances_mm;
        let span = travel
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        if span.0 < span.1 {
            // the stops unlabelled (a legend would cover the data): the axis says where
            for y in [lo, hi] {
                travel.push(Series {
                    label: String::new(),
                    points: vec![(span.0, y), (span.1, y)],
                    markers: false,
                    color: Some(7),
                });
            }
            travel_label = format!("z_s − z_u [mm]; grey: stops at {lo:.0}, +{hi:.0} mm");
        }
    }
    let mut out = vec![chart(
        "Body acceleration",
        "a_s [m/s²] (gravity excluded)",
        accel,
    )];
    if let Some(w) = weighted_panel {
        out.push(chart(
            "Wk-weighted body acceleration (ISO 2631-1)",
            "a_w [m/s²]",
            w,
        ));
    }
    out.extend([
        chart(
            "Dynamic tyre load",
            "ΔF_t / F_static [–] (−1: lift-off)",
            series(2, "", false),
        ),
        chart("Suspension travel", &travel_label, travel),
        chart("Damper force", "F [N] (+ rebound)", series(4, "", false)),
        chart(
            "Damper velocity",
            "v [m/s] (+ rebound)",
            series(5, "", false),
        ),
    ]);
    let mut pressures = Vec::new();
    for (i, (_, r)) in runs.iter().enumerate() {
        for (j, name) in r.pressure_names.iter().enumerate() {
            if let Some(c) = r.channels.get(BASE + j).filter(|c| !c.buckets.is_empty()) {
                // several runs: a run's chambers in its colour, unlabelled (the first panel
                // names the runs)
                pressures.push(Series {
                    label: if single { name.clone() } else { String::new() },
                    points: c.points(),
                    markers: false,
                    color: Some(if single { j } else { i }),
                });
            }
        }
    }
    if !pressures.is_empty() {
        let span = pressures
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        pressures.push(Series {
            label: format!("cavitation ({} bar)", damper::CAVITATION_PA / 1e5),
            points: vec![
                (span.0, damper::CAVITATION_PA / 1e5),
                (span.1, damper::CAVITATION_PA / 1e5),
            ],
            markers: false,
            color: Some(7),
        });
        let y = if single {
            "p [bar] (absolute)"
        } else {
            "p_A, p_B, p_C [bar] (absolute)"
        };
        out.push(chart("Chamber pressures", y, pressures));
    }
    out
}

/// Writes `timeseries.png` and `.svg` of `charts` into `dir`; returns the files.
pub fn write(files: &Files, dir: &Path, charts: &[Chart]) -> Result<Vec<PathBuf>, PlotError> {
    write_named(files, dir, "timeseries", charts)
}

/// Writes `<name>.png` and `.svg` of `charts` into `dir`; returns the files.
pub fn write_named(
    files: &Files,
    dir: &Path,
    name: &str,
    charts: &[Chart],
) -> Result<Vec<PathBuf>, PlotError> {
    let mut out = Vec::new();
    for ext in ["png", "svg"] {
        let path = dir.join(format!("{name}.{ext}"));
        qcar_plot::write_stack(files, &path, charts, (1100, 260))?;
        out.push(path);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_decimation_keeps_every_peak_and_a_bounded_number_of_buckets() {
        let mut c = Channel::default();
        let mut per_bucket = 1;
        let mut in_bucket = 0;
        let n = 1_000_003;
        for k in 0..n {
            let t = f64::from(k) * 1e-3;
            // a slow sine with one spike
            let y = if k == 777_777 { 50.0 } else { (t * 0.1).sin() };
            c.add(t, y);
            in_bucket += 1;
            if in_bucket >= per_bucket {
                c.close();
                in_bucket = 0;
                if c.buckets.len() >= 2 * MAX_BUCKETS {
                    c.halve();
                    per_bucket *= 2;
                }
            }
        }
        c.close();
        assert!(c.buckets.len() <= 2 * MAX_BUCKETS && c.buckets.len() >= MAX_BUCKETS / 2);
        let pts = c.points();
        let max = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert_eq!(max, 50.0);
        assert!(pts.windows(2).all(|w| w[0].0 <= w[1].0), "time order");
    }
}

//! Road profiles, ISO 8608 synthesis and the EUSAMA plate: known values, continuity,
//! statistics and validation messages.

use std::f64::consts::{PI, TAU};

use damper::InvalidValue;
use rustfft::{FftPlanner, num_complex::Complex};
use vehicle::error::point_index;
use vehicle::eusama::{EusamaPlate, EusamaSpec, Sweep};
use vehicle::road::iso8608::{Iso8608Class, Iso8608Road, Iso8608Spec};
use vehicle::road::{Road, RoadSpec};

// ---------------------------------------------------------------------------------------------
// helpers

fn build(spec: &RoadSpec) -> Box<dyn Road> {
    match spec.build() {
        Ok(road) => road,
        Err(e) => panic!("{spec:?} should be valid: {e}"),
    }
}

fn build_json(json: &str) -> Box<dyn Road> {
    build(&parse(json))
}

fn parse(json: &str) -> RoadSpec {
    match serde_json::from_str(json) {
        Ok(spec) => spec,
        Err(e) => panic!("{json} should parse: {e}"),
    }
}

/// The error `spec` must give.
fn build_err(spec: &RoadSpec) -> InvalidValue {
    match spec.build() {
        Ok(road) => panic!("{spec:?} should be rejected, built {road:?}"),
        Err(e) => e,
    }
}

fn json_err(json: &str) -> InvalidValue {
    build_err(&parse(json))
}

/// Checks the message has the field path, the value and the allowed text.
fn assert_message(e: &InvalidValue, field: &str, value: &str, allowed_part: &str) {
    let text = e.to_string();
    assert_eq!(e.field, field, "{text}");
    assert_eq!(e.value, value, "{text}");
    assert!(e.allowed.contains(allowed_part), "{text}");
    assert!(
        text.starts_with(&format!("`{field}` = {value}: allowed is ")),
        "{text}"
    );
}

fn iso(class: Iso8608Class, length_m: f64, seed: u64) -> Iso8608Road {
    match Iso8608Road::new(&Iso8608Spec {
        seed,
        ..Iso8608Spec::new(class, length_m)
    }) {
        Ok(road) => road,
        Err(e) => panic!("{e}"),
    }
}

/// Central difference of the height [–].
fn central_difference(road: &dyn Road, s: f64, delta: f64) -> f64 {
    (road.profile(s + delta).0 - road.profile(s - delta).0) / (2.0 * delta)
}

/// Checks, at `n + 1` points over [a, b] and right at `edges`, that the slope is the derivative
/// of the height and that it is continuous (C¹), to `tol` relative to `slope_scale`.
fn assert_c1(road: &dyn Road, a: f64, b: f64, n: u32, edges: &[f64], slope_scale: f64) {
    // Small enough for the O(δ h'') error at a curvature jump (C¹, not C²).
    let delta = 1e-7;
    let tol = 1e-5 * slope_scale;
    let grid = (0..=n).map(|i| a + (b - a) * f64::from(i) / f64::from(n));
    for s in grid.chain(edges.iter().copied()) {
        let (_, slope) = road.profile(s);
        let fd = central_difference(road, s, delta);
        assert!(
            (slope - fd).abs() <= tol,
            "slope {slope} vs finite difference {fd} at s = {s}"
        );
        // A jump stays as the offset shrinks; a continuous slope changes by ~2e-9 · h''.
        let (left, right) = (road.profile(s - 1e-9).1, road.profile(s + 1e-9).1);
        assert!(
            (left - right).abs() <= tol,
            "slope jumps from {left} to {right} at s = {s}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// deterministic roads: known values and continuity

#[test]
fn flat_is_level() {
    let road = build(&RoadSpec::Flat);
    for s in [0.0, 1.0, 1e6] {
        assert_eq!(road.profile(s), (0.0, 0.0));
    }
}

#[test]
fn sine_has_its_amplitude_at_a_quarter_wavelength_and_is_c1() {
    let road = build_json(r#"{"type": "sine", "amplitude_m": 0.02, "wavelength_m": 4.0}"#);
    let (h, d) = road.profile(1.0);
    assert!((h - 0.02).abs() < 1e-15 && d.abs() < 1e-15, "{h} {d}");
    let (h0, d0) = road.profile(0.0);
    assert_eq!(h0, 0.0);
    assert!((d0 - 0.02 * TAU / 4.0).abs() < 1e-15);
    assert!((road.profile(3.0).0 + 0.02).abs() < 1e-15);
    assert_c1(road.as_ref(), 0.0, 12.0, 997, &[], 0.02 * TAU / 4.0);
}

#[test]
fn cosine_bump_peaks_at_its_middle_and_is_c1() {
    let road = build_json(
        r#"{"type": "cosine_bump", "height_m": 0.08, "length_m": 0.5, "position_m": 10.0}"#,
    );
    assert_eq!(road.profile(10.25), (0.08, road.profile(10.25).1));
    assert!(road.profile(10.25).1.abs() < 1e-15);
    assert!((road.profile(10.125).0 - 0.04).abs() < 1e-15);
    assert_eq!(road.profile(9.99), (0.0, 0.0));
    assert_eq!(road.profile(10.51), (0.0, 0.0));
    let max_slope = PI * 0.08 / 0.5;
    assert!((road.profile(10.125).1 - max_slope).abs() < 1e-14);
    assert_c1(road.as_ref(), 9.5, 11.0, 1499, &[10.0, 10.5], max_slope);
}

#[test]
fn negative_cosine_bump_is_a_dip() {
    let road = build_json(
        r#"{"type": "cosine_bump", "height_m": -0.03, "length_m": 2.0, "position_m": 0.0}"#,
    );
    assert!((road.profile(1.0).0 + 0.03).abs() < 1e-15);
    assert_c1(road.as_ref(), 0.0, 2.5, 501, &[0.0, 2.0], PI * 0.03 / 2.0);
}

#[test]
fn sharp_pothole_jumps_to_its_depth_with_zero_slope() {
    let road =
        build_json(r#"{"type": "pothole", "depth_m": 0.05, "length_m": 0.4, "position_m": 5.0}"#);
    assert_eq!(road.profile(4.9999), (0.0, 0.0));
    assert_eq!(road.profile(5.0), (-0.05, 0.0));
    assert_eq!(road.profile(5.2), (-0.05, 0.0));
    assert_eq!(road.profile(5.3999), (-0.05, 0.0));
    assert_eq!(road.profile(5.4), (0.0, 0.0));
    // Slope reported 0 at and around both jumps.
    for s in [4.999_999, 5.0, 5.000_001, 5.399_999, 5.4, 5.400_001] {
        assert_eq!(road.profile(s).1, 0.0, "s = {s}");
    }
}

#[test]
fn pothole_with_edges_is_c1_with_a_flat_bottom() {
    let road = build_json(
        r#"{"type": "pothole", "depth_m": 0.05, "length_m": 0.4, "position_m": 5.0,
            "edge_m": 0.1}"#,
    );
    assert_eq!(road.profile(5.2), (-0.05, 0.0));
    assert_eq!(road.profile(5.15).0, -0.05);
    assert!((road.profile(5.05).0 + 0.025).abs() < 1e-15);
    assert!((road.profile(5.35).0 + 0.025).abs() < 1e-15);
    assert!(road.profile(5.05).1 < 0.0 && road.profile(5.35).1 > 0.0);
    assert_eq!(road.profile(4.99), (0.0, 0.0));
    assert_eq!(road.profile(5.41), (0.0, 0.0));
    let max_slope = 0.5 * 0.05 * PI / 0.1;
    assert_c1(
        road.as_ref(),
        4.8,
        5.6,
        1601,
        &[5.0, 5.1, 5.3, 5.4],
        max_slope,
    );
    // The deepest point is the depth.
    let min = (0..=4000)
        .map(|i| road.profile(4.8 + 0.8 * f64::from(i) / 4000.0).0)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(min, -0.05);
}

#[test]
fn pothole_with_edges_of_half_its_length_is_a_cosine_dip() {
    let road = build_json(
        r#"{"type": "pothole", "depth_m": 0.02, "length_m": 1.0, "position_m": 0.0,
            "edge_m": 0.5}"#,
    );
    assert!((road.profile(0.5).0 + 0.02).abs() < 1e-15);
    assert_c1(road.as_ref(), 0.0, 1.0, 333, &[0.0, 0.5, 1.0], 0.02 * PI);
}

#[test]
fn sharp_step_up_and_down() {
    let up = build_json(r#"{"type": "step", "height_m": 0.1, "position_m": 3.0}"#);
    assert_eq!(up.profile(2.9999), (0.0, 0.0));
    assert_eq!(up.profile(3.0), (0.1, 0.0));
    assert_eq!(up.profile(100.0), (0.1, 0.0));
    for s in [2.999_999, 3.0, 3.000_001] {
        assert_eq!(up.profile(s).1, 0.0, "slope 0 around the jump, s = {s}");
    }
    let down = build_json(r#"{"type": "step", "height_m": -0.12, "position_m": 3.0}"#);
    assert_eq!(down.profile(4.0), (-0.12, 0.0));
}

#[test]
fn step_with_an_edge_is_c1_and_stays_raised() {
    let road =
        build_json(r#"{"type": "step", "height_m": 0.1, "position_m": 3.0, "edge_m": 0.05}"#);
    assert!((road.profile(3.025).0 - 0.05).abs() < 1e-15);
    let (h, d) = road.profile(3.05);
    assert!((h - 0.1).abs() < 1e-15 && d.abs() < 1e-12, "{h} {d}");
    assert_eq!(road.profile(3.051), (0.1, 0.0));
    assert_eq!(road.profile(50.0), (0.1, 0.0));
    assert_c1(
        road.as_ref(),
        2.9,
        3.2,
        601,
        &[3.0, 3.05],
        0.5 * 0.1 * PI / 0.05,
    );
}

#[test]
fn ramp_rises_linearly_and_stays_with_kinks_at_its_ends() {
    let road =
        build_json(r#"{"type": "ramp", "position_m": 2.0, "length_m": 4.0, "height_m": 0.2}"#);
    assert_eq!(road.profile(1.0), (0.0, 0.0));
    assert_eq!(road.profile(2.0), (0.0, 0.05));
    assert_eq!(road.profile(4.0), (0.1, 0.05));
    assert_eq!(road.profile(6.0), (0.2, 0.0));
    assert_eq!(road.profile(60.0), (0.2, 0.0));
    assert_c1(road.as_ref(), 2.001, 5.999, 300, &[], 0.05);
    // The documented kinks.
    assert_eq!(road.profile(1.999_999).1, 0.0);
    assert_eq!(road.profile(6.000_001).1, 0.0);
    assert!((central_difference(road.as_ref(), 3.0, 1e-6) - 0.05).abs() < 1e-9);
}

#[test]
fn sequence_adds_the_heights_of_its_sections() {
    let parts = [
        r#"{"type": "sine", "amplitude_m": 0.005, "wavelength_m": 3.0}"#,
        r#"{"type": "cosine_bump", "height_m": 0.05, "length_m": 0.5, "position_m": 10.0}"#,
        r#"{"type": "step", "height_m": 0.1, "position_m": 12.0, "edge_m": 0.05}"#,
        r#"{"type": "step", "height_m": -0.1, "position_m": 12.05, "edge_m": 0.05}"#,
        r#"{"type": "pothole", "depth_m": 0.04, "length_m": 0.6, "position_m": 15.0,
            "edge_m": 0.1}"#,
        r#"{"type": "ramp", "position_m": 20.0, "length_m": 5.0, "height_m": 0.5}"#,
        r#"{"type": "sequence", "sections": [
            {"type": "cosine_bump", "height_m": 0.02, "length_m": 1.0, "position_m": 30.0}]}"#,
    ];
    let sequence = build_json(&format!(
        r#"{{"type": "sequence", "sections": [{}]}}"#,
        parts.join(",")
    ));
    let singles: Vec<Box<dyn Road>> = parts.iter().map(|p| build_json(p)).collect();
    let mut checked_nonzero = 0;
    for i in 0..=4000 {
        let s = 40.0 * f64::from(i) / 4000.0;
        let (h, d) = sequence.profile(s);
        let (hs, ds) = singles.iter().fold((0.0, 0.0), |(h, d), r| {
            let (hi, di) = r.profile(s);
            (h + hi, d + di)
        });
        assert_eq!((h, d), (hs, ds), "s = {s}");
        if singles[1..].iter().any(|r| r.profile(s).0 != 0.0) {
            checked_nonzero += 1;
        }
    }
    assert!(checked_nonzero > 1000);
    // The ramp and the nested bump on top of the sine.
    let s = 30.5;
    let sine = 0.005 * (TAU * s / 3.0).sin();
    assert!((sequence.profile(s).0 - (0.5 + 0.02 + sine)).abs() < 1e-12);
}

#[test]
fn json_round_trip_keeps_the_description() {
    let spec = parse(
        r#"{"type": "sequence", "sections": [
            {"type": "flat"},
            {"type": "pothole", "depth_m": 0.05, "length_m": 0.4, "position_m": 5.0},
            {"type": "iso8608", "class": "C", "length_m": 100.0, "seed": 3},
            {"type": "measured", "points": [[0.0, 0.0], [1.0, 0.01]]}]}"#,
    );
    let json = serde_json::to_string(&spec).unwrap_or_default();
    let back: RoadSpec = parse(&json);
    assert_eq!(back, spec);
    match &spec {
        RoadSpec::Sequence { sections } => {
            assert_eq!(
                sections[1],
                RoadSpec::Pothole {
                    depth_m: 0.05,
                    length_m: 0.4,
                    position_m: 5.0,
                    edge_m: 0.0
                }
            );
            let RoadSpec::Iso8608(iso) = &sections[2] else {
                panic!("not iso: {:?}", sections[2]);
            };
            assert_eq!(iso.waviness, 2.0);
            assert_eq!(iso.n_min_per_m, 0.011);
            assert_eq!(iso.n_max_per_m, 2.83);
            assert_eq!(iso.gd_n0_m3, None);
        }
        other => panic!("not a sequence: {other:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// measured profiles

/// Rows of a measured profile: (distance [m], height [m]).
type Points = Vec<(f64, f64)>;

/// The sampled road: h = 0.01 sin(2π s / 5) [m] and its slope.
fn sine_reference(s: f64) -> (f64, f64) {
    let (amplitude, k) = (0.01, TAU / 5.0);
    (amplitude * (k * s).sin(), amplitude * k * (k * s).cos())
}

/// `sine_reference` at 101 unevenly spaced points, about 0.2 m apart.
fn measured_sine() -> Points {
    (0..=100)
        .map(|i| {
            let s = 0.2 * f64::from(i) + 0.05 * f64::from(i).sin();
            (s, sine_reference(s).0)
        })
        .collect()
}

#[test]
fn measured_interpolates_a_sampled_sine() {
    let points = measured_sine();
    let f = sine_reference;
    let road = build(&RoadSpec::Measured {
        points: points.clone(),
    });
    let (first, last) = (points[0].0, points[100].0);
    let (mut max_h, mut max_d) = (0.0_f64, 0.0_f64);
    for i in 0..=5000 {
        let s = first + (last - first) * f64::from(i) / 5000.0;
        let (h, d) = road.profile(s);
        let (he, de) = f(s);
        max_h = max_h.max((h - he).abs());
        max_d = max_d.max((d - de).abs());
    }
    eprintln!("measured sine: max height error {max_h:.3e} m, max slope error {max_d:.3e}");
    // Linear interpolation would be off by ~1.2e-4 m (1.2 % of the amplitude) and ~15 % in
    // slope at this spacing (~25 points per wavelength). The shape-preserving interpolant
    // (PCHIP, issue 11) gives 8.4e-5 m and 11 %: its harmonic-mean slopes are first-order
    // accurate on smooth data (the unconstrained three-point cubic had 2.5e-5 m and 4 %, and
    // overshot at steps).
    assert!(max_h < 1e-2 * 0.01, "height error {max_h}");
    assert!(max_d < 0.12 * 0.01 * TAU / 5.0, "slope error {max_d}");
    // Through the points, C¹ at them.
    for &(s, h) in &points {
        assert!((road.profile(s).0 - h).abs() < 1e-15);
    }
    let knots: Vec<f64> = points[1..100].iter().map(|p| p.0).collect();
    // C¹ inside the points (the held ends are not, by design).
    assert_c1(
        road.as_ref(),
        first + 1e-3,
        last - 1e-3,
        2000,
        &knots,
        0.01 * TAU / 5.0,
    );
}

#[test]
fn measured_holds_its_end_heights_outside_the_points() {
    let road = build(&RoadSpec::Measured {
        points: vec![(1.0, 0.02), (2.0, 0.05), (4.0, -0.01)],
    });
    assert_eq!(road.profile(0.0), (0.02, 0.0));
    assert_eq!(road.profile(-5.0), (0.02, 0.0));
    assert_eq!(road.profile(4.5), (-0.01, 0.0));
    assert_eq!(road.profile(2.0).0, 0.05);
    let two = build(&RoadSpec::Measured {
        points: vec![(0.0, 0.0), (2.0, 0.1)],
    });
    let (h, d) = two.profile(1.0);
    assert!(
        (h - 0.05).abs() < 1e-15 && (d - 0.05).abs() < 1e-15,
        "two points: linear"
    );
}

#[test]
fn measured_errors_carry_the_point_index() {
    let cases: [(Points, &str, &str, &str, Option<usize>); 7] = [
        (
            vec![(0.0, 0.0), (1.0, 0.0), (0.5, 0.0)],
            "points[2].distance_m",
            "0.5",
            "> points[1].distance_m = 1 [m] (distances strictly increasing)",
            Some(2),
        ),
        (
            vec![(0.0, 0.0), (1.0, 0.0), (1.0, 0.1)],
            "points[2].distance_m",
            "1",
            "strictly increasing",
            Some(2),
        ),
        (
            vec![(0.0, 0.0), (f64::NAN, 0.0)],
            "points[1].distance_m",
            "NaN",
            "finite [m]",
            Some(1),
        ),
        (
            vec![(0.0, 0.0), (1.0, 0.0), (2.0, f64::NAN)],
            "points[2].height_m",
            "NaN",
            "finite [m]",
            Some(2),
        ),
        (
            vec![(0.0, f64::INFINITY), (1.0, 0.0)],
            "points[0].height_m",
            "inf",
            "finite [m]",
            Some(0),
        ),
        (
            vec![(0.0, 0.0)],
            "points",
            "1 point(s)",
            "at least 2 points",
            None,
        ),
        (vec![], "points", "0 point(s)", "at least 2 points", None),
    ];
    for (points, field, value, allowed, index) in cases {
        let e = build_err(&RoadSpec::Measured { points });
        assert_message(&e, field, value, allowed);
        assert_eq!(point_index(&e), index, "{e}");
    }
    // Inside a sequence the path grows, the index stays readable.
    let e = build_err(&RoadSpec::Sequence {
        sections: vec![
            RoadSpec::Flat,
            RoadSpec::Measured {
                points: vec![(0.0, 0.0), (2.0, 0.0), (1.0, 0.0)],
            },
        ],
    });
    assert_eq!(e.field, "sections[1].points[2].distance_m");
    assert_eq!(point_index(&e), Some(2));
}

// ---------------------------------------------------------------------------------------------
// ISO 8608

/// σ² = G_d(n0) n0² (1/n1 − 1/n2) for w = 2 [m²].
fn variance_w2(gd_n0: f64, n1: f64, n2: f64) -> f64 {
    gd_n0 * 0.01 * (1.0 / n1 - 1.0 / n2)
}

/// Samples `profile()` at ds = 1/(16 n_max) over the length: (samples, ds).
fn sample(road: &Iso8608Road) -> (Vec<f64>, f64) {
    let ds = 1.0 / (16.0 * road.band().1);
    let n = (road.length() / ds).floor() as usize;
    ((0..n).map(|k| road.profile(k as f64 * ds).0).collect(), ds)
}

fn sample_variance(x: &[f64]) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / x.len() as f64
}

/// One-sided periodogram [m³] at frequencies k/(N ds), k = 1 … N/2, normalised so that
/// Σ P Δn equals the variance.
fn periodogram(x: &[f64], ds: f64) -> Vec<(f64, f64)> {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<Complex<f64>> = x.iter().map(|&v| Complex::new(v - mean, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let dn = 1.0 / (n as f64 * ds);
    (1..=n / 2)
        .map(|k| {
            let scale = if 2 * k == n { 1.0 } else { 2.0 };
            (k as f64 * dn, scale * buf[k].norm_sqr() * ds / n as f64)
        })
        .collect()
}

/// Worst relative error of the band-averaged periodogram against the band-averaged G_d, over
/// the one-third-octave bands inside [2 n_min, n_max/2] (printed when `print`); also checks
/// the normalisation and returns the samples' variance.
fn psd_band_errors(road: &Iso8608Road, print: bool) -> (f64, f64) {
    let (n_min, n_max) = road.band();
    let (x, ds) = sample(road);
    let variance = sample_variance(&x);
    let psd = periodogram(&x, ds);
    let dn = psd[0].0;
    let integral: f64 = psd.iter().map(|p| p.1 * dn).sum();
    assert!((integral / variance - 1.0).abs() < 1e-9, "normalisation");

    let ratio = 2f64.powf(1.0 / 3.0);
    let mut lo = 2.0 * n_min;
    let mut worst = 0.0_f64;
    let mut bands = 0;
    if print {
        eprintln!("band [cycles/m]   bins  PSD/G_d − 1");
    }
    while lo * ratio <= n_max / 2.0 * (1.0 + 1e-12) {
        let hi = lo * ratio;
        let in_band: Vec<&(f64, f64)> = psd.iter().filter(|p| p.0 >= lo && p.0 < hi).collect();
        assert!(in_band.len() >= 10, "band {lo}–{hi} too narrow");
        let measured = in_band.iter().map(|p| p.1).sum::<f64>() / in_band.len() as f64;
        let model = in_band.iter().map(|p| road.gd(p.0)).sum::<f64>() / in_band.len() as f64;
        let error = measured / model - 1.0;
        if print {
            eprintln!("  {lo:.4}–{hi:.4}  {:5}  {error:+.4}", in_band.len());
        }
        worst = worst.max(error.abs());
        bands += 1;
        lo = hi;
    }
    assert_eq!(bands, 18);
    (worst, variance)
}

/// PSD within 10 % in every band and variance within 3 % of σ² = G_d(n0) n0² (1/n1 − 1/n2);
/// returns σ of the samples [m].
///
/// The road is 10 km long: a single realisation over 2 km puts only 12–30 periodogram bins
/// into the lowest bands, and there the band average scatters by ±10 % and more from seed to
/// seed (the estimator, not the generator: over 30 seeds the worst band is off by 13 % in the
/// median at 2 km, 2.4 % at 10 km).
fn check_iso_statistics(class: Iso8608Class) -> f64 {
    let road = iso(class, 10_000.0, 1);
    let (n_min, n_max) = road.band();
    eprintln!("class {class:?}, 10 km, seed 1:");
    let (worst, variance) = psd_band_errors(&road, true);
    assert!(
        worst < 0.10,
        "class {class:?}: PSD off by {worst:.3} in a band"
    );

    let theory = variance_w2(class.gd_n0(), n_min, n_max);
    assert!((road.variance_theory() / theory - 1.0).abs() < 1e-12);
    let sigma = variance.sqrt();
    eprintln!(
        "class {class:?}: worst band error {worst:.4}; variance sampled {variance:.5e} m², \
         theory {theory:.5e} m² ({:+.4}), Σ A²/2 {:.5e} m²; σ = {:.3} mm (theory {:.3} mm)",
        variance / theory - 1.0,
        road.variance_components(),
        sigma * 1e3,
        theory.sqrt() * 1e3
    );
    assert!(
        (variance / theory - 1.0).abs() < 0.03,
        "variance {variance} vs {theory}"
    );
    sigma
}

#[test]
fn iso_class_a_matches_its_psd_and_variance() {
    let sigma = check_iso_statistics(Iso8608Class::A);
    // standards.md: about 3.8 mm over 0.011–2.83 cycles/m.
    assert!((variance_w2(16e-6, 0.011, 2.83).sqrt() - 3.8e-3).abs() < 0.01e-3);
    assert!((sigma - 3.8e-3).abs() < 0.06e-3, "σ = {sigma}");
}

#[test]
fn iso_class_c_matches_its_psd_and_variance() {
    let sigma = check_iso_statistics(Iso8608Class::C);
    // standards.md: about 15.2 mm over 0.011–2.83 cycles/m.
    assert!((variance_w2(256e-6, 0.011, 2.83).sqrt() - 15.2e-3).abs() < 0.05e-3);
    assert!((sigma - 15.2e-3).abs() < 0.23e-3, "σ = {sigma}");
}

/// The 2 km road of the brief: variance within 3 % (the PSD bands are too noisy there for a
/// 10 % check, see `check_iso_statistics`); the band errors are printed.
#[test]
fn iso_2_km_road_has_the_class_variance() {
    for class in [Iso8608Class::A, Iso8608Class::C] {
        let road = iso(class, 2000.0, 1);
        eprintln!("class {class:?}, 2 km, seed 1:");
        let (worst, variance) = psd_band_errors(&road, true);
        let theory = variance_w2(class.gd_n0(), 0.011, 2.83);
        eprintln!(
            "class {class:?} 2 km: worst band error {worst:.4}, variance {:+.4}, σ = {:.3} mm",
            variance / theory - 1.0,
            variance.sqrt() * 1e3
        );
        assert!((variance / theory - 1.0).abs() < 0.03, "{class:?}");
    }
}

/// The PSD check holds for other seeds too (slow in a debug build:
/// `cargo test --release -- --ignored`).
#[test]
#[ignore = "20 roads of 10 km; run with --release -- --ignored"]
fn iso_psd_holds_for_many_seeds() {
    let mut worst_all = Vec::new();
    for seed in 1..=20 {
        let road = iso(Iso8608Class::C, 10_000.0, seed);
        let (worst, variance) = psd_band_errors(&road, false);
        let theory = road.variance_theory();
        assert!(worst < 0.10, "seed {seed}: band error {worst}");
        assert!((variance / theory - 1.0).abs() < 0.03, "seed {seed}");
        worst_all.push(worst);
    }
    eprintln!("worst band error per seed: {worst_all:.3?}");
}

#[test]
fn iso_class_values_are_the_geometric_means() {
    let expected = [
        16e-6, 64e-6, 256e-6, 1024e-6, 4096e-6, 16384e-6, 65536e-6, 262144e-6,
    ];
    for (class, g) in Iso8608Class::ALL.iter().zip(expected) {
        assert_eq!(class.gd_n0(), g, "{class:?}");
    }
    let road = iso(Iso8608Class::B, 100.0, 0);
    assert_eq!(road.gd(0.1), 64e-6);
    assert!(
        (road.gd(0.2) - 16e-6).abs() < 1e-20,
        "w = 2: ×1/4 per octave"
    );
}

#[test]
fn iso_variance_theory_is_exact_for_any_waviness() {
    let (n1, n2, g) = (0.05, 3.0, 1e-4);
    for w in [0.5, 1.0, 1.0 + 1e-12, 1.5, 2.0, 3.0] {
        let road = match Iso8608Road::new(&Iso8608Spec {
            class: None,
            gd_n0_m3: Some(g),
            waviness: w,
            n_min_per_m: n1,
            n_max_per_m: n2,
            length_m: 500.0,
            seed: 0,
        }) {
            Ok(r) => r,
            Err(e) => panic!("{e}"),
        };
        let exact = if (w - 1.0).abs() < 1e-9 {
            g * 0.1 * (n2 / n1).ln()
        } else {
            g * 0.1f64.powf(w) * (n2.powf(1.0 - w) - n1.powf(1.0 - w)) / (1.0 - w)
        };
        let v = road.variance_theory();
        assert!((v / exact - 1.0).abs() < 1e-9, "w = {w}: {v} vs {exact}");
        // The sum of the cosines has (close to) the same variance: midpoint rule.
        assert!(
            (road.variance_components() / v - 1.0).abs() < 0.01,
            "w = {w}"
        );
    }
}

#[test]
fn iso_component_count_fills_the_band() {
    let road = iso(Iso8608Class::C, 2000.0, 1);
    assert_eq!(road.components(), 5638, "ceil((2.83 − 0.011) · 2000)");
    assert!(road.grid_spacing() <= 1.0 / (16.0 * 2.83));
    let short = iso(Iso8608Class::C, 0.1, 1);
    assert_eq!(short.components(), 1);
}

#[test]
fn iso_same_seed_is_bit_identical_and_another_seed_differs() {
    let a = iso(Iso8608Class::C, 500.0, 42);
    let b = iso(Iso8608Class::C, 500.0, 42);
    let c = iso(Iso8608Class::C, 500.0, 43);
    let sigma = a.variance_theory().sqrt();
    let mut max_difference = 0.0_f64;
    for i in 0..20_000 {
        let s = 500.0 * f64::from(i) / 20_000.0 + 1e-3;
        let (ha, da) = a.profile(s);
        let (hb, db) = b.profile(s);
        assert_eq!(ha.to_bits(), hb.to_bits(), "s = {s}");
        assert_eq!(da.to_bits(), db.to_bits(), "s = {s}");
        assert_eq!(a.exact(s).0.to_bits(), b.exact(s).0.to_bits());
        max_difference = max_difference.max((ha - c.profile(s).0).abs());
    }
    assert!(
        max_difference > sigma,
        "seeds 42 and 43 give nearly the same road"
    );
}

/// Golden values: the profile must not change across platforms, toolchains or refactorings
/// (phases from ChaCha8 via `seed_from_u64`, libm trigonometry, the in-crate FFT, the f32
/// table).
#[test]
fn iso_profile_golden_values() {
    let road = iso(Iso8608Class::C, 200.0, 1);
    let got: Vec<u64> = GOLDEN_S
        .iter()
        .map(|&s| road.profile(s).0.to_bits())
        .collect();
    eprintln!("golden: {got:#018x?}");
    let expected: [u64; 5] = GOLDEN;
    assert_eq!(got, expected);
}

/// The golden values before the table was stored in f32 (f64 table, one length-K FFT) differ
/// from today's by the f32 rounding of the table only. The interpolated height is
/// `h00 y0 + h01 y1 + ds (h10 d0 + h11 d1)` with `h00, h01 >= 0`, `h00 + h01 = 1` and
/// `|h10| + |h11| <= 4/27 + 4/27 < 0.3` on [0, 1], and rounding moves each table value by at
/// most 2^−24 of itself, so the change is at most `2^−24 (max |y| + 0.3 ds max |d|)` (plus the
/// f64 round-off of the synthesis, 1e-12 σ here).
#[test]
fn iso_f32_table_moves_the_former_golden_values_by_the_rounding_only() {
    let road = iso(Iso8608Class::C, 200.0, 1);
    let (heights, slopes) = road.table();
    let max_abs = |x: &[f32]| x.iter().map(|v| f64::from(v.abs())).fold(0.0, f64::max);
    let rounding = 2f64.powi(-24)
        * (max_abs(heights) + 0.3 * road.grid_spacing() * max_abs(slopes))
        + 1e-12 * road.variance_theory().sqrt();
    for (&s, bits) in GOLDEN_S.iter().zip(GOLDEN_F64_TABLE) {
        let (before, now) = (f64::from_bits(bits), road.profile(s).0);
        eprintln!(
            "s = {s}: {now:+.9e} m, f64 table {before:+.9e} m, change {:.1e} m",
            now - before
        );
        assert!(
            (now - before).abs() <= rounding,
            "s = {s}: {now} vs {before}"
        );
    }
    // the bound is tight enough to mean something: well below the interpolation error
    assert!(rounding < 1e-6 * road.variance_theory().sqrt());
}

/// Distances [m] of the golden values.
const GOLDEN_S: [f64; 5] = [0.0, 0.37, 50.0, 123.456, 200.0];

const GOLDEN: [u64; 5] = [
    0xbf83_d4d0_c000_0000,
    0xbf7b_7820_08bd_078d,
    0x3f88_6c6d_c85f_4e29,
    0xbf80_394e_18a5_ea3e,
    0x3f94_42d2_02d7_bf77,
];

/// The golden values of the f64 table (commits up to 77265f1).
const GOLDEN_F64_TABLE: [u64; 5] = [
    0xbf83_d4d0_c9db_85b0,
    0xbf7b_7820_0aff_3bec,
    0x3f88_6c6d_cd83_4493,
    0xbf80_394e_1ff8_f0cd,
    0x3f94_42d2_09c7_527a,
];

#[test]
fn iso_interpolation_agrees_with_the_direct_sum() {
    for class in [Iso8608Class::A, Iso8608Class::C] {
        let road = iso(class, 2000.0, 1);
        let sigma = road.variance_theory().sqrt();
        let ds = road.grid_spacing();
        let (mut max_h, mut max_d, mut slope_sq) = (0.0_f64, 0.0_f64, 0.0);
        let n = 3000;
        for i in 0..n {
            // Spread over the road and over the grid cell (golden-ratio sequence).
            let u = (f64::from(i) * 0.618_033_988_749_895).fract();
            let cell = (f64::from(i) * 2000.0 / f64::from(n) / ds).floor();
            let s = ((cell + u) * ds).min(2000.0);
            let (h, d) = road.profile(s);
            let (he, de) = road.exact(s);
            max_h = max_h.max((h - he).abs());
            max_d = max_d.max((d - de).abs());
            slope_sq += de * de;
        }
        let slope_rms = (slope_sq / f64::from(n)).sqrt();
        eprintln!(
            "class {class:?}: |profile − exact| ≤ {:.2e} σ, slope ≤ {:.2e} of its RMS {slope_rms:.3e}",
            max_h / sigma,
            max_d / slope_rms
        );
        assert!(max_h < 1e-4 * sigma, "height {max_h} vs σ {sigma}");
        assert!(max_d < 1e-3 * slope_rms, "slope {max_d} vs RMS {slope_rms}");
    }
}

#[test]
fn iso_slopes_match_finite_differences() {
    let road = iso(Iso8608Class::C, 300.0, 5);
    let mut slope_sq = 0.0;
    let mut worst = 0.0_f64;
    let n = 5000;
    for i in 0..n {
        let s = 1.0 + 298.0 * f64::from(i) / f64::from(n) + 1e-4 * f64::from(i % 7);
        let (_, d) = road.profile(s);
        let fd = central_difference(&road, s, 1e-6);
        slope_sq += d * d;
        worst = worst.max((d - fd).abs());
        // The direct sum too.
        let fd_exact = (road.exact(s + 1e-6).0 - road.exact(s - 1e-6).0) / 2e-6;
        assert!((road.exact(s).1 - fd_exact).abs() < 1e-6, "s = {s}");
    }
    let rms = (slope_sq / f64::from(n)).sqrt();
    assert!(
        worst < 1e-6 * rms.max(1e-3),
        "worst {worst}, RMS slope {rms}"
    );
    // C¹ across grid points.
    let ds = road.grid_spacing();
    let knots: Vec<f64> = (100..110).map(|k| f64::from(k) * ds).collect();
    assert_c1(&road, 10.0, 11.0, 50, &knots, rms);
}

#[test]
fn iso_holds_its_end_heights_outside_the_road() {
    let road = iso(Iso8608Class::D, 100.0, 9);
    let (h_end, d_end) = road.profile(100.0);
    assert!(d_end != 0.0);
    assert_eq!(road.profile(100.000_001), (h_end, 0.0));
    assert_eq!(road.profile(1e9), (h_end, 0.0));
    assert_eq!(road.profile(-1.0), (road.profile(0.0).0, 0.0));
    // s = 0 is a grid point: the table's f32 height, the direct sum rounded to f32 (within
    // 2^−24 of it, plus the f64 round-off)
    let exact = road.exact(0.0).0;
    assert!((road.profile(0.0).0 - exact).abs() <= 2f64.powi(-24) * exact.abs() + 1e-15);
    assert!(road.profile(f64::NAN).0.is_nan());
}

#[test]
fn iso_in_a_sequence_adds_to_a_bump() {
    let iso_spec = Iso8608Spec {
        seed: 2,
        ..Iso8608Spec::new(Iso8608Class::B, 100.0)
    };
    let rough = build(&RoadSpec::Iso8608(iso_spec.clone()));
    let both = build(&RoadSpec::Sequence {
        sections: vec![
            RoadSpec::Iso8608(iso_spec),
            RoadSpec::CosineBump {
                height_m: 0.05,
                length_m: 1.0,
                position_m: 50.0,
            },
        ],
    });
    assert_eq!(both.profile(50.5).0, rough.profile(50.5).0 + 0.05);
    assert_eq!(both.profile(20.0), rough.profile(20.0));
}

// ---------------------------------------------------------------------------------------------
// EUSAMA plate

fn plate(sweep: Sweep) -> EusamaPlate {
    match EusamaPlate::new(&EusamaSpec {
        sweep,
        ..EusamaSpec::default()
    }) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn eusama_defaults() {
    let spec: EusamaSpec = serde_json::from_str("{}").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(spec, EusamaSpec::default());
    assert_eq!(
        (
            spec.amplitude_m,
            spec.f_start_hz,
            spec.f_end_hz,
            spec.duration_s,
            spec.sweep
        ),
        (3e-3, 25.0, 2.0, 20.0, Sweep::Linear)
    );
    let spec: EusamaSpec = serde_json::from_str(r#"{"sweep": "exponential", "f_end_hz": 5.0}"#)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(spec.sweep, Sweep::Exponential);
    assert_eq!(spec.f_end_hz, 5.0);
}

#[test]
fn eusama_frequency_runs_from_start_to_end() {
    for (sweep, middle) in [(Sweep::Linear, 13.5), (Sweep::Exponential, 50f64.sqrt())] {
        let p = plate(sweep);
        assert_eq!(p.duration(), 20.0);
        assert_eq!(p.frequency(0.0), 25.0, "{sweep:?}");
        assert!((p.frequency(20.0) - 2.0).abs() < 1e-12, "{sweep:?}");
        assert!((p.frequency(10.0) - middle).abs() < 1e-12, "{sweep:?}");
        assert_eq!(p.frequency(-1.0), 25.0);
        assert_eq!(p.frequency(20.5), 0.0, "stopped");
        for i in 0..2000 {
            let t = 20.0 * f64::from(i) / 2000.0;
            assert!(p.frequency(t + 0.01) < p.frequency(t), "{sweep:?} t = {t}");
        }
    }
}

/// Times [s] where z changes sign inside (0, T), refined by bisection.
fn zero_crossings(p: &EusamaPlate) -> Vec<f64> {
    let dt = 1e-3;
    let z = |t: f64| p.position(t).0;
    let steps = (p.duration() / dt).round() as u32;
    let mut out = Vec::new();
    for i in 1..=steps {
        let (mut a, mut b) = (f64::from(i - 1) * dt, f64::from(i) * dt);
        if i == 1 {
            a = 1e-9; // skip the crossing at t = 0
        }
        if i == steps {
            b -= 1e-9; // and one at exactly t = T
        }
        if z(a).signum() == z(b).signum() {
            continue;
        }
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if z(m).signum() == z(a).signum() {
                a = m;
            } else {
                b = m;
            }
        }
        out.push(0.5 * (a + b));
    }
    out
}

#[test]
fn eusama_zero_crossings_follow_the_frequency() {
    for sweep in [Sweep::Linear, Sweep::Exponential] {
        let p = plate(sweep);
        let mut crossings = vec![0.0];
        crossings.extend(zero_crossings(&p));
        // Half-cycles: φ(T)/π; linear: 2 · (25 + 2)/2 · 20 = 540, the last at t = T.
        if sweep == Sweep::Linear {
            assert_eq!(
                crossings.len(),
                1 + 539,
                "t = 0 and the crossings inside (0, T)"
            );
        }
        let mut worst = 0.0_f64;
        let mut measured = Vec::new();
        for w in crossings.windows(2) {
            let f = 0.5 / (w[1] - w[0]);
            let t_mid = 0.5 * (w[0] + w[1]);
            let error = f / p.frequency(t_mid) - 1.0;
            worst = worst.max(error.abs());
            measured.push((t_mid, f));
        }
        // Fit the law to the measured frequencies (f linear in t, or ln f linear in t) and
        // read its ends.
        let y: Vec<f64> = measured
            .iter()
            .map(|&(_, f)| if sweep == Sweep::Linear { f } else { f.ln() })
            .collect();
        let n = y.len() as f64;
        let t_mean = measured.iter().map(|m| m.0).sum::<f64>() / n;
        let y_mean = y.iter().sum::<f64>() / n;
        let (mut sxy, mut sxx) = (0.0, 0.0);
        for (m, yi) in measured.iter().zip(&y) {
            sxy += (m.0 - t_mean) * (yi - y_mean);
            sxx += (m.0 - t_mean) * (m.0 - t_mean);
        }
        let at = |t: f64| {
            let v = y_mean + sxy / sxx * (t - t_mean);
            if sweep == Sweep::Linear { v } else { v.exp() }
        };
        let (f_start, f_end) = (at(0.0), at(20.0));
        eprintln!(
            "{sweep:?}: {} half-cycles inside (0, T); fitted from zero crossings: \
             f(0) = {f_start:.4} Hz, f(T) = {f_end:.4} Hz; worst deviation of a half-cycle \
             from frequency() {worst:.2e}",
            measured.len()
        );
        assert!(worst < 2e-3, "{sweep:?}: {worst}");
        assert!((f_start - 25.0).abs() < 0.02, "{sweep:?}: f(0) = {f_start}");
        assert!((f_end - 2.0).abs() < 0.02, "{sweep:?}: f(T) = {f_end}");
    }
}

#[test]
fn eusama_velocity_and_acceleration_match_finite_differences() {
    for sweep in [Sweep::Linear, Sweep::Exponential] {
        let p = plate(sweep);
        let h = 1e-6;
        let v_scale = TAU * 25.0 * 3e-3;
        let a_scale = v_scale * TAU * 25.0;
        for i in 0..=4000 {
            let t = -0.5 + 20.4 * f64::from(i) / 4000.0;
            let (z, v, a) = p.position(t);
            assert!(z.abs() <= 3e-3 * (1.0 + 1e-12));
            let fv = (p.position(t + h).0 - p.position(t - h).0) / (2.0 * h);
            let fa = (p.position(t + h).1 - p.position(t - h).1) / (2.0 * h);
            assert!(
                (v - fv).abs() < 1e-6 * v_scale,
                "{sweep:?} t = {t}: {v} vs {fv}"
            );
            assert!(
                (a - fa).abs() < 1e-5 * a_scale,
                "{sweep:?} t = {t}: {a} vs {fa}"
            );
        }
    }
}

#[test]
fn eusama_plate_starts_at_zero_and_stops_after_the_sweep() {
    let p = plate(Sweep::Linear);
    let (z0, v0, _) = p.position(0.0);
    assert_eq!(z0, 0.0);
    assert!((v0 - TAU * 25.0 * 3e-3).abs() < 1e-15);
    let (z_end, _, _) = p.position(20.0);
    assert_eq!(p.position(20.001), (z_end, 0.0, 0.0));
    assert_eq!(p.position(1e6), (z_end, 0.0, 0.0));
}

#[test]
fn eusama_rejects_bad_settings() {
    let base = EusamaSpec::default();
    let cases = [
        (
            EusamaSpec {
                amplitude_m: 0.0,
                ..base.clone()
            },
            "amplitude_m",
            "0",
            "finite and > 0 [m]",
        ),
        (
            EusamaSpec {
                f_start_hz: -25.0,
                ..base.clone()
            },
            "f_start_hz",
            "-25",
            "finite and > 0 [Hz]",
        ),
        (
            EusamaSpec {
                f_end_hz: f64::NAN,
                ..base.clone()
            },
            "f_end_hz",
            "NaN",
            "finite and > 0 [Hz]",
        ),
        (
            EusamaSpec {
                duration_s: f64::INFINITY,
                ..base.clone()
            },
            "duration_s",
            "inf",
            "finite and > 0 [s]",
        ),
    ];
    for (spec, field, value, allowed) in cases {
        match EusamaPlate::new(&spec) {
            Ok(p) => panic!("{spec:?} accepted: {p:?}"),
            Err(e) => assert_message(&e, field, value, allowed),
        }
    }
    let e = serde_json::from_str::<EusamaSpec>(r#"{"stroke_mm": 6}"#)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("unknown field `stroke_mm`"), "{e}");
    let e = serde_json::from_str::<EusamaSpec>(r#"{"sweep": "log"}"#)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        e.contains("unknown variant `log`") && e.contains("exponential"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------------
// validation messages

#[test]
fn every_field_rule_names_the_field_value_and_allowed_range() {
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            r#"{"type": "sine", "amplitude_m": 0.0, "wavelength_m": 1.0}"#,
            "amplitude_m",
            "0",
            "finite and > 0 [m]",
        ),
        (
            r#"{"type": "sine", "amplitude_m": 0.01, "wavelength_m": -2.0}"#,
            "wavelength_m",
            "-2",
            "finite and > 0 [m]",
        ),
        (
            r#"{"type": "cosine_bump", "height_m": 0.0, "length_m": 1.0, "position_m": 0.0}"#,
            "height_m",
            "0",
            "finite and non-zero [m] (either sign)",
        ),
        (
            r#"{"type": "cosine_bump", "height_m": 0.1, "length_m": 0.0, "position_m": 0.0}"#,
            "length_m",
            "0",
            "finite and > 0 [m]",
        ),
        (
            r#"{"type": "cosine_bump", "height_m": 0.1, "length_m": 1.0, "position_m": -1.5}"#,
            "position_m",
            "-1.5",
            "finite and >= 0 [m]",
        ),
        (
            r#"{"type": "pothole", "depth_m": -0.1, "length_m": 1.0, "position_m": 0.0}"#,
            "depth_m",
            "-0.1",
            "finite and > 0 [m]",
        ),
        (
            r#"{"type": "pothole", "depth_m": 0.1, "length_m": -1.0, "position_m": 0.0}"#,
            "length_m",
            "-1",
            "finite and > 0 [m]",
        ),
        (
            r#"{"type": "pothole", "depth_m": 0.1, "length_m": 1.0, "position_m": 0.0,
                "edge_m": 0.6}"#,
            "edge_m",
            "0.6",
            "<= length_m / 2 = 0.5 [m]",
        ),
        (
            r#"{"type": "pothole", "depth_m": 0.1, "length_m": 1.0, "position_m": 0.0,
                "edge_m": -0.1}"#,
            "edge_m",
            "-0.1",
            "finite and >= 0 [m]",
        ),
        (
            r#"{"type": "step", "height_m": 0.0, "position_m": 1.0}"#,
            "height_m",
            "0",
            "non-zero",
        ),
        (
            r#"{"type": "step", "height_m": 0.1, "position_m": -1.0}"#,
            "position_m",
            "-1",
            "finite and >= 0 [m]",
        ),
        (
            r#"{"type": "step", "height_m": 0.1, "position_m": 1.0, "edge_m": -0.01}"#,
            "edge_m",
            "-0.01",
            "finite and >= 0 [m]",
        ),
        (
            r#"{"type": "ramp", "position_m": 1.0, "length_m": 0.0, "height_m": 0.1}"#,
            "length_m",
            "0",
            "finite and > 0 [m]",
        ),
        (
            r#"{"type": "ramp", "position_m": 1.0, "length_m": 2.0, "height_m": 0.0}"#,
            "height_m",
            "0",
            "non-zero",
        ),
        (
            r#"{"type": "ramp", "position_m": -3.0, "length_m": 2.0, "height_m": 0.1}"#,
            "position_m",
            "-3",
            "finite and >= 0 [m]",
        ),
        (
            r#"{"type": "sequence", "sections": []}"#,
            "sections",
            "[] (no sections)",
            "at least one section",
        ),
        (
            r#"{"type": "iso8608", "length_m": 100.0}"#,
            "class",
            "missing (and no gd_n0_m3)",
            "exactly one of `class`",
        ),
        (
            r#"{"type": "iso8608", "class": "C", "gd_n0_m3": 2.56e-4, "length_m": 100.0}"#,
            "gd_n0_m3",
            "0.000256 together with class = \"C\"",
            "exactly one of `class` (\"A\" … \"H\") and `gd_n0_m3`",
        ),
        (
            r#"{"type": "iso8608", "gd_n0_m3": -1e-6, "length_m": 100.0}"#,
            "gd_n0_m3",
            "-0.000001",
            "finite and > 0 [m³]",
        ),
        (
            r#"{"type": "iso8608", "class": "A", "waviness": 0.0, "length_m": 100.0}"#,
            "waviness",
            "0",
            "finite and > 0 [–]",
        ),
        (
            r#"{"type": "iso8608", "class": "A", "n_min_per_m": 0.0, "length_m": 100.0}"#,
            "n_min_per_m",
            "0",
            "finite and > 0 [cycles/m]",
        ),
        (
            r#"{"type": "iso8608", "class": "A", "n_min_per_m": 3.0, "length_m": 100.0}"#,
            "n_max_per_m",
            "2.83",
            "finite and > n_min_per_m = 3 [cycles/m]",
        ),
        (
            r#"{"type": "iso8608", "class": "A", "length_m": 0.0}"#,
            "length_m",
            "0",
            "finite and > 0 [m]",
        ),
        (
            r#"{"type": "iso8608", "class": "A", "length_m": 1e6}"#,
            "length_m",
            "1000000",
            "<= about 741043 [m] with n_max_per_m = 2.83 (the interpolation table",
        ),
    ];
    for &(json, field, value, allowed) in cases {
        let e = json_err(json);
        assert_message(&e, field, value, allowed);
        // The same inside a sequence, with the path.
        let nested = json_err(&format!(
            r#"{{"type": "sequence", "sections": [{{"type": "flat"}}, {{"type": "flat"}}, {json}]}}"#
        ));
        assert_message(&nested, &format!("sections[2].{field}"), value, allowed);
    }
}

#[test]
fn error_text_reads_as_documented() {
    let e = json_err(
        r#"{"type": "sequence", "sections": [{"type": "flat"}, {"type": "flat"},
            {"type": "pothole", "depth_m": -0.1, "length_m": 1.0, "position_m": 0.0}]}"#,
    );
    assert_eq!(
        e.to_string(),
        "`sections[2].depth_m` = -0.1: allowed is finite and > 0 [m]"
    );
}

#[test]
fn non_finite_values_are_rejected_without_panics() {
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    for x in bad {
        let specs = [
            RoadSpec::Sine {
                amplitude_m: x,
                wavelength_m: 1.0,
            },
            RoadSpec::Sine {
                amplitude_m: 0.1,
                wavelength_m: x,
            },
            RoadSpec::CosineBump {
                height_m: x,
                length_m: 1.0,
                position_m: 0.0,
            },
            RoadSpec::CosineBump {
                height_m: 0.1,
                length_m: 1.0,
                position_m: x,
            },
            RoadSpec::Pothole {
                depth_m: 0.1,
                length_m: x,
                position_m: 0.0,
                edge_m: 0.0,
            },
            RoadSpec::Pothole {
                depth_m: 0.1,
                length_m: 1.0,
                position_m: 0.0,
                edge_m: x,
            },
            RoadSpec::Step {
                height_m: x,
                position_m: 0.0,
                edge_m: 0.0,
            },
            RoadSpec::Ramp {
                position_m: 0.0,
                length_m: 1.0,
                height_m: x,
            },
            RoadSpec::Iso8608(Iso8608Spec {
                n_max_per_m: x,
                ..Iso8608Spec::new(Iso8608Class::A, 10.0)
            }),
            RoadSpec::Iso8608(Iso8608Spec {
                length_m: x,
                ..Iso8608Spec::new(Iso8608Class::A, 10.0)
            }),
            RoadSpec::Iso8608(Iso8608Spec {
                class: None,
                gd_n0_m3: Some(x),
                ..Iso8608Spec::new(Iso8608Class::A, 10.0)
            }),
        ];
        for spec in specs {
            let e = build_err(&spec);
            assert_eq!(e.value, x.to_string(), "{e}");
            assert!(e.allowed.starts_with("finite"), "{e}");
        }
    }
}

#[test]
fn nan_distance_gives_nan_never_a_panic() {
    let specs = [
        r#"{"type": "flat"}"#,
        r#"{"type": "sine", "amplitude_m": 0.01, "wavelength_m": 1.0}"#,
        r#"{"type": "cosine_bump", "height_m": 0.1, "length_m": 1.0, "position_m": 0.0}"#,
        r#"{"type": "pothole", "depth_m": 0.1, "length_m": 1.0, "position_m": 0.0}"#,
        r#"{"type": "pothole", "depth_m": 0.1, "length_m": 1.0, "position_m": 0.0, "edge_m": 0.1}"#,
        r#"{"type": "step", "height_m": 0.1, "position_m": 0.0}"#,
        r#"{"type": "ramp", "position_m": 0.0, "length_m": 1.0, "height_m": 0.1}"#,
        r#"{"type": "iso8608", "class": "E", "length_m": 10.0}"#,
        r#"{"type": "measured", "points": [[0.0, 0.0], [1.0, 0.1], [2.0, 0.0]]}"#,
    ];
    for json in specs {
        let road = build_json(json);
        let (h, d) = road.profile(f64::NAN);
        assert!(h.is_nan() && d.is_nan(), "{json}");
        for s in [f64::INFINITY, f64::NEG_INFINITY, -1e300, 1e300] {
            let _ = road.profile(s);
        }
    }
}

#[test]
fn overlapping_features_in_a_sequence_name_both_sections() {
    let e = json_err(
        r#"{"type": "sequence", "sections": [
            {"type": "cosine_bump", "height_m": 0.05, "length_m": 2.0, "position_m": 10.0},
            {"type": "sine", "amplitude_m": 0.01, "wavelength_m": 3.0},
            {"type": "pothole", "depth_m": 0.05, "length_m": 1.0, "position_m": 11.5}]}"#,
    );
    assert_eq!(
        e.to_string(),
        "`sections[2]` = a feature occupying [11.5 m, 12.5 m]: allowed is no \
         overlap with sections[0], which occupies [10 m, 12 m] (features in a sequence must \
         not overlap; touching is fine)"
    );
    // A sharp step inside a ramp.
    let e = json_err(
        r#"{"type": "sequence", "sections": [
            {"type": "ramp", "position_m": 0.0, "length_m": 5.0, "height_m": 0.1},
            {"type": "step", "height_m": 0.1, "position_m": 2.0}]}"#,
    );
    assert_eq!(e.field, "sections[1]");
    assert!(
        e.allowed.contains("sections[0], which occupies [0 m, 5 m]"),
        "{e}"
    );
    // Two edged steps whose transitions overlap.
    let e = json_err(
        r#"{"type": "sequence", "sections": [
            {"type": "step", "height_m": 0.1, "position_m": 2.0, "edge_m": 0.1},
            {"type": "step", "height_m": 0.1, "position_m": 2.05, "edge_m": 0.1}]}"#,
    );
    assert_eq!(e.field, "sections[1]");
    assert!(
        e.value.contains("[2.05 m, 2.15 m]") && e.allowed.contains("[2 m, 2.1 m]"),
        "{e}"
    );
    // Two sharp steps at the same place.
    let e = json_err(
        r#"{"type": "sequence", "sections": [
            {"type": "step", "height_m": 0.1, "position_m": 2.0},
            {"type": "step", "height_m": 0.1, "position_m": 2.0}]}"#,
    );
    assert_eq!(e.field, "sections[1]");
    // Across nesting, with the full paths.
    let e = json_err(
        r#"{"type": "sequence", "sections": [
            {"type": "cosine_bump", "height_m": 0.05, "length_m": 2.0, "position_m": 10.0},
            {"type": "sequence", "sections": [
                {"type": "flat"},
                {"type": "ramp", "position_m": 11.0, "length_m": 1.0, "height_m": 0.1}]}]}"#,
    );
    assert_eq!(e.field, "sections[1].sections[1]");
    assert!(e.allowed.contains("no overlap with sections[0],"), "{e}");
}

#[test]
fn touching_features_and_steps_in_a_row_are_fine() {
    let road = build_json(
        r#"{"type": "sequence", "sections": [
            {"type": "cosine_bump", "height_m": 0.05, "length_m": 0.1, "position_m": 10.0},
            {"type": "cosine_bump", "height_m": 0.05, "length_m": 0.1, "position_m": 10.1},
            {"type": "step", "height_m": 0.1, "position_m": 10.2},
            {"type": "step", "height_m": 0.1, "position_m": 10.3, "edge_m": 0.1},
            {"type": "step", "height_m": -0.2, "position_m": 10.4, "edge_m": 0.1},
            {"type": "ramp", "position_m": 10.5, "length_m": 1.0, "height_m": 0.1}]}"#,
    );
    assert!((road.profile(10.35).0 - 0.15).abs() < 1e-12);
    assert!((road.profile(12.0).0 - 0.1).abs() < 1e-12);
}

#[test]
fn serde_errors_name_the_unknown_class_and_field() {
    let e =
        serde_json::from_str::<RoadSpec>(r#"{"type": "iso8608", "class": "Z", "length_m": 100.0}"#)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
    assert!(
        e.contains("unknown variant `Z`, expected one of `A`, `B`, `C`, `D`, `E`, `F`, `G`, `H`"),
        "{e}"
    );
    let e = serde_json::from_str::<RoadSpec>(
        r#"{"type": "cosine_bump", "height_m": 0.1, "length_m": 1.0, "position_m": 0.0,
            "hight_m": 0.1}"#,
    )
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(e.contains("unknown field `hight_m`"), "{e}");
    let e = serde_json::from_str::<RoadSpec>(
        r#"{"type": "iso8608", "class": "A", "length_m": 100.0, "lenght_m": 5.0}"#,
    )
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(e.contains("unknown field `lenght_m`"), "{e}");
    let e = serde_json::from_str::<RoadSpec>(r#"{"type": "speed_bump"}"#)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("unknown variant `speed_bump`"), "{e}");
    let e = serde_json::from_str::<RoadSpec>(r#"{"type": "ramp", "position_m": 0.0}"#)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("missing field `length_m`"), "{e}");
}

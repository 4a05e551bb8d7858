//! The ISO 8608 road's checks: the synthesis (FFT, polyphase and direct sums agree), its table
//! against the direct sum, the seed, the plan's grid and a cancelled synthesis.

use super::*;

#[test]
fn fft_matches_the_direct_dft() {
    let n = 16;
    let x: Vec<(f64, f64)> = (0..n)
        .map(|j| (f64::from(j).sin() + 0.3, f64::from(j * j % 7) - 2.0))
        .collect();
    let twiddles: Vec<(f64, f64)> = (0..n / 2)
        .map(|j| {
            let a = TAU * f64::from(j) / f64::from(n);
            (a.cos(), a.sin())
        })
        .collect();
    let (mut re, mut im): (Vec<f64>, Vec<f64>) = x.iter().copied().unzip();
    assert!(inverse_dft(&mut re, &mut im, &twiddles, &Cancel::never()));
    for k in 0..n {
        let (mut sr, mut si) = (0.0, 0.0);
        for (j, &(xr, xi)) in x.iter().enumerate() {
            let a = TAU * f64::from(k) * j as f64 / 16.0;
            sr += xr * a.cos() - xi * a.sin();
            si += xr * a.sin() + xi * a.cos();
        }
        assert!((re[k as usize] - sr).abs() < 1e-12, "k = {k}");
        assert!((im[k as usize] - si).abs() < 1e-12, "k = {k}");
    }
}

/// Rounding an f64 to the nearest f32 moves it by at most half an ulp of f32, 2^−24 of its
/// magnitude (normal range; the table's values are far above f32's subnormals).
const F32_ROUNDING: f64 = 1.0 / 16_777_216.0;

/// Round-off of one FFT evaluation of the sum against another (the polyphase one and a
/// single length-K FFT), relative to σ (heights) or to the RMS slope (slopes): measured
/// ≤ 2e-15 (`polyphase_agrees_with_the_full_length_fft` prints it), bounded with margin.
const FFT_ROUND_OFF: f64 = 1e-13;

/// Round-off of the f64 synthesis against the direct sum, relative to σ or to the RMS slope,
/// for a band up to `n_max` [cycles/m] on a road of `length` [m]. The direct sum is the less
/// accurate of the two: it rounds each argument `2π n_i s + φ_i`, up to
/// `2π (n_max length + 1)` [rad], to within ε = 2^−52 of its magnitude, a phase error that
/// is an error of that relative size in the term (measured ≤ 1.3e-12 of the RMS slope at
/// 300 m, where that bound is 4.7e-12); the FFT's own error is `FFT_ROUND_OFF`.
fn direct_sum_round_off(n_max: f64, length: f64) -> f64 {
    4.0 * f64::EPSILON * TAU * (n_max * length + 1.0) + FFT_ROUND_OFF
}

/// Class D over the band [n_min, n_max] [cycles/m], `length` [m], seed 3.
fn spec(n_min: f64, n_max: f64, length: f64) -> Iso8608Spec {
    Iso8608Spec {
        n_min_per_m: n_min,
        n_max_per_m: n_max,
        seed: 3,
        ..Iso8608Spec::new(Iso8608Class::D, length)
    }
}

/// The plan of `spec`, with the FFT length replaced by `fft_len` when given (grid
/// re-derived the way `plan` does).
fn plan_with(spec: &Iso8608Spec, fft_len: Option<usize>) -> Plan {
    let mut plan = spec.plan().expect("valid spec");
    if let Some(k_len) = fft_len {
        (plan.ds, plan.points) = grid(plan.dn, k_len, spec.length_m);
        plan.fft_len = k_len;
    }
    plan
}

/// The f64 output of `synthesise`, checking that it stores every grid point exactly once.
fn synthesised(components: &[Component], n_min: f64, plan: &Plan) -> (Vec<f64>, Vec<f64>) {
    let (mut height, mut slope) = (vec![f64::NAN; plan.points], vec![f64::NAN; plan.points]);
    let mut stored = vec![0_u32; plan.points];
    assert!(synthesise(
        components,
        n_min,
        plan,
        &Cancel::never(),
        |k, h, d| {
            height[k] = h;
            slope[k] = d;
            stored[k] += 1;
        }
    ));
    assert!(stored.iter().all(|&n| n == 1), "every point once");
    (height, slope)
}

/// Reference: the construction before the polyphase one, a single length-K inverse FFT of
/// the N coefficients zero-padded to K (needs N <= K).
fn full_length_fft(components: &[Component], n_min: f64, plan: &Plan) -> (Vec<f64>, Vec<f64>) {
    let k_len = plan.fft_len;
    let (mut hr, mut hi) = (vec![0.0; k_len], vec![0.0; k_len]);
    let (mut sr, mut si) = (vec![0.0; k_len], vec![0.0; k_len]);
    for (i, c) in components.iter().enumerate() {
        let (cr, ci) = (
            c.amplitude * libm::cos(c.phase),
            c.amplitude * libm::sin(c.phase),
        );
        let k = TAU * c.n;
        hr[i] = cr;
        hi[i] = ci;
        sr[i] = -k * ci;
        si[i] = k * cr;
    }
    let twiddles: Vec<(f64, f64)> = (0..k_len / 2)
        .map(|j| {
            let angle = TAU * j as f64 / k_len as f64;
            (libm::cos(angle), libm::sin(angle))
        })
        .collect();
    assert!(inverse_dft(&mut hr, &mut hi, &twiddles, &Cancel::never()));
    assert!(inverse_dft(&mut sr, &mut si, &twiddles, &Cancel::never()));
    let f0 = n_min + 0.5 * plan.dn;
    (0..plan.points)
        .map(|k| {
            let j = k % k_len;
            let carrier = TAU * f0 * (k as f64 * plan.ds);
            let (cos, sin) = (libm::cos(carrier), libm::sin(carrier));
            (cos * hr[j] - sin * hi[j], cos * sr[j] - sin * si[j])
        })
        .unzip()
}

/// σ of the sum [m] and its RMS slope [–], from the amplitudes: sqrt(Σ A²/2) and
/// sqrt(Σ (2π n A)²/2).
fn scales(components: &[Component]) -> (f64, f64) {
    let (mut h, mut d) = (0.0, 0.0);
    for c in components {
        h += 0.5 * c.amplitude * c.amplitude;
        d += 0.5 * (TAU * c.n * c.amplitude).powi(2);
    }
    (h.sqrt(), d.sqrt())
}

/// (band, length [m], FFT length override, expected N, L, M, whether points = K + 1).
type Case = ((f64, f64), f64, Option<usize>, usize, usize, usize, bool);

/// Sizes covering M = 1 (L = K, and N > K folded), M = 2, M = 16 and 32, N a power of two
/// and not, N = 1, and points = K + 1 (the point at s = length that reads X_0).
const CASES: [Case; 9] = [
    ((0.011, 2.83), 2.0, None, 6, 8, 16, false),
    ((0.011, 2.83), 2.0, Some(8), 6, 8, 1, true),
    ((0.011, 2.83), 2.0, Some(4), 6, 4, 1, true),
    ((0.011, 2.83), 0.1, None, 1, 1, 32, false),
    ((0.5, 2.5), 100.0, None, 200, 256, 16, true),
    ((0.5, 2.5), 100.0, Some(512), 200, 256, 2, true),
    ((0.5, 2.5), 100.0, Some(256), 200, 256, 1, true),
    ((0.5, 2.5), 128.0, None, 256, 256, 32, true),
    ((0.011, 2.83), 300.0, None, 846, 1024, 16, false),
];

#[test]
fn polyphase_equals_the_direct_sum_for_several_sizes() {
    for ((n_min, n_max), length, fft_len, n, l, m, wraps) in CASES {
        let spec = spec(n_min, n_max, length);
        let plan = plan_with(&spec, fft_len);
        let case = format!("band {n_min}–{n_max}, {length} m, K = {}", plan.fft_len);
        let sub_len = plan.components.next_power_of_two().min(plan.fft_len);
        assert_eq!(
            (plan.components, sub_len, plan.fft_len / sub_len),
            (n, l, m),
            "{case}: N, L, M"
        );
        assert_eq!(
            plan.points == plan.fft_len + 1,
            wraps,
            "{case}: points = K + 1"
        );
        let components = draw_components(&spec, &plan);
        let (sigma, slope_rms) = scales(&components);
        let round_off = direct_sum_round_off(n_max, length);
        let (height, slope) = synthesised(&components, n_min, &plan);
        let (table_h, table_d) = tabulate(&components, n_min, &plan, &Cancel::never()).unwrap();
        let (mut worst_h, mut worst_d) = (0.0_f64, 0.0_f64);
        for k in 0..plan.points {
            let (h, d) = direct_sum(&components, k as f64 * plan.ds);
            worst_h = worst_h.max((height[k] - h).abs() / sigma);
            worst_d = worst_d.max((slope[k] - d).abs() / slope_rms);
            // f32 table: the f64 value rounded, so within 2^−24 of it
            let bound_h = F32_ROUNDING * h.abs() + 2.0 * round_off * sigma;
            let bound_d = F32_ROUNDING * d.abs() + 2.0 * round_off * slope_rms;
            assert!(
                (f64::from(table_h[k]) - h).abs() <= bound_h,
                "{case}: k = {k}"
            );
            assert!(
                (f64::from(table_d[k]) - d).abs() <= bound_d,
                "{case}: k = {k}"
            );
        }
        eprintln!(
            "{case}: f64 synthesis − direct sum ≤ {worst_h:.1e} σ, slope ≤ {worst_d:.1e} RMS"
        );
        assert!(worst_h < round_off, "{case}: height {worst_h} σ");
        assert!(worst_d < round_off, "{case}: slope {worst_d} of the RMS");
    }
}

#[test]
fn polyphase_agrees_with_the_full_length_fft() {
    for ((n_min, n_max), length, fft_len, ..) in CASES {
        let spec = spec(n_min, n_max, length);
        let plan = plan_with(&spec, fft_len);
        if plan.components > plan.fft_len {
            continue; // the reference cannot fold
        }
        let case = format!("band {n_min}–{n_max}, {length} m, K = {}", plan.fft_len);
        let components = draw_components(&spec, &plan);
        let (sigma, slope_rms) = scales(&components);
        let (height, slope) = synthesised(&components, n_min, &plan);
        let (ref_h, ref_d) = full_length_fft(&components, n_min, &plan);
        if plan.components.next_power_of_two() >= plan.fft_len {
            // M = 1: the same FFT, the twiddle e^0 = 1 exactly, so the same numbers.
            assert_eq!(height, ref_h, "{case}");
            assert_eq!(slope, ref_d, "{case}");
            continue;
        }
        let worst_h = height
            .iter()
            .zip(&ref_h)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let worst_d = slope
            .iter()
            .zip(&ref_d)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "{case}: polyphase − full FFT ≤ {:.1e} σ, slope ≤ {:.1e} RMS",
            worst_h / sigma,
            worst_d / slope_rms
        );
        assert!(worst_h < FFT_ROUND_OFF * sigma, "{case}: height");
        assert!(worst_d < FFT_ROUND_OFF * slope_rms, "{case}: slope");
    }
}

/// The table is the f64 synthesis rounded to f32, so it equals the direct sum to f32
/// precision: within 2^−24 of each value (plus the f64 round-off), not to the ~1e-13 σ of
/// the f64 synthesis (`polyphase_equals_the_direct_sum_for_several_sizes`).
#[test]
fn table_equals_the_direct_sum_at_the_grid_points() {
    let road = Iso8608Road::new(&Iso8608Spec {
        seed: 7,
        ..Iso8608Spec::new(Iso8608Class::D, 300.0)
    })
    .expect("valid spec");
    let (sigma, slope_rms) = scales(&road.components);
    let round_off = direct_sum_round_off(road.band.1, road.length);
    let mut rounded = 0;
    for k in (0..road.height.len()).step_by(97) {
        let s = k as f64 * road.ds;
        let (h, d) = road.exact(s);
        let (th, td) = (f64::from(road.height[k]), f64::from(road.slope[k]));
        assert!(
            (th - h).abs() <= F32_ROUNDING * h.abs() + 2.0 * round_off * sigma,
            "k = {k}"
        );
        assert!(
            (td - d).abs() <= F32_ROUNDING * d.abs() + 2.0 * round_off * slope_rms,
            "k = {k}"
        );
        rounded += usize::from(th != h);
    }
    // the table really is f32: its values are not the f64 sums
    assert!(rounded > 0);
}

#[test]
fn same_seed_gives_an_identical_table() {
    let build = |seed| {
        Iso8608Road::new(&Iso8608Spec {
            seed,
            ..Iso8608Spec::new(Iso8608Class::C, 1000.0)
        })
        .expect("valid spec")
    };
    let bits = |road: &Iso8608Road| -> (Vec<u32>, Vec<u32>) {
        let (h, d) = road.table();
        (
            h.iter().map(|x| x.to_bits()).collect(),
            d.iter().map(|x| x.to_bits()).collect(),
        )
    };
    let (a, b, c) = (build(11), build(11), build(12));
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.end_height.to_bits(), b.end_height.to_bits());
    let (ha, _) = a.table();
    let (hc, _) = c.table();
    let differ = ha.iter().zip(hc).filter(|(x, y)| x != y).count();
    assert!(
        differ > ha.len() / 2,
        "seeds 11 and 12: {differ} points differ"
    );
}

#[test]
fn plan_uses_an_integer_number_of_components_and_a_fine_enough_grid() {
    let spec = Iso8608Spec::new(Iso8608Class::C, 2000.0);
    let plan = spec.plan().expect("valid spec");
    assert_eq!(plan.components, 5638); // ceil(2.819 · 2000)
    assert!((plan.dn * 5638.0 - 2.819).abs() < 1e-12);
    assert!(plan.ds <= 1.0 / (16.0 * 2.83));
    assert!(plan.fft_len.is_power_of_two());
    assert!((plan.points - 1) as f64 * plan.ds >= 2000.0);
}

/// A raised cancellation stops the synthesis (`None`), a road built without one is the
/// same as [`Iso8608Road::new`]'s.
#[test]
fn a_raised_cancel_stops_the_synthesis() {
    let spec = Iso8608Spec::new(Iso8608Class::C, 2000.0);
    let cancel = Cancel::new();
    let road = Iso8608Road::new_cancellable(&spec, &cancel)
        .unwrap()
        .unwrap();
    assert_eq!(road.table(), Iso8608Road::new(&spec).unwrap().table());
    cancel.cancel();
    assert!(
        Iso8608Road::new_cancellable(&spec, &cancel)
            .unwrap()
            .is_none()
    );
    let built = crate::RoadSpec::Iso8608(spec)
        .build_cancellable(&cancel)
        .unwrap();
    assert!(built.is_none());
}

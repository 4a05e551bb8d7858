//! The optimiser's checks: its fronts and optima on the textbook problems (ZDT1, ZDT2, TNK, a
//! parabola, a sphere), determinism and resumption, the initial points, the cube's edges, failed
//! regions and the refusals of bad input, settings and checkpoints.

use super::super::front::{hypervolume, pareto_set};
use super::*;

type Problem = fn(&[f64]) -> Evaluated;

/// Runs `generations` generations; returns the final state and every evaluation.
fn run(
    settings: Settings,
    n_var: usize,
    n_obj: usize,
    generations: u64,
    problem: Problem,
    via_json: bool,
) -> (Nsga2, Vec<Evaluated>) {
    let mut nsga = Nsga2::new(settings, n_var, n_obj, vec![]).expect("valid settings");
    let mut archive = Vec::new();
    for _ in 0..generations {
        let candidates = nsga.ask();
        let evaluated: Vec<Evaluated> = candidates.iter().map(|x| problem(x)).collect();
        archive.extend(evaluated.iter().cloned());
        nsga.tell(&candidates, evaluated).expect("tell");
        if via_json {
            let json = serde_json::to_string(&nsga).expect("serialise");
            nsga = serde_json::from_str(&json).expect("deserialise");
        }
    }
    (nsga, archive)
}

fn ok(x: &[f64], objectives: Vec<f64>, violation: f64) -> Evaluated {
    Evaluated {
        x: x.to_vec(),
        objectives,
        violation,
        failed: false,
    }
}

fn zdt_g(x: &[f64]) -> f64 {
    1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64
}

fn zdt1(x: &[f64]) -> Evaluated {
    let g = zdt_g(x);
    ok(x, vec![x[0], g * (1.0 - (x[0] / g).sqrt())], 0.0)
}

fn zdt2(x: &[f64]) -> Evaluated {
    let g = zdt_g(x);
    ok(x, vec![x[0], g * (1.0 - (x[0] / g).powi(2))], 0.0)
}

/// TNK (Tanaka 1995): x ∈ [0, π]², f = x, g1 = x1² + x2² − 1 − 0.1 cos(16 atan(x1/x2)) ≥ 0,
/// g2 = (x1 − ½)² + (x2 − ½)² ≤ ½.
fn tnk_objectives(x1: f64, x2: f64) -> (Vec<f64>, f64) {
    let g1 = x1 * x1 + x2 * x2 - 1.0 - 0.1 * (16.0 * x1.atan2(x2)).cos();
    let g2 = (x1 - 0.5).powi(2) + (x2 - 0.5).powi(2) - 0.5;
    (vec![x1, x2], (-g1).max(0.0) + g2.max(0.0))
}

fn tnk(x: &[f64]) -> Evaluated {
    let (f, v) = tnk_objectives(std::f64::consts::PI * x[0], std::f64::consts::PI * x[1]);
    ok(x, f, v)
}

fn objectives_of(points: &[Evaluated]) -> Vec<Vec<f64>> {
    pareto_set(points)
        .into_iter()
        .map(|i| points[i].objectives.clone())
        .collect()
}

fn settings(population: usize, seed: u64) -> Settings {
    Settings {
        population,
        seed,
        ..Settings::default()
    }
}

/// The HV of `n` points on the front f2 = h(f1) placed at f1 = (i/(n−1))^p, the best over a
/// few p: a lower bound of the best HV any `n` points can reach.
fn best_n_points(h: fn(f64) -> f64, n: usize, reference: &[f64]) -> f64 {
    [0.5, 0.75, 1.0, 1.25, 4.0 / 3.0, 1.5, 2.0]
        .iter()
        .map(|&p| {
            let points: Vec<Vec<f64>> = (0..n)
                .map(|i| {
                    let t = (i as f64 / (n - 1) as f64).powf(p);
                    vec![t, h(t)]
                })
                .collect();
            hypervolume(&points, reference)
        })
        .fold(0.0, f64::max)
}

#[test]
fn zdt1_and_zdt2_reach_the_front() {
    let reference = [1.1, 1.1];
    // Exact HV of the continuous fronts: 1.21 − ∫₀¹ (1 − f1^½) = 1.21 − 1/3 (ZDT1) and
    // 1.21 − ∫₀¹ (1 − f1²) = 1.21 − 2/3 (ZDT2). 40 points cannot reach them: the best 40
    // reach 0.9867 (ZDT1) and 0.9790 (ZDT2) of it, so the parents are measured against
    // that and the archive of all evaluations against the exact value.
    for (name, problem, h, exact, min_parents, min_archive) in [
        (
            "ZDT1",
            zdt1 as Problem,
            (|t: f64| 1.0 - t.sqrt()) as fn(f64) -> f64,
            1.21 - 1.0 / 3.0,
            0.985,
            0.985,
        ),
        (
            "ZDT2",
            zdt2 as Problem,
            |t: f64| 1.0 - t * t,
            1.21 - 2.0 / 3.0,
            0.98,
            0.975,
        ),
    ] {
        let best40 = best_n_points(h, 40, &reference);
        let (nsga, archive) = run(settings(40, 3), 10, 2, 100, problem, false);
        let parents = hypervolume(&objectives_of(nsga.parents()), &reference);
        let all = hypervolume(&objectives_of(&archive), &reference);
        eprintln!(
            "{name}: HV parents {parents:.5} ({:.4} of exact, {:.4} of best 40 {best40:.5}), \
                 archive {all:.5} ({:.4}), exact {exact:.5}",
            parents / exact,
            parents / best40,
            all / exact
        );
        assert!(
            parents / best40 > min_parents,
            "{name}: parents HV {parents} vs {best40}"
        );
        assert!(
            all / exact > min_archive,
            "{name}: archive HV {all} vs {exact}"
        );
    }
}

#[test]
fn tnk_constrained() {
    let (nsga, archive) = run(settings(40, 5), 2, 2, 80, tnk, false);
    let parents = nsga.parents();
    let front = pareto_set(parents);
    assert!(front.len() >= 20, "only {} Pareto points", front.len());
    assert!(
        parents.iter().all(|p| p.violation == 0.0),
        "infeasible parents remain"
    );
    // Reference: the Pareto set of a dense 500 × 500 grid over [0, 1.2]².
    let n = 500;
    let mut grid = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let (x1, x2) = (
                1.2 * i as f64 / (n - 1) as f64,
                1.2 * j as f64 / (n - 1) as f64,
            );
            let (f, v) = tnk_objectives(x1, x2);
            if v == 0.0 {
                grid.push(f);
            }
        }
    }
    // Grid points' Pareto front: sort by f1, keep strictly decreasing f2.
    grid.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut grid_front: Vec<Vec<f64>> = Vec::new();
    for p in grid {
        if grid_front.last().is_none_or(|q| p[1] < q[1]) {
            grid_front.push(p);
        }
    }
    let reference = [1.2, 1.2];
    let dense = hypervolume(&grid_front, &reference);
    let hv = hypervolume(&objectives_of(parents), &reference);
    let all = hypervolume(&objectives_of(&archive), &reference);
    eprintln!(
        "TNK: HV parents {hv:.5} ({:.4}), archive {all:.5} ({:.4}), grid {dense:.5}",
        hv / dense,
        all / dense
    );
    // Convergence: by how much a dense-front point dominates a Pareto parent in every
    // objective (additive ε; ≤ 0 when none dominates it).
    let gap = pareto_set(parents)
        .into_iter()
        .map(|i| {
            let p = &parents[i].objectives;
            grid_front
                .iter()
                .map(|q| (p[0] - q[0]).min(p[1] - q[1]))
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    eprintln!("TNK: additive ε of the Pareto parents to the dense front {gap:.2e}");
    assert!(gap < 0.02, "a parent is {gap} behind the front");
    assert!(hv / dense > 0.965, "TNK HV {hv} vs dense {dense}");
    assert!(all / dense > 0.97, "TNK archive HV {all} vs dense {dense}");
}

#[test]
fn single_objective_parabola_and_sphere() {
    let parabola: Problem = |x| ok(x, vec![(x[0] - 0.3719).powi(2)], 0.0);
    let (nsga, _) = run(settings(24, 11), 1, 1, 30, parabola, false);
    let best = nsga.parents()[0].x[0];
    eprintln!("parabola: best x {best:.6} (optimum 0.3719)");
    assert!((best - 0.3719).abs() < 1e-3, "best x {best}");
    let sphere: Problem = |x| {
        let f = x
            .iter()
            .enumerate()
            .map(|(j, v)| (v - 0.1 * (j + 2) as f64).powi(2))
            .sum();
        ok(x, vec![f], 0.0)
    };
    let (nsga, _) = run(settings(24, 12), 5, 1, 200, sphere, false);
    let best = &nsga.parents()[0];
    let error = best
        .x
        .iter()
        .enumerate()
        .map(|(j, v)| (v - 0.1 * (j + 2) as f64).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "sphere 5-D: max |x − x*| {error:.2e}, f {:.2e}",
        best.objectives[0]
    );
    assert!(error < 1e-3, "sphere error {error}");
    // Parents are ordered best first for one objective.
    assert!(
        nsga.parents()
            .windows(2)
            .all(|w| w[0].objectives[0] <= w[1].objectives[0])
    );
}

#[test]
fn deterministic_and_resumable() {
    let (a, _) = run(settings(24, 9), 10, 2, 30, zdt1, false);
    let (b, _) = run(settings(24, 9), 10, 2, 30, zdt1, false);
    let (c, _) = run(settings(24, 9), 10, 2, 30, zdt1, true);
    let (d, _) = run(settings(24, 10), 10, 2, 30, zdt1, false);
    let bits = |n: &Nsga2| -> Vec<u64> {
        n.parents()
            .iter()
            .flat_map(|p| p.x.iter().chain(&p.objectives).map(|v| v.to_bits()))
            .collect()
    };
    assert_eq!(bits(&a), bits(&b), "same seed, different parents");
    assert_eq!(bits(&a), bits(&c), "JSON round trip changed the run");
    assert_eq!(a, c);
    assert_ne!(bits(&a), bits(&d), "another seed gave the same parents");
    assert_eq!(a.generation(), 30);
    assert_eq!(a.ask(), a.ask(), "ask is not pure");
}

#[test]
fn initial_points_and_latin_hypercube() {
    let base = vec![vec![0.25, 0.5, 1.0]];
    let nsga = Nsga2::new(settings(8, 1), 3, 2, base.clone()).expect("valid");
    let x = nsga.ask();
    assert_eq!(x.len(), 8);
    assert_eq!(x[0], base[0]);
    // The other 7 points: one per stratum [k/7, (k+1)/7) in every dimension.
    for j in 0..3 {
        let mut strata: Vec<usize> = x[1..].iter().map(|p| (p[j] * 7.0) as usize).collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..7).collect::<Vec<_>>(), "dimension {j}");
    }
    // Every candidate of a later generation lies in the unit cube.
    let (later, _) = run(settings(24, 2), 4, 2, 5, zdt1, false);
    assert!(
        later
            .ask()
            .iter()
            .flatten()
            .all(|v| (0.0..=1.0).contains(v))
    );
}

#[test]
fn extreme_settings_stay_in_the_cube() {
    for (eta_c, eta_m, pc, pm) in [
        (0.0, 0.0, 1.0, Some(1.0)),
        (1000.0, 1000.0, 1.0, Some(1.0)),
        (0.0, 1000.0, 0.0, Some(0.0)),
    ] {
        let s = Settings {
            population: 6,
            crossover_probability: pc,
            crossover_eta: eta_c,
            mutation_probability: pm,
            mutation_eta: eta_m,
            seed: 8,
        };
        // Corners and faces of the cube as initial points exercise the bounds.
        let initial = vec![
            vec![0.0, 1.0, 0.0],
            vec![1.0, 1.0, 1.0],
            vec![0.0, 0.0, 0.5],
        ];
        let mut nsga = Nsga2::new(s, 3, 2, initial).expect("valid");
        for _ in 0..10 {
            let x = nsga.ask();
            assert!(x.iter().flatten().all(|v| (0.0..=1.0).contains(v)), "{x:?}");
            let e = x.iter().map(|x| zdt1(x)).collect();
            nsga.tell(&x, e).expect("tell");
        }
    }
}

#[test]
fn failed_region_never_errors() {
    // 30 % of the cube fails: 0.35 < x1 < 0.65 (with garbage objectives).
    let problem: Problem = |x| {
        if x[0] > 0.35 && x[0] < 0.65 {
            Evaluated {
                x: x.to_vec(),
                objectives: vec![f64::NAN],
                violation: f64::NAN,
                failed: true,
            }
        } else {
            zdt1(x)
        }
    };
    let (nsga, archive) = run(settings(24, 4), 5, 2, 40, problem, true);
    let failures = archive.iter().filter(|e| e.failed).count();
    eprintln!(
        "failed region: {failures} of {} evaluations failed",
        archive.len()
    );
    assert!(failures > 0);
    assert!(nsga.parents().iter().all(|p| !p.failed));
    // Everything fails: still no error, and the run goes on.
    let all_fail: Problem = |x| Evaluated {
        x: x.to_vec(),
        objectives: vec![],
        violation: 0.0,
        failed: true,
    };
    let (nsga, _) = run(settings(6, 4), 2, 3, 3, all_fail, true);
    assert_eq!(nsga.parents().len(), 6);
    assert!(nsga.parents().iter().all(|p| p.failed));
}

#[test]
fn tell_rejects_bad_input() {
    let mut nsga = Nsga2::new(settings(4, 1), 2, 2, vec![]).expect("valid");
    let x = nsga.ask();
    let good: Vec<Evaluated> = x.iter().map(|x| ok(x, vec![x[0], x[1]], 0.0)).collect();
    let err = |n: &mut Nsga2, c: &[Vec<f64>], e: Vec<Evaluated>| {
        n.tell(c, e).expect_err("should fail").to_string()
    };
    assert_eq!(
        nsga.tell(&x[..3], good[..3].to_vec()),
        Err(Nsga2Error::CandidateCount {
            generation: 0,
            expected: 4,
            given: 3
        })
    );
    let msg = err(&mut nsga, &x[..3], good[..3].to_vec());
    assert!(msg.contains("4 candidates, 3 were given"), "{msg}");
    let mut other = x.clone();
    other[2][1] = f64::from_bits(other[2][1].to_bits() ^ 1);
    let msg = err(&mut nsga, &other, good.clone());
    assert!(msg.contains("candidate 2"), "{msg}");
    let msg = err(&mut nsga, &x, good[..2].to_vec());
    assert!(msg.contains("2 evaluations given for 4"), "{msg}");
    let mut bad = good.clone();
    bad[1].objectives[0] = f64::NAN;
    assert!(matches!(
        nsga.tell(&x, bad.clone()),
        Err(Nsga2Error::Result {
            role: "evaluation",
            index: 1,
            problem: ResultProblem::NotFinite { objective: 0, value }
        }) if value.is_nan()
    ));
    let msg = err(&mut nsga, &x, bad);
    assert!(
        msg.contains("evaluation 1") && msg.contains("objective 0"),
        "{msg}"
    );
    let mut bad = good.clone();
    bad[3].objectives.push(1.0);
    let msg = err(&mut nsga, &x, bad);
    assert!(
        msg.contains("evaluation 3: 3 objectives, expected 2"),
        "{msg}"
    );
    let mut bad = good.clone();
    bad[0].violation = -1.0;
    let msg = err(&mut nsga, &x, bad);
    assert!(msg.contains("evaluation 0: violation"), "{msg}");
    let mut bad = good.clone();
    bad.swap(0, 1);
    let msg = err(&mut nsga, &x, bad);
    assert!(msg.contains("evaluation 0: its x"), "{msg}");
    assert_eq!(nsga.generation(), 0, "a failed tell changed the state");
    // Results of generation 0 handed in again at generation 1.
    nsga.tell(&x, good.clone()).expect("good tell");
    let msg = err(&mut nsga, &x, good);
    assert!(
        msg.contains("candidate 0 is not the one generation 1"),
        "{msg}"
    );
}

#[test]
fn settings_and_checkpoint_validation() {
    assert!(Settings::default().validate(3).is_ok());
    let bad = |s: Settings, n: usize, field: &str| {
        let msg = s.validate(n).expect_err("should fail").to_string();
        assert!(msg.contains(field), "{msg}");
    };
    bad(Settings::default(), 0, "variables");
    bad(Settings::default(), 65, "1..=64");
    bad(settings(5, 1), 2, "population");
    bad(settings(2, 1), 2, "population");
    bad(settings(10_002, 1), 2, "population");
    let s = Settings::default();
    bad(
        Settings {
            crossover_probability: 1.5,
            ..s.clone()
        },
        2,
        "crossover_probability",
    );
    bad(
        Settings {
            mutation_probability: Some(f64::NAN),
            ..s.clone()
        },
        2,
        "mutation_probability",
    );
    bad(
        Settings {
            crossover_eta: f64::INFINITY,
            ..s.clone()
        },
        2,
        "crossover_eta",
    );
    bad(
        Settings {
            mutation_eta: -1.0,
            ..s.clone()
        },
        2,
        "mutation_eta",
    );
    assert!(Nsga2::new(s.clone(), 2, 0, vec![]).is_err());
    assert_eq!(
        Nsga2::new(s.clone(), 2, 2, vec![vec![0.5, 1.5]]),
        Err(Nsga2Error::Point {
            role: "initial point",
            index: 0,
            problem: PointProblem::OutOfRange {
                variable: 1,
                value: 1.5
            }
        })
    );
    let msg = Nsga2::new(s.clone(), 2, 2, vec![vec![0.5, 1.5]])
        .expect_err("outside")
        .to_string();
    assert!(
        msg.contains("initial point 0") && msg.contains("variable 1"),
        "{msg}"
    );
    assert!(Nsga2::new(s.clone(), 2, 2, vec![vec![0.5]]).is_err());
    assert!(Nsga2::new(settings(4, 1), 2, 2, vec![vec![0.5, 0.5]; 5]).is_err());
    // A tampered checkpoint is refused at deserialisation.
    let (nsga, _) = run(settings(4, 1), 2, 2, 2, zdt1_2, false);
    let mut json: serde_json::Value = serde_json::to_value(&nsga).expect("serialise");
    json["parents"][0]["x"][0] = serde_json::json!(2.0);
    let msg = serde_json::from_value::<Nsga2>(json)
        .expect_err("tampered")
        .to_string();
    assert!(msg.contains("parent 0"), "{msg}");
    let mut json: serde_json::Value = serde_json::to_value(&nsga).expect("serialise");
    json["generation"] = serde_json::json!(0);
    assert!(serde_json::from_value::<Nsga2>(json).is_err());
}

/// ZDT1's formula on two variables.
fn zdt1_2(x: &[f64]) -> Evaluated {
    zdt1(x)
}

//! Pure functions on evaluated design points and objective vectors: constrained domination,
//! non-dominated sorting, crowding distance, the Pareto set, the exact hypervolume and the knee.
//!
//! Every objective is MINIMISED. Nothing here panics, whatever the input: non-finite values,
//! objective vectors of different lengths and empty inputs all have a defined (documented)
//! answer.

use std::cmp::Ordering;

use serde::{Deserialize, Serialize};

/// One evaluated design point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluated {
    /// The design point in the unit cube [0,1]^n.
    pub x: Vec<f64>,
    /// The objective values (all minimised). Meaningless when `failed`.
    pub objectives: Vec<f64>,
    /// Total constraint violation, ≥ 0 (0 = feasible). Ignored when `failed`.
    pub violation: f64,
    /// The evaluation errored: the objectives and the violation mean nothing.
    pub failed: bool,
}

impl Evaluated {
    /// Not failed and no constraint violated (`violation <= 0`; a NaN violation is infeasible).
    pub fn is_feasible(&self) -> bool {
        !self.failed && self.violation <= 0.0
    }
}

/// Pareto dominance of objective vectors: `a` is ≤ `b` in every objective and < in at least
/// one. Vectors of different lengths (or empty) never dominate; a NaN comparison is false.
fn pareto_dominates(a: &[f64], b: &[f64]) -> bool {
    if a.len() != b.len() || a.is_empty() {
        return false;
    }
    let mut strictly = false;
    for (&u, &v) in a.iter().zip(b) {
        match u.partial_cmp(&v) {
            Some(Ordering::Less) => strictly = true,
            Some(Ordering::Equal) => {}
            Some(Ordering::Greater) | None => return false,
        }
    }
    strictly
}

/// Constrained domination (Deb 2000, "An efficient constraint handling method for genetic
/// algorithms"; NSGA-II paper, Deb et al. 2002, sec. VI, definition 1), extended to failed
/// evaluations:
///
/// 1. a non-failed point dominates a failed one; two failed points: neither;
/// 2. a feasible point dominates an infeasible one;
/// 3. two infeasible points: the smaller violation dominates (equal: neither);
/// 4. two feasible points: Pareto dominance (≤ in every objective, < in at least one).
pub fn dominates(a: &Evaluated, b: &Evaluated) -> bool {
    match (a.failed, b.failed) {
        (true, _) => false,
        (false, true) => true,
        (false, false) => match (a.is_feasible(), b.is_feasible()) {
            (true, false) => true,
            (false, true) => false,
            (false, false) => a.violation < b.violation,
            (true, true) => pareto_dominates(&a.objectives, &b.objectives),
        },
    }
}

/// Fast non-dominated sort (Deb et al. 2002, sec. III-A) under [`dominates`]: the fronts, best
/// first, as indices into `points`; each front in ascending index order, every index exactly
/// once. O(M N²) time; memory O(N + number of dominating pairs).
pub fn non_dominated_sort(points: &[Evaluated]) -> Vec<Vec<usize>> {
    let n = points.len();
    // dominated[p]: the points p dominates (S_p); count[q]: how many points dominate q (n_q).
    let mut dominated: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut count = vec![0usize; n];
    for p in 0..n {
        for q in (p + 1)..n {
            if dominates(&points[p], &points[q]) {
                dominated[p].push(q);
                count[q] += 1;
            } else if dominates(&points[q], &points[p]) {
                dominated[q].push(p);
                count[p] += 1;
            }
        }
    }
    let mut fronts = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&p| count[p] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &p in &current {
            for &q in &dominated[p] {
                count[q] -= 1;
                if count[q] == 0 {
                    next.push(q);
                }
            }
        }
        next.sort_unstable();
        fronts.push(std::mem::replace(&mut current, next));
    }
    // `dominates` is a strict partial order, so every point has been placed; should a cycle
    // ever leave some out, they form a last front rather than being lost.
    let left: Vec<usize> = (0..n).filter(|&q| count[q] > 0).collect();
    if !left.is_empty() {
        fronts.push(left);
    }
    fronts
}

/// Crowding distance (Deb et al. 2002, sec. III-B) of the members of `front` (indices into
/// `points`), in the order of `front`.
///
/// For each objective, the members are sorted by (objective value, index); the two boundary
/// members get an infinite distance and every interior member adds
/// (f_next − f_prev) / (f_max − f_min). An objective whose range over the front is zero or
/// not finite, or which is not finite at some member, adds nothing (not even the infinite
/// boundaries: identical points get no preference). Failed members take no part and get 0;
/// the objectives counted are the first `min(len)` over the non-failed members. Indices out
/// of range get 0.
pub fn crowding_distance(points: &[Evaluated], front: &[usize]) -> Vec<f64> {
    let mut distance = vec![0.0; front.len()];
    // (position in `front`, point) of the members that take part.
    let members: Vec<(usize, usize, &Evaluated)> = front
        .iter()
        .enumerate()
        .filter_map(|(pos, &i)| points.get(i).map(|p| (pos, i, p)))
        .filter(|(_, _, p)| !p.failed)
        .collect();
    let n_obj = members
        .iter()
        .map(|(_, _, p)| p.objectives.len())
        .min()
        .unwrap_or(0);
    for k in 0..n_obj {
        if members.iter().any(|(_, _, p)| !p.objectives[k].is_finite()) {
            continue;
        }
        let mut order: Vec<(f64, usize, usize)> = members
            .iter()
            .map(|&(pos, i, p)| (p.objectives[k], i, pos))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let (Some(first), Some(last)) = (order.first(), order.last()) else {
            continue;
        };
        let range = last.0 - first.0;
        if !(range.is_finite() && range > 0.0) {
            continue;
        }
        distance[first.2] = f64::INFINITY;
        distance[last.2] = f64::INFINITY;
        for w in order.windows(3) {
            distance[w[1].2] += (w[2].0 - w[0].0) / range;
        }
    }
    distance
}

/// The Pareto set: indices of the feasible, non-failed points with all-finite objectives that
/// no other such point Pareto-dominates. Exact duplicates (the same objective vector bit for
/// bit) are kept once, at the lowest index. Ascending.
pub fn pareto_set(points: &[Evaluated]) -> Vec<usize> {
    let candidates: Vec<usize> = (0..points.len())
        .filter(|&i| {
            let p = &points[i];
            p.is_feasible() && p.objectives.iter().all(|v| v.is_finite())
        })
        .collect();
    let same_bits = |a: &[f64], b: &[f64]| {
        a.len() == b.len() && a.iter().zip(b).all(|(u, v)| u.to_bits() == v.to_bits())
    };
    candidates
        .iter()
        .copied()
        .filter(|&i| {
            let pi = &points[i].objectives;
            candidates.iter().all(|&j| {
                let pj = &points[j].objectives;
                !(pareto_dominates(pj, pi) || (j < i && same_bits(pj, pi)))
            })
        })
        .collect()
}

/// The exact hypervolume (Lebesgue measure) dominated by `front` and bounded by `reference`,
/// for any number of objectives m = `reference.len()` ≥ 1 (minimisation).
///
/// Only points with exactly m finite values that strictly dominate the reference in every
/// objective (p_k < r_k for all k) count; the others contribute nothing. m = 1: r − min;
/// m = 2: a sort-and-sweep; m ≥ 3: recursive slicing along the last objective (HSO, While et
/// al. 2006), O(n^(m−1) log n), fine for a few hundred points and m ≤ 4. An empty or
/// non-finite reference gives 0.
pub fn hypervolume(front: &[Vec<f64>], reference: &[f64]) -> f64 {
    if reference.is_empty() || reference.iter().any(|r| !r.is_finite()) {
        return 0.0;
    }
    let points: Vec<&[f64]> = front
        .iter()
        .map(Vec::as_slice)
        .filter(|p| {
            p.len() == reference.len()
                && p.iter().zip(reference).all(|(v, r)| v.is_finite() && v < r)
        })
        .collect();
    hv_recursive(points, reference)
}

/// Hypervolume of `points` (all valid, strictly dominating `reference`) in the first
/// `reference.len()` objectives.
fn hv_recursive(mut points: Vec<&[f64]>, reference: &[f64]) -> f64 {
    let m = reference.len();
    if points.is_empty() {
        return 0.0;
    }
    match m {
        0 => 0.0,
        1 => {
            let min = points.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
            reference[0] - min
        }
        2 => {
            points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
            let mut area = 0.0;
            let mut lowest = reference[1];
            for p in points {
                if p[1] < lowest {
                    area += (reference[0] - p[0]) * (lowest - p[1]);
                    lowest = p[1];
                }
            }
            area
        }
        _ => {
            let last = m - 1;
            points.sort_by(|a, b| a[last].total_cmp(&b[last]));
            let mut volume = 0.0;
            for i in 0..points.len() {
                let upper = points.get(i + 1).map_or(reference[last], |p| p[last]);
                let depth = upper - points[i][last];
                if depth > 0.0 {
                    volume += depth * hv_recursive(points[..=i].to_vec(), &reference[..last]);
                }
            }
            volume
        }
    }
}

/// The knee of a front: each objective normalised over the points to [0,1] (min → 0, max → 1;
/// a zero range → 0), the index of the point with the smallest sum of normalised objectives,
/// i.e. the point farthest below the hyperplane through the extreme points (for two
/// objectives exactly the "maximum distance to the line between the extremes" knee of Das
/// 1999 / Deb & Gupta 2011). Ties → the lowest index.
///
/// The number of objectives is that of the first point; points of another length or with a
/// non-finite value take no part (neither in the ranges nor as candidates). No eligible point
/// (e.g. an empty front) → `None`.
pub fn knee(front: &[Vec<f64>]) -> Option<usize> {
    let m = front.first()?.len();
    let eligible: Vec<usize> = (0..front.len())
        .filter(|&i| front[i].len() == m && front[i].iter().all(|v| v.is_finite()))
        .collect();
    let mut lo = vec![f64::INFINITY; m];
    let mut hi = vec![f64::NEG_INFINITY; m];
    for &i in &eligible {
        for k in 0..m {
            lo[k] = lo[k].min(front[i][k]);
            hi[k] = hi[k].max(front[i][k]);
        }
    }
    let score = |i: usize| -> f64 {
        (0..m)
            .map(|k| {
                let range = hi[k] - lo[k];
                if range > 0.0 && range.is_finite() {
                    (front[i][k] - lo[k]) / range
                } else {
                    0.0
                }
            })
            .sum()
    };
    let mut best: Option<(usize, f64)> = None;
    for &i in &eligible {
        let s = score(i);
        if best.is_none_or(|(_, b)| s.total_cmp(&b) == Ordering::Less) {
            best = Some((i, s));
        }
    }
    best.map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::ChaCha8Rng;
    use rand_core::{Rng, SeedableRng};

    fn feasible(objectives: &[f64]) -> Evaluated {
        Evaluated {
            x: vec![0.5],
            objectives: objectives.to_vec(),
            violation: 0.0,
            failed: false,
        }
    }

    fn infeasible(objectives: &[f64], violation: f64) -> Evaluated {
        Evaluated {
            violation,
            ..feasible(objectives)
        }
    }

    fn failed() -> Evaluated {
        Evaluated {
            x: vec![0.5],
            objectives: vec![],
            violation: f64::NAN,
            failed: true,
        }
    }

    /// Inclusion–exclusion: HV = Σ over non-empty subsets S of (−1)^(|S|+1) Π_k (r_k − max_S p_k).
    fn hv_inclusion_exclusion(points: &[Vec<f64>], reference: &[f64]) -> f64 {
        let n = points.len();
        let mut total = 0.0;
        for mask in 1u32..(1 << n) {
            let mut volume = 1.0;
            for (k, r) in reference.iter().enumerate() {
                let worst = (0..n)
                    .filter(|i| mask & (1 << i) != 0)
                    .map(|i| points[i][k])
                    .fold(f64::NEG_INFINITY, f64::max);
                volume *= (r - worst).max(0.0);
            }
            let sign = if mask.count_ones() % 2 == 1 {
                1.0
            } else {
                -1.0
            };
            total += sign * volume;
        }
        total
    }

    #[test]
    fn domination_rules() {
        let a = feasible(&[1.0, 2.0]);
        let b = feasible(&[1.0, 3.0]);
        let c = feasible(&[0.5, 4.0]);
        assert!(dominates(&a, &b) && !dominates(&b, &a));
        assert!(!dominates(&a, &c) && !dominates(&c, &a));
        assert!(!dominates(&a, &a), "a point does not dominate itself");
        let i1 = infeasible(&[0.0, 0.0], 0.1);
        let i2 = infeasible(&[-5.0, -5.0], 0.2);
        assert!(
            dominates(&b, &i1) && !dominates(&i1, &b),
            "feasible beats infeasible"
        );
        assert!(
            dominates(&i1, &i2) && !dominates(&i2, &i1),
            "smaller violation wins"
        );
        let i3 = infeasible(&[9.0, 9.0], 0.1);
        assert!(
            !dominates(&i1, &i3) && !dominates(&i3, &i1),
            "equal violation: neither"
        );
        let f = failed();
        assert!(
            dominates(&i2, &f) && !dominates(&f, &i2),
            "non-failed beats failed"
        );
        assert!(!dominates(&f, &failed()), "failed vs failed: neither");
        // Different objective counts or NaN: no dominance, no panic.
        assert!(!dominates(&feasible(&[1.0]), &feasible(&[2.0, 2.0])));
        assert!(!dominates(
            &feasible(&[f64::NAN, 0.0]),
            &feasible(&[1.0, 1.0])
        ));
    }

    #[test]
    fn sort_with_infeasible_failed_and_duplicates() {
        let points = vec![
            failed(),                     // 0
            feasible(&[2.0, 2.0]),        // 1: front 1
            infeasible(&[0.0, 0.0], 1.0), // 2
            feasible(&[1.0, 3.0]),        // 3: front 1
            feasible(&[3.0, 3.0]),        // 4: front 2 (dominated by 1)
            feasible(&[2.0, 2.0]),        // 5: duplicate of 1, front 1
            infeasible(&[5.0, 5.0], 0.5), // 6: less violated than 2
            failed(),                     // 7
            feasible(&[4.0, 4.0]),        // 8: front 3
        ];
        let fronts = non_dominated_sort(&points);
        assert_eq!(
            fronts,
            vec![
                vec![1, 3, 5],
                vec![4],
                vec![8],
                vec![6],
                vec![2],
                vec![0, 7]
            ]
        );
        assert!(non_dominated_sort(&[]).is_empty());
        assert_eq!(pareto_set(&points), vec![1, 3]);
        assert!(pareto_set(&[failed(), infeasible(&[0.0], 1.0)]).is_empty());
    }

    #[test]
    fn crowding_hand_case() {
        // A 2-objective front: (0,4), (1,2), (2,1.5), (4,0); a failed member gets 0.
        let points = vec![
            feasible(&[2.0, 1.5]),
            feasible(&[0.0, 4.0]),
            failed(),
            feasible(&[4.0, 0.0]),
            feasible(&[1.0, 2.0]),
        ];
        let front = [0, 1, 2, 3, 4];
        let d = crowding_distance(&points, &front);
        // Point (1,2): f1 neighbours 0 and 2 → 2/4; f2 neighbours 1.5 and 4 → 2.5/4.
        // Point (2,1.5): f1 neighbours 1 and 4 → 3/4; f2 neighbours 0 and 2 → 2/4.
        assert_eq!(d[1], f64::INFINITY);
        assert_eq!(d[3], f64::INFINITY);
        assert_eq!(d[2], 0.0);
        assert!((d[4] - (0.5 + 0.625)).abs() < 1e-15, "{}", d[4]);
        assert!((d[0] - (0.75 + 0.5)).abs() < 1e-15, "{}", d[0]);
        // Duplicates: zero range in every objective → all 0 (no arbitrary boundary).
        let dup = vec![feasible(&[1.0, 1.0]); 3];
        assert_eq!(crowding_distance(&dup, &[0, 1, 2]), vec![0.0; 3]);
        // Two points: both boundaries. Out-of-range index: 0, no panic.
        let two = vec![feasible(&[0.0, 1.0]), feasible(&[1.0, 0.0])];
        assert_eq!(
            crowding_distance(&two, &[0, 1, 7]),
            vec![f64::INFINITY, f64::INFINITY, 0.0]
        );
        assert!(crowding_distance(&two, &[]).is_empty());
    }

    #[test]
    fn knee_hand_cases() {
        assert_eq!(knee(&[]), None);
        assert_eq!(knee(&[vec![3.0, 4.0]]), Some(0));
        // Extremes (0,1) and (1,0); (0.3,0.3) is farthest below the line.
        let front = vec![
            vec![0.0, 1.0],
            vec![0.5, 0.45],
            vec![0.3, 0.3],
            vec![1.0, 0.0],
        ];
        assert_eq!(knee(&front), Some(2));
        // Scale invariance: the same front with objective 2 in other units.
        let scaled: Vec<Vec<f64>> = front.iter().map(|p| vec![p[0], 1000.0 * p[1]]).collect();
        assert_eq!(knee(&scaled), Some(2));
        // A straight line: every point ties → lowest index.
        let line = vec![vec![1.0, 0.0], vec![0.5, 0.5], vec![0.0, 1.0]];
        assert_eq!(knee(&line), Some(0));
        // Non-finite points are skipped.
        let nan = vec![
            vec![f64::NAN, 0.0],
            vec![1.0, 0.0],
            vec![0.0, 1.0],
            vec![0.2, 0.2],
        ];
        assert_eq!(knee(&nan), Some(3));
    }

    #[test]
    fn hypervolume_2d_hand_cases() {
        let r = [1.0, 1.0];
        assert_eq!(hypervolume(&[vec![0.5, 0.5]], &r), 0.25);
        // Two overlapping rectangles: 0.32 + 0.32 − 0.16.
        let two = [vec![0.2, 0.6], vec![0.6, 0.2]];
        assert!((hypervolume(&two, &r) - 0.48).abs() < 1e-15);
        // Order, a dominated point, a duplicate, points on or outside the reference, NaN.
        let messy = [
            vec![0.6, 0.2],
            vec![0.7, 0.7],
            vec![1.0, 0.1],
            vec![0.2, 0.6],
            vec![1.5, -1.0],
            vec![0.2, 0.6],
            vec![f64::NAN, 0.0],
            vec![0.1],
        ];
        assert!((hypervolume(&messy, &r) - 0.48).abs() < 1e-15);
        assert_eq!(hypervolume(&[], &r), 0.0);
        assert_eq!(hypervolume(&[vec![0.0, 0.0]], &[]), 0.0);
        assert_eq!(hypervolume(&[vec![0.0, 0.0]], &[f64::INFINITY, 1.0]), 0.0);
        // m = 1: reference − min.
        assert_eq!(
            hypervolume(&[vec![0.25], vec![0.5], vec![2.0]], &[1.0]),
            0.75
        );
    }

    #[test]
    fn hypervolume_3d_hand_cases() {
        let r = [1.0, 1.0, 1.0];
        assert_eq!(hypervolume(&[vec![0.5, 0.5, 0.5]], &r), 0.125);
        // Two boxes 0.5·1·1... (0,0,0.5) → 0.5, (0.5,0.5,0) → 0.25, overlap 0.125.
        let two = [vec![0.0, 0.0, 0.5], vec![0.5, 0.5, 0.0]];
        assert!((hypervolume(&two, &r) - 0.625).abs() < 1e-15);
        // A point outside in one coordinate adds nothing.
        let out = [
            vec![0.0, 0.0, 0.5],
            vec![0.5, 0.5, 1.0],
            vec![-1.0, -1.0, 2.0],
        ];
        assert!((hypervolume(&out, &r) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn hypervolume_matches_inclusion_exclusion() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        for (m, n) in [(2, 10), (3, 10), (3, 12), (4, 10)] {
            for _ in 0..5 {
                // Points near the simplex so that many are mutually non-dominated.
                let points: Vec<Vec<f64>> = (0..n)
                    .map(|_| {
                        let raw: Vec<f64> = (0..m).map(|_| u() + 0.05).collect();
                        let s: f64 = raw.iter().sum();
                        raw.iter().map(|v| v / s + 0.1 * u()).collect()
                    })
                    .collect();
                let reference = vec![1.0; m];
                let exact = hv_inclusion_exclusion(&points, &reference);
                let hv = hypervolume(&points, &reference);
                assert!(
                    (hv - exact).abs() < 1e-12,
                    "m={m} n={n}: hso {hv} vs inclusion–exclusion {exact}"
                );
                assert!(hv > 0.0);
            }
        }
    }
}

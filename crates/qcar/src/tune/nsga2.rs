//! NSGA-II (Deb, Pratap, Agarwal & Meyarivan 2002, "A fast and elitist multiobjective genetic
//! algorithm: NSGA-II", IEEE TEC 6(2)) in ask/tell form, on the unit cube [0,1]^n.
//!
//! [`Nsga2::ask`] returns the candidates of the current generation, a pure function of the
//! state; the caller evaluates them anywhere (another process, a cluster) and hands the
//! results to [`Nsga2::tell`], which does the (μ+λ) environmental selection and advances the
//! generation. The serialised [`Nsga2`] is the whole checkpoint: no RNG state is stored,
//! because the generator of generation g is derived from (seed, g) alone.
//!
//! # Random draws
//!
//! The generator of generation g is `ChaCha8Rng::seed_from_u64(settings.seed)` followed by
//! `set_stream(g)`. A uniform u ∈ [0,1) is `(next_u64() >> 11) · 2⁻⁵³`; an index in 0..k is
//! `(next_u64() · k) >> 64` (128-bit multiply-shift). The draws come in this fixed order:
//!
//! * Generation 0, with L = population − (number of initial points) Latin-hypercube points:
//!   for each variable j = 0..n: a Fisher–Yates shuffle of 0..L (for i = L−1 down to 1, one
//!   index in 0..=i), then L jitters u, one per point; point i gets x_j = (perm_j[i] + u_i)/L.
//!   No draw when L = 0.
//! * Generation g ≥ 1, for each pair of offspring (2k, 2k+1), k = 0..population/2, always the
//!   same number of draws, 8 + 5n:
//!   1. two binary tournaments, each 3 draws: index a in 0..N, index b in 0..N−1 (b ≥ a is
//!      shifted by one, so b ≠ a), a coin u (used only when rank and crowding tie: a wins
//!      when u < 0.5);
//!   2. SBX: one u (the pair crosses when u < crossover_probability), then per variable
//!      j = 0..n three u's: apply (the variable crosses when u < 0.5), β's u, swap (the
//!      children's values are swapped when u < 0.5);
//!   3. polynomial mutation of child 2k then of child 2k+1: per variable two u's, whether
//!      (u < mutation probability) and δ's u.
//!
//!   Draws whose value is not needed (a pair that does not cross, a variable not mutated) are
//!   still made, so that every offspring's draws sit at a fixed place in the stream.

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::front::{Evaluated, crowding_distance, non_dominated_sort};

/// What the optimiser refuses: a setting, a point, a result or a checkpoint, each with the
/// value that is wrong and what is allowed. On any of them the state is unchanged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Nsga2Error {
    /// A setting (or the number of variables or objectives) out of its range.
    #[error("{field} must be {allowed}, got {value}")]
    Setting {
        /// The setting, e.g. `population`.
        field: &'static str,
        /// Its value as given.
        value: String,
        /// What is allowed, e.g. `even and in 4..=10000`.
        allowed: String,
    },
    /// An initial point or a checkpoint's parent that is no design point.
    #[error("{role} {index}: {problem}")]
    Point {
        /// What the item is: `initial point` or `checkpoint parent`.
        role: &'static str,
        /// Its index (0-based).
        index: usize,
        /// What is wrong with it.
        problem: PointProblem,
    },
    /// An evaluation or a checkpoint's parent whose objectives or violation are not valid.
    #[error("{role} {index}: {problem}")]
    Result {
        /// What the item is: `evaluation` or `checkpoint parent`.
        role: &'static str,
        /// Its index (0-based).
        index: usize,
        /// What is wrong with it.
        problem: ResultProblem,
    },
    /// More initial points than the population.
    #[error("{given} initial points given, at most population = {population} allowed")]
    TooManyInitial {
        /// How many were given.
        given: usize,
        /// The population.
        population: usize,
    },
    /// A checkpoint whose parents are not a population.
    #[error("checkpoint of generation {generation} must hold {expected} parents, it holds {held}")]
    CheckpointParents {
        /// The generation (0-based).
        generation: u64,
        /// How many are expected.
        expected: usize,
        /// How many it holds.
        held: usize,
    },
    /// Results for another generation's candidates.
    #[error(
        "generation {generation} has {expected} candidates, {given} were given (results of \
         another generation?)"
    )]
    CandidateCount {
        /// The generation (0-based).
        generation: u64,
        /// How many are expected.
        expected: usize,
        /// How many were given.
        given: usize,
    },
    /// A candidate the generation did not ask for.
    #[error(
        "candidate {index} is not the one generation {generation} asked for (results of \
         another generation or run?)"
    )]
    NotAsked {
        /// The candidate (0-based).
        index: usize,
        /// The generation (0-based).
        generation: u64,
    },
    /// Not one evaluation per candidate.
    #[error("{given} evaluations given for {candidates} candidates")]
    EvaluationCount {
        /// How many were given.
        given: usize,
        /// The number of candidates.
        candidates: usize,
    },
    /// An evaluation of another candidate at this place.
    #[error("evaluation {index}: its x is not candidate {index} (results out of order?)")]
    OutOfOrder {
        /// The evaluation (0-based).
        index: usize,
    },
    /// The generation counter at its largest value.
    #[error("generation counter overflow")]
    GenerationOverflow,
}

/// Why a point is no design point (`n_var` values in [0, 1]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PointProblem {
    /// Not `n_var` values.
    #[error("has {got} variables, expected {expected}")]
    Variables {
        /// How many it has.
        got: usize,
        /// `n_var`.
        expected: usize,
    },
    /// A value outside [0, 1].
    #[error("variable {variable} is {value}, outside [0, 1]")]
    OutOfRange {
        /// The variable (0-based).
        variable: usize,
        /// Its value.
        value: f64,
    },
}

/// Why a result of a candidate that did not fail is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResultProblem {
    /// Not one value per objective.
    #[error("{got} objectives, expected {expected}")]
    Objectives {
        /// How many it has.
        got: usize,
        /// The number of objectives.
        expected: usize,
    },
    /// An objective that is not finite.
    #[error("objective {objective} is {value} (not finite; mark the evaluation failed instead)")]
    NotFinite {
        /// The objective (0-based).
        objective: usize,
        /// Its value.
        value: f64,
    },
    /// A violation that is negative or not finite.
    #[error("violation is {value}, must be finite and ≥ 0")]
    Violation {
        /// Its value.
        value: f64,
    },
}

/// The largest number of objectives accepted.
pub const MAX_OBJECTIVES: usize = 32;

/// Parents closer than this in a variable are not crossed (Deb's NSGA-II C code, `EPS`).
const SBX_EPS: f64 = 1.0e-14;

/// The algorithm's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Population size N (parents, and offspring per generation): even, 4..=10 000.
    pub population: usize,
    /// Probability that a pair of parents is crossed (SBX), in [0,1].
    pub crossover_probability: f64,
    /// SBX distribution index η_c, in [0, 1000] (larger: children closer to the parents).
    pub crossover_eta: f64,
    /// Per-variable mutation probability, in [0,1]; `None` = 1/n_var.
    pub mutation_probability: Option<f64>,
    /// Polynomial-mutation distribution index η_m, in [0, 1000].
    pub mutation_eta: f64,
    /// Seed of the random generator.
    pub seed: u64,
}

impl Default for Settings {
    /// N = 24, p_c = 0.9, η_c = 15, p_m = 1/n, η_m = 20, seed 1.
    fn default() -> Self {
        Self {
            population: 24,
            crossover_probability: 0.9,
            crossover_eta: 15.0,
            mutation_probability: None,
            mutation_eta: 20.0,
            seed: 1,
        }
    }
}

impl Settings {
    /// Checks every field, and the number of variables `n_var` (1..=64), with a message naming
    /// the field and its allowed range.
    pub fn validate(&self, n_var: usize) -> Result<(), Nsga2Error> {
        let setting = |field, value: String, allowed: &str| Nsga2Error::Setting {
            field,
            value,
            allowed: allowed.to_string(),
        };
        if !(1..=64).contains(&n_var) {
            return Err(setting(
                "number of variables",
                n_var.to_string(),
                "in 1..=64",
            ));
        }
        if !(4..=10_000).contains(&self.population) || !self.population.is_multiple_of(2) {
            return Err(setting(
                "population",
                self.population.to_string(),
                "even and in 4..=10000",
            ));
        }
        let probability = |field, p: f64| {
            if (0.0..=1.0).contains(&p) {
                Ok(())
            } else {
                Err(setting(field, p.to_string(), "in [0, 1]"))
            }
        };
        probability("crossover_probability", self.crossover_probability)?;
        if let Some(p) = self.mutation_probability {
            probability("mutation_probability", p)?;
        }
        let eta = |field, e: f64| {
            if (0.0..=1000.0).contains(&e) {
                Ok(())
            } else {
                Err(setting(field, e.to_string(), "finite and in [0, 1000]"))
            }
        };
        eta("crossover_eta", self.crossover_eta)?;
        eta("mutation_eta", self.mutation_eta)
    }

    /// The per-variable mutation probability for `n_var` variables.
    fn mutation_probability_for(&self, n_var: usize) -> f64 {
        self.mutation_probability
            .unwrap_or(1.0 / n_var.max(1) as f64)
    }
}

/// NSGA-II state; serialised, it is the checkpoint (a JSON round trip with serde_json's
/// `float_roundtrip` continues bit for bit). Deserialisation validates the state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "State")]
pub struct Nsga2 {
    settings: Settings,
    n_var: usize,
    n_obj: usize,
    generation: u64,
    /// Seed points placed first in generation 0.
    initial: Vec<Vec<f64>>,
    parents: Vec<Evaluated>,
}

/// The serialised form of [`Nsga2`], validated into it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    settings: Settings,
    n_var: usize,
    n_obj: usize,
    generation: u64,
    initial: Vec<Vec<f64>>,
    parents: Vec<Evaluated>,
}

impl TryFrom<State> for Nsga2 {
    type Error = Nsga2Error;

    fn try_from(s: State) -> Result<Self, Nsga2Error> {
        let mut nsga = Nsga2::new(s.settings, s.n_var, s.n_obj, s.initial)?;
        let expected = if s.generation == 0 {
            0
        } else {
            nsga.settings.population
        };
        if s.parents.len() != expected {
            return Err(Nsga2Error::CheckpointParents {
                generation: s.generation,
                expected,
                held: s.parents.len(),
            });
        }
        for (i, p) in s.parents.iter().enumerate() {
            check_point(&p.x, nsga.n_var).map_err(|problem| Nsga2Error::Point {
                role: "checkpoint parent",
                index: i,
                problem,
            })?;
            nsga.check_result(p).map_err(|problem| Nsga2Error::Result {
                role: "checkpoint parent",
                index: i,
                problem,
            })?;
        }
        nsga.generation = s.generation;
        nsga.parents = s.parents;
        Ok(nsga)
    }
}

/// A design point: `n_var` finite values in [0,1].
fn check_point(x: &[f64], n_var: usize) -> Result<(), PointProblem> {
    if x.len() != n_var {
        return Err(PointProblem::Variables {
            got: x.len(),
            expected: n_var,
        });
    }
    match x.iter().position(|v| !(0.0..=1.0).contains(v)) {
        Some(j) => Err(PointProblem::OutOfRange {
            variable: j,
            value: x[j],
        }),
        None => Ok(()),
    }
}

/// The random generator of one generation.
struct Draws(ChaCha8Rng);

impl Draws {
    fn new(seed: u64, generation: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(generation);
        Self(rng)
    }

    /// Uniform in [0,1), 53 bits.
    fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform index in 0..k (k ≥ 1), multiply-shift.
    fn index(&mut self, k: usize) -> usize {
        ((u128::from(self.0.next_u64()) * k as u128) >> 64) as usize
    }
}

impl Nsga2 {
    /// A new run at generation 0. `initial` (at most `population` points of `n_var` finite
    /// values in [0,1], e.g. the base tuning) are placed first among generation 0's candidates;
    /// a Latin hypercube fills the rest. `n_obj` must be in 1..=[`MAX_OBJECTIVES`].
    pub fn new(
        settings: Settings,
        n_var: usize,
        n_obj: usize,
        initial: Vec<Vec<f64>>,
    ) -> Result<Self, Nsga2Error> {
        settings.validate(n_var)?;
        if !(1..=MAX_OBJECTIVES).contains(&n_obj) {
            return Err(Nsga2Error::Setting {
                field: "number of objectives",
                value: n_obj.to_string(),
                allowed: format!("in 1..={MAX_OBJECTIVES}"),
            });
        }
        if initial.len() > settings.population {
            return Err(Nsga2Error::TooManyInitial {
                given: initial.len(),
                population: settings.population,
            });
        }
        for (i, x) in initial.iter().enumerate() {
            check_point(x, n_var).map_err(|problem| Nsga2Error::Point {
                role: "initial point",
                index: i,
                problem,
            })?;
        }
        Ok(Self {
            settings,
            n_var,
            n_obj,
            generation: 0,
            initial,
            parents: Vec::new(),
        })
    }

    /// The number of completed generations (calls of [`Nsga2::tell`]).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The current parents (empty at generation 0), in selection order: front by front, each
    /// front in ascending order of its index in parents ∪ offspring, the last front admitted
    /// by descending crowding distance.
    pub fn parents(&self) -> &[Evaluated] {
        &self.parents
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The number of design variables.
    pub fn n_var(&self) -> usize {
        self.n_var
    }

    /// The number of objectives.
    pub fn n_obj(&self) -> usize {
        self.n_obj
    }

    /// The candidates of the current generation (`population` points in [0,1]^n), a pure
    /// function of the state. Generation 0: the initial points, then a Latin hypercube.
    /// Later: offspring of the parents by crowded binary tournament, SBX and polynomial
    /// mutation; the tournament's ranks and crowding distances are those of the parents
    /// among themselves (recomputed here, so nothing but the parents is stored). The draw
    /// order is in the module documentation. Bit-for-bit reproducible on every platform: the
    /// SBX and mutation use `libm::pow` (the pinned pure-Rust libm), not the system's.
    pub fn ask(&self) -> Vec<Vec<f64>> {
        let mut draws = Draws::new(self.settings.seed, self.generation);
        if self.parents.is_empty() {
            self.initial_population(&mut draws)
        } else {
            self.offspring(&mut draws)
        }
    }

    /// Generation 0: the initial points then L stratified points per dimension.
    fn initial_population(&self, draws: &mut Draws) -> Vec<Vec<f64>> {
        let l = self.settings.population.saturating_sub(self.initial.len());
        let mut lhs = vec![vec![0.0; self.n_var]; l];
        for j in 0..self.n_var {
            let mut perm: Vec<usize> = (0..l).collect();
            for i in (1..l).rev() {
                let k = draws.index(i + 1);
                perm.swap(i, k);
            }
            for (i, point) in lhs.iter_mut().enumerate() {
                point[j] = (perm[i] as f64 + draws.uniform()) / l as f64;
            }
        }
        self.initial.iter().cloned().chain(lhs).collect()
    }

    /// Generation ≥ 1: `population` children of the parents.
    fn offspring(&self, draws: &mut Draws) -> Vec<Vec<f64>> {
        let (rank, crowding) = rank_and_crowding(&self.parents);
        let n = self.parents.len();
        let pm = self.settings.mutation_probability_for(self.n_var);
        let mut children = Vec::with_capacity(self.settings.population);
        for _ in 0..self.settings.population / 2 {
            let a = tournament(draws, n, &rank, &crowding);
            let b = tournament(draws, n, &rank, &crowding);
            let (mut c1, mut c2) = sbx(
                draws,
                &self.parents[a].x,
                &self.parents[b].x,
                self.settings.crossover_probability,
                self.settings.crossover_eta,
            );
            polynomial_mutation(draws, &mut c1, pm, self.settings.mutation_eta);
            polynomial_mutation(draws, &mut c2, pm, self.settings.mutation_eta);
            children.push(c1);
            children.push(c2);
        }
        children
    }

    /// Hands in the evaluations of this generation's candidates: `candidates` must be exactly
    /// [`Nsga2::ask`]'s answer (bit for bit) and `evaluated[i]` the result for
    /// `candidates[i]` (its `x` bit-identical to it). A non-failed result needs `n_obj` finite
    /// objectives and a finite violation ≥ 0; a failed one may hold anything (it is stored with
    /// no objectives and violation 0, so that the checkpoint stays valid JSON). Then the (μ+λ)
    /// selection of Deb et al. 2002 (sec. III-C): parents ∪ offspring sorted into fronts,
    /// whole fronts admitted while they fit, the last one by descending crowding distance
    /// (ties: lower index in parents ∪ offspring). On error the state is unchanged.
    pub fn tell(
        &mut self,
        candidates: &[Vec<f64>],
        evaluated: Vec<Evaluated>,
    ) -> Result<(), Nsga2Error> {
        let expected = self.ask();
        if candidates.len() != expected.len() {
            return Err(Nsga2Error::CandidateCount {
                generation: self.generation,
                expected: expected.len(),
                given: candidates.len(),
            });
        }
        if let Some(i) = (0..expected.len()).find(|&i| !same_bits(&candidates[i], &expected[i])) {
            return Err(Nsga2Error::NotAsked {
                index: i,
                generation: self.generation,
            });
        }
        if evaluated.len() != candidates.len() {
            return Err(Nsga2Error::EvaluationCount {
                given: evaluated.len(),
                candidates: candidates.len(),
            });
        }
        for (i, e) in evaluated.iter().enumerate() {
            if !same_bits(&e.x, &candidates[i]) {
                return Err(Nsga2Error::OutOfOrder { index: i });
            }
            self.check_result(e).map_err(|problem| Nsga2Error::Result {
                role: "evaluation",
                index: i,
                problem,
            })?;
        }
        let next_generation = self
            .generation
            .checked_add(1)
            .ok_or(Nsga2Error::GenerationOverflow)?;

        let mut pool = std::mem::take(&mut self.parents);
        pool.extend(evaluated.into_iter().map(|mut e| {
            if e.failed {
                e.objectives.clear();
                e.violation = 0.0;
            }
            e
        }));
        let selected = select(&pool, self.settings.population);
        let mut slots: Vec<Option<Evaluated>> = pool.into_iter().map(Some).collect();
        self.parents = selected
            .into_iter()
            .filter_map(|i| slots.get_mut(i).and_then(Option::take))
            .collect();
        self.generation = next_generation;
        Ok(())
    }

    /// A result's objectives and violation (failed results are not checked).
    fn check_result(&self, e: &Evaluated) -> Result<(), ResultProblem> {
        if e.failed {
            return Ok(());
        }
        if e.objectives.len() != self.n_obj {
            return Err(ResultProblem::Objectives {
                got: e.objectives.len(),
                expected: self.n_obj,
            });
        }
        if let Some(k) = e.objectives.iter().position(|v| !v.is_finite()) {
            return Err(ResultProblem::NotFinite {
                objective: k,
                value: e.objectives[k],
            });
        }
        if !(e.violation.is_finite() && e.violation >= 0.0) {
            return Err(ResultProblem::Violation { value: e.violation });
        }
        Ok(())
    }
}

/// Bit-for-bit equality of two points.
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(u, v)| u.to_bits() == v.to_bits())
}

/// The non-domination rank (0 = best) and crowding distance of every point.
fn rank_and_crowding(points: &[Evaluated]) -> (Vec<usize>, Vec<f64>) {
    let mut rank = vec![0; points.len()];
    let mut crowding = vec![0.0; points.len()];
    for (r, front) in non_dominated_sort(points).iter().enumerate() {
        for (&i, d) in front.iter().zip(crowding_distance(points, front)) {
            rank[i] = r;
            crowding[i] = d;
        }
    }
    (rank, crowding)
}

/// (μ+λ) environmental selection: the indices of the `size` survivors of `pool`, in selection
/// order.
fn select(pool: &[Evaluated], size: usize) -> Vec<usize> {
    let mut chosen = Vec::with_capacity(size);
    for front in non_dominated_sort(pool) {
        let room = size - chosen.len();
        if front.len() <= room {
            chosen.extend_from_slice(&front);
        } else {
            let distance = crowding_distance(pool, &front);
            let mut order: Vec<(f64, usize)> = distance.into_iter().zip(front).collect();
            // Descending distance, then ascending index.
            order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            chosen.extend(order.into_iter().take(room).map(|(_, i)| i));
        }
        if chosen.len() == size {
            break;
        }
    }
    chosen
}

/// Binary tournament with Deb's crowded comparison (2002, sec. III-B: lower rank wins, equal
/// rank → larger crowding distance wins), a tie settled by a coin. Three draws, always.
fn tournament(draws: &mut Draws, n: usize, rank: &[usize], crowding: &[f64]) -> usize {
    let a = draws.index(n);
    let mut b = draws.index(n.saturating_sub(1).max(1));
    if b >= a && n > 1 {
        b += 1;
    }
    let coin = draws.uniform();
    let (Some(&ra), Some(&rb)) = (rank.get(a), rank.get(b)) else {
        return a.min(n.saturating_sub(1));
    };
    if ra != rb {
        return if ra < rb { a } else { b };
    }
    let (da, db) = (crowding[a], crowding[b]);
    if da > db {
        a
    } else if db > da {
        b
    } else if coin < 0.5 {
        a
    } else {
        b
    }
}

/// Simulated binary crossover with bounds [0,1] (Deb & Agrawal 1995, "Simulated binary
/// crossover for continuous search space", Complex Systems 9; the bounded form of Deb's
/// NSGA-II C code, `realcross`). For y1 < y2 and u uniform:
///
/// β = 1 + 2 (y1 − 0)/(y2 − y1) for the lower child (1 + 2 (1 − y2)/(y2 − y1) for the upper),
/// α = 2 − β^−(η+1), β_q = (u α)^(1/(η+1)) if u ≤ 1/α else (1/(2 − u α))^(1/(η+1)),
/// c1 = ½ (y1 + y2 − β_q (y2 − y1)), c2 = ½ (y1 + y2 + β_q (y2 − y1)), clamped to [0,1].
fn sbx(
    draws: &mut Draws,
    p1: &[f64],
    p2: &[f64],
    probability: f64,
    eta: f64,
) -> (Vec<f64>, Vec<f64>) {
    let mut c1 = p1.to_vec();
    let mut c2 = p2.to_vec();
    let cross = draws.uniform() < probability;
    let exponent = 1.0 / (eta + 1.0);
    let beta_q = |u: f64, beta: f64| {
        let alpha = 2.0 - libm::pow(beta, -(eta + 1.0));
        if u <= 1.0 / alpha {
            libm::pow(u * alpha, exponent)
        } else {
            libm::pow(1.0 / (2.0 - u * alpha), exponent)
        }
    };
    for j in 0..c1.len().min(c2.len()) {
        let apply = draws.uniform();
        let u = draws.uniform();
        let swap = draws.uniform();
        if !(cross && apply < 0.5) {
            continue;
        }
        let (y1, y2) = if p1[j] < p2[j] {
            (p1[j], p2[j])
        } else {
            (p2[j], p1[j])
        };
        if y2 - y1 <= SBX_EPS {
            continue;
        }
        let lower = 0.5 * ((y1 + y2) - beta_q(u, 1.0 + 2.0 * y1 / (y2 - y1)) * (y2 - y1));
        let upper = 0.5 * ((y1 + y2) + beta_q(u, 1.0 + 2.0 * (1.0 - y2) / (y2 - y1)) * (y2 - y1));
        let (lower, upper) = (lower.clamp(0.0, 1.0), upper.clamp(0.0, 1.0));
        if swap < 0.5 {
            c1[j] = upper;
            c2[j] = lower;
        } else {
            c1[j] = lower;
            c2[j] = upper;
        }
    }
    (c1, c2)
}

/// Polynomial mutation with bounds [0,1] (Deb & Goyal 1996, "A combined genetic adaptive
/// search (GeneAS) for engineering design", Comp. Sci. and Informatics 26; Deb & Agrawal's
/// bounded variant of the NSGA-II C code, `real_mutate_ind`). With δ1 = y, δ2 = 1 − y and u
/// uniform:
///
/// u ≤ ½: δ_q = (2u + (1 − 2u)(1 − δ1)^(η+1))^(1/(η+1)) − 1,
/// u > ½: δ_q = 1 − (2(1 − u) + 2(u − ½)(1 − δ2)^(η+1))^(1/(η+1)),
/// y ← clamp(y + δ_q, 0, 1).
fn polynomial_mutation(draws: &mut Draws, x: &mut [f64], probability: f64, eta: f64) {
    let exponent = 1.0 / (eta + 1.0);
    for y in x.iter_mut() {
        let whether = draws.uniform();
        let u = draws.uniform();
        if whether >= probability {
            continue;
        }
        let (delta1, delta2) = (*y, 1.0 - *y);
        let delta_q = if u <= 0.5 {
            let val = 2.0 * u + (1.0 - 2.0 * u) * libm::pow(1.0 - delta1, eta + 1.0);
            libm::pow(val, exponent) - 1.0
        } else {
            let val = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * libm::pow(1.0 - delta2, eta + 1.0);
            1.0 - libm::pow(val, exponent)
        };
        *y = (*y + delta_q).clamp(0.0, 1.0);
    }
}

#[cfg(test)]
mod tests;

//! The EUSAMA road-holding result of a run on the test plate: `EUSAMA % = F_min / F_static ·
//! 100`, with `F_min` the minimum tyre–plate force during the sweep (`standards.md`; the
//! inverted formula `(F_static − F_min) / F_static` that circulates is not used).

use serde::Serialize;

/// Accumulates the minimum tyre–plate force and when it occurred.
#[derive(Debug, Clone)]
pub struct EusamaAccumulator {
    static_load: f64,
    sweep_end_s: f64,
    min_force: f64,
    t_at_min: f64,
}

/// The EUSAMA result (keys carry their units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Eusama {
    /// Minimum tyre–plate force over the static wheel load, in percent.
    pub eusama_percent: f64,
    /// Rating band of `eusama_percent`: 0–20 poor, 20–40 acceptable, > 40 good.
    pub eusama_rating: &'static str,
    /// Minimum tyre–plate force during the sweep [N].
    pub tyre_force_min_n: f64,
    /// Plate frequency at the minimum [Hz].
    pub frequency_at_min_hz: f64,
}

impl EusamaAccumulator {
    /// For a wheel of static load `static_load_n` [N] on a sweep ending at `sweep_end_s` [s]
    /// (samples after the sweep, when the plate has stopped, are ignored).
    pub fn new(static_load_n: f64, sweep_end_s: f64) -> Self {
        Self {
            static_load: static_load_n,
            sweep_end_s,
            min_force: f64::INFINITY,
            t_at_min: 0.0,
        }
    }

    /// Adds the tyre force [N] at time `t` [s].
    pub fn push(&mut self, t: f64, tyre_force_n: f64) {
        if t <= self.sweep_end_s && tyre_force_n < self.min_force {
            self.min_force = tyre_force_n;
            self.t_at_min = t;
        }
    }

    /// The result; `frequency` maps a time to the plate frequency [Hz].
    pub fn finish(&self, frequency: impl Fn(f64) -> f64) -> Eusama {
        let pct = 100.0 * self.min_force / self.static_load;
        Eusama {
            eusama_percent: pct,
            eusama_rating: rating(pct),
            tyre_force_min_n: self.min_force,
            frequency_at_min_hz: frequency(self.t_at_min),
        }
    }
}

/// The rating band in use for a EUSAMA percentage.
pub fn rating(percent: f64) -> &'static str {
    if percent > 40.0 {
        "good"
    } else if percent > 20.0 {
        "acceptable"
    } else {
        "poor"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_is_the_minimum_over_static_not_the_inverted_formula() {
        let mut acc = EusamaAccumulator::new(4000.0, 20.0);
        for (t, f) in [(1.0, 3500.0), (5.0, 1000.0), (9.0, 2500.0), (21.0, 0.0)] {
            acc.push(t, f);
        }
        let r = acc.finish(|t| 25.0 - t);
        assert_eq!(r.eusama_percent, 25.0);
        assert_eq!(r.eusama_rating, "acceptable");
        assert_eq!(r.frequency_at_min_hz, 20.0);
        assert_eq!(rating(45.0), "good");
        assert_eq!(rating(15.0), "poor");
    }
}

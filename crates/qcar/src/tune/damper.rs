//! A study's dampers, typed: each read and checked once, when the study is loaded, and each
//! candidate the base damper with the variables' parameters set on its typed values. The runs
//! of a generation take the typed damper as it is ([`super::Study::cases`]); the damper-file
//! text exists only where a file is written ([`super::Study::file_form`]: the batch text of
//! `--ask`, `pareto.json`, the Pareto damper files and the study's digest).

use qcar_core::scenario::DamperSpec;

/// The scales of a map damper's halves: its tune variables.
pub const MAP_SCALES: [&str; 2] = ["rebound_scale", "compression_scale"];

/// The numbers of a piecewise-linear damper, by their file names.
const PIECEWISE: [&str; 5] = [
    "rebound_low",
    "rebound_high",
    "compression_low",
    "compression_high",
    "knee",
];

/// A damper of a study, typed.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyDamper {
    /// The damper: a twin-tube's parameters resolved (the paper's values where its file is
    /// silent, the δ0 rule for the constant areas it leaves out), another model's numbers as
    /// its file gives them, a map's table read. Never [`DamperSpec::File`].
    pub spec: DamperSpec,
    /// What its file form starts from.
    pub(super) origin: Origin,
}

/// What a study damper's file form starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Origin {
    /// A damper file the study read, its index in [`super::Study`]'s files: 0 the base, then
    /// the references in their order.
    File(usize),
    /// The base damper with the study's variables set.
    Tuned,
}

impl StudyDamper {
    /// Whether it is a twin-tube (its parameters are the canonical names).
    pub fn is_twin_tube(&self) -> bool {
        matches!(self.spec, DamperSpec::TwinTube { .. })
    }

    /// The twin-tube parameters, for a twin-tube damper that is valid.
    pub fn twin_tube(&self) -> Option<&damper::TwinTubeParams> {
        match &self.spec {
            DamperSpec::TwinTube { params } => params.validate().ok().map(|()| params),
            _ => None,
        }
    }

    /// The value of parameter `name`: a twin-tube's canonical parameter as the model resolves
    /// it (the δ0 rule for a constant area its file leaves out), or a number of another
    /// model's damper (a map damper's scales are 1 unless its file gives them).
    pub fn value(&self, name: &str) -> Option<f64> {
        match &self.spec {
            DamperSpec::TwinTube { params } => params.get(name),
            _ => self
                .numbers()
                .into_iter()
                .find(|(n, _)| *n == name)
                .map(|(_, x)| x),
        }
    }

    /// The numbers a study may vary of a damper of another model than the twin-tube, by their
    /// file names: a linear damper's coefficient, a piecewise-linear one's slopes and knee, a
    /// map's two scales. Empty for a twin-tube (its names are [`damper::CANONICAL_NAMES`]).
    pub fn numbers(&self) -> Vec<(&'static str, f64)> {
        match &self.spec {
            DamperSpec::Linear { c_n_s_m } => vec![("c_n_s_m", *c_n_s_m)],
            DamperSpec::PiecewiseLinear(p) => PIECEWISE
                .into_iter()
                .zip([
                    p.rebound_low,
                    p.rebound_high,
                    p.compression_low,
                    p.compression_high,
                    p.knee,
                ])
                .collect(),
            DamperSpec::Map(m) => MAP_SCALES
                .into_iter()
                .zip([m.rebound_scale, m.compression_scale])
                .collect(),
            DamperSpec::TwinTube { .. } | DamperSpec::File { .. } => Vec::new(),
        }
    }

    /// The SI unit of parameter `name` (`""` for a name the damper does not have): a
    /// twin-tube's as the model states it, a linear or piecewise-linear damper's slopes in
    /// N s/m and its knee in m/s, a map's scales without one (`"–"`).
    pub fn unit(&self, name: &str) -> &'static str {
        match &self.spec {
            DamperSpec::TwinTube { .. } => damper::unit_of(name).unwrap_or(""),
            _ => match name {
                "c_n_s_m" => "N s/m",
                "knee" => "m/s",
                n if PIECEWISE.contains(&n) => "N s/m",
                n if MAP_SCALES.contains(&n) => "–",
                _ => "",
            },
        }
    }

    /// Sets parameter `name` to `value` (not validated); `false`, changing nothing, for a
    /// name the damper does not have. A twin-tube's `delta1` and `delta2` are set together
    /// (their sum is 1).
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        let slot = match &mut self.spec {
            DamperSpec::TwinTube { params } => {
                if !params.set(name, value) {
                    return false;
                }
                match name {
                    "delta1" => params.delta2 = 1.0 - value,
                    "delta2" => params.delta1 = 1.0 - value,
                    _ => {}
                }
                return true;
            }
            DamperSpec::Linear { c_n_s_m } if name == "c_n_s_m" => c_n_s_m,
            DamperSpec::PiecewiseLinear(p) => match name {
                "rebound_low" => &mut p.rebound_low,
                "rebound_high" => &mut p.rebound_high,
                "compression_low" => &mut p.compression_low,
                "compression_high" => &mut p.compression_high,
                "knee" => &mut p.knee,
                _ => return false,
            },
            DamperSpec::Map(m) => match name {
                "rebound_scale" => &mut m.rebound_scale,
                "compression_scale" => &mut m.compression_scale,
                _ => return false,
            },
            _ => return false,
        };
        *slot = value;
        true
    }

    /// Checks the damper as a scenario's would be checked (every parameter in its range).
    pub fn validate(&self) -> Result<(), damper::InvalidValue> {
        match &self.spec {
            DamperSpec::TwinTube { params } => params.validate(),
            // the model's coefficient `c` is the file's `c_n_s_m`
            DamperSpec::Linear { c_n_s_m } => {
                damper::Linear::new(*c_n_s_m)
                    .map(|_| ())
                    .map_err(|e| damper::InvalidValue {
                        field: "c_n_s_m".into(),
                        ..e
                    })
            }
            DamperSpec::PiecewiseLinear(p) => p.validate(),
            DamperSpec::Map(m) => m.build().map(|_| ()),
            DamperSpec::File { .. } => Err(damper::InvalidValue::new(
                "model",
                "file",
                "the damper itself, not another file",
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn twin_tube() -> StudyDamper {
        StudyDamper {
            spec: DamperSpec::TwinTube {
                params: damper::TwinTubeParams::paper(),
            },
            origin: Origin::Tuned,
        }
    }

    #[test]
    fn a_twin_tube_split_is_set_together_and_a_constant_area_becomes_explicit() {
        let mut d = twin_tube();
        // the δ0 rule: Aconst_AB = δ0 Amax_BA
        assert_eq!(d.value("a_const_ab"), Some(0.1 * 2.04e-5));
        assert!(d.set("delta1", 0.25));
        assert_eq!(d.value("delta2"), Some(0.75));
        assert!(d.set("a_const_ab", 3e-7));
        assert!(d.set("delta0", 0.2));
        // the set area stays; the others follow δ0
        assert_eq!(d.value("a_const_ab"), Some(3e-7));
        assert_eq!(d.value("a_const_ba"), Some(0.2 * 2.04e-5));
        assert!(!d.set("c_n_s_m", 1.0));
        assert!(d.validate().is_ok());
        assert!(d.set("a2", 1e-4)); // a2 < a1: no valid damper
        assert!(d.validate().is_err());
        assert!(d.twin_tube().is_none());
    }

    #[test]
    fn another_models_numbers_are_its_file_names() {
        let mut d = StudyDamper {
            spec: DamperSpec::Linear { c_n_s_m: 1500.0 },
            origin: Origin::Tuned,
        };
        assert_eq!(d.numbers(), vec![("c_n_s_m", 1500.0)]);
        assert!(d.set("c_n_s_m", 2000.0));
        assert_eq!(d.value("c_n_s_m"), Some(2000.0));
        assert!(!d.set("knee", 0.1));
        assert!(!d.is_twin_tube());
        assert_eq!(d.unit("c_n_s_m"), "N s/m");
        assert_eq!(d.unit("knee"), "m/s");
        assert_eq!(d.unit("rebound_scale"), "–");
        assert_eq!(twin_tube().unit("pk"), "Pa");
        assert!(d.set("c_n_s_m", -1.0));
        assert!(d.validate().is_err());
    }
}

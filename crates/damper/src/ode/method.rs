//! The integration methods behind [`crate::ode::solve`], named as in scenario files and on
//! the command line.
//!
//! [`Method`] is usable directly at the file edge: it (de)serialises with the names of the
//! scenario format (`"rodas4p2"`, `"tr_bdf2"`, …, [`Method::name`]), derives a JSON Schema,
//! and parses from those names or the command line's spellings (`tr-bdf2`) with an error
//! that lists the valid names ([`std::str::FromStr`], [`ParseMethodError`]).

use crate::error::InvalidValue;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::ode::rosenbrock::tableau::{RODAS4, RODAS4P2, RODAS5P, Tableau};

/// Integration methods offered behind [`crate::ode::solve`]: the native Rosenbrock methods
/// ([`crate::ode::rosenbrock`]) and those of diffsol; `docs/damper.md` has the measurement
/// that chose the default. Serialised by [`Method::name`].
///
/// The JSON Schema (the scenario format's `solver.method` in `qcar schema`) is the
/// definition `MethodName` with one plain-text description per name, the default first.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema,
)]
#[schemars(
    rename = "MethodName",
    description = "Integration method names in scenario files."
)]
pub enum Method {
    /// Rodas4P2 (Steinebach 2020), native: Rodas4's structure with the Prothero–Robinson
    /// order conditions, so the order does not drop on stiff non-autonomous problems (the
    /// default: fewest steps and fastest at rtol 1e-5…1e-7 on the rig, `docs/damper.md`).
    #[default]
    #[serde(rename = "rodas4p2")]
    #[schemars(description = "Rodas4P2, the native Rosenbrock method (the default).")]
    Rodas4P2,
    /// Rodas4 (Hairer–Wanner), a native Rosenbrock method ([`crate::ode::rosenbrock`]):
    /// order 4(3), L-stable, one analytic Jacobian and one small dense LU per step, order-3
    /// dense output, native `max_step`, no allocation while stepping.
    #[serde(rename = "rodas4")]
    #[schemars(description = "Rodas4, native Rosenbrock.")]
    Rodas4,
    /// Rodas5P (Steinebach 2023), native: order 5(4), eight stages, order-4 dense output.
    #[serde(rename = "rodas5p")]
    #[schemars(description = "Rodas5P, native Rosenbrock.")]
    Rodas5P,
    /// Variable-order (1–5) BDF with a dense LU of the iteration matrix, reused across steps
    /// (fewest right-hand-side evaluations of the diffsol methods on these stiff, kinked
    /// right-hand sides).
    #[serde(rename = "bdf")]
    #[schemars(description = "Variable-order BDF (diffsol).")]
    Bdf,
    /// ESDIRK 3(4), L-stable singly diagonally implicit Runge–Kutta (diffsol).
    #[serde(rename = "esdirk34")]
    #[schemars(description = "ESDIRK 3(4).")]
    Esdirk34,
    /// TR-BDF2, order 2, L-stable (diffsol).
    #[serde(rename = "tr_bdf2")]
    #[schemars(description = "TR-BDF2.")]
    TrBdf2,
    /// Tsitouras 4(5), explicit (diffsol): what a first simulator would use; step-limited by
    /// the oil column stiffness.
    #[serde(rename = "tsit45")]
    #[schemars(description = "Tsitouras 4(5), explicit.")]
    Tsit45,
}

impl Method {
    /// Every method, for benchmarks and tests.
    pub const ALL: [Method; 7] = [
        Method::Rodas4,
        Method::Rodas4P2,
        Method::Rodas5P,
        Method::Bdf,
        Method::Esdirk34,
        Method::TrBdf2,
        Method::Tsit45,
    ];

    /// The name in scenario files (the serde name) and in [`std::fmt::Display`]:
    /// `rodas4p2`, `rodas4`, `rodas5p`, `bdf`, `esdirk34`, `tr_bdf2`, `tsit45`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Bdf => "bdf",
            Method::Rodas4 => "rodas4",
            Method::Rodas4P2 => "rodas4p2",
            Method::Rodas5P => "rodas5p",
            Method::Esdirk34 => "esdirk34",
            Method::TrBdf2 => "tr_bdf2",
            Method::Tsit45 => "tsit45",
        }
    }

    /// The command line's spelling (`qcar rig --method`): [`Method::name`] with `-` for `_`
    /// (`tr-bdf2`); [`std::str::FromStr`] accepts both.
    pub fn cli_name(self) -> &'static str {
        match self {
            Method::TrBdf2 => "tr-bdf2",
            m => m.name(),
        }
    }

    /// A short description.
    pub fn describe(self) -> &'static str {
        match self {
            Method::Rodas4 => {
                "native Rodas4 (Rosenbrock 4(3), L-stable, analytic Jacobian, dense LU)"
            }
            Method::Rodas4P2 => {
                "native Rodas4P2 (Rosenbrock 4(3), Prothero-Robinson order, analytic Jacobian)"
            }
            Method::Rodas5P => {
                "native Rodas5P (Rosenbrock 5(4), Prothero-Robinson order, analytic Jacobian)"
            }
            Method::Bdf => "diffsol 0.19 BDF (variable order 1-5, dense LU, analytic Jacobian)",
            Method::Esdirk34 => "diffsol 0.19 ESDIRK34 (dense LU, analytic Jacobian)",
            Method::TrBdf2 => "diffsol 0.19 TR-BDF2 (dense LU, analytic Jacobian)",
            Method::Tsit45 => "diffsol 0.19 Tsit45 (explicit)",
        }
    }

    /// Whether this build can integrate with the method: the native ones always, diffsol's
    /// with the cargo feature `diffsol`.
    pub fn available(self) -> bool {
        self.tableau().is_some() || cfg!(feature = "diffsol")
    }

    /// The error for a diffsol method in a build without the `diffsol` feature, naming the
    /// field `method` and what is allowed.
    pub fn unavailable(self) -> InvalidValue {
        InvalidValue::new(
            "method",
            self.name(),
            "a native Rosenbrock method (rodas4p2, rodas4, rodas5p); diffsol's methods (bdf, \
             esdirk34, tr_bdf2, tsit45) need qcar built with the `diffsol` feature \
             (`cargo build --release -p qcar --features diffsol`)",
        )
    }

    /// The tableau of a native Rosenbrock method; `None` for the diffsol methods.
    pub fn tableau(self) -> Option<&'static Tableau> {
        match self {
            Method::Rodas4 => Some(&RODAS4),
            Method::Rodas4P2 => Some(&RODAS4P2),
            Method::Rodas5P => Some(&RODAS5P),
            Method::Bdf | Method::Esdirk34 | Method::TrBdf2 | Method::Tsit45 => None,
        }
    }
}

impl std::fmt::Display for Method {
    /// [`Method::name`].
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A method name that is not one of [`Method::ALL`]'s names.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown integration method `{given}`: valid are {}", valid_names())]
pub struct ParseMethodError {
    /// The name that was given.
    pub given: String,
}

/// The valid names, in [`Method::ALL`] order, with the command line's other spelling.
fn valid_names() -> String {
    Method::ALL
        .iter()
        .map(|m| {
            if m.cli_name() == m.name() {
                m.name().to_string()
            } else {
                format!("{} (or {})", m.name(), m.cli_name())
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

impl std::str::FromStr for Method {
    type Err = ParseMethodError;

    /// [`Method::name`] or [`Method::cli_name`], exactly (case-sensitive, as the scenario
    /// format).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s || m.cli_name() == s)
            .ok_or_else(|| ParseMethodError { given: s.into() })
    }
}

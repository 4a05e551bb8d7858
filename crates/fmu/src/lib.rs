//! # qcar-fmu
//!
//! Every qcar damper — the twin-tube of Ferdek & Łuczko (2012), the linear, the piecewise
//! linear and the map damper — as an FMI 2.0 Co-Simulation FMU, for Simulink, Modelica
//! tools, Adams and Python (`fmpy`). `qcar fmu DAMPER.json` packs it: the model description
//! ([`model_description`]), this crate's `cdylib` as `binaries/linux64/<id>.so`, and the
//! damper as `resources/damper.json` ([`FmuSpec`]), which the binary reads at
//! `fmi2Instantiate`.
//!
//! - inputs: the stroke `x` [m] and stroke velocity `v` [m/s], positive in rebound;
//! - outputs: the force `F` [N] (positive in rebound) and the absorbed power `F v` [W]; for
//!   the twin-tube also the chamber pressures `p_A`, `p_B`, `p_C` and their minimum `p_min`
//!   [Pa, absolute] and `cavitation` (the lowest pressure below 10 kPa);
//! - parameters: every parameter of the damper file (its key, unit and value as start), fixed
//!   (set before `fmi2ExitInitializationMode`, checked there); for the twin-tube the relative
//!   tolerance `rtol` of the pressures' integration.
//!
//! Between communication points the twin-tube's pressures are integrated by the damper
//! crate's Rosenbrock method on the host's stroke continued as a polynomial ([`instance`]).
//! The state is cheap (three pressures and the inputs), so `canGetAndSetFMUstate` and
//! `canSerializeFMUstate` are provided.
//!
//! # Layout
//!
//! - [`spec`]: the resource file and the variables, one definition for the model
//!   description and the binary;
//! - [`model_description`]: the XML;
//! - [`instance`]: one instance's state machine and step, as safe Rust;
//! - [`ffi`]: the `fmi2…` C functions over it.
//!
//! # Example
//!
//! The paper's damper, instantiated, initialised and stepped through one millisecond of
//! rebound, as a host does (here through the safe [`instance::Instance`], the C functions
//! call the same):
//!
//! ```
//! use qcar_fmu::instance::Instance;
//! use qcar_fmu::spec::{FmuDamper, FmuSpec, VR_F, VR_V};
//!
//! let spec = FmuSpec {
//!     guid: "{example}".into(),
//!     model_name: "paper".into(),
//!     damper: FmuDamper::TwinTube {
//!         params: damper::TwinTubeParams::paper(),
//!         orifice_law: damper::OrificeLaw::default(),
//!     },
//!     rtol: 1e-6,
//! };
//! let mut fmu = Instance::new(spec);
//! fmu.setup_experiment(None, 0.0)?;
//! fmu.enter_initialization()?;
//! fmu.exit_initialization()?;
//! fmu.set_real(VR_V, 0.5)?; // 0.5 m/s in rebound
//! fmu.do_step(0.0, 1e-3)?;
//! // the rebound chamber's pressure has risen: the damper pulls back
//! assert!(fmu.get_real(VR_F)? > 0.0);
//! # Ok::<(), qcar_fmu::instance::FmuError>(())
//! ```

pub mod ffi;
pub mod instance;
pub mod model_description;
pub mod spec;

pub use model_description::model_description;
pub use spec::{FmuDamper, FmuSpec, RESOURCE_FILE};

//! The three FMU models behind the [`crate::fmi2`] layer: each is one file holding its variable
//! table (name, explicit value reference, type, causality, variability, unit, description, range
//! and an accessor into the model) and the behaviour the layer calls; nothing else.
//!
//! * [`EhaArmPlant`] — the arm with its two actuators ([`crate::plant::Plant`]).
//! * [`EhaController`] — the four controllers ([`crate::control::AnyController`]).
//! * [`EhaDemand`] — the position demand: the paper's cases or a table from the FMU's resources
//!   (the demand source of the SSP system `EhaArmClosedLoop`).
//!
//! Value references are a public contract and never change: an FMU's own variables carry
//! explicit ones below [`table::PARAMETER_VR_BASE`]; the Real parameters of a library
//! `ParamSpec` catalogue take the ones `modelDescription/<modelIdentifier>.vrs` records under
//! their names (compiled in), so a catalogue is ordered by meaning. The registry records every
//! name with its value reference, append-only, and `tests/model_description.rs` fails if one
//! changes or a variable is not recorded.
//!
//! # Adding a variable
//! A controller parameter is a field of a settings struct declared with
//! [`tunables!`](crate::tunables) (its doc comment, `#[fmu(name, unit, min, max)]` and
//! `#[preset(...)]`), used in the law; it takes the next free value reference. Another
//! variable is one line in the FMU's `OWN` table (the next free value reference below
//! [`table::PARAMETER_VR_BASE`]) or, for the plant, a row of its `ParamSpec` catalogue. Then
//! regenerate the committed files: `EHA_REGENERATE=1 cargo test --test model_description` (the
//! test fails, saying so, until they are).
//!
//! # Adding an FMU
//! 1. A model file here: a struct implementing [`crate::fmi2::Model`], with its `OWN` table built
//!    from the constructors of [`table`] and the three statics `VARIABLES`, `POSITIONS`, `TABLE`
//!    (see [`crate::fmi2::VariableTable`]); re-export it below.
//! 2. A `cdylib` crate `build/fmus/<name>` whose `lib.rs` is `eha::export_fmi2!(eha::fmu::Name);`,
//!    listed in the workspace.
//! 3. Its committed `modelDescription/<Name>.xml` and `.vrs` (a case in
//!    `tests/model_description.rs`, then regenerate as above), and its packaging in
//!    `build/packager`.

pub mod controller;
pub mod demand;
pub mod plant;
pub mod table;

pub use controller::EhaController;
pub use demand::EhaDemand;
pub use plant::EhaArmPlant;
pub use table::REAL_TYPES;

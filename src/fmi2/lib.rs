//! `eha-fmi2`: a model-agnostic FMI 2.0 Co-Simulation layer. It depends on no model: the
//! compiler keeps hydraulics, controllers and plant out of it, and a model reaches it only
//! through the [`Model`] trait.
//!
//! Layering inside the crate (each module only uses the ones below it):
//!
//! * [`abi`] — one generic `extern "C"` function per fmi2 function, and the
//!   [`export_fmi2!`] macro that exports them for one model as one-line `#[no_mangle]` shims.
//!   All argument checks, the state machine ([`state`]), logging ([`log`]) and FMU states
//!   ([`serialize`]) live here, so a model never sees a pointer or the FMI handle.
//! * [`serialize`] — FMU states as bytes (fmi2SerializeFMUstate and back).
//! * [`instance`] — one instance: the model, the layer's own state, the logger, the FMU
//!   states it owns.
//! * [`baked`] — a parameter set baked into an FMU's resources: start values of its own under
//!   a new model name, modelIdentifier and GUID, applied at instantiation and reset.
//! * [`check`] — the per-value checks of fmi2Set/Get and of a baked set: lookup, settability
//!   by state, each value against its variable.
//! * [`state`] — the FMI 2.0 state machine; [`log`] — the logger and its categories;
//!   [`resource`] — the resources folder from fmuResourceLocation.
//! * [`xml`] — the modelDescription.xml generated from the table (with its
//!   UnitDefinitions from [`units`]), and the GUID derived from it.
//! * [`model`] — what a model provides: the [`Model`] trait, a static [`VariableTable`] (each
//!   [`Variable`] with its explicit value reference and its [`Access`] into the model), and the
//!   [`StateVisitor`] that saves and restores its dynamic state.
//! * [`types`] — the C types of the standard's headers, on `libc`'s C types (no bindgen);
//!   [`units`] — unit strings → SI base-unit exponents; [`hash`] — FNV-1a.
//!
//! The crate's tests (`src/fmi2/tests/`) hold the layer to the standard on a toy model; the
//! product's FMU tests (`tests/fmi2_*` of the root crate) include their harness for the real
//! models.
//!
//! # A new FMU
//! Implement [`Model`] for a struct (its table as three `static`s, see [`VariableTable`]) and
//! export it from a `cdylib` crate with `eha_fmi2::export_fmi2!(MyModel);`.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]
// The standard's C names (fmi2OK, componentEnvironment, ...) are kept verbatim.
#![allow(non_upper_case_globals, non_snake_case, non_camel_case_types)]

pub mod abi;
pub mod baked;
pub mod check;
pub mod hash;
pub mod instance;
pub mod log;
pub mod model;
pub mod resource;
pub mod serialize;
pub mod state;
pub mod types;
pub mod units;
pub mod xml;

pub use model::{
    positions, positions_len, Access, BaseType, Causality, DefaultExperiment, Dependencies,
    EnumItem, Initial, Model, ModelInfo, StateVisitor, TypeDefinition, VarType, Variability,
    Variable, VariableTable,
};
pub use xml::{guid, model_description_xml};

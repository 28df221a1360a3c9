//! A model-agnostic FMI 2.0 Co-Simulation layer.
//!
//! * [`types`] — the C types of the standard's headers, declared in the crate (no bindgen).
//! * [`model`] — the [`Model`] trait a model implements: a static [`VariableTable`] (each
//!   [`Variable`] with its explicit value reference and its [`Access`]or into the model) plus
//!   behaviour.
//! * [`abi`] — one generic `extern "C"` function per fmi2 function and the [`crate::export_fmi2!`]
//!   macro that exports them for one model. All argument checks, the state machine
//!   ([`state`]), logging ([`log`]) and FMU states ([`serialize`]) live here, so a model never
//!   sees a pointer or the FMI handle.
//! * [`xml`] — the modelDescription.xml generated from the table, and the GUID derived from it.
//! * [`units`] — unit strings → SI base-unit exponents for UnitDefinitions.

// The standard's C names (fmi2OK, componentEnvironment, ...) are kept verbatim.
#![allow(non_upper_case_globals, non_snake_case, non_camel_case_types)]

pub mod abi;
pub mod instance;
pub mod log;
pub mod model;
pub mod serialize;
pub mod state;
pub mod types;
pub mod units;
pub mod xml;

pub use model::{
    positions, positions_len, Access, BaseType, Causality, DefaultExperiment, Dependencies,
    EnumItem, Initial, Model, ModelInfo, TypeDefinition, VarType, Variability, Variable,
    VariableTable,
};
pub use xml::{guid, model_description_xml};

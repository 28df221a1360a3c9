//! # eha — electro-hydraulic 2-DOF arm, its controllers, and their FMI 2.0 / 3.0 Co-Simulation wrappers
//!
//! Design source: Guo, Yin, Yu, Jiang, *Coupled-disturbance-observer-based position tracking control
//! for a cascade electro-hydraulic system*, ISA Transactions (2017). Equation numbers in the docs
//! refer to that paper; where the printed equations cannot be taken literally the reading adopted is
//! stated next to the code and collected, numbered, in [`readings`]: "reading N" in the docs is
//! its heading "Reading N".
//!
//! Layering (each layer only knows the ones above it):
//!
//! * [`types`], [`params`] — SI signal types shared by plant and controllers, and the paper's
//!   parameter tables (Table 1, Table 2) as defaults.
//! * [`arm_model`] — the arm's kinematics and inertia seen from its cylinders (mount geometry,
//!   Lagrange dynamics, reflected inertia): one model, used by the plant with its true parameters
//!   and by the controllers' equivalent mass with their nominal ones.
//! * [`plant`] — the physics: two servo-valve/cylinder actuators (eq. 2) driving the 2-DOF arm,
//!   with the `coupled` and `paper` load models. Knows nothing about control or FMI.
//! * [`control`] — the four controllers behind one [`control::Controller`] trait. They see only
//!   measurements, demands and *nominal* parameters, never the plant's true loads, and never
//!   import the plant.
//! * [`fmi2`] — the model-agnostic FMI 2.0 and FMI 3.0 Co-Simulation layer (ABI types, state
//!   machine, argument checks, logging, FMU state, modelDescription generation): the workspace crate
//!   `eha-fmi2` (`src/fmi2/`), which cannot see this crate. It lends the models its
//!   [`fmi2::StateVisitor`].
//! * [`fmu`] — the two FMU models (`EhaController`, `EhaArmPlant`): variable tables mapping value
//!   references onto the library above. The shared libraries themselves are thin crates under
//!   `build/fmus/` that only instantiate the export macro.
//!
//! What measures the product is not part of it: the native closed loop (demand cases, metrics,
//! the results table), the robustness envelope and Monte Carlo, the observer study and the
//! analysis binaries (`eha-closed-loop`, `eha-robustness`, `eha-observer`, `eha-linearise`) are
//! the workspace crate `eha-lab` (`tests/lab/`), which sits on top of this crate; nothing here
//! imports it, so the FMU libraries link only the product.
#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

pub mod arm_model;
pub mod control;
pub mod demand_table;
mod enumeration;
/// The FMI 2.0 / 3.0 layer (the `eha-fmi2` crate), re-exported so that `eha::fmi2::...` paths work.
pub use eha_fmi2 as fmi2;
/// Exports one model's fmi2 symbols (see [`eha_fmi2::export_fmi2!`]).
pub use eha_fmi2::export_fmi2;
/// Exports one model's fmi3 symbols (see [`eha_fmi2::export_fmi3!`]).
pub use eha_fmi2::export_fmi3;
pub mod fmu;
pub mod params;
pub mod plant;
/// The paper's readings adopted, numbered (documentation only).
pub mod readings;
pub mod rng;
pub mod tunables;
pub mod types;

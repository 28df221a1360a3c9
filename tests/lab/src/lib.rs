//! # eha-lab — what measures the product: the native closed loop, the robustness and observer studies
//!
//! The lab sits on top of the product (the `eha` crate: plant, controllers, FMU models) and the
//! product knows nothing of it, so the FMU libraries under `build/fmus/` link only the product.
//!
//! * [`sim`] — the native closed loop (no FMI): demand cases, sensor noise, metrics, the results
//!   table.
//! * [`robustness`] — the robustness envelope and the Monte Carlo (issue 8): perturbed plants,
//!   realistic sensing, the true plant's inverse (feasibility, capacity bound), verdicts.
//! * [`observer_study`] — the observer structures under realistic sensing (issue 8, item 4).
//! * [`valve`] — valve activity: the command above 50 Hz, rail time caused by noise (issue 19).
//!
//! The analysis binaries (`src/bin/`): `eha-closed-loop` (the results table), `eha-robustness`
//! (the envelope and the Monte Carlo, run by `build/main.sh`), `eha-observer` (the observer
//! study), `eha-linearise` (the sampled closed loop linearised along a run). Run them with
//! `cargo run --release -p eha-lab --bin NAME -- --help`.
#![warn(missing_docs)]

pub mod observer_study;
pub mod robustness;
pub mod sim;
pub mod valve;

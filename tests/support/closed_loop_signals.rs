//! The signals that close the loop between the FMUs, derived from their variable tables (the one
//! source of truth) rather than listed again: the measurements are the controller inputs the
//! plant outputs, the demand the controller inputs the plant reads too. Included with `#[path]`
//! by the test crates that wire the two FMUs by hand.
#![allow(dead_code)]

use eha::fmi2::{Causality, Model};
use eha::fmu::{EhaArmPlant, EhaController};

/// Names of `M`'s variables of causality `c`, in the table's order.
fn names_of<M: Model>(c: Causality) -> impl Iterator<Item = &'static str> {
    M::variables()
        .iter()
        .filter(move |v| v.causality == c)
        .map(|v| v.name)
}

/// The controller inputs that `P` has with causality `c`, in the controller's order.
fn controller_inputs_that_plant_has(c: Causality) -> Vec<&'static str> {
    let plant: Vec<_> = names_of::<EhaArmPlant>(c).collect();
    names_of::<EhaController>(Causality::Input)
        .filter(|n| plant.contains(n))
        .collect()
}

/// The measurements the plant hands the controller (y, v, pL, xv of each actuator).
pub fn measurements() -> Vec<&'static str> {
    controller_inputs_that_plant_has(Causality::Output)
}

/// The demand both FMUs read (y_ref and its first two derivatives of each actuator).
pub fn demand() -> Vec<&'static str> {
    controller_inputs_that_plant_has(Causality::Input)
}

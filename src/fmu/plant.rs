//! `EhaArmPlant`: the arm with its two electro-hydraulic actuators as an FMI 2.0 Co-Simulation
//! model.
//!
//! `fmi2DoStep(t, h)` holds the inputs set for time t (valve voltages and, for the paper load
//! model, the demand) constant over [t, t+h] and integrates the plant (RK4 substeps of at most
//! `internal_step`); the outputs then describe the plant at t+h. Outputs never depend on the
//! inputs at the same communication point (dependencies=""): a master may step the controller
//! first and the plant second without an algebraic loop. Before the first step the outputs show
//! the start equilibrium (at rest at `y1_start`, `y2_start`, the pressures holding gravity).

use super::table::{
    catalogue_description, enumeration, input, model_info, output, parse_registry, registry_len,
    with_catalogue, with_real_types, Registry,
};
use std::borrow::Cow;

use crate::fmi2::{
    positions, positions_len, Dependencies, Model, ModelInfo, TypeDefinition, Variability,
    Variable, VariableTable,
};
use crate::plant::{LoadModel, Plant, PlantConfig, PlantOutputs};
use crate::tunables::first_paragraph;
use crate::types::{Demand, StateVisitor, Vec2, VisitState};

static TYPES: [TypeDefinition; 8] = with_real_types([LoadModel::TYPE]);

const C: Variability = Variability::Continuous;
/// The outputs are plant states (or functions of them): none depends on an input at the same
/// communication point.
const NO_INPUTS: Dependencies = Dependencies::Only(&[]);

/// The plant's own variables, each with its explicit value reference (below
/// [`super::table::PARAMETER_VR_BASE`]; a new variable takes the next free one).
#[rustfmt::skip]
const OWN: [Variable<EhaArmPlant>; 25] = [
    input(0, "u1", "V", "Valve voltage of actuator 1 (shoulder), held over the step (V; clipped at +-voltage_limit)", |m| m.u[0], |m, x| m.u[0] = x),
    input(1, "u2", "V", "Valve voltage of actuator 2 (elbow), held over the step (V; clipped at +-voltage_limit)", |m| m.u[1], |m, x| m.u[1] = x),
    input(2, "y1_ref", "m", "Demanded position of cylinder 1 from mid-stroke (m); used only by load_model = paper", |m| m.demand.position[0], |m, x| m.demand.position[0] = x),
    input(3, "y2_ref", "m", "Demanded position of cylinder 2 from mid-stroke (m); used only by load_model = paper", |m| m.demand.position[1], |m, x| m.demand.position[1] = x),
    input(4, "y1_ref_der", "m/s", "Demanded velocity of cylinder 1 (m/s); used only by load_model = paper", |m| m.demand.velocity[0], |m, x| m.demand.velocity[0] = x),
    input(5, "y2_ref_der", "m/s", "Demanded velocity of cylinder 2 (m/s); used only by load_model = paper", |m| m.demand.velocity[1], |m, x| m.demand.velocity[1] = x),
    input(6, "y1_ref_der2", "m/s2", "Demanded acceleration of cylinder 1 (m/s2); used only by load_model = paper", |m| m.demand.acceleration[0], |m, x| m.demand.acceleration[0] = x),
    input(7, "y2_ref_der2", "m/s2", "Demanded acceleration of cylinder 2 (m/s2); used only by load_model = paper", |m| m.demand.acceleration[1], |m, x| m.demand.acceleration[1] = x),
    output(8, "y1", "m", C, "Position of cylinder 1 from mid-stroke, state x_11 of eq. (1) (m)", NO_INPUTS, |m| m.out.measurement.position[0]),
    output(9, "v1", "m/s", C, "Velocity of cylinder 1, state x_12 (m/s)", NO_INPUTS, |m| m.out.measurement.velocity[0]),
    output(10, "pL1", "Pa", C, "Load pressure of actuator 1, state x_13 (Pa)", NO_INPUTS, |m| m.out.measurement.load_pressure[0]),
    output(11, "xv1", "m", C, "Servo-valve spool position of actuator 1, state x_14 (m)", NO_INPUTS, |m| m.out.measurement.spool_position[0]),
    output(12, "y2", "m", C, "Position of cylinder 2 from mid-stroke, state x_21 (m)", NO_INPUTS, |m| m.out.measurement.position[1]),
    output(13, "v2", "m/s", C, "Velocity of cylinder 2, state x_22 (m/s)", NO_INPUTS, |m| m.out.measurement.velocity[1]),
    output(14, "pL2", "Pa", C, "Load pressure of actuator 2, state x_23 (Pa)", NO_INPUTS, |m| m.out.measurement.load_pressure[1]),
    output(15, "xv2", "m", C, "Servo-valve spool position of actuator 2, state x_24 (m)", NO_INPUTS, |m| m.out.measurement.spool_position[1]),
    output(16, "a1", "m/s2", C, "Acceleration of cylinder 1 under the held voltage (m/s2)", NO_INPUTS, |m| m.out.acceleration[0]),
    output(17, "a2", "m/s2", C, "Acceleration of cylinder 2 under the held voltage (m/s2)", NO_INPUTS, |m| m.out.acceleration[1]),
    output(18, "theta1", "rad", C, "Shoulder joint angle, upper arm from the horizontal (rad)", NO_INPUTS, |m| m.out.joint_angle[0]),
    output(19, "theta2", "rad", C, "Elbow joint angle, forearm relative to the upper arm (rad)", NO_INPUTS, |m| m.out.joint_angle[1]),
    output(20, "FL1", "N", C, "Load force on rod 1, F_L1 = F_net1 - m1*a1 against eq. (2)'s lumped mass (N)", NO_INPUTS, |m| m.out.load_force[0]),
    output(21, "FL2", "N", C, "Load force on rod 2, F_L2 = F_net2 - m2*a2 (N)", NO_INPUTS, |m| m.out.load_force[1]),
    output(22, "d1", "m/s2", C, "Disturbance d1 = FL1/m1 that the observers estimate (m/s2)", NO_INPUTS, |m| m.out.disturbance[0]),
    output(23, "d2", "m/s2", C, "Disturbance d2 = FL2/m2 (m/s2)", NO_INPUTS, |m| m.out.disturbance[1]),
    enumeration(24, "load_model", "LoadModel", "Load model: 1 coupled (physically exact, default), 2 paper (the paper's Lagrange loads on the demanded motion)",
        |m| m.cfg.load_model as i32,
        |m, x| {
            m.cfg.load_model = LoadModel::from_i32(x).ok_or_else(|| format!("load_model {x} is not a LoadModel"))?;
            m.refresh();
            Ok(())
        }),
];

/// The value-reference registry, a public contract: the parameters' value references by name.
const REGISTRY: &Registry = &parse_registry::<{ registry_len(VRS) }>(VRS);
const VRS: &str = include_str!("../../modelDescription/EhaArmPlant.vrs");

/// Every variable: the own ones, then the `PlantConfig::parameters()` catalogue.
static VARIABLES: [Variable<EhaArmPlant>; OWN.len() + PlantConfig::parameters().len()] =
    with_catalogue(
        OWN,
        PlantConfig::parameters(),
        REGISTRY,
        |m, i| (PlantConfig::parameters()[i].get)(&m.cfg),
        |m, i, x| {
            (PlantConfig::parameters()[i].set)(&mut m.cfg, x);
            m.refresh();
        },
    );
static POSITIONS: [u16; positions_len(&VARIABLES)] = positions(&VARIABLES);
static TABLE: VariableTable<EhaArmPlant> = VariableTable::new(&VARIABLES, &POSITIONS);

/// The plant FMU model. See the module docs.
#[derive(Clone, Debug)]
pub struct EhaArmPlant {
    cfg: PlantConfig,
    /// Built from `cfg` (None only if `cfg` is unusable; initialization then fails).
    plant: Option<Plant>,
    u: Vec2,
    demand: Demand,
    out: PlantOutputs,
}

impl EhaArmPlant {
    fn build(&mut self) -> Result<(), String> {
        let p = Plant::new(self.cfg)?;
        self.out = p.outputs();
        self.plant = Some(p);
        Ok(())
    }

    /// Before initialization the plant (and so the outputs) is a function of the parameters
    /// alone: rebuilt after every parameter change, absent (outputs zero) while the parameters
    /// are not a usable combination (fmi2ExitInitializationMode then says why). This keeps an FMU
    /// state saved at any point before initialization reproducible from its parameters.
    fn refresh(&mut self) {
        if self.build().is_err() {
            self.plant = None;
            self.out = PlantOutputs::default();
        }
    }
}

impl Model for EhaArmPlant {
    fn info() -> ModelInfo {
        model_info(
            "EhaArmPlant",
            "2-DOF arm driven by two electro-hydraulic servo actuators (Guo et al., ISA Transactions 2017, eq. 1-2, Tables 1-2), coupled or paper load model",
        )
    }

    fn variables() -> &'static VariableTable<Self> {
        &TABLE
    }

    fn type_definitions() -> &'static [TypeDefinition] {
        &TYPES
    }

    fn variable_description(v: &Variable<Self>) -> Cow<'static, str> {
        catalogue_description(v, PlantConfig::parameters(), |p| {
            first_paragraph(p.description)
        })
    }

    fn new() -> Self {
        let mut m = EhaArmPlant {
            cfg: PlantConfig::default(),
            plant: None,
            u: Vec2::zeros(),
            demand: Demand::default(),
            out: PlantOutputs::default(),
        };
        // The defaults are valid (tested); were they not, ExitInitializationMode would say why.
        let _ = m.build();
        m
    }

    fn update_initial_outputs(&mut self) -> Result<(), String> {
        self.build()
    }

    fn exit_initialization(&mut self, _start_time: f64) -> Result<Vec<String>, String> {
        self.build()?;
        Ok(Vec::new())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), String> {
        let Some(p) = self.plant.as_mut() else {
            return Err("the plant configuration is unusable".into());
        };
        p.step(self.u, &self.demand, h).map_err(|e| e.to_string())?;
        self.out = p.outputs();
        Ok(())
    }

    fn rebuild(&mut self, initialized: bool) -> Result<(), String> {
        if initialized {
            // Validated by fmi2ExitInitializationMode when the state was saved.
            self.build()
        } else {
            self.refresh();
            Ok(())
        }
    }

    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        if let Some(p) = self.plant.as_mut() {
            p.visit_state(v);
            // Outputs are a function of the (possibly just restored) state.
            self.out = p.outputs();
        }
    }

    fn check_state(&self) -> Result<(), String> {
        self.plant.as_ref().map_or(Ok(()), Plant::check_state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_is_recorded_in_the_registry() {
        let missing = super::super::table::unrecorded(REGISTRY, PlantConfig::parameters());
        assert!(missing.is_empty(), "not in the registry: {missing:?}");
    }

    #[test]
    fn the_table_is_valid() {
        crate::fmi2::xml::validate_table::<EhaArmPlant>().unwrap();
    }
}

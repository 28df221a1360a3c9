//! `EhaController`: the four controllers as an FMI 2.0 Co-Simulation model.
//!
//! Sampling convention: `fmi2DoStep(t, h)` samples the inputs set for time t, computes the
//! control with sampling period h, and from then on `u1 u2` hold the voltage to apply over
//! [t, t+h] (zero-order hold); `d1_hat d2_hat` and `e1 e2` are the values of that sample. A master
//! that steps the controller first and the plant second in each communication step
//! (Gauss-Seidel) therefore adds no delay. Before the first step no sample exists: u = 0 V,
//! d_hat = 0, and e = y − y_ref of the current inputs.
//!
//! Presets and explicitly set values: every Real parameter shows the value of the selected
//! `preset` until the user sets it; a value set explicitly (fmi2SetReal) overrides the preset's,
//! whatever the order in which `preset` and the value are set. The preset is re-applied, keeping
//! the explicit values, whenever an Enumeration changes and at fmi2ExitInitializationMode.
//! Gains that violate Theorem 2's sufficient conditions are reported as fmi2Warning (logged) by
//! fmi2ExitInitializationMode; an unusable configuration is an fmi2Error.

use super::table::{Table, REAL_TYPES};
use crate::control::{
    AnyController, ControlOutput, Controller, ControllerConfig, ControllerKind, DerivativeMethod,
    Preset, ReferenceSource, VelocitySource,
};
use crate::fmi2::{
    Dependencies, EnumItem, Model, ModelInfo, TypeDefinition, VarType, Variability, Variable,
};
use crate::types::{Demand, Measurement, StateVisitor, Vec2, VisitState};
use std::sync::OnceLock;

/// Value references of the inputs, outputs and Enumeration parameters (assigned in this order).
pub mod vr {
    /// First input: y1 y2 v1 v2 pL1 pL2 xv1 xv2 y1_ref y2_ref y1_ref_der y2_ref_der y1_ref_der2 y2_ref_der2.
    pub const Y1: u32 = 0;
    /// y2 (m).
    pub const Y2: u32 = 1;
    /// y1_ref (m).
    pub const Y1_REF: u32 = 8;
    /// y2_ref (m).
    pub const Y2_REF: u32 = 9;
    /// Number of inputs.
    pub const N_INPUTS: u32 = 14;
    /// u1 (V); outputs: u1 u2 d1_hat d2_hat e1 e2.
    pub const U1: u32 = 14;
    /// Number of outputs.
    pub const N_OUTPUTS: u32 = 6;
    /// `controller` Enumeration.
    pub const CONTROLLER: u32 = 20;
    /// `preset` Enumeration.
    pub const PRESET: u32 = 21;
    /// `reference_source` Enumeration.
    pub const REFERENCE_SOURCE: u32 = 22;
    /// `derivative_method` Enumeration.
    pub const DERIVATIVE_METHOD: u32 = 23;
    /// `velocity_source` Enumeration.
    pub const VELOCITY_SOURCE: u32 = 24;
    /// First Real parameter (the order of `ControllerConfig::parameters()`).
    pub const FIRST_PARAM: u32 = 25;
}

macro_rules! items {
    ($($name:literal = $v:literal : $d:literal),+ $(,)?) => { &[$(EnumItem { name: $name, value: $v, description: $d }),+] };
}

static ENUMS: [TypeDefinition; 5] = [
    TypeDefinition::Enumeration {
        name: "ControllerKind",
        description: "control law",
        items: items!(
            "cdob_backstepping" = 1: "coupled disturbance observer (eq. 46-47) + backstepping (eq. 17/48): the paper's design",
            "hdob_backstepping" = 2: "decoupled (high-gain) disturbance observer, Kd12 = Kd21 = 0, + backstepping",
            "flatness_pidob" = 3: "flatness-based control with a PI disturbance observer (eq. 51-54)",
            "robust_hinf" = 4: "robust H-infinity output feedback (eq. 50), one per actuator",
        ),
    },
    TypeDefinition::Enumeration {
        name: "Preset",
        description: "gain set",
        items: items!(
            "coupled_arm" = 1: "designed for the physically coupled arm (equivalent mass, retuned gains); the default",
            "paper" = 2: "the paper's gains and masses, as printed (with the documented readings)",
        ),
    },
    TypeDefinition::Enumeration {
        name: "ReferenceSource",
        description: "where the demand's derivatives come from",
        items: items!(
            "inputs" = 1: "use the y_ref_der and y_ref_der2 inputs",
            "filtered" = 2: "derive them from y_ref alone with a command filter",
        ),
    },
    TypeDefinition::Enumeration {
        name: "DerivativeMethod",
        description: "how the virtual-control derivatives are obtained (Remark 4)",
        items: items!(
            "difference" = 1: "one-sample backward difference",
            "dsc" = 2: "dynamic surface control: first-order filters on the virtual controls",
        ),
    },
    TypeDefinition::Enumeration {
        name: "VelocitySource",
        description: "where the velocity comes from",
        items: items!(
            "measured" = 1: "use the v1 v2 inputs",
            "estimated" = 2: "estimate it from the measured positions and load pressures",
        ),
    },
];

fn types() -> &'static [TypeDefinition] {
    static T: OnceLock<Vec<TypeDefinition>> = OnceLock::new();
    T.get_or_init(|| REAL_TYPES.iter().chain(ENUMS.iter()).copied().collect())
}

const E1_DEPS: &[u32] = &[vr::Y1, vr::Y1_REF];
const E2_DEPS: &[u32] = &[vr::Y2, vr::Y2_REF];

fn table() -> &'static [Variable] {
    static T: OnceLock<Vec<Variable>> = OnceLock::new();
    T.get_or_init(|| {
        let mut t = Table::default();
        t.input("y1", "m", "Measured position of cylinder 1 from mid-stroke (m)");
        t.input("y2", "m", "Measured position of cylinder 2 from mid-stroke (m)");
        t.input("v1", "m/s", "Measured velocity of cylinder 1 (m/s); ignored with velocity_source = estimated");
        t.input("v2", "m/s", "Measured velocity of cylinder 2 (m/s); ignored with velocity_source = estimated");
        t.input("pL1", "Pa", "Load pressure of actuator 1 (Pa)");
        t.input("pL2", "Pa", "Load pressure of actuator 2 (Pa)");
        t.input("xv1", "m", "Servo-valve spool position of actuator 1 (m)");
        t.input("xv2", "m", "Servo-valve spool position of actuator 2 (m)");
        t.input("y1_ref", "m", "Demanded position of cylinder 1 (m)");
        t.input("y2_ref", "m", "Demanded position of cylinder 2 (m)");
        t.input("y1_ref_der", "m/s", "Demanded velocity of cylinder 1 (m/s); used with reference_source = inputs");
        t.input("y2_ref_der", "m/s", "Demanded velocity of cylinder 2 (m/s); used with reference_source = inputs");
        t.input("y1_ref_der2", "m/s2", "Demanded acceleration of cylinder 1 (m/s2); used with reference_source = inputs");
        t.input("y2_ref_der2", "m/s2", "Demanded acceleration of cylinder 2 (m/s2); used with reference_source = inputs");
        let d = Variability::Discrete;
        let all = Dependencies::AllInputs;
        t.output("u1", "V", d, "Valve voltage of actuator 1 to hold over [t, t+h], saturated at +-u_max (V)", all);
        t.output("u2", "V", d, "Valve voltage of actuator 2 to hold over [t, t+h], saturated at +-u_max (V)", all);
        t.output("d1_hat", "m/s2", d, "Disturbance estimate FL1/m1 at the last sample (m/s2); zero for robust_hinf", all);
        t.output("d2_hat", "m/s2", d, "Disturbance estimate FL2/m2 at the last sample (m/s2); zero for robust_hinf", all);
        t.output("e1", "m", d, "Tracking error y1 - y1_ref at the last sample (m)", Dependencies::Only(E1_DEPS));
        t.output("e2", "m", d, "Tracking error y2 - y2_ref at the last sample (m)", Dependencies::Only(E2_DEPS));
        t.parameter("controller", VarType::Enumeration("ControllerKind"), "Control law: 1 cdob_backstepping, 2 hdob_backstepping, 3 flatness_pidob, 4 robust_hinf");
        t.parameter("preset", VarType::Enumeration("Preset"), "Gain set: 1 coupled_arm (default), 2 paper; explicitly set gains override the preset's values");
        t.parameter("reference_source", VarType::Enumeration("ReferenceSource"), "Demand derivatives: 1 inputs, 2 filtered from y_ref");
        t.parameter("derivative_method", VarType::Enumeration("DerivativeMethod"), "Virtual-control derivatives: 1 difference, 2 dsc");
        t.parameter("velocity_source", VarType::Enumeration("VelocitySource"), "Velocity: 1 measured (v1 v2 inputs), 2 estimated from the positions and load pressures");
        t.params(ControllerConfig::parameters());
        t.vars
    })
}

fn n_params() -> usize {
    ControllerConfig::parameters().len()
}

/// The controller FMU model. See the module docs.
#[derive(Clone, Debug)]
pub struct EhaController {
    cfg: ControllerConfig,
    /// Real parameters the user set explicitly (indexed like `ControllerConfig::parameters()`).
    explicit: Vec<bool>,
    /// Built at fmi2ExitInitializationMode.
    controller: Option<AnyController>,
    meas: Measurement,
    demand: Demand,
    out: ControlOutput,
    error: Vec2,
}

impl EhaController {
    fn apply_preset(&mut self) {
        let explicit = &self.explicit;
        let names = ControllerConfig::parameters();
        let keep = |name: &str| {
            names
                .iter()
                .zip(explicit)
                .any(|(p, &e)| e && p.name == name)
        };
        self.cfg.apply_preset(self.cfg.preset, &keep);
    }

    fn input(&self, vr: u32) -> f64 {
        let (m, d, k) = (&self.meas, &self.demand, (vr & 1) as usize);
        match vr / 2 {
            0 => m.position[k],
            1 => m.velocity[k],
            2 => m.load_pressure[k],
            3 => m.spool_position[k],
            4 => d.position[k],
            5 => d.velocity[k],
            _ => d.acceleration[k],
        }
    }

    fn input_mut(&mut self, vr: u32) -> &mut f64 {
        let k = (vr & 1) as usize;
        let (m, d) = (&mut self.meas, &mut self.demand);
        match vr / 2 {
            0 => &mut m.position[k],
            1 => &mut m.velocity[k],
            2 => &mut m.load_pressure[k],
            3 => &mut m.spool_position[k],
            4 => &mut d.position[k],
            5 => &mut d.velocity[k],
            _ => &mut d.acceleration[k],
        }
    }
}

impl Model for EhaController {
    fn info() -> ModelInfo {
        ModelInfo {
            model_identifier: "EhaController",
            model_name: "EhaController",
            description: "Position controllers for a 2-DOF electro-hydraulic arm (Guo et al., ISA Transactions 2017): CDOB/HDOB backstepping, flatness + PIDOB, robust H-infinity; sampled in fmi2DoStep, output held over the step",
            author: "eha contributors",
            version: env!("CARGO_PKG_VERSION"),
            copyright: "eha contributors",
            license: "MIT OR Apache-2.0",
        }
    }

    fn variables() -> &'static [Variable] {
        table()
    }

    fn type_definitions() -> &'static [TypeDefinition] {
        types()
    }

    fn new() -> Self {
        EhaController {
            cfg: ControllerConfig::default(),
            explicit: vec![false; n_params()],
            controller: None,
            meas: Measurement::default(),
            demand: Demand::default(),
            out: ControlOutput::default(),
            error: Vec2::zeros(),
        }
    }

    fn get_real(&self, vr: u32) -> f64 {
        match vr {
            0..=13 => self.input(vr),
            14 | 15 => self.out.voltage[(vr - 14) as usize],
            16 | 17 => self.out.disturbance_estimate[(vr - 16) as usize],
            18 | 19 => self.error[(vr - 18) as usize],
            _ => ControllerConfig::parameters()
                .get(vr.wrapping_sub(vr::FIRST_PARAM) as usize)
                .map_or(f64::NAN, |p| (p.get)(&self.cfg)),
        }
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        if vr < vr::N_INPUTS {
            *self.input_mut(vr) = value;
            return Ok(());
        }
        let i = vr.wrapping_sub(vr::FIRST_PARAM) as usize;
        let p = ControllerConfig::parameters()
            .get(i)
            .ok_or_else(|| format!("value reference {vr} is not a settable Real"))?;
        (p.set)(&mut self.cfg, value);
        self.explicit[i] = true;
        Ok(())
    }

    fn get_integer(&self, vr: u32) -> i32 {
        match vr {
            vr::CONTROLLER => self.cfg.kind as i32,
            vr::PRESET => self.cfg.preset as i32,
            vr::REFERENCE_SOURCE => self.cfg.reference_source as i32,
            vr::DERIVATIVE_METHOD => self.cfg.derivative_method as i32,
            _ => self.cfg.velocity_source as i32,
        }
    }

    fn set_integer(&mut self, vr: u32, x: i32) -> Result<(), String> {
        let bad = || format!("{x} is not a legal value of enumeration parameter {vr}");
        match vr {
            vr::CONTROLLER => self.cfg.kind = ControllerKind::from_i32(x).ok_or_else(bad)?,
            vr::PRESET => self.cfg.preset = Preset::from_i32(x).ok_or_else(bad)?,
            vr::REFERENCE_SOURCE => {
                self.cfg.reference_source = ReferenceSource::from_i32(x).ok_or_else(bad)?
            }
            vr::DERIVATIVE_METHOD => {
                self.cfg.derivative_method = DerivativeMethod::from_i32(x).ok_or_else(bad)?
            }
            vr::VELOCITY_SOURCE => {
                self.cfg.velocity_source = VelocitySource::from_i32(x).ok_or_else(bad)?
            }
            _ => return Err(bad()),
        }
        // The preset's values may depend on the law; explicit values survive.
        self.apply_preset();
        Ok(())
    }

    fn get_boolean(&self, _vr: u32) -> bool {
        false
    }

    fn set_boolean(&mut self, vr: u32, _value: bool) -> Result<(), String> {
        Err(format!("value reference {vr} is not a Boolean"))
    }

    fn update_initial_outputs(&mut self) -> Result<(), String> {
        self.out = ControlOutput::default();
        self.error = self.meas.position - self.demand.position;
        Ok(())
    }

    fn exit_initialization(&mut self, _start_time: f64) -> Result<Vec<String>, String> {
        self.apply_preset();
        let c = AnyController::new(&self.cfg)?;
        let warnings = c.warnings().to_vec();
        self.controller = Some(c);
        self.update_initial_outputs()?;
        Ok(warnings)
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), String> {
        let Some(c) = self.controller.as_mut() else {
            return Err("the controller was not built".into());
        };
        self.out = c.step(h, &self.meas, &self.demand);
        self.error = self.meas.position - self.demand.position;
        Ok(())
    }

    fn rebuild(&mut self, initialized: bool) -> Result<(), String> {
        self.controller = if initialized {
            Some(AnyController::new(&self.cfg)?)
        } else {
            None
        };
        Ok(())
    }

    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        for e in self.explicit.iter_mut() {
            let mut x = if *e { 1.0 } else { 0.0 };
            v.real(&mut x);
            *e = x != 0.0;
        }
        self.out.voltage.visit_state(v);
        self.out.disturbance_estimate.visit_state(v);
        for s in self.out.saturated.iter_mut() {
            let mut x = if *s { 1.0 } else { 0.0 };
            v.real(&mut x);
            *s = x != 0.0;
        }
        self.error.visit_state(v);
        if let Some(c) = self.controller.as_mut() {
            c.visit_state(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_match_the_named_constants() {
        let v = EhaController::variables();
        let name = |r: u32| v[r as usize].name;
        assert_eq!(name(vr::Y1), "y1");
        assert_eq!(name(vr::Y2_REF), "y2_ref");
        assert_eq!(name(vr::N_INPUTS - 1), "y2_ref_der2");
        assert_eq!(name(vr::U1), "u1");
        assert_eq!(name(vr::U1 + vr::N_OUTPUTS - 1), "e2");
        assert_eq!(name(vr::CONTROLLER), "controller");
        assert_eq!(name(vr::VELOCITY_SOURCE), "velocity_source");
        assert_eq!(
            name(vr::FIRST_PARAM),
            ControllerConfig::parameters()[0].name
        );
        assert_eq!(v.len(), vr::FIRST_PARAM as usize + n_params());
        crate::fmi2::xml::validate_table::<EhaController>().unwrap();
    }
}

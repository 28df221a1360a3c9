//! The controllers, behind one [`Controller`] trait.
//!
//! Every controller is discrete-time: it is sampled once per call to [`Controller::step`] with the
//! caller's sampling period, and its output is held over the following period (zero-order hold).
//! Controllers see only measurements, demands and *nominal* parameters, never the plant's true
//! loads. Their output voltage is saturated at ±u_max.
//!
//! The pieces, each readable without the others and without any FFI code:
//!
//! * [`backstepping`] + [`observer`]: the paper's design, backstepping (eq. 14–17, 48) on the
//!   coupled disturbance observer [`observer::CoupledDisturbanceObserver`] (eq. 3/4, 46/47); the
//!   decoupled (HDOB) variant is the same observer with Kd12 = Kd21 = 0.
//! * [`flatness`]: flatness controller with the PI disturbance observer (eq. 51–54).
//! * [`hinf`]: the robust H∞ law (eq. 50), Tustin-discretised.
//! * [`theorem2`]: the gain conditions of Theorem 2, checked whenever gains change.
//! * [`equivalent_mass`]: the design mass, lumped (paper) or reflected through the arm (coupled arm).
//! * [`reference_filter`], [`velocity_estimator`]: derivatives of a position-only demand and a
//!   velocity estimate from the measured positions and pressures.
//! * [`bench`](mod@bench): the `bench` preset's settings for a real rig (the default).
//! * [`config`]: [`config::ControllerConfig`], every gain and nominal parameter with its presets, and
//!   the parameter catalogue the controller FMU's variable table is generated from; each setting
//!   is declared once, as a field with its FMU name, unit, range, description and preset values
//!   ([`tunables`](crate::tunables)).
//! * [`any`]: [`any::AnyController`], enum dispatch over the laws plus the shared pre-processing
//!   (filtered reference, estimated velocity); no heap allocation per step.

pub mod flatness;
pub mod hinf;
pub mod nominal;
pub mod reference_filter;
pub mod saturation_recovery;
pub mod velocity_estimator;

pub mod any;
pub mod backstepping;
pub mod bench;
pub mod config;
pub mod equivalent_mass;
pub mod observer;
pub mod theorem2;

pub use any::AnyController;
pub use config::ControllerConfig;

use crate::enumeration::fmi_enumeration;
use crate::types::{Demand, Measurement, Vec2, VisitState};

fmi_enumeration! {
    /// Which control law (FMU parameter `controller`).
    pub enum ControllerKind("control law") {
        /// Coupled disturbance observer (eq. 46–47) + backstepping (eq. 17/48): the paper's design.
        CdobBackstepping = 1, "cdob_backstepping": "coupled disturbance observer (eq. 46-47) + backstepping (eq. 17/48): the paper's design",
        /// The same with the decoupled (high-gain) observer, Kd12 = Kd21 = 0.
        HdobBackstepping = 2, "hdob_backstepping": "decoupled (high-gain) disturbance observer, Kd12 = Kd21 = 0, + backstepping",
        /// Flatness-based controller with a PI disturbance observer (eq. 51–54).
        FlatnessPidob = 3, "flatness_pidob": "flatness-based control with a PI disturbance observer (eq. 51-54)",
        /// Robust H∞ output feedback (eq. 50), one per actuator.
        RobustHinf = 4, "robust_hinf": "robust H-infinity output feedback (eq. 50), one per actuator",
    }
}

fmi_enumeration! {
    /// Gain set (FMU parameter `preset`). Codes are stable: a new preset takes a new code.
    pub enum Preset("gain set") {
        /// Designed for the physically coupled arm with perfect sensors (equivalent mass, retuned
        /// gains, measured velocity, one-sample differences): the accuracy reference of a simulation.
        CoupledArm = 1, "coupled_arm": "designed for the physically coupled arm with perfect sensors (equivalent mass, retuned gains, measured velocity)",
        /// The paper's gains and masses, as printed (with the documented readings).
        Paper = 2, "paper": "the paper's gains and masses, as printed (with the documented readings)",
        /// For a real rig (the default): the coupled-arm model with gains tuned over the robustness
        /// envelope under realistic sensing, velocity estimated from position and pressure, dynamic
        /// surface control for the virtual-control derivatives and a start-up ramp-in of the demand.
        Bench = 3, "bench": "for a real rig, the default: tuned over the robustness envelope with sensor noise, velocity estimated, dsc, start-up ramp-in",
    }
}

fmi_enumeration! {
    /// Where the demand's derivatives come from (FMU parameter `reference_source`).
    pub enum ReferenceSource("where the demand's derivatives come from") {
        /// Use the `_der` and `_der2` inputs.
        Inputs = 1, "inputs": "use the y_ref_der and y_ref_der2 inputs",
        /// Derive them from y_ref alone with a command filter.
        Filtered = 2, "filtered": "derive them from y_ref alone with a command filter",
    }
}

fmi_enumeration! {
    /// How the virtual-control derivatives α̇ are obtained (Remark 4; FMU `derivative_method`).
    pub enum DerivativeMethod("how the virtual-control derivatives are obtained (Remark 4)") {
        /// One-sample backward difference.
        Difference = 1, "difference": "one-sample backward difference",
        /// Dynamic surface control: first-order filters on the virtual controls.
        Dsc = 2, "dsc": "dynamic surface control: first-order filters on the virtual controls",
    }
}

fmi_enumeration! {
    /// Where the velocity comes from (FMU parameter `velocity_source`).
    pub enum VelocitySource("where the velocity comes from") {
        /// Use the measured velocity input.
        Measured = 1, "measured": "use the v1 v2 inputs",
        /// Estimate it from the measured positions and (model-aided, the default) load pressures.
        Estimated = 2, "estimated": "estimate it from the measured positions and load pressures",
    }
}

/// What a controller computes at a sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlOutput {
    /// Valve voltages u_i (V), saturated at ±u_max; held over the next sampling period.
    pub voltage: Vec2,
    /// Disturbance estimates d̂_i = F̂_L,i/m_i (m/s²); zero for controllers without an observer.
    pub disturbance_estimate: Vec2,
    /// The observer's own estimate δ̂_i (m/s²) of the residual per design mass,
    /// `δ_i = F_i/m_model,i − ẍ_i` (F_i = A_p·p_L,i − K·y_i − b·v_i): what the observer of eq.
    /// (46)/(47) estimates on the design mass, with the modelled coupling included, and what the
    /// law compensates (in α_i2). With m_model = m_i (the paper's lumped mass) it is d̂_i itself;
    /// zero for controllers without an observer.
    pub model_disturbance_estimate: Vec2,
    /// The design mass m_model,i (kg) that [`Self::model_disturbance_estimate`] is per; zero for
    /// controllers without a model mass.
    pub model_mass: Vec2,
    /// Whether each voltage was clipped by the saturation at this sample.
    pub saturated: [bool; 2],
}

/// A discrete-time controller of the two actuators.
pub trait Controller: VisitState {
    /// One sample. `dt` (s) is the sampling period; the returned voltage is held over [t, t+dt].
    fn step(&mut self, dt: f64, meas: &Measurement, demand: &Demand) -> ControlOutput;
    /// Return every dynamic state to its initial value.
    fn reset(&mut self);
}

/// Symmetric saturation at ±`limit`, reporting whether it clipped.
pub fn saturate(x: f64, limit: f64) -> (f64, bool) {
    if x > limit {
        (limit, true)
    } else if x < -limit {
        (-limit, true)
    } else {
        (x, false)
    }
}

//! Flatness-based position controller with a PI disturbance observer (eq. 51–54).
//!
//! Per actuator i (states x_i1 = y, x_i2 = v, x_i3 = p_L, x_i4 = x_v of eq. 1):
//!
//! * **PIDOB (eq. 51)**: a model velocity `x̂̇_i2 = (−K·x_i1 − b·x_i2 + A_p·x_i3)/m_if − d̂_i`
//!   and `d̂_i = k_p·(x̂_i2 − x_i2) + k_i·∫(x̂_i2 − x_i2)dt`. The printed signs lost their hats in
//!   the text dump; this is the stable reading: with an exact model the velocity mismatch
//!   ε = x̂_i2 − x_i2 obeys ε̇ = d − d̂, so d̂/d = (k_p·s + k_i)/(s² + k_p·s + k_i) (the paper's
//!   k_p = 30, k_i = 300: ω_n = 17 rad/s, ζ = 0.87 — a slow estimate, visibly biased in the
//!   paper's Fig. 5b).
//! * **Tracking errors (eq. 52)**: `e_i0 = ∫e_i1`, `e_i1 = x_i1 − y_id`, `e_i2 = x_i2 − x*_i2`,
//!   `e_i3 = x_i3 − x*_i3`.
//! * **Virtual controls (eq. 53)**: `x*_i2 = ẏ_id − k1v·e_i1`;
//!   `x*_i3 = [m·ÿ_id + b·ẏ_id + K·y_id − m·k0·e_i0 + (K − b·k1v + m·k1v² − m·k1)·e_i1 +
//!   (b − m·k1v − m·k2)·e_i2 + m·d̂_i]/A_p`;
//!   `x*_i4 = (γ1·x_i2 + γ2·x_i3 − k3·e_i3 + ẋ*_i3)/(γ3·sqrt(p_s − sgn(x_v)·x_i3))`.
//! * **Control (eq. 54)**: `u_i = (T_sv·ẋ*_i4 + x*_i4)/K_sv`.
//!
//! # Readings adopted
//!
//! * **e_i1 coefficient ([reading 9](crate::readings)).** As printed, `K − b·k1 + m·k1v² − m·k1` leaves a
//!   residual `b·(k1v − k1)/m·e_i1` (≈ −3e6 s⁻² with the paper's numbers) in ė_i2; with `b·k1v`
//!   the error dynamics become exactly ė0 = e1, ė1 = e2 − k1v·e1, ė2 = −k0·e0 − k1·e1 − k2·e2
//!   (+ A_p/m·e3 + d̂ − d), i.e. s³ + (k1v + k2)s² + (k1 + k2·k1v)s + k0. The unit test
//!   `error_dynamics_follow_the_design_polynomial` checks this by simulation.
//! * **The load term** in x*_i3 is m·d̂_i (a force): d̂_i is an acceleration (F_L/m) here.
//! * **Ksv counted once ([reading 2](crate::readings))**: x_i4 is the spool position in metres, so
//!   γ3 = (4β_e/V_t)·k_q with k_q the orifice flow coefficient (Q = k_q·x_v·√Δp).
//! * **sgn(x_v)** is the sign of the spool opening the law itself demands (the sign of the
//!   numerator of x*_i4), smoothed as tanh(x̃_v/ε) with ε = [`FlatnessGains::sign_spool_scale`];
//!   no spool measurement is needed (the bench has none). The radicand is kept above
//!   [`FlatnessGains::min_pressure_drop_fraction`]·p_s.
//! * **ẋ*_i3, ẋ*_i4** are not available analytically (they would need ẏ_id's third derivative
//!   and the derivative of the measured pressure): backward difference, or dynamic surface
//!   control (Remark 4) where each virtual control passes a first-order filter z (time constant
//!   τ, exactly discretised), the filtered z is what the next stage tracks, and ż = (x* − z)/τ.
//!
//! Masses: `m_if` is the nominal mass of each [`NominalActuator`]; [`FlatnessPidob::set_mass`]
//! replaces it every sample (the coupled-arm preset feeds the posture-dependent equivalent mass,
//! [reading 6](crate::readings) and the `coupled_arm` preset there).

use super::bench;
use super::nominal::NominalActuator;
use super::{saturate, ControlOutput, Controller, ControllerKind, DerivativeMethod, Preset};
use crate::tunables::tunables;
use crate::types::{Demand, Measurement, StateVisitor, Vec2, VisitState};

tunables! {
    /// Gains of the flatness controller and its PIDOB (eq. 51–54), shared by both actuators.
    ///
    /// Presets: `paper` the paper's (Section 4.2); `coupled_arm` the paper's too, used with the
    /// equivalent mass (which that preset's `arm_inertia_fraction = 1` feeds to the law every
    /// sample; measured on the coupled arm: max|e| 0.003 / 0.015 mm (case 1 / case 2) at 10 kHz
    /// and 0.012 / 0.053 mm at 1 kHz, no saturation; lowering k1, k2, k1v only made it worse);
    /// `bench` the design for the coupled arm below ([`Self::coupled_arm`], used with the
    /// equivalent mass fed through [`FlatnessPidob::set_mass`] every sample and
    /// [`DerivativeMethod::Dsc`]) with a stiffer pressure loop ([`bench::FLATNESS_PRESSURE_GAIN`]).
    ///
    /// The design for the coupled arm: error dynamics with a triple pole at λ = [`COUPLED_ARM_POLE`]: k1v = λ,
    /// k2 = 2λ, k1 = 3λ² − k2·k1v, k0 = λ³ (so s³ + 3λs² + 3λ²s + λ³; k0 now gives real integral
    /// action against gravity and leakage, whereas the paper's k0 = 100 puts the integral pole at
    /// 0.002 rad/s). Only the polynomial matters, not the split between k1v and k2 (checked:
    /// identical results). The pressure loop is faster, k3 = 300 1/s, and the DSC filters slower,
    /// τ = 1 ms, than with the paper's gains: with a few hundred kilograms of reflected mass the
    /// velocity channel m·(k1v + k2)/A_p turns 0.1 mm/s of velocity noise into ~0.1 bar of
    /// pressure demand, which the paper's 0.2 ms differentiation would pass to the valve. Chosen
    /// by a grid search over λ ∈ 60…130 rad/s, τ ∈ 0.2…1.5 ms, k3 ∈ 50…900 1/s on the coupled
    /// plant, cases 1 and 2, 10 kHz and 1 kHz, with true velocity and with the velocity
    /// estimated from a position with 1 µm RMS noise (plus 0.05 bar on the pressures): λ = 100
    /// or k3 ≥ 600 lose stability in case 2; τ ≤ 0.5 ms saturates with noise.
    ///
    /// Measured on the coupled plant over t ∈ [1, 10] s, max|e| shoulder / elbow (mm):
    ///
    /// | | case 1, 10 kHz | case 1, 1 kHz | case 2, 10 kHz | case 2, 1 kHz |
    /// |---|---|---|---|---|
    /// | true velocity | 0.0003 / 0.0036 | 0.0003 / 0.0037 | 0.0068 / 0.036 | 0.0068 / 0.037 |
    /// | noise + hydraulic velocity observer | 0.0008 / 0.0060 | 0.0023 / 0.013 | 0.0083 / 0.028 | 0.0094 / 0.034 |
    ///
    /// (noise: 1 µm RMS on positions, 0.05 bar RMS on pressures; velocity from
    /// [`VelocityEstimatorParams::coupled_arm`](crate::control::velocity_estimator::VelocityEstimatorParams::coupled_arm));
    /// max|u| 8.6 V (10 V peaks with noise), saturated ≤ 0.01 % of the time.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct FlatnessGains, presets(preset: Preset, kind: ControllerKind) {
        /// PIDOB proportional gain k_p, eq. (51) (paper: {paper})
        #[fmu("kp", "1/s", -1e9, 1e9)]
        #[preset(_ => 30.0)]
        pub kp: f64,
        /// PIDOB integral gain k_i, eq. (51) (paper: {paper})
        #[fmu("ki", "1/s2", -1e9, 1e9)]
        #[preset(_ => 300.0)]
        pub ki: f64,
        /// Flatness integral tracking gain k0, eq. (53) (paper: {paper})
        #[fmu("k0", "1/s3", -1e12, 1e12)]
        #[preset(Paper | CoupledArm => 100.0, Bench => COUPLED_ARM_POLE.powi(3))]
        pub k0: f64,
        /// Flatness position gain k1, eq. (53) (paper: {paper})
        #[fmu("k1", "1/s2", -1e12, 1e12)]
        #[preset(
            Paper | CoupledArm => 5000.0,
            Bench => 3.0 * COUPLED_ARM_POLE * COUPLED_ARM_POLE - (2.0 * COUPLED_ARM_POLE) * COUPLED_ARM_POLE,
        )]
        pub k1: f64,
        /// Flatness velocity-error gain k2, eq. (53) (paper: {paper})
        #[fmu("k2", "1/s", -1e9, 1e9)]
        #[preset(Paper | CoupledArm => 500.0, Bench => 2.0 * COUPLED_ARM_POLE)]
        pub k2: f64,
        /// Flatness pressure-error gain k3, eq. (53) (paper: {paper}; bench: {bench})
        #[fmu("k3", "1/s", -1e9, 1e9)]
        #[preset(Paper | CoupledArm => 50.0, Bench => bench::FLATNESS_PRESSURE_GAIN)]
        pub k3: f64,
        /// Flatness velocity virtual-control gain k1v, eq. (53) (paper: {paper})
        #[fmu("k1v", "1/s", -1e9, 1e9)]
        #[preset(Paper | CoupledArm => 100.0, Bench => COUPLED_ARM_POLE)]
        pub k1v: f64,
        /// Time constant of the flatness controller's dynamic-surface filters on x*_i3, x*_i4
        /// (derivative_method = dsc), Remark 4
        ///
        /// Not in the paper; τ → 0 is the backward difference.
        #[fmu("flatness_dsc_time_constant", "s", 1e-7, 1.0)]
        #[preset(Paper | CoupledArm => 2e-4, Bench => 1e-3)]
        pub dsc_time_constant: f64,
        /// Spool scale of the tanh replacing sgn(x_v) in the flatness law's orifice radicand,
        /// eq. (53)
        ///
        /// Not in the paper; 1e-5 m is 0.2 % of the 5 mm full opening.
        #[fmu("flatness_sign_spool_scale", "m", 1e-9, 1e-1)]
        #[preset(_ => 1e-5)]
        pub sign_spool_scale: f64,
        /// Lower bound of p_s - sgn(x_v)*p_L in eq. (53), as a fraction of p_s
        ///
        /// Not in the paper.
        #[fmu("flatness_min_pressure_drop_fraction", "1", 1e-6, 1.0)]
        #[preset(_ => 0.05)]
        pub min_pressure_drop_fraction: f64,
    }
}

/// The pole λ (rad/s) of the `coupled_arm` flatness design's error dynamics, (s + λ)³.
pub const COUPLED_ARM_POLE: f64 = 80.0;

impl Default for FlatnessGains {
    /// The paper's gains (Section 4.2).
    fn default() -> Self {
        Self::paper()
    }
}

impl FlatnessGains {
    /// The paper's gains (Section 4.2; same as `Default`).
    pub fn paper() -> Self {
        Self::preset(Preset::Paper, ControllerKind::FlatnessPidob)
    }

    /// The gains designed for the physically coupled arm (see the type's docs): the `bench`
    /// preset's with the pressure gain k3 = 300 1/s.
    pub fn coupled_arm() -> Self {
        Self {
            k3: 300.0,
            ..Self::preset(Preset::Bench, ControllerKind::FlatnessPidob)
        }
    }

    /// Names and values of every gain, in a fixed order (what [`Self::validate`] checks for
    /// finiteness; the FMU's parameter catalogue is [`crate::control::ControllerConfig::parameters`]).
    pub fn named_values(&self) -> [(&'static str, f64); 10] {
        [
            ("kp", self.kp),
            ("ki", self.ki),
            ("k0", self.k0),
            ("k1", self.k1),
            ("k2", self.k2),
            ("k3", self.k3),
            ("k1v", self.k1v),
            ("dsc_time_constant", self.dsc_time_constant),
            ("sign_spool_scale", self.sign_spool_scale),
            (
                "min_pressure_drop_fraction",
                self.min_pressure_drop_fraction,
            ),
        ]
    }

    /// Coefficients (a2, a1, a0) of the position-error characteristic polynomial
    /// s³ + a2·s² + a1·s + a0 (with the item-11 reading of eq. 53).
    pub fn error_polynomial(&self) -> [f64; 3] {
        [self.k1v + self.k2, self.k1 + self.k2 * self.k1v, self.k0]
    }

    /// Err if a gain is not finite, the error dynamics are not Hurwitz (Routh: a2, a1, a0 > 0,
    /// a2·a1 > a0), the PIDOB or the pressure loop is not stable, or a filter setting is unusable.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in self.named_values() {
            if !v.is_finite() {
                return Err(format!("flatness gain {name} is not finite"));
            }
        }
        let [a2, a1, a0] = self.error_polynomial();
        if !(a2 > 0.0 && a1 > 0.0 && a0 >= 0.0 && a2 * a1 > a0) {
            return Err(format!(
                "flatness error dynamics s^3 + {a2}s^2 + {a1}s + {a0} are not Hurwitz (k0, k1, k2, k1v)"
            ));
        }
        if !(self.kp > 0.0 && self.ki >= 0.0) {
            return Err("PIDOB needs kp > 0 and ki >= 0".into());
        }
        if self.k3 <= 0.0 {
            return Err("flatness pressure gain k3 must be > 0".into());
        }
        if self.dsc_time_constant <= 0.0 || self.sign_spool_scale <= 0.0 {
            return Err("dsc_time_constant and sign_spool_scale must be > 0".into());
        }
        if !(self.min_pressure_drop_fraction > 0.0 && self.min_pressure_drop_fraction <= 1.0) {
            return Err("min_pressure_drop_fraction must be in (0, 1]".into());
        }
        Ok(())
    }

    /// The e_i1 and e_i2 coefficients of x*_i3 (N/m and N·s/m), eq. (53) with the item-11 reading
    /// (`printed = false`) or literally as printed (`printed = true`, for verification only).
    pub fn pressure_demand_coefficients(
        &self,
        m: f64,
        b: f64,
        k: f64,
        printed: bool,
    ) -> (f64, f64) {
        let bk = if printed { b * self.k1 } else { b * self.k1v };
        let c1 = k - bk + m * self.k1v * self.k1v - m * self.k1;
        let c2 = b - m * self.k1v - m * self.k2;
        (c1, c2)
    }
}

/// Dynamic state of one actuator's channel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Channel {
    /// PIDOB model velocity x̂_i2 (m/s).
    v_hat: f64,
    /// ∫(x̂_i2 − x_i2)dt (m).
    obs_int: f64,
    /// e_i0 = ∫(x_i1 − y_id)dt (m·s).
    e0: f64,
    /// Previous x*_i3 (Pa) [difference] or its DSC filter state z3 [DSC].
    z3: f64,
    /// Previous x*_i4 (m) [difference] or its DSC filter state z4 [DSC].
    z4: f64,
}

impl VisitState for Channel {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        v.real(&mut self.v_hat);
        v.real(&mut self.obs_int);
        v.real(&mut self.e0);
        v.real(&mut self.z3);
        v.real(&mut self.z4);
    }
}

/// The flatness controller with PIDOB (eq. 51–54) for two actuators.
#[derive(Clone, Debug)]
pub struct FlatnessPidob {
    gains: FlatnessGains,
    nominal: [NominalActuator; 2],
    method: DerivativeMethod,
    u_max: f64,
    ch: [Channel; 2],
    started: bool,
}

impl FlatnessPidob {
    /// Builds the controller from gains, the nominal actuators (their `mass` is m_if), the
    /// virtual-control derivative method and the saturation limit `u_max` (V).
    pub fn new(
        gains: FlatnessGains,
        nominal: [NominalActuator; 2],
        method: DerivativeMethod,
        u_max: f64,
    ) -> Result<Self, String> {
        gains.validate()?;
        if !(u_max.is_finite() && u_max > 0.0) {
            return Err(format!("u_max must be > 0, got {u_max}"));
        }
        for (i, n) in nominal.iter().enumerate() {
            let h = &n.hydraulics;
            let ok = n.mass > 0.0
                && h.piston_area > 0.0
                && h.supply_pressure > 0.0
                && h.valve_gain > 0.0
                && h.valve_time_constant >= 0.0
                && h.flow_coefficient() > 0.0
                && h.compliance_factor() > 0.0
                && h.viscous_damping.is_finite()
                && h.load_stiffness.is_finite()
                && h.leakage_coefficient.is_finite();
            if !ok {
                return Err(format!(
                    "flatness controller: unusable nominal actuator {i}"
                ));
            }
        }
        Ok(Self {
            gains,
            nominal,
            method,
            u_max,
            ch: [Channel::default(); 2],
            started: false,
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &FlatnessGains {
        &self.gains
    }

    /// The nominal actuators in use (their `mass` is the current m_if).
    pub fn nominal(&self) -> &[NominalActuator; 2] {
        &self.nominal
    }

    /// Sets the model masses m_if (kg) used by the PIDOB and the control law from now on (for
    /// example the posture-dependent equivalent mass of [`super::equivalent_mass`]). Non-positive or
    /// non-finite entries are ignored.
    pub fn set_mass(&mut self, m: Vec2) {
        for i in 0..2 {
            if m[i].is_finite() && m[i] > 0.0 {
                self.nominal[i].mass = m[i];
            }
        }
    }

    /// One actuator's virtual controls (x*_3, flow numerator) given the channel state.
    fn pressure_demand(&self, i: usize, meas: &Measurement, demand: &Demand, d_hat: f64) -> f64 {
        let g = &self.gains;
        let n = &self.nominal[i];
        let h = &n.hydraulics;
        let (m, b, k) = (n.mass, h.viscous_damping, h.load_stiffness);
        let e1 = meas.position[i] - demand.position[i];
        let x2s = demand.velocity[i] - g.k1v * e1;
        let e2 = meas.velocity[i] - x2s;
        let (c1, c2) = g.pressure_demand_coefficients(m, b, k, false);
        (m * demand.acceleration[i] + b * demand.velocity[i] + k * demand.position[i]
            - m * g.k0 * self.ch[i].e0
            + c1 * e1
            + c2 * e2
            + m * d_hat)
            / h.piston_area
    }

    /// Spool demand x*_4 (m) from the desired flow rate term (Pa/s) and the measured pressure.
    fn spool_demand(&self, i: usize, flow_term: f64, p_l: f64) -> f64 {
        let h = &self.nominal[i].hydraulics;
        let g3 = h.compliance_factor() * h.flow_coefficient();
        let ps = h.supply_pressure;
        let unloaded = flow_term / (g3 * ps.sqrt());
        let sgn = (unloaded / self.gains.sign_spool_scale).tanh();
        let drop = (ps - sgn * p_l).max(self.gains.min_pressure_drop_fraction * ps);
        flow_term / (g3 * drop.sqrt())
    }
}

/// One virtual control through its surface filter: from the filter state `z` (the tracked value
/// at the previous sample) and the new raw value `raw`, returns the tracked value at this sample
/// and its derivative. The filter `z⁺ = z + α·(raw − z)` is the exact discretisation of
/// τ·ż = raw − z (α = 1 − e^{−dt/τ}); its derivative is taken as the sample-mean slope
/// (z⁺ − z)/dt, so that α = 1 (τ → 0) is exactly the backward difference.
fn surface(z: f64, raw: f64, first: bool, alpha: f64, dt: f64) -> (f64, f64) {
    if first || !(dt.is_finite() && dt > 0.0) {
        return (raw, 0.0);
    }
    let zn = z + alpha * (raw - z);
    (zn, (zn - z) / dt)
}

impl Controller for FlatnessPidob {
    fn step(&mut self, dt: f64, meas: &Measurement, demand: &Demand) -> ControlOutput {
        let mut out = ControlOutput::default();
        let dt_ok = dt.is_finite() && dt > 0.0;
        let first = !self.started;
        if first {
            // Start the observer on the measured velocity and the filters on the current
            // virtual controls: no kick from the initial conditions.
            for i in 0..2 {
                self.ch[i] = Channel {
                    v_hat: meas.velocity[i],
                    ..Channel::default()
                };
            }
        }
        let g = self.gains;
        let alpha = match self.method {
            DerivativeMethod::Difference => 1.0,
            DerivativeMethod::Dsc if dt_ok => -(-dt / g.dsc_time_constant).exp_m1(),
            DerivativeMethod::Dsc => 0.0,
        };
        for i in 0..2 {
            let n = self.nominal[i];
            let h = n.hydraulics;
            let c = self.ch[i];
            let (x1, x2, x3) = (meas.position[i], meas.velocity[i], meas.load_pressure[i]);
            let d_hat = g.kp * (c.v_hat - x2) + g.ki * c.obs_int;

            let x3s = self.pressure_demand(i, meas, demand, d_hat);
            let comp = h.compliance_factor();
            let (g1, g2) = (comp * h.piston_area, comp * h.leakage_coefficient);

            // Stage 3: pressure virtual control and its derivative.
            let (x3_track, x3_dot) = surface(c.z3, x3s, first, alpha, dt);
            let e3 = x3 - x3_track;
            let flow_term = g1 * x2 + g2 * x3 - g.k3 * e3 + x3_dot;
            let x4s = self.spool_demand(i, flow_term, x3);
            let (x4_track, x4_dot) = surface(c.z4, x4s, first, alpha, dt);
            let u_raw = (h.valve_time_constant * x4_dot + x4_track) / h.valve_gain;
            let (u, sat) = if u_raw.is_finite() {
                saturate(u_raw, self.u_max)
            } else {
                (0.0, true)
            };
            out.voltage[i] = u;
            out.saturated[i] = sat;
            out.disturbance_estimate[i] = d_hat;

            // Propagate the states over [t, t + dt] (forward Euler for the observer and the
            // error integral, exact for the DSC filters).
            let ch = &mut self.ch[i];
            ch.z3 = x3_track;
            ch.z4 = x4_track;
            if dt_ok {
                let model = h.model_acceleration(x1, x2, x3, n.mass);
                ch.obs_int += dt * (c.v_hat - x2);
                ch.v_hat += dt * (model - d_hat);
                // Anti-windup (conditional integration): e0 enters x*_3 as −m·k0·e0, so a
                // positive error pushes u negative; while the valve is saturated in the direction
                // the integral would push (u·e < 0), the integral holds.
                let e = x1 - demand.position[i];
                if !(sat && u * e < 0.0) {
                    ch.e0 += dt * e;
                }
            }
        }
        self.started = true;
        out
    }

    fn reset(&mut self) {
        self.ch = [Channel::default(); 2];
        self.started = false;
    }
}

impl VisitState for FlatnessPidob {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        for c in self.ch.iter_mut() {
            c.visit_state(v);
        }
        self.started.visit_state(v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::HydraulicParams;

    /// With e3 = 0 and d̂ = d, the position errors of eq. (52) must evolve by the linear system
    /// with characteristic polynomial s³ + (k1v + k2)s² + (k1 + k2·k1v)s + k0 for the item-11
    /// reading, and visibly not for the coefficient as printed.
    #[test]
    fn error_dynamics_follow_the_design_polynomial() {
        let g = FlatnessGains::default();
        let h = HydraulicParams::default();
        let (m, b, k, ap) = (3.347, h.viscous_damping, 0.0, h.piston_area);
        let run = |printed: bool| -> f64 {
            let (c1, c2) = g.pressure_demand_coefficients(m, b, k, printed);
            // Plant: m·ẍ = −K·x − b·ẋ + A_p·x3 − m·d with x3 = x*3 (e3 = 0), d̂ = d.
            let yd = |t: f64| {
                (
                    0.01 * (3.0 * t).sin(),
                    0.03 * (3.0 * t).cos(),
                    -0.09 * (3.0 * t).sin(),
                )
            };
            let dist = |t: f64| 50.0 * (7.0 * t).sin() + 20.0;
            // State: x, v, e0. Linear reference state: e0, e1, e2.
            let f = |t: f64, s: [f64; 3]| -> [f64; 3] {
                let (y, yv, ya) = yd(t);
                let e1 = s[0] - y;
                let e2 = s[1] - (yv - g.k1v * e1);
                let x3 =
                    (m * ya + b * yv + k * y - m * g.k0 * s[2] + c1 * e1 + c2 * e2 + m * dist(t))
                        / ap;
                [s[1], h.model_acceleration(s[0], s[1], x3, m) - dist(t), e1]
            };
            let fl = |e: [f64; 3]| -> [f64; 3] {
                [
                    e[1],
                    e[2] - g.k1v * e[1],
                    -g.k0 * e[0] - g.k1 * e[1] - g.k2 * e[2],
                ]
            };
            let rk4 =
                |s: [f64; 3], t: f64, h: f64, f: &dyn Fn(f64, [f64; 3]) -> [f64; 3]| -> [f64; 3] {
                    let add = |a: [f64; 3], b: [f64; 3], c: f64| {
                        [a[0] + c * b[0], a[1] + c * b[1], a[2] + c * b[2]]
                    };
                    let k1 = f(t, s);
                    let k2 = f(t + h / 2.0, add(s, k1, h / 2.0));
                    let k3 = f(t + h / 2.0, add(s, k2, h / 2.0));
                    let k4 = f(t + h, add(s, k3, h));
                    std::array::from_fn(|j| {
                        s[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
                    })
                };
            // Initial errors: e1 = 1 mm, e2 = 0.
            let (y0, yv0, _) = yd(0.0);
            let mut s = [y0 + 1e-3, yv0 - g.k1v * 1e-3, 0.0];
            let mut e = [0.0, 1e-3, 0.0];
            let hstep = 1e-5;
            let mut worst = 0.0f64;
            for n in 0..20_000 {
                let t = n as f64 * hstep;
                s = rk4(s, t, hstep, &f);
                e = rk4(e, t, hstep, &|_, e| fl(e));
                let (y, _, _) = yd(t + hstep);
                worst = worst.max((s[0] - y - e[1]).abs());
            }
            worst
        };
        let corrected = run(false);
        let printed = run(true);
        assert!(
            corrected < 1e-9,
            "corrected reading deviates by {corrected} m"
        );
        assert!(
            printed > 1e-4,
            "printed reading should deviate, got {printed} m"
        );
    }

    #[test]
    fn validation_catches_bad_gains() {
        assert!(FlatnessGains::default().validate().is_ok());
        let bad = [
            FlatnessGains {
                k1v: -700.0,
                ..Default::default()
            },
            FlatnessGains {
                kp: 0.0,
                ..Default::default()
            },
            FlatnessGains {
                k3: 0.0,
                ..Default::default()
            },
            FlatnessGains {
                dsc_time_constant: 0.0,
                ..Default::default()
            },
            FlatnessGains {
                k0: 1e9,
                ..Default::default()
            },
            FlatnessGains {
                k1: f64::NAN,
                ..Default::default()
            },
        ];
        for g in bad {
            assert!(g.validate().is_err(), "{g:?}");
        }
    }

    /// One actuator of eq. (2) with the orifice law, a known load force and sub-stepped RK4.
    struct Actuator {
        x: [f64; 4],
        p: HydraulicParams,
        m: f64,
    }

    impl Actuator {
        fn deriv(&self, x: [f64; 4], u: f64, fl: f64) -> [f64; 4] {
            let p = &self.p;
            let ps = p.supply_pressure;
            let drop = (ps - (x[3] / 1e-6).tanh() * x[2]).max(0.0);
            let q = p.flow_coefficient() * x[3] * drop.sqrt();
            [
                x[1],
                (p.net_force(x[0], x[1], x[2]) - fl) / self.m,
                p.compliance_factor() * (-p.piston_area * x[1] - p.leakage_coefficient * x[2] + q),
                (-x[3] + p.valve_gain * u) / p.valve_time_constant,
            ]
        }
        fn step(&mut self, u: f64, fl: f64, h: f64) {
            let n = (h / 1e-5).ceil() as usize;
            let hh = h / n as f64;
            for _ in 0..n {
                let x = self.x;
                let add = |a: [f64; 4], b: [f64; 4], c: f64| -> [f64; 4] {
                    std::array::from_fn(|j| a[j] + c * b[j])
                };
                let k1 = self.deriv(x, u, fl);
                let k2 = self.deriv(add(x, k1, hh / 2.0), u, fl);
                let k3 = self.deriv(add(x, k2, hh / 2.0), u, fl);
                let k4 = self.deriv(add(x, k3, hh), u, fl);
                self.x = std::array::from_fn(|j| {
                    x[j] + hh / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
                });
            }
        }
    }

    /// Closed loop on two eq.-(2) actuators with a load force: tracks the paper's case-1 demand
    /// to well under a millimetre with both derivative methods at 10 kHz and 1 kHz, estimates the
    /// load, stays unsaturated.
    #[test]
    fn tracks_case1_on_a_simple_actuator_model() {
        use crate::types::DemandCase;
        for method in [DerivativeMethod::Difference, DerivativeMethod::Dsc] {
            for &dt in &[1e-4, 1e-3] {
                let nominal = [NominalActuator::paper(0), NominalActuator::paper(1)];
                let mut c =
                    FlatnessPidob::new(FlatnessGains::default(), nominal, method, 10.0).unwrap();
                let mut plant: Vec<Actuator> = (0..2)
                    .map(|i| Actuator {
                        x: [0.0; 4],
                        p: HydraulicParams::default(),
                        m: nominal[i].mass,
                    })
                    .collect();
                let mut worst_e: f64 = 0.0;
                let mut worst_d: f64 = 0.0;
                let mut sat = 0usize;
                let n = (4.0 / dt) as usize;
                for k in 0..n {
                    let t = k as f64 * dt;
                    let d = DemandCase::Case1.demand(t, crate::params::table1::STROKE);
                    let fl = [
                        300.0 + 200.0 * (0.5 * std::f64::consts::PI * t).sin(),
                        -100.0,
                    ];
                    let meas = Measurement {
                        position: Vec2::new(plant[0].x[0], plant[1].x[0]),
                        velocity: Vec2::new(plant[0].x[1], plant[1].x[1]),
                        load_pressure: Vec2::new(plant[0].x[2], plant[1].x[2]),
                        spool_position: Vec2::new(plant[0].x[3], plant[1].x[3]),
                    };
                    let out = c.step(dt, &meas, &d);
                    assert!(out.voltage.iter().all(|u| u.is_finite()));
                    if t > 1.0 {
                        for i in 0..2 {
                            worst_e = worst_e.max((meas.position[i] - d.position[i]).abs());
                            worst_d = worst_d
                                .max((out.disturbance_estimate[i] - fl[i] / plant[i].m).abs());
                            sat += out.saturated[i] as usize;
                        }
                    }
                    for i in 0..2 {
                        plant[i].step(out.voltage[i], fl[i], dt);
                    }
                }
                println!("{method:?} dt={dt}: max_e={worst_e:.3e} max_dd={worst_d:.3e} sat={sat}");
                assert!(worst_e < 0.5e-3, "{method:?} dt={dt}: max|e| = {worst_e} m");
                assert!(
                    worst_d < 30.0,
                    "{method:?} dt={dt}: max|d - d_hat| = {worst_d} m/s^2"
                );
                assert!(sat < n / 100, "{method:?} dt={dt}: saturated {sat} samples");
            }
        }
    }

    #[test]
    fn set_mass_and_state_round_trip() {
        let nominal = [NominalActuator::paper(0), NominalActuator::paper(1)];
        let mut c = FlatnessPidob::new(
            FlatnessGains::default(),
            nominal,
            DerivativeMethod::Dsc,
            10.0,
        )
        .unwrap();
        c.set_mass(Vec2::new(250.0, -1.0));
        assert_eq!(c.nominal()[0].mass, 250.0);
        assert_eq!(c.nominal()[1].mass, nominal[1].mass);
        struct Count(usize);
        impl StateVisitor for Count {
            fn real(&mut self, _: &mut f64) {
                self.0 += 1;
            }
        }
        let mut n = Count(0);
        c.visit_state(&mut n);
        assert_eq!(n.0, 11);
    }
}

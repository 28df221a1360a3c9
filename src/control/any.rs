//! [`AnyController`]: the configured control law behind one concrete type (enum dispatch, no heap
//! per step), with the shared pre-processing of the demand and the velocity.
//!
//! Per sample, in this order:
//! 1. **Demand** ([`ReferenceSource`]): `inputs` passes the demand through; `filtered` keeps the
//!    position demand y_ref as given and replaces its derivatives by those of the command filter
//!    ([`CommandFilter`]), which sees y_ref alone.
//! 2. **Start-up ramp-in** (`startup_ramp_time` T_r > 0, the `bench` preset): over the first T_r
//!    the demand y_d is replaced by the blend `y0 + s·(y_d − y0)` from the position y0 measured
//!    at the first sample, s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ with τ = t/T_r (the quintic smoothstep: s, ṡ, s̈
//!    go from 0, 0, 0 to 1, 0, 0), with the blend's exact derivatives
//!    `ṡ·(y_d − y0) + s·ẏ_d` and `s̈·(y_d − y0) + 2ṡ·ẏ_d + s·ÿ_d`. The blend stays between y0 and
//!    y_d, so a demand inside the stroke never asks for a position outside it, and the demanded
//!    velocity starts at zero instead of a step (case 2 starts at 0.18 m/s). t counts the sample
//!    periods since the first sample.
//! 3. **Velocity** ([`VelocitySource`]): `measured` passes the measured velocity through;
//!    `estimated` replaces it by the [`VelocityEstimator`]'s estimate from the measured positions,
//!    aided by the hydraulic model acceleration w·(A_p·p_L − K·y − b·v̂)/m with the design mass m
//!    when `velocity_estimator_model_weight` w > 0 (w = 1: the design mass; the `bench`
//!    preset's w = 1.6 assumes the lighter m/w), purely kinematic when w = 0.
//! 4. **Saturation recovery** (`saturation_recovery_bandwidth` ω > 0, the `bench` preset): once
//!    the previous commands have been on the valve's rail for `saturation_recovery_delay`, the
//!    law tracks the plant's own position (with the demand's velocity and acceleration) instead
//!    of the demand, and off the rail it returns to the demand without crossing it
//!    ([`SaturationRecovery`]).
//! 5. **Law**: CDOB/HDOB + backstepping ([`Backstepping`]), flatness + PIDOB ([`FlatnessPidob`]) or
//!    H∞ ([`RobustHinf`]). The flatness law gets the design mass of the [`EquivalentMass`](super::equivalent_mass::EquivalentMass) model
//!    every sample (the lumped m_i with the `paper` preset), and its PIDOB estimate, which is per
//!    design mass, is converted to the plant's convention d_i = F_L,i/m_i exactly as the
//!    backstepping law does (see [`super::backstepping`]).
//!
//! The filters are stepped with the time elapsed since the previous sample (the period passed at
//! the previous call), which is what a sample-to-sample observer needs when the FMU's
//! communication step varies.

use super::backstepping::Backstepping;
use super::config::ControllerConfig;
use super::equivalent_mass::MassModel;
use super::flatness::FlatnessPidob;
use super::hinf::RobustHinf;
use super::nominal::NominalActuator;
use super::reference_filter::CommandFilter;
use super::saturation_recovery::SaturationRecovery;
use super::velocity_estimator::{VelocityEstimator, VelocityModel};
use super::{ControlOutput, Controller, ControllerKind, ReferenceSource, VelocitySource};
use crate::types::{Demand, Measurement, StateVisitor, Vec2, VisitState};

/// The control laws.
// The variants differ in size by design: the controller lives in one inline value (an FMU
// instance, a simulation) and must not allocate, so boxing the large one is not an option.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
enum Law {
    /// CDOB or HDOB + backstepping.
    Backstepping(Backstepping),
    /// Flatness + PIDOB, with the design-mass model.
    Flatness(FlatnessPidob, MassModel, [NominalActuator; 2]),
    /// Robust H∞.
    Hinf(RobustHinf),
}

/// The velocity estimator with what its hydraulic model needs.
#[derive(Clone, Debug)]
struct VelocityFromPosition {
    estimator: VelocityEstimator,
    /// Model weight w ∈ (0, 1] of the hydraulic model, or 0 for the kinematic one.
    weight: f64,
    mass_model: MassModel,
    nominal: [NominalActuator; 2],
}

/// The start-up ramp-in of the demand (module docs, step 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartupRamp {
    /// T_r (s), positive.
    duration: f64,
    /// Time since the first sample (s).
    elapsed: f64,
    /// Position measured at the first sample (m).
    origin: Vec2,
    /// Whether the first sample has been taken.
    started: bool,
}

impl StartupRamp {
    /// A ramp of `duration` (s); `None` unless it is positive and finite.
    pub fn new(duration: f64) -> Option<Self> {
        (duration.is_finite() && duration > 0.0).then_some(Self {
            duration,
            elapsed: 0.0,
            origin: Vec2::zeros(),
            started: false,
        })
    }

    /// The demand to track at this sample, `elapsed` (s) after the previous one; `position` is
    /// the measured position (m), used at the first sample only.
    pub fn apply(&mut self, elapsed: f64, position: &Vec2, demand: &Demand) -> Demand {
        if !self.started {
            self.started = true;
            self.origin = *position;
        } else if elapsed.is_finite() && elapsed > 0.0 {
            self.elapsed += elapsed;
        }
        let tau = self.elapsed / self.duration;
        if tau >= 1.0 {
            return *demand;
        }
        let t = self.duration;
        let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
        let s1 = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / t;
        let s2 = 60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau)) / (t * t);
        let gap = demand.position - self.origin;
        Demand {
            position: self.origin + gap * s,
            velocity: gap * s1 + demand.velocity * s,
            acceleration: gap * s2 + demand.velocity * (2.0 * s1) + demand.acceleration * s,
        }
    }

    /// Back to before the first sample.
    pub fn reset(&mut self) {
        self.elapsed = 0.0;
        self.origin = Vec2::zeros();
        self.started = false;
    }
}

impl VisitState for StartupRamp {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        v.real(&mut self.elapsed);
        self.origin.visit_state(v);
        self.started.visit_state(v);
    }
}

/// The controller selected by a [`ControllerConfig`].
#[derive(Clone, Debug)]
pub struct AnyController {
    law: Law,
    command_filter: Option<CommandFilter>,
    startup_ramp: Option<StartupRamp>,
    velocity_estimator: Option<VelocityFromPosition>,
    saturation_recovery: Option<SaturationRecovery>,
    /// The period passed at the previous sample (s); 0 before the first one.
    last_period: f64,
    warnings: Vec<String>,
}

impl AnyController {
    /// Builds the controller of `cfg.kind`. `Err` if `cfg` does not validate; the Theorem 2
    /// warnings of a usable configuration are kept in [`Self::warnings`].
    pub fn new(cfg: &ControllerConfig) -> Result<Self, String> {
        Self::with_warnings(cfg, cfg.validate()?)
    }

    /// [`Self::new`] for a configuration whose Real parameters are known to lie within their
    /// ranges (the FMU layer checked every value set; a preset's are in range by test), so only
    /// the checks beyond the ranges run ([`ControllerConfig::validate_in_range`]).
    pub fn from_in_range(cfg: &ControllerConfig) -> Result<Self, String> {
        Self::with_warnings(cfg, cfg.validate_in_range()?)
    }

    fn with_warnings(cfg: &ControllerConfig, warnings: Vec<String>) -> Result<Self, String> {
        let law = match cfg.kind {
            ControllerKind::CdobBackstepping | ControllerKind::HdobBackstepping => {
                let mut gains = cfg.backstepping;
                gains.kd = cfg.effective_observer_gain();
                Law::Backstepping(Backstepping::new(
                    gains,
                    cfg.derivative_method,
                    cfg.u_max,
                    cfg.nominal,
                    cfg.mass_model,
                ))
            }
            ControllerKind::FlatnessPidob => Law::Flatness(
                FlatnessPidob::new(cfg.flatness, cfg.nominal, cfg.derivative_method, cfg.u_max)?,
                MassModel::new(cfg.mass_model),
                cfg.nominal,
            ),
            ControllerKind::RobustHinf => Law::Hinf(RobustHinf::new(cfg.hinf, cfg.u_max)?),
        };
        let command_filter = match cfg.reference_source {
            ReferenceSource::Inputs => None,
            ReferenceSource::Filtered => Some(CommandFilter::new(cfg.command_filter)?),
        };
        let velocity_estimator = match cfg.velocity_source {
            VelocitySource::Measured => None,
            VelocitySource::Estimated => {
                let weight = cfg.velocity_estimator_model_weight;
                let mut params = cfg.velocity_estimator;
                params.model = if weight > 0.0 {
                    VelocityModel::Hydraulic
                } else {
                    VelocityModel::Kinematic
                };
                Some(VelocityFromPosition {
                    estimator: VelocityEstimator::new(params)?,
                    weight,
                    mass_model: MassModel::new(cfg.mass_model),
                    nominal: cfg.nominal,
                })
            }
        };
        Ok(Self {
            law,
            command_filter,
            startup_ramp: StartupRamp::new(cfg.startup_ramp_time),
            velocity_estimator,
            saturation_recovery: SaturationRecovery::new(cfg.saturation_recovery),
            last_period: 0.0,
            warnings,
        })
    }

    /// The violated sufficient conditions of Theorem 2 found when the controller was built.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The backstepping law, if that is the one configured (for diagnostics).
    pub fn backstepping(&self) -> Option<&Backstepping> {
        match &self.law {
            Law::Backstepping(b) => Some(b),
            _ => None,
        }
    }
}

impl Controller for AnyController {
    fn step(&mut self, dt: f64, meas: &Measurement, demand: &Demand) -> ControlOutput {
        let elapsed = if self.last_period > 0.0 {
            self.last_period
        } else {
            dt
        };
        let mut d = *demand;
        if let Some(f) = &mut self.command_filter {
            let filtered = f.step(elapsed, demand.position);
            d.velocity = filtered.velocity;
            d.acceleration = filtered.acceleration;
        }
        if let Some(r) = &mut self.startup_ramp {
            d = r.apply(elapsed, &meas.position, &d);
        }
        let mut m = *meas;
        if let Some(e) = &mut self.velocity_estimator {
            m.velocity = if e.weight > 0.0 {
                // The hydraulic model's acceleration is F/m; dividing the design mass by w scales
                // it by w.
                let mass = e.mass_model.model_mass(&e.nominal, &meas.position);
                let mut nominal = e.nominal;
                for i in 0..2 {
                    nominal[i].mass = mass[i] / e.weight;
                }
                e.estimator.step_measured(elapsed, meas, &nominal)
            } else {
                e.estimator.step(elapsed, meas.position)
            };
        }
        if let Some(g) = &mut self.saturation_recovery {
            d = g.apply(elapsed, &m.position, &d);
        }
        let out = match &mut self.law {
            Law::Backstepping(b) => b.step(dt, &m, &d),
            Law::Flatness(f, model, nominal) => {
                let mass = model.model_mass(nominal, &m.position);
                f.set_mass(mass);
                let mut out = f.step(dt, &m, &d);
                for i in 0..2 {
                    let a_model = nominal[i].hydraulics.model_acceleration(
                        m.position[i],
                        m.velocity[i],
                        m.load_pressure[i],
                        mass[i],
                    );
                    let d_raw = out.disturbance_estimate[i];
                    out.disturbance_estimate[i] =
                        nominal[i].lumped_disturbance(mass[i], d_raw, a_model - d_raw);
                    out.model_disturbance_estimate[i] = d_raw;
                }
                out.model_mass = mass;
                out
            }
            Law::Hinf(h) => h.step(dt, &m, &d),
        };
        if let Some(g) = &mut self.saturation_recovery {
            g.record(&out);
        }
        if dt > 0.0 && dt.is_finite() {
            self.last_period = dt;
        }
        out
    }

    fn reset(&mut self) {
        match &mut self.law {
            Law::Backstepping(b) => b.reset(),
            Law::Flatness(f, ..) => f.reset(),
            Law::Hinf(h) => h.reset(),
        }
        if let Some(f) = &mut self.command_filter {
            f.reset();
        }
        if let Some(r) = &mut self.startup_ramp {
            r.reset();
        }
        if let Some(e) = &mut self.velocity_estimator {
            e.estimator.reset();
        }
        if let Some(g) = &mut self.saturation_recovery {
            g.reset();
        }
        self.last_period = 0.0;
    }
}

impl VisitState for AnyController {
    /// Order: the law's states, the command filter's (if used), the start-up ramp's (if used),
    /// the velocity estimator's (if used), the saturation-recovery governor's (if used), the
    /// previous period.
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        match &mut self.law {
            Law::Backstepping(b) => b.visit_state(v),
            Law::Flatness(f, ..) => f.visit_state(v),
            Law::Hinf(h) => h.visit_state(v),
        }
        if let Some(f) = &mut self.command_filter {
            f.visit_state(v);
        }
        if let Some(r) = &mut self.startup_ramp {
            r.visit_state(v);
        }
        if let Some(e) = &mut self.velocity_estimator {
            e.estimator.visit_state(v);
        }
        if let Some(g) = &mut self.saturation_recovery {
            g.visit_state(v);
        }
        v.real(&mut self.last_period);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Preset;
    use crate::types::{restore_state, save_state, Vec2};

    /// The ramp starts at the measured position at rest, stays between it and the demand, has
    /// the derivatives of its own position (checked by central differences) and passes the
    /// demand through from T_r on.
    #[test]
    fn startup_ramp_blends_the_demand_in_smoothly() {
        let (t_r, h) = (1.0, 1e-4);
        let origin = Vec2::new(0.01, -0.02);
        let demand_at = |t: f64| Demand {
            position: Vec2::new(0.029 * (5.0 * t).sin(), 0.029 * (6.0 * t).cos()),
            velocity: Vec2::new(0.145 * (5.0 * t).cos(), -0.174 * (6.0 * t).sin()),
            acceleration: Vec2::new(-0.725 * (5.0 * t).sin(), -1.044 * (6.0 * t).cos()),
        };
        let mut ramp = StartupRamp::new(t_r).unwrap();
        assert!(StartupRamp::new(0.0).is_none() && StartupRamp::new(f64::NAN).is_none());
        let n = (1.2 / h) as usize;
        let out: Vec<Demand> = (0..n)
            .map(|k| ramp.apply(h, &origin, &demand_at(k as f64 * h)))
            .collect();
        assert_eq!(out[0].position, origin);
        assert_eq!(out[0].velocity, Vec2::zeros());
        for k in 1..n - 1 {
            let t = k as f64 * h;
            let d = demand_at(t);
            for i in 0..2 {
                let (lo, hi) = (origin[i].min(d.position[i]), origin[i].max(d.position[i]));
                assert!(out[k].position[i] >= lo - 1e-15 && out[k].position[i] <= hi + 1e-15);
            }
            let v = (out[k + 1].position - out[k - 1].position) / (2.0 * h);
            let a = (out[k + 1].velocity - out[k - 1].velocity) / (2.0 * h);
            assert!((v - out[k].velocity).amax() < 1e-6, "t = {t}");
            assert!((a - out[k].acceleration).amax() < 1e-4, "t = {t}");
            if t >= t_r + h {
                assert_eq!(out[k], d);
            }
        }
        ramp.reset();
        assert_eq!(
            ramp.apply(h, &Vec2::zeros(), &demand_at(0.3)).position,
            Vec2::zeros()
        );
    }

    #[test]
    fn every_kind_builds_and_restores_its_state() {
        let meas = Measurement {
            position: Vec2::new(1e-3, -2e-3),
            velocity: Vec2::new(0.01, 0.02),
            load_pressure: Vec2::new(5e5, -2e5),
            spool_position: Vec2::new(1e-4, -1e-4),
        };
        let demand = Demand {
            position: Vec2::new(1.1e-3, -1.9e-3),
            ..Demand::default()
        };
        for kind in [
            ControllerKind::CdobBackstepping,
            ControllerKind::HdobBackstepping,
            ControllerKind::FlatnessPidob,
            ControllerKind::RobustHinf,
        ] {
            for preset in [Preset::Paper, Preset::CoupledArm, Preset::Bench] {
                let mut cfg = ControllerConfig::new(kind, preset);
                cfg.reference_source = ReferenceSource::Filtered;
                cfg.velocity_source = VelocitySource::Estimated;
                let mut c = AnyController::new(&cfg).unwrap();
                for _ in 0..5 {
                    c.step(1e-4, &meas, &demand);
                }
                let saved = save_state(&mut c);
                let mut twin = c.clone();
                let a = c.step(1e-4, &meas, &demand);
                // Disturb the twin, restore it from the saved state: it must repeat `a` exactly.
                twin.step(1e-4, &meas, &demand);
                restore_state(&mut twin, &saved).unwrap();
                let b = twin.step(1e-4, &meas, &demand);
                assert_eq!(a, b, "{kind:?} {preset:?}");
                c.reset();
                let mut fresh = AnyController::new(&cfg).unwrap();
                assert_eq!(
                    c.step(1e-4, &meas, &demand),
                    fresh.step(1e-4, &meas, &demand)
                );
            }
        }
    }
}

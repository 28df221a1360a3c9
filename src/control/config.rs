//! [`ControllerConfig`]: every setting of every controller, the two gain presets, and the table of
//! tunable Real parameters that the controller FMU exposes.
//!
//! # Presets and explicitly set values
//!
//! A preset is a complete set of values for every Real parameter ([`ControllerConfig::new`]);
//! the controller FMU lays the values the user set explicitly over it once, at
//! fmi2ExitInitializationMode, so **a value the user sets overrides the preset's value**,
//! whatever the order in which `preset` and the value were set.
//!
//! # Validation
//!
//! [`ControllerConfig::validate`] returns `Err` for an unusable configuration (a value outside its
//! declared range, a non-physical nominal parameter, a gain set that makes the loop meaningless) and
//! `Ok(warnings)` otherwise; the warnings are the violated sufficient conditions of Theorem 2 (see
//! [`super::theorem2`] for the policy), reported only for the backstepping controllers.

use nalgebra::Matrix2;

use super::backstepping::BacksteppingGains;
use super::bench;
use super::equivalent_mass::EquivalentMass;
use super::flatness::FlatnessGains;
use super::hinf::HinfGains;
use super::nominal::NominalActuator;
use super::reference_filter::CommandFilterParams;
use super::saturation_recovery::{self, SaturationRecoveryParams};
use super::theorem2;
use super::velocity_estimator::VelocityEstimatorParams;
use super::{ControllerKind, DerivativeMethod, Preset, ReferenceSource, VelocitySource};
use crate::arm_model::geometry::mount_parameter;
use crate::params::table1;
use crate::params::{arm_parameter, hydraulic_parameters, rod_mass_parameter};
use crate::types::{flatten_params, params_len, ParamSpec};

/// Every setting of the controllers (SI units unless stated).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Which control law runs.
    pub kind: ControllerKind,
    /// The gain set last applied.
    pub preset: Preset,
    /// Where the demand's derivatives come from.
    pub reference_source: ReferenceSource,
    /// How α̇_i2, α̇_i3 are obtained (backstepping only).
    pub derivative_method: DerivativeMethod,
    /// Where the velocity comes from.
    pub velocity_source: VelocitySource,
    /// Output saturation u_max (V).
    pub u_max: f64,
    /// Backstepping + (C/H)DOB gains, eq. (17), (46).
    pub backstepping: BacksteppingGains,
    /// Flatness controller + PIDOB gains, eq. (51)–(54).
    pub flatness: FlatnessGains,
    /// Robust H∞ coefficients, eq. (50).
    pub hinf: HinfGains,
    /// Command filter deriving ẏ_ref, ÿ_ref from y_ref (`reference_source = filtered`).
    pub command_filter: CommandFilterParams,
    /// Velocity estimator from the positions and load pressures (`velocity_source = estimated`):
    /// its bandwidth.
    pub velocity_estimator: VelocityEstimatorParams,
    /// Weight w ≥ 0 of the hydraulic model acceleration (A_p·p_L − K·y − b·v̂)/m (design mass m)
    /// in the velocity estimator, which then assumes the mass m/w: 0 kinematic (position only),
    /// 1 the design mass, w > 1 a lighter one (the `bench` preset's
    /// [`bench::VELOCITY_MODEL_WEIGHT`] with the backstepping laws: an estimator that assumes more
    /// mass than the plant has under-reports the velocity of the hydraulic mode and takes the
    /// loop's damping away; 1 with the flatness law, see that constant).
    pub velocity_estimator_model_weight: f64,
    /// Nominal actuators (lumped mass m_i of eq. 2 and Table 1 hydraulics), one per actuator.
    pub nominal: [NominalActuator; 2],
    /// The design-mass model (lumped or equivalent mass), used by the backstepping and flatness
    /// controllers.
    pub mass_model: EquivalentMass,
    /// Duration T_r (s) of the start-up ramp-in of the demand (0: none). Over the first T_r the
    /// controller tracks `y0 + s(t/T_r)·(y_ref − y0)`, y0 the position measured at the first
    /// sample and s the quintic smoothstep, with the derivatives of that blend (see
    /// [`super::any`]); from T_r on the demand is passed through unchanged.
    pub startup_ramp_time: f64,
    /// The reference governor that recovers from a stretch at the valve limit without
    /// overshoot ([`super::saturation_recovery`]; bandwidth 0: off).
    pub saturation_recovery: SaturationRecoveryParams,
}

impl Default for ControllerConfig {
    /// CDOB + backstepping with the `bench` preset (the controller FMU's default).
    fn default() -> Self {
        Self::new(ControllerKind::CdobBackstepping, Preset::Bench)
    }
}

impl ControllerConfig {
    /// The configuration of `preset` for controller `kind`, with the demand's derivatives taken
    /// from the inputs. `paper` and `coupled_arm` take the velocity from its input and α̇ by
    /// backward differences; `bench` estimates the velocity and uses dynamic surface control
    /// (each preset's defaults of the two Enumerations).
    pub fn new(kind: ControllerKind, preset: Preset) -> Self {
        let nominal = [NominalActuator::paper(0), NominalActuator::paper(1)];
        let (backstepping, flatness, hinf, mass_model) = match preset {
            Preset::Paper => (
                BacksteppingGains::paper(),
                FlatnessGains::paper(),
                HinfGains::default(),
                EquivalentMass::lumped(),
            ),
            Preset::CoupledArm => (
                coupled_arm_gains(),
                coupled_arm_flatness_gains(),
                HinfGains::coupled_arm(),
                EquivalentMass::coupled_arm(),
            ),
            Preset::Bench => (
                bench::backstepping_gains(),
                bench::flatness_gains(),
                HinfGains::coupled_arm(),
                bench::mass_model(),
            ),
        };
        let (derivative_method, velocity_source) = match preset {
            Preset::Paper | Preset::CoupledArm => {
                (DerivativeMethod::Difference, VelocitySource::Measured)
            }
            Preset::Bench => (DerivativeMethod::Dsc, VelocitySource::Estimated),
        };
        Self {
            kind,
            preset,
            reference_source: ReferenceSource::Inputs,
            derivative_method,
            velocity_source,
            u_max: table1::U_MAX,
            backstepping,
            flatness,
            hinf,
            command_filter: CommandFilterParams::default(),
            velocity_estimator: match preset {
                Preset::Paper => VelocityEstimatorParams::default(),
                Preset::CoupledArm => VelocityEstimatorParams {
                    bandwidth: COUPLED_ARM_VELOCITY_BANDWIDTH,
                    ..VelocityEstimatorParams::default()
                },
                Preset::Bench => VelocityEstimatorParams {
                    bandwidth: match kind {
                        ControllerKind::FlatnessPidob => bench::FLATNESS_VELOCITY_BANDWIDTH,
                        _ => bench::VELOCITY_BANDWIDTH,
                    },
                    min_periods: bench::VELOCITY_MIN_PERIODS,
                    ..VelocityEstimatorParams::default()
                },
            },
            velocity_estimator_model_weight: match (preset, kind) {
                (
                    Preset::Bench,
                    ControllerKind::CdobBackstepping | ControllerKind::HdobBackstepping,
                ) => bench::VELOCITY_MODEL_WEIGHT,
                _ => 1.0,
            },
            nominal,
            mass_model,
            startup_ramp_time: match preset {
                Preset::Paper | Preset::CoupledArm => 0.0,
                Preset::Bench => bench::STARTUP_RAMP_TIME,
            },
            // The governor serves the backstepping laws; the flatness law integrates its error
            // conditionally (anti-windup of its own) and got worse with it (bench, case 2,
            // 10 kHz, Monte Carlo: stable 92.5 → 83 %).
            saturation_recovery: match (preset, kind) {
                (
                    Preset::Bench,
                    ControllerKind::CdobBackstepping | ControllerKind::HdobBackstepping,
                ) => saturation_recovery::BENCH,
                _ => SaturationRecoveryParams::OFF,
            },
        }
    }

    /// Every Real parameter: FMU name, SI unit, meaning, legal range, accessors.
    pub const fn parameters() -> &'static [ParamSpec<ControllerConfig>] {
        &PARAMETERS
    }

    /// Looks a parameter up by its FMU name.
    pub fn parameter(name: &str) -> Option<&'static ParamSpec<ControllerConfig>> {
        PARAMETERS.iter().find(|p| p.name == name)
    }

    /// The description of `p` with its preset placeholders rendered from the presets, so that a
    /// preset value the text quotes is the code's: `{PRESET}` is `p`'s value in preset `PRESET`
    /// (an item name of `preset`) for `cdob_backstepping`, `{PRESET:LAW}` for the law `LAW` (an
    /// item name of `controller`), `{PRESET:NAME}` the value of parameter `NAME`. Panics on
    /// another placeholder (every description is rendered by a test).
    pub fn describe(p: &ParamSpec<ControllerConfig>) -> String {
        let mut out = String::with_capacity(p.description.len());
        let mut rest = p.description;
        while let Some(open) = rest.find('{') {
            out.push_str(&rest[..open]);
            let close = rest[open..]
                .find('}')
                .map(|c| open + c)
                .unwrap_or_else(|| panic!("{}: unclosed placeholder", p.name));
            let token = &rest[open + 1..close];
            let (preset, what) = token.split_once(':').unwrap_or((token, ""));
            let preset = match preset {
                "coupled_arm" => Preset::CoupledArm,
                "paper" => Preset::Paper,
                "bench" => Preset::Bench,
                _ => panic!("{}: unknown preset in {{{token}}}", p.name),
            };
            let (kind, spec) = match what {
                "" => (ControllerKind::CdobBackstepping, p),
                "cdob_backstepping" => (ControllerKind::CdobBackstepping, p),
                "hdob_backstepping" => (ControllerKind::HdobBackstepping, p),
                "flatness_pidob" => (ControllerKind::FlatnessPidob, p),
                "robust_hinf" => (ControllerKind::RobustHinf, p),
                name => (
                    ControllerKind::CdobBackstepping,
                    Self::parameter(name)
                        .unwrap_or_else(|| panic!("{}: unknown name in {{{token}}}", p.name)),
                ),
            };
            out.push_str(&quote((spec.get)(&Self::new(kind, preset))));
            rest = &rest[close + 1..];
        }
        out.push_str(rest);
        out
    }

    /// The observer gain matrix actually used by `kind`: the HDOB drops the cross gains.
    pub fn effective_observer_gain(&self) -> Matrix2<f64> {
        let kd = self.backstepping.kd;
        match self.kind {
            ControllerKind::HdobBackstepping => Matrix2::new(kd[(0, 0)], 0.0, 0.0, kd[(1, 1)]),
            _ => kd,
        }
    }

    /// `Err`: unusable configuration. `Ok(warnings)`: usable, e.g. Theorem 2 not satisfied.
    pub fn validate(&self) -> Result<Vec<String>, String> {
        for p in &PARAMETERS {
            let x = (p.get)(self);
            if !x.is_finite() || x < p.min || x > p.max {
                return Err(format!(
                    "parameter {} = {x} is outside its range [{}, {}] {}",
                    p.name, p.min, p.max, p.unit
                ));
            }
        }
        self.validate_in_range()
    }

    /// [`Self::validate`] without the range check of each Real parameter, for a configuration
    /// whose values are known to be in range (checked where they were set).
    pub fn validate_in_range(&self) -> Result<Vec<String>, String> {
        for (i, n) in self.nominal.iter().enumerate() {
            let h = &n.hydraulics;
            if h.rated_voltage > 0.0 && h.rated_pressure_drop > 0.0 && h.valve_gain > 0.0 {
                // flow_coefficient is then finite and positive; the ranges above guarantee the rest.
            } else {
                return Err(format!(
                    "actuator {}: the valve rating must be positive",
                    i + 1
                ));
            }
        }
        self.mass_model.validate()?;
        // The gains of the law that runs are checked; the others may hold anything in range.
        let mut warnings = Vec::new();
        match self.kind {
            ControllerKind::CdobBackstepping | ControllerKind::HdobBackstepping => {
                let v = theorem2::check(&self.backstepping.k, &self.effective_observer_gain())?;
                warnings.extend(v.iter().map(|w| w.to_string()));
            }
            ControllerKind::FlatnessPidob => self.flatness.validate()?,
            ControllerKind::RobustHinf => self.hinf.validate()?,
        }
        Ok(warnings)
    }
}

/// A value as a description quotes it: shortest, in exponent form when small (`1e-3`).
fn quote(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-2 {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Bandwidth of the (model-aided) velocity estimator in the `coupled_arm` preset (rad/s). With
/// 1 µm / 0.05 bar sensor noise at 10 kHz, 1000 rad/s gave 0.008 / 0.033 mm (case 1) against
/// 0.15 mm and saturation with 300 rad/s, whose lag eats the position loop's phase margin.
const COUPLED_ARM_VELOCITY_BANDWIDTH: f64 = 1000.0;

/// The `coupled_arm` preset's backstepping and observer gains, designed on the coupled plant:
///
/// * design mass = equivalent mass (`arm_inertia_fraction = 1`), scaling m / MPa / V as in the
///   paper reading (the couplings g_i1 ≈ 0.5…2.5 (m/s²)/MPa on the shoulder, g_i2 ≈ 560 MPa/(s·V));
/// * k_i1 = k_i2 = 120 /s: the position-to-pressure stiffness (m_i/A_p)·k_i1·k_i2 is then ~1 bar per
///   10 µm on the shoulder (the paper's 5000·500 would be ~1.6 bar per µm). At 1 kHz the limit is
///   k_i1 = k_i2 ≈ 200 (limit cycle at 250); 120 keeps a margin of ~1.7 and still gives max|e| of
///   a few µm at 10 kHz;
/// * k_i3 = k_i4 = 150 /s damp the pressure–spool pair (−k·… ± 560j in the design coordinates);
///   100 was too little at 1 kHz (saturation ~10 %), 300 starts to chatter at 1 kHz;
/// * Kd11 = Kd22 = 300 /s (observer three times faster than the paper's), Kd12 = −Kd21 = 30 /s in
///   the paper's 1:10 ratio; cross gains of 0 … ±100 change max|e| by < 0.001 mm (the posture-
///   dependent coupling is not something a constant cross gain follows);
/// * DSC time constant 5 ms (only with `derivative_method = dsc`): the setting for noisy sensors at
///   10 kHz, where the one-sample difference amplifies 1 µm of position noise by ~1/h² into volts.
///   Measured with 1 µm / 0.05 bar noise and `velocity_source = estimated`, `dsc`: 0.008 / 0.034 mm
///   (case 1), 0.010 / 0.073 mm (case 2), no saturation. The same setting at 1 kHz saturates
///   (the estimator's 1000 rad/s is then e^{−1} per sample); at 1 kHz with noise use
///   k_i1 = k_i2 = 60, `dsc` with τ = 2 ms and velocity_estimator_bandwidth = 300: measured
///   0.020 / 0.062 mm (case 1), 0.022 / 0.099 mm (case 2), no saturation.
fn coupled_arm_gains() -> BacksteppingGains {
    BacksteppingGains {
        k: [[120.0, 120.0, 150.0, 150.0], [120.0, 120.0, 150.0, 150.0]],
        kd: Matrix2::new(300.0, 30.0, -30.0, 300.0),
        tanh_k: 10.0,
        dsc_min_periods: 0.0,
        spool_gain_min_periods: 0.0,
        dsc_time_constant: 5e-3,
        position_scale: 1.0,
        pressure_scale: 1e6,
        spool_observer_gain: 0.0,
        pressure_observer_gain: 0.0,
    }
}

/// The `coupled_arm` preset's flatness gains: the paper's, used with the equivalent mass (which
/// the preset's `arm_inertia_fraction = 1` feeds to the law every sample). Measured on the coupled
/// arm: max|e| 0.003 / 0.015 mm (case 1 / case 2) at 10 kHz and 0.012 / 0.053 mm at 1 kHz, no
/// saturation; lowering k1, k2, k1v only made it worse.
fn coupled_arm_flatness_gains() -> FlatnessGains {
    FlatnessGains::paper()
}

/// One parameter: `p!(name, unit, description, min, max, field path after `c.`)`. A preset value
/// the description quotes is a placeholder rendered from the presets ([`ControllerConfig::describe`]).
macro_rules! p {
    ($name:expr, $unit:expr, $desc:expr, $min:expr, $max:expr, $($f:tt)+) => {
        ParamSpec::<ControllerConfig> {
            name: $name,
            unit: $unit,
            description: $desc,
            min: $min,
            max: $max,
            get: |c| c.$($f)+,
            set: |c, v| c.$($f)+ = v,
        }
    };
}

/// Every Real parameter, grouped by meaning. The order is free: the controller FMU takes each
/// parameter's value reference from its registry by name, and a new row is recorded there by
/// `EHA_REGENERATE=1 cargo test --test model_description`.
const GROUPS: &[&[ParamSpec<ControllerConfig>]] = &[
    // The valve command.
    &[
        p!("u_max", "V", "Valve voltage saturation u_max (Table 1: 10 V)", 1e-3, 1e3, u_max),
    ],
    // Backstepping and its observers, eq. (17), (46).
    &[
        p!("k11", "1/s", "Backstepping gain k_11 of actuator 1, eq. (17) (scaled coordinates)", 1e-9, 1e7, backstepping.k[0][0]),
        p!("k12", "1/s", "Backstepping gain k_12 of actuator 1, eq. (17) (scaled coordinates)", 1e-9, 1e7, backstepping.k[0][1]),
        p!("k13", "1/s", "Backstepping gain k_13 of actuator 1, eq. (17) (scaled coordinates)", 1e-9, 1e7, backstepping.k[0][2]),
        p!("k14", "1/s", "Backstepping gain k_14 of actuator 1, eq. (17) (scaled coordinates)", 1e-9, 1e7, backstepping.k[0][3]),
        p!("k21", "1/s", "Backstepping gain k_21 of actuator 2, eq. (17) (scaled coordinates)", 1e-9, 1e7, backstepping.k[1][0]),
        p!("k22", "1/s", "Backstepping gain k_22 of actuator 2, eq. (17) (scaled coordinates)", 1e-9, 1e7, backstepping.k[1][1]),
        p!("k23", "1/s", "Backstepping gain k_23 of actuator 2, eq. (17) (scaled coordinates)", 1e-9, 1e7, backstepping.k[1][2]),
        p!("k24", "1/s", "Backstepping gain k_24 of actuator 2, eq. (17) (scaled coordinates)", 1e-9, 1e7, backstepping.k[1][3]),
        p!("Kd11", "1/s", "Disturbance-observer gain Kd_11, eq. (46)", -1e6, 1e6, backstepping.kd[(0, 0)]),
        p!("Kd12", "1/s", "Disturbance-observer cross gain Kd_12, eq. (46) (ignored by hdob_backstepping)", -1e6, 1e6, backstepping.kd[(0, 1)]),
        p!("Kd21", "1/s", "Disturbance-observer cross gain Kd_21, eq. (46) (ignored by hdob_backstepping)", -1e6, 1e6, backstepping.kd[(1, 0)]),
        p!("Kd22", "1/s", "Disturbance-observer gain Kd_22, eq. (46)", -1e6, 1e6, backstepping.kd[(1, 1)]),
        p!("tanh_k", "1/V", "k of tanh(k*x_i4) replacing sgn(x_i4) in g_i2, Remark 3 (spool in volt-equivalent units)", 1e-3, 1e6, backstepping.tanh_k),
        p!("dsc_time_constant", "s", "Time constant of the dynamic-surface filters on alpha_i2, alpha_i3 (derivative_method = dsc), Remark 4", 1e-7, 1.0, backstepping.dsc_time_constant),
        p!("dsc_min_periods", "1", "Smallest time constant of the backstepping DSC filters in sampling periods: tau_eff = max(dsc_time_constant, n*h) (0: dsc_time_constant alone; bench: {bench})", 0.0, 1e6, backstepping.dsc_min_periods),
        p!("spool_gain_min_periods", "1", "Smallest time constant 1/k_i4 of the backstepping law's spool loop in sampling periods n: it uses min(k_i4, 1/(n*h)) (0: k_i4 at every rate; bench: {bench}, i.e. k_14 = {bench:k14} at 10 kHz, 500 at 1 kHz)", 0.0, 1e6, backstepping.spool_gain_min_periods),
        p!("bs_position_scale", "m", "Position unit of the backstepping design coordinates (eq. 17 is unit-dependent)", 1e-6, 1e3, backstepping.position_scale),
        p!("bs_pressure_scale", "Pa", "Pressure unit of the backstepping design coordinates (eq. 17 is unit-dependent)", 1.0, 1e9, backstepping.pressure_scale),
        p!("pressure_observer_gain", "1/s", "Gain L_p of the backstepping law's pressure-stage observer of the model error in the load-pressure equation (0: off, as in the paper; bench: {bench})", 0.0, 1e6, backstepping.pressure_observer_gain),
        p!("spool_observer_gain", "1/s", "Gain L_s of the backstepping law's spool-stage observer of the model error in the servo-valve equation (0: off, as in the paper)", 0.0, 1e6, backstepping.spool_observer_gain),
    ],
    // The design-mass model and the observer's model of the arm.
    &[
        p!("m1", "kg", "Lumped mass m_1 of eq. (2) (Table 2: 3.347 kg); the unit of d1_hat = FL1/m1 and the design mass when arm_inertia_fraction = 0", 1e-3, 1e5, nominal[0].mass),
        p!("m2", "kg", "Lumped mass m_2 of eq. (2) (Table 2: 1.498 kg); the unit of d2_hat = FL2/m2 and the design mass when arm_inertia_fraction = 0", 1e-3, 1e5, nominal[1].mass),
        p!("arm_inertia_fraction", "1", "Weight w of the equivalent mass m_rod,i + [R^-1 M R^-1]_ii in the design mass (0: lumped m_i as in the paper, 1: equivalent mass)", 0.0, 1.0, mass_model.arm_inertia_fraction),
        p!("coupling_feedforward", "1", "Weight of the inertia coupling feed-forward [R^-1 M R^-1]_12 * y_ref_der2 of the other actuator in the backstepping model and observer (0: left to the observer)", 0.0, 1.0, mass_model.coupling_feedforward),
        p!("observer_coupling", "1", "Weight w_o of the off-diagonal reflected inertia [R^-1 M R^-1]_12 in the disturbance observer's model (eq. 47 on the 2x2 inertia [m_1, w_o*N_12; w_o*N_12, m_2]): the coupling N_12 times the other actuator's estimated acceleration is modelled instead of left to the observer (0: diagonal model; excludes coupling_feedforward)", 0.0, 1.0, mass_model.observer_coupling),
        p!("observer_bias", "1", "Weight w_b of the nominal arm's bias forces R^-1 (C dtheta + G - M R^-1 dR dtheta) (gravity, Coriolis, centrifugal; at the measured positions and the velocity in use) in the disturbance observer's model (0: left to the observer)", 0.0, 1.0, mass_model.observer_bias),
        p!("observer_coupling_bandwidth", "rad/s", "Bandwidth of the low-pass on the observer's known coupling term (from the measured forces, observer_coupling > 0), which keeps the other actuator's pressure noise out of the pressure demand (0: unfiltered)", 0.0, 1e7, mass_model.observer_coupling_bandwidth),
        rod_mass_parameter!(ControllerConfig, "1", "; nominal value of the equivalent-mass model", mass_model.rod_mass[0]),
        rod_mass_parameter!(ControllerConfig, "2", "; nominal value of the equivalent-mass model", mass_model.rod_mass[1]),
        arm_parameter!(ControllerConfig, "; nominal value of the equivalent-mass model", forearm_mass, mass_model.arm),
        arm_parameter!(ControllerConfig, "; nominal value of the equivalent-mass model", disc_mass, mass_model.arm),
        arm_parameter!(ControllerConfig, "; nominal value of the equivalent-mass model", upper_arm_inertia, mass_model.arm),
        arm_parameter!(ControllerConfig, "; nominal value of the equivalent-mass model", forearm_inertia, mass_model.arm),
        arm_parameter!(ControllerConfig, "; nominal value of the equivalent-mass model", forearm_with_load_inertia, mass_model.arm),
        arm_parameter!(ControllerConfig, "; nominal value of the equivalent-mass model", upper_arm_length, mass_model.arm),
        arm_parameter!(ControllerConfig, "; nominal value of the equivalent-mass model", forearm_centroid, mass_model.arm),
        mount_parameter!(
            ControllerConfig,
            "1",
            "; nominal value of the equivalent-mass model",
            rod_pin_radius,
            mass_model.geometry.mounts[0]
        ),
        mount_parameter!(
            ControllerConfig,
            "1",
            "; nominal value of the equivalent-mass model",
            barrel_pin_radius,
            mass_model.geometry.mounts[0]
        ),
        mount_parameter!(
            ControllerConfig,
            "1",
            "; nominal value of the equivalent-mass model",
            mid_length,
            mass_model.geometry.mounts[0]
        ),
        mount_parameter!(
            ControllerConfig,
            "1",
            "; nominal value of the equivalent-mass model",
            mid_angle,
            mass_model.geometry.mounts[0]
        ),
        mount_parameter!(
            ControllerConfig,
            "2",
            "; nominal value of the equivalent-mass model",
            rod_pin_radius,
            mass_model.geometry.mounts[1]
        ),
        mount_parameter!(
            ControllerConfig,
            "2",
            "; nominal value of the equivalent-mass model",
            barrel_pin_radius,
            mass_model.geometry.mounts[1]
        ),
        mount_parameter!(
            ControllerConfig,
            "2",
            "; nominal value of the equivalent-mass model",
            mid_length,
            mass_model.geometry.mounts[1]
        ),
        mount_parameter!(
            ControllerConfig,
            "2",
            "; nominal value of the equivalent-mass model",
            mid_angle,
            mass_model.geometry.mounts[1]
        ),
    ],
    // The nominal hydraulics: the catalogue shared with the plant (names, units, ranges).
    &hydraulic_parameters!(
        ControllerConfig,
        "1",
        "; nominal value used by the controller, eq. (15), (16)",
        nominal[0].hydraulics
    ),
    &hydraulic_parameters!(
        ControllerConfig,
        "2",
        "; nominal value used by the controller, eq. (15), (16)",
        nominal[1].hydraulics
    ),
    // Flatness + PIDOB, eq. (51)-(54).
    &[
        p!("kp", "1/s", "PIDOB proportional gain k_p, eq. (51) (paper: {paper})", -1e9, 1e9, flatness.kp),
        p!("ki", "1/s2", "PIDOB integral gain k_i, eq. (51) (paper: {paper})", -1e9, 1e9, flatness.ki),
        p!("k0", "1/s3", "Flatness integral tracking gain k0, eq. (53) (paper: {paper})", -1e12, 1e12, flatness.k0),
        p!("k1", "1/s2", "Flatness position gain k1, eq. (53) (paper: {paper})", -1e12, 1e12, flatness.k1),
        p!("k2", "1/s", "Flatness velocity-error gain k2, eq. (53) (paper: {paper})", -1e9, 1e9, flatness.k2),
        p!("k3", "1/s", "Flatness pressure-error gain k3, eq. (53) (paper: {paper}; bench: {bench})", -1e9, 1e9, flatness.k3),
        p!("k1v", "1/s", "Flatness velocity virtual-control gain k1v, eq. (53) (paper: {paper})", -1e9, 1e9, flatness.k1v),
        p!("flatness_dsc_time_constant", "s", "Time constant of the flatness controller's dynamic-surface filters on x*_i3, x*_i4 (derivative_method = dsc), Remark 4", 1e-7, 1.0, flatness.dsc_time_constant),
        p!("flatness_sign_spool_scale", "m", "Spool scale of the tanh replacing sgn(x_v) in the flatness law's orifice radicand, eq. (53)", 1e-9, 1e-1, flatness.sign_spool_scale),
        p!("flatness_min_pressure_drop_fraction", "1", "Lower bound of p_s - sgn(x_v)*p_L in eq. (53), as a fraction of p_s", 1e-6, 1.0, flatness.min_pressure_drop_fraction),
    ],
    // Robust H-infinity, eq. (50).
    &[
        p!("hinf_n0", "", "H-infinity numerator coefficient n0 of eq. (50) (paper: {paper}; multiplies s^4 in the adopted ascending reading)", -1e9, 1e9, hinf.n0),
        p!("hinf_n1", "", "H-infinity numerator coefficient n1 of eq. (50) (paper: {paper})", -1e9, 1e9, hinf.n1),
        p!("hinf_n2", "", "H-infinity numerator coefficient n2 of eq. (50) (paper: {paper})", -1e9, 1e9, hinf.n2),
        p!("hinf_n3", "", "H-infinity numerator coefficient n3 of eq. (50) (paper: {paper})", -1e9, 1e9, hinf.n3),
        p!("hinf_n4", "", "H-infinity numerator coefficient n4 of eq. (50) (paper: {paper}; multiplies s^0 in the adopted reading)", -1e9, 1e9, hinf.n4),
        p!("hinf_d0", "", "H-infinity denominator coefficient d0 of eq. (50) (paper: {paper}; multiplies s^4 in the adopted reading)", -1e9, 1e9, hinf.d0),
        p!("hinf_d1", "", "H-infinity denominator coefficient d1 of eq. (50) (paper: {paper})", -1e9, 1e9, hinf.d1),
        p!("hinf_d2", "", "H-infinity denominator coefficient d2 of eq. (50) (paper: {paper})", -1e9, 1e9, hinf.d2),
        p!("hinf_d3", "", "H-infinity denominator coefficient d3 of eq. (50) (paper: {paper})", -1e9, 1e9, hinf.d3),
        p!("hinf_d4", "", "H-infinity denominator coefficient d4 of eq. (50) (paper: {paper}; multiplies s^0 in the adopted reading)", -1e9, 1e9, hinf.d4),
        p!("hinf_error_unit", "m", "Unit of the tracking error fed to the H-infinity transfer function of eq. (50) (1e-3: millimetres)", 1e-9, 1e3, hinf.error_unit),
    ],
    // Where the demand's derivatives and the velocity come from.
    &[
        p!("command_filter_bandwidth", "rad/s", "Bandwidth of the command filter deriving y_ref_der, y_ref_der2 from y_ref (reference_source = filtered)", 1e-3, 1e7, command_filter.bandwidth),
        p!("velocity_estimator_bandwidth", "rad/s", "Bandwidth of the velocity estimator from the measured positions and load pressures (velocity_source = estimated; bench: {bench} with the backstepping laws, {bench:flatness_pidob} with flatness)", 1e-3, 1e7, velocity_estimator.bandwidth),
        p!("velocity_estimator_min_periods", "1", "Smallest pole time constant of the velocity estimator in sampling periods n: it runs at min(velocity_estimator_bandwidth, 1/(n*h)) (0: the bandwidth at every rate; bench: {bench}, i.e. 200 rad/s at 1 kHz)", 0.0, 1e6, velocity_estimator.min_periods),
        p!("velocity_estimator_model_weight", "1", "Weight of the model acceleration (A_p*p_L - K*y - b*v)/m (eq. 47) in the velocity estimator, which then assumes the mass m/w: 0 kinematic from position only, 1 the design mass, above 1 a lighter mass (bench: {bench} with the backstepping laws, {bench:flatness_pidob} with flatness)", 0.0, 4.0, velocity_estimator_model_weight),
    ],
    // Start-up and saturation recovery.
    &[
        p!("startup_ramp_time", "s", "Start-up ramp-in T_r: over the first T_r the demand is blended from the position measured at the first sample by a quintic smoothstep (0: none; bench: {bench} s)", 0.0, 1e3, startup_ramp_time),
        p!("saturation_recovery_bandwidth", "rad/s", "Bandwidth omega of the saturation-recovery reference governor: after the valve command has been on the rail towards the demand for saturation_recovery_delay, the law tracks the plant's own position (with the demand's velocity and acceleration), and once off the rail the offset xi returns to 0 as xi'' = -omega^2 xi - 2 omega xi' without crossing it (0: off; bench: {bench} for CDOB/HDOB, {bench:flatness_pidob} for the other laws)", 0.0, 1e6, saturation_recovery.bandwidth),
        p!("saturation_recovery_delay", "s", "Time the valve command must stay on the rail before the saturation-recovery governor captures the reference (shorter rail touches, e.g. from sensor noise, change nothing)", 0.0, 1e3, saturation_recovery.delay),
        p!("saturation_recovery_max_period", "s", "Longest sampling period at which the saturation-recovery governor works; at longer periods the demand passes through (0: every period; bench: {bench}, i.e. 10 kHz and 1 kHz; a loop that limit-cycles puts the valve on the rail in stints the governor cannot tell from a stretch the valve cannot follow)", 0.0, 1e3, saturation_recovery.max_period),
    ],
];
static PARAMETERS: [ParamSpec<ControllerConfig>; params_len(GROUPS)] = flatten_params(GROUPS);

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn parameter_names_are_unique_and_defaults_in_range() {
        let mut seen = HashSet::new();
        for p in ControllerConfig::parameters() {
            assert!(seen.insert(p.name), "duplicate {}", p.name);
            assert!(p.min <= p.max, "{}", p.name);
            assert!(
                !p.unit.contains('^'),
                "{}: integer-exponent unit strings only",
                p.name
            );
        }
        // The controller FMU relies on it: a value it did not check itself is a preset's.
        for preset in [Preset::Paper, Preset::CoupledArm, Preset::Bench] {
            let c = ControllerConfig::new(ControllerKind::CdobBackstepping, preset);
            assert_eq!(c.validate().map(|w| w.is_empty()), Ok(true), "{preset:?}");
            for kind in [
                ControllerKind::HdobBackstepping,
                ControllerKind::FlatnessPidob,
                ControllerKind::RobustHinf,
            ] {
                let c = ControllerConfig::new(kind, preset);
                assert!(c.validate().is_ok(), "{kind:?} {preset:?}");
            }
        }
    }

    #[test]
    fn get_and_set_address_the_same_field() {
        let mut c = ControllerConfig::default();
        for (i, p) in ControllerConfig::parameters().iter().enumerate() {
            let x = 0.5 * (p.min + p.max) + i as f64 * 1e-9;
            (p.set)(&mut c, x);
            assert_eq!((p.get)(&c), x, "{}", p.name);
        }
        // Every parameter addresses a different field: a second pass reads back what was set.
        for (i, p) in ControllerConfig::parameters().iter().enumerate() {
            assert_eq!(
                (p.get)(&c),
                0.5 * (p.min + p.max) + i as f64 * 1e-9,
                "{}",
                p.name
            );
        }
    }

    /// Presets and laws differ only in the Real parameters and the two Enumerations a preset
    /// sets: the controller FMU, which shows and overrides only those, holds every preset.
    #[test]
    fn presets_differ_only_in_their_parameters() {
        let base = ControllerConfig::default();
        for preset in [Preset::Paper, Preset::CoupledArm, Preset::Bench] {
            for kind in [
                ControllerKind::CdobBackstepping,
                ControllerKind::HdobBackstepping,
                ControllerKind::FlatnessPidob,
                ControllerKind::RobustHinf,
            ] {
                let target = ControllerConfig::new(kind, preset);
                let mut c = ControllerConfig {
                    kind,
                    preset,
                    derivative_method: target.derivative_method,
                    velocity_source: target.velocity_source,
                    ..base
                };
                for p in ControllerConfig::parameters() {
                    (p.set)(&mut c, (p.get)(&target));
                }
                assert_eq!(c, target, "{kind:?} {preset:?}");
            }
        }
    }

    #[test]
    fn descriptions_quote_the_presets() {
        for p in ControllerConfig::parameters() {
            let d = ControllerConfig::describe(p);
            assert!(!d.contains(['{', '}']), "{}: {d}", p.name);
        }
        let k3 = ControllerConfig::parameter("k3").unwrap();
        assert!(ControllerConfig::describe(k3).ends_with("(paper: 50; bench: 1200)"));
        let weight = ControllerConfig::parameter("velocity_estimator_model_weight").unwrap();
        assert!(ControllerConfig::describe(weight)
            .ends_with("(bench: 1.6 with the backstepping laws, 1 with flatness)"));
        let period = ControllerConfig::parameter("saturation_recovery_max_period").unwrap();
        assert!(ControllerConfig::describe(period).contains("(0: every period; bench: 1e-3, i.e."));
        // What the texts derive from the bench values, at 1 kHz and 10 kHz.
        let bench = ControllerConfig::new(ControllerKind::CdobBackstepping, Preset::Bench);
        assert_eq!(1.0 / (bench.velocity_estimator.min_periods * 1e-3), 200.0);
        let n = bench.backstepping.spool_gain_min_periods;
        assert_eq!(1.0 / (n * 1e-3), 500.0);
        assert!(bench.backstepping.k[0][3] < 1.0 / (n * 1e-4));
        assert_eq!(bench.saturation_recovery.max_period, 1e-3);
    }

    #[test]
    fn validation_errors_and_warnings() {
        let mut c = ControllerConfig::new(ControllerKind::CdobBackstepping, Preset::Paper);
        c.backstepping.kd[(1, 0)] = 10.0;
        let w = c.validate().unwrap();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("III"));
        // The HDOB ignores the cross gains: no warning.
        c.kind = ControllerKind::HdobBackstepping;
        assert!(c.validate().unwrap().is_empty());
        c.backstepping.k[0][1] = 0.0;
        assert!(c.validate().is_err());
        let c = ControllerConfig {
            u_max: f64::NAN,
            ..ControllerConfig::default()
        };
        assert!(c.validate().unwrap_err().contains("u_max"));
        // The nominal arm's cross-check is the plant's (ArmParams::validate).
        let mut c = ControllerConfig::default();
        c.mass_model.arm.forearm_with_load_inertia = 0.02;
        assert!(c.validate().unwrap_err().contains("nominal arm"));
    }
}

//! [`ControllerConfig`]: every setting of every controller, its presets, and the table of
//! tunable Real parameters that the controller FMU exposes.
//!
//! Every setting is declared once, as a field of `ControllerConfig` or of one of its settings
//! structs (each in the file of the law it belongs to), with [`tunables!`](crate::tunables):
//! its doc comment is the FMU description, and its attributes give the FMU name, unit, range and
//! its value in each preset. [`ControllerConfig::parameters`] and [`ControllerConfig::new`] are
//! generated from those declarations.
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
use super::saturation_recovery::SaturationRecoveryParams;
use super::theorem2;
use super::velocity_estimator::VelocityEstimatorParams;
use super::{ControllerKind, DerivativeMethod, Preset, ReferenceSource, VelocitySource};
use crate::params::{hydraulic_parameters, table1};
use crate::tunables::{first_paragraph, tunables, Tunable};
use crate::types::{param_spec, ParamSpec};

tunables! {
    /// Every setting of the controllers (SI units unless stated).
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct ControllerConfig, presets(preset: Preset, kind: ControllerKind) {
        /// Which control law runs.
        #[preset(_ => kind)]
        pub kind: ControllerKind,
        /// The gain set last applied.
        #[preset(_ => preset)]
        pub preset: Preset,
        /// Where the demand's derivatives come from: the inputs in every preset.
        #[preset(_ => ReferenceSource::Inputs)]
        pub reference_source: ReferenceSource,
        /// How α̇_i2, α̇_i3 are obtained (backstepping only): `paper` and `coupled_arm` by
        /// backward differences, `bench` by dynamic surface control.
        #[preset(Paper | CoupledArm => DerivativeMethod::Difference, Bench => DerivativeMethod::Dsc)]
        pub derivative_method: DerivativeMethod,
        /// Where the velocity comes from: `paper` and `coupled_arm` its input, `bench` the
        /// estimator.
        #[preset(Paper | CoupledArm => VelocitySource::Measured, Bench => VelocitySource::Estimated)]
        pub velocity_source: VelocitySource,
        /// Valve voltage saturation u_max (Table 1: 10 V)
        #[fmu("u_max", "V", 1e-3, 1e3)]
        #[preset(_ => table1::U_MAX)]
        pub u_max: f64,
        /// Backstepping + (C/H)DOB gains, eq. (17), (46).
        #[group]
        pub backstepping: BacksteppingGains,
        /// Flatness controller + PIDOB gains, eq. (51)–(54).
        #[group]
        pub flatness: FlatnessGains,
        /// Robust H∞ coefficients, eq. (50).
        #[group]
        pub hinf: HinfGains,
        /// Command filter deriving ẏ_ref, ÿ_ref from y_ref (`reference_source = filtered`).
        #[group]
        pub command_filter: CommandFilterParams,
        /// Velocity estimator from the positions and load pressures (`velocity_source =
        /// estimated`).
        #[group]
        pub velocity_estimator: VelocityEstimatorParams,
        /// Weight of the model acceleration (A_p*p_L - K*y - b*v)/m (eq. 47) in the velocity
        /// estimator, which then assumes the mass m/w: 0 kinematic from position only, 1 the
        /// design mass, above 1 a lighter mass (bench: {bench} with the backstepping laws,
        /// {bench:flatness_pidob} with flatness)
        ///
        /// w ≥ 0 weighs the hydraulic model acceleration (A_p·p_L − K·y − b·v̂)/m (design mass m)
        /// in; the `bench` preset's [`bench::VELOCITY_MODEL_WEIGHT`] with the backstepping laws:
        /// an estimator that assumes more mass than the plant has under-reports the velocity of
        /// the hydraulic mode and takes the loop's damping away; 1 with the flatness law, see
        /// that constant.
        #[fmu("velocity_estimator_model_weight", "1", 0.0, 4.0)]
        #[preset(
            Bench if matches!(kind, CdobBackstepping | HdobBackstepping) => bench::VELOCITY_MODEL_WEIGHT,
            _ => 1.0,
        )]
        pub velocity_estimator_model_weight: f64,
        /// The nominal actuators: the lumped mass m_i of eq. (2) and the Table 1 hydraulics, one
        /// per actuator (the paper's in every preset).
        #[fmu(rows [
            &[
                param_spec!(ControllerConfig, [nominal[0].mass], "m1", "kg", "Lumped mass m_1 of eq. (2) (Table 2: 3.347 kg); the unit of d1_hat = FL1/m1 and the design mass when arm_inertia_fraction = 0", (1e-3, 1e5)),
                param_spec!(ControllerConfig, [nominal[1].mass], "m2", "kg", "Lumped mass m_2 of eq. (2) (Table 2: 1.498 kg); the unit of d2_hat = FL2/m2 and the design mass when arm_inertia_fraction = 0", (1e-3, 1e5)),
            ],
            &hydraulic_parameters!(ControllerConfig, "1", "; nominal value used by the controller, eq. (15), (16)", nominal[0].hydraulics),
            &hydraulic_parameters!(ControllerConfig, "2", "; nominal value used by the controller, eq. (15), (16)", nominal[1].hydraulics),
        ])]
        #[preset(_ => [NominalActuator::paper(0), NominalActuator::paper(1)])]
        pub nominal: [NominalActuator; 2],
        /// The design-mass model (lumped or equivalent mass), used by the backstepping and
        /// flatness controllers.
        #[group]
        pub mass_model: EquivalentMass,
        /// Start-up ramp-in T_r: over the first T_r the demand is blended from the position
        /// measured at the first sample by a quintic smoothstep (0: none; bench: {bench} s)
        ///
        /// Over the first T_r the controller tracks `y0 + s(t/T_r)·(y_ref − y0)`, y0 the position
        /// measured at the first sample and s the quintic smoothstep, with the derivatives of
        /// that blend (see [`super::any`]); from T_r on the demand is passed through unchanged.
        #[fmu("startup_ramp_time", "s", 0.0, 1e3)]
        #[preset(Bench => bench::STARTUP_RAMP_TIME, _ => 0.0)]
        pub startup_ramp_time: f64,
        /// The reference governor that recovers from a stretch at the valve limit without
        /// overshoot ([`super::saturation_recovery`]; bandwidth 0: off).
        #[group]
        pub saturation_recovery: SaturationRecoveryParams,
    }
}

impl Default for ControllerConfig {
    /// CDOB + backstepping with the `bench` preset (the controller FMU's default).
    fn default() -> Self {
        Self::new(ControllerKind::CdobBackstepping, Preset::Bench)
    }
}

impl ControllerConfig {
    /// The configuration of `preset` for controller `kind` (each field's preset values).
    pub fn new(kind: ControllerKind, preset: Preset) -> Self {
        Self::preset(preset, kind)
    }

    /// Every Real parameter: FMU name, SI unit, meaning, legal range, accessors.
    pub const fn parameters() -> &'static [ParamSpec<ControllerConfig>] {
        Self::PARAMETERS
    }

    /// Looks a parameter up by its FMU name.
    pub fn parameter(name: &str) -> Option<&'static ParamSpec<ControllerConfig>> {
        Self::PARAMETERS.iter().find(|p| p.name == name)
    }

    /// The description of `p` with its preset placeholders rendered from the presets, so that a
    /// preset value the text quotes is the code's: `{PRESET}` is `p`'s value in preset `PRESET`
    /// (an item name of `preset`) for `cdob_backstepping`, `{PRESET:LAW}` for the law `LAW` (an
    /// item name of `controller`), `{PRESET:NAME}` the value of parameter `NAME`. Panics on
    /// another placeholder (every description is rendered by a test).
    pub fn describe(p: &ParamSpec<ControllerConfig>) -> String {
        let text = first_paragraph(p.description);
        let mut out = String::with_capacity(text.len());
        let mut rest = text.as_str();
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
        for p in Self::PARAMETERS {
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

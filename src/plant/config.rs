//! Plant configuration: every parameter of the plant, its defaults (Table 1, Table 2, the
//! documented mount) and the FMU-facing parameter table.

use crate::arm_model::geometry::mount_parameter;
use crate::arm_model::{ArmModel, MountGeometry};
use crate::enumeration::fmi_enumeration;
use crate::params::{
    arm_parameter, hydraulic_parameters, rod_mass_parameter, table1, ArmParams, HydraulicParams,
    ROD_MASS,
};
use crate::tunables::{tunables, Tunable};
use crate::types::{param_spec, ParamSpec, Vec2};

fmi_enumeration! {
    /// Which load acts on the cylinders (FMU parameter `load_model`, an Enumeration).
    pub enum LoadModel("which load acts on the cylinders") {
        /// Physically exact: the arm's inertia, Coriolis and gravity terms react on both rods through
        /// the mount geometry (one coupled 2×2 mass matrix, rod masses added). The default.
        Coupled = 1, "coupled": "physically exact: the arm's inertia, Coriolis and gravity react on both rods through the mount geometry",
        /// The paper's simulation model: the arm's Lagrange loads computed on the *demanded* motion
        /// and applied as an external force F_L,i on the lumped mass m_i (Table 2's link masses) of
        /// eq. (2).
        Paper = 2, "paper": "the paper's model: the arm's Lagrange loads on the demanded motion act on the lumped masses of eq. (2)",
    }
}

/// One cylinder's end stops: a one-sided spring-damper contact outside ±`limit`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EndStop {
    /// Stop position from mid-stroke (m), symmetric. Default 32 mm: outside the ±29 mm the demands
    /// span, inside the 80 mm stroke of the bench's cylinders and clear of the mount's dead points.
    pub limit: f64,
    /// Contact stiffness (N/m). Default 1e8 N/m (a piston on its end cap): the full hydraulic
    /// force A_p·p_s ≈ 1964 N penetrates 0.02 mm, and the reflected ~300 kg of the shoulder
    /// arriving at full valve speed (0.36 m/s) about 0.6 mm.
    pub stiffness: f64,
    /// Contact damping (N·s/m), ramped in over the first 0.1 mm of penetration. Default 5e4 N·s/m:
    /// damping ratio ≈ 2 on the paper model's 1.5 kg, ≈ 0.14 on the coupled shoulder's ~300 kg.
    pub damping: f64,
}

impl Default for EndStop {
    fn default() -> Self {
        Self {
            limit: 0.032,
            stiffness: 1e8,
            damping: 5e4,
        }
    }
}

tunables! {
    /// Every parameter of the plant. SI units.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct PlantConfig, default {
        /// Table 1 hydraulics, one set per actuator (0: shoulder, 1: elbow).
        #[fmu(rows [
            &hydraulic_parameters!(PlantConfig, "1", "", hydraulics[0]),
            &hydraulic_parameters!(PlantConfig, "2", "", hydraulics[1]),
        ])]
        #[default([HydraulicParams::default(); 2])]
        pub hydraulics: [HydraulicParams; 2],
        /// Table 2 arm.
        #[fmu(rows [&[
            arm_parameter!(PlantConfig, "; also the paper's lumped mass of actuator 1 in eq. (2)", upper_arm_mass, arm),
            arm_parameter!(PlantConfig, "; also the paper's lumped mass of actuator 2 in eq. (2)", forearm_mass, arm),
            arm_parameter!(PlantConfig, "", disc_mass, arm),
            arm_parameter!(PlantConfig, "", upper_arm_inertia, arm),
            arm_parameter!(PlantConfig, "", forearm_inertia, arm),
            arm_parameter!(PlantConfig, "", forearm_with_load_inertia, arm),
            arm_parameter!(PlantConfig, "", upper_arm_length, arm),
            arm_parameter!(PlantConfig, "", upper_arm_centroid, arm),
            arm_parameter!(PlantConfig, "", forearm_centroid, arm),
            arm_parameter!(PlantConfig, "", upper_arm_centroid_angle, arm),
            arm_parameter!(PlantConfig, "", gravity, arm),
        ]])]
        #[default(ArmParams::default())]
        pub arm: ArmParams,
        /// Cylinder-to-joint mounts.
        #[fmu(rows [&[
            mount_parameter!(PlantConfig, "1", "", rod_pin_radius, geometry.mounts[0]),
            mount_parameter!(PlantConfig, "1", "", barrel_pin_radius, geometry.mounts[0]),
            mount_parameter!(PlantConfig, "1", "", mid_length, geometry.mounts[0]),
            mount_parameter!(PlantConfig, "1", "", mid_angle, geometry.mounts[0]),
            mount_parameter!(PlantConfig, "2", "", rod_pin_radius, geometry.mounts[1]),
            mount_parameter!(PlantConfig, "2", "", barrel_pin_radius, geometry.mounts[1]),
            mount_parameter!(PlantConfig, "2", "", mid_length, geometry.mounts[1]),
            mount_parameter!(PlantConfig, "2", "", mid_angle, geometry.mounts[1]),
        ]])]
        #[default(MountGeometry::default())]
        pub geometry: MountGeometry,
        /// End stops per cylinder.
        #[fmu(rows [&[
            param_spec!(PlantConfig, [end_stops[0].limit], "end_stop1", "m", "End stops at +-end_stop from mid-stroke (default 32 mm, outside the +-29 mm demand range) (actuator 1)", (0.001, 1.0)),
            param_spec!(PlantConfig, [end_stops[0].stiffness], "end_stop_stiffness1", "N/m", "End-stop contact stiffness (actuator 1)", (1000.0, 10000000000.0)),
            param_spec!(PlantConfig, [end_stops[0].damping], "end_stop_damping1", "N.s/m", "End-stop contact damping (ramped in over the first 0.1 mm) (actuator 1)", (0.0, 10000000.0)),
            param_spec!(PlantConfig, [end_stops[1].limit], "end_stop2", "m", "End stops at +-end_stop from mid-stroke (default 32 mm, outside the +-29 mm demand range) (actuator 2)", (0.001, 1.0)),
            param_spec!(PlantConfig, [end_stops[1].stiffness], "end_stop_stiffness2", "N/m", "End-stop contact stiffness (actuator 2)", (1000.0, 10000000000.0)),
            param_spec!(PlantConfig, [end_stops[1].damping], "end_stop_damping2", "N.s/m", "End-stop contact damping (ramped in over the first 0.1 mm) (actuator 2)", (0.0, 10000000.0)),
        ]])]
        #[default([EndStop::default(); 2])]
        pub end_stops: [EndStop; 2],
        /// Rod + piston mass per cylinder (kg), used by the coupled load model. Default 0.4 kg: a
        /// 16 mm steel rod of ~0.2 m (0.32 kg) plus the 25 mm piston and the rod eye.
        #[fmu(rows [&[
            rod_mass_parameter!(PlantConfig, "1", "", rod_mass[0]),
            rod_mass_parameter!(PlantConfig, "2", "", rod_mass[1]),
        ]])]
        #[default(Vec2::new(ROD_MASS, ROD_MASS))]
        pub rod_mass: Vec2,
        /// Which load model acts on the rods (the FMU's Enumeration `load_model`).
        #[default(LoadModel::Coupled)]
        pub load_model: LoadModel,
        /// Largest RK4 substep inside one plant step (the step is split into equal substeps)
        ///
        /// Default 50 µs (two substeps per 10 kHz control period, 20 per 1 kHz one): the
        /// convergence test in `tests/physics.rs` shows a scaled error of ~2e-9 against a 16×
        /// finer step, and the stiffest mode (the paper model's 1.5 kg on an end stop) stays
        /// inside RK4's stability region, see [`PlantConfig::stiffest_rate`].
        #[fmu("internal_step", "s", 1e-7, 1e-3)]
        #[default(50e-6)]
        pub internal_step: f64,
        /// Start position y_i(0) from mid-stroke (m); the plant starts at rest with the pressure
        /// that holds gravity there.
        #[fmu("m", -1.0, 1.0, [
            ("y1_start", [[0]], "Initial position of cylinder 1 from mid-stroke (starts at rest, pressure holding gravity)"),
            ("y2_start", [[1]], "Initial position of cylinder 2 from mid-stroke (starts at rest, pressure holding gravity)"),
        ])]
        #[default(Vec2::zeros())]
        pub start_position: Vec2,
        /// Pressure drop below which the orifice root is replaced by its C1 linearised core
        ///
        /// See [`super::actuator::signed_root`]. Default 1 bar.
        #[fmu("valve_transition_pressure", "Pa", 1.0, 1e7)]
        #[default(1e5)]
        pub valve_transition_pressure: f64,
        /// Servo amplifier input limit: the valve voltages are clipped at +-voltage_limit
        ///
        /// Default u_max = 10 V.
        #[fmu("voltage_limit", "V", 0.1, 1000.0)]
        #[default(table1::U_MAX)]
        pub voltage_limit: f64,
    }
}

/// The smallest moment arm allowed anywhere between the end stops, as a fraction of the rod-pin
/// radius a (the moment arm's maximum). Below it the reflected inertia R⁻¹·M·R⁻¹ grows without
/// bound near a dead point.
pub const MIN_MOMENT_ARM_FRACTION: f64 = 0.25;

impl PlantConfig {
    /// Every scalar parameter with its FMU name, SI unit, description and legal range.
    /// (`load_model` is an enumeration and not in this table.)
    pub const fn parameters() -> &'static [ParamSpec<PlantConfig>] {
        Self::PARAMETERS
    }

    /// Looks a parameter up by its FMU name.
    pub fn parameter(name: &str) -> Option<&'static ParamSpec<PlantConfig>> {
        Self::PARAMETERS.iter().find(|p| p.name == name)
    }

    /// Cross-checks the whole configuration: every scalar finite and within its range, and
    /// * I2f ≥ I2 (the disc adds inertia),
    /// * the end stops outside the ±L_max/2 demand range, and the mount non-singular up to them
    ///   (moment arm ≥ [`MIN_MOMENT_ARM_FRACTION`]·a at both stops),
    /// * the start position strictly inside the stops,
    /// * the internal step resolving the servo valve (≤ T_sv/10) and, for the stiffest mode,
    ///   inside RK4's stability region: internal_step·[`Self::stiffest_rate`] ≤ 2.5 (RK4's
    ///   real-axis limit is 2.79).
    pub fn validate(&self) -> Result<(), String> {
        for p in Self::PARAMETERS {
            let v = (p.get)(self);
            if !v.is_finite() || v < p.min || v > p.max {
                return Err(format!(
                    "{} = {v} {} outside [{}, {}]",
                    p.name, p.unit, p.min, p.max
                ));
            }
        }
        self.arm.validate()?;
        let half_stroke = 0.5 * table1::STROKE;
        for i in 0..2 {
            let n = i + 1;
            let lim = self.end_stops[i].limit;
            if lim <= half_stroke {
                return Err(format!(
                    "end_stop{n} = {lim} m must lie outside the demand range ±{half_stroke} m"
                ));
            }
            self.geometry.mounts[i]
                .validate_range(-lim, lim, MIN_MOMENT_ARM_FRACTION)
                .map_err(|e| format!("actuator {n}: {e}"))?;
            let y0 = self.start_position[i];
            if y0.abs() >= lim {
                return Err(format!(
                    "y{n}_start = {y0} m must lie inside the end stops ±{lim} m"
                ));
            }
            let tsv = self.hydraulics[i].valve_time_constant;
            if self.internal_step > 0.1 * tsv {
                return Err(format!(
                    "internal_step = {} s does not resolve valve_time_constant{n} = {tsv} s (needs ≤ T_sv/10)",
                    self.internal_step
                ));
            }
        }
        let rate = self.stiffest_rate();
        if self.internal_step * rate > 2.5 {
            return Err(format!(
                "internal_step = {} s is too large for the stiffest mode ({rate:.3e} 1/s): use ≤ {:.3e} s",
                self.internal_step,
                2.5 / rate
            ));
        }
        Ok(())
    }

    /// A conservative bound (1/s) on the magnitude of the plant's fastest eigenvalue: for each
    /// actuator the larger of the valve rate 1/T_sv, the pressure rate (4β_e/V_t)·(C_tl + ∂Q/∂p)
    /// at the orifice's linearised core, and the end-stop contact |λ| ≤ (c + b)/m + sqrt((k_stop +
    /// k_hyd)/m), with k_hyd = 4β_e·A_p²/V_t and m the smallest moving mass: the lumped mass m_i in
    /// the paper model, the smallest eigenvalue of m_rod·I + R⁻¹·M·R⁻¹ over the stroke in the
    /// coupled one.
    pub fn stiffest_rate(&self) -> f64 {
        let masses = match self.load_model {
            LoadModel::Paper => Vec2::new(self.arm.upper_arm_mass, self.arm.forearm_mass),
            LoadModel::Coupled => {
                let arm = ArmModel::new(&self.arm, &self.geometry);
                let mut lo = f64::INFINITY;
                for a in -4..=4 {
                    for b in -4..=4 {
                        let y = Vec2::new(
                            self.end_stops[0].limit * f64::from(a) / 4.0,
                            self.end_stops[1].limit * f64::from(b) / 4.0,
                        );
                        let m = arm.reflected_inertia(&y)
                            + nalgebra::Matrix2::from_diagonal(&self.rod_mass);
                        lo = lo.min(m.symmetric_eigenvalues().min());
                    }
                }
                Vec2::repeat(lo.max(self.rod_mass.min()))
            }
        };
        let mut rate: f64 = 0.0;
        for i in 0..2 {
            let h = &self.hydraulics[i];
            let s = &self.end_stops[i];
            let ce = h.compliance_factor();
            let xv_max = h.valve_gain * self.voltage_limit;
            let dqdp = 1.25 * h.flow_coefficient() * xv_max / self.valve_transition_pressure.sqrt();
            let k_hyd = ce * h.piston_area * h.piston_area;
            let m = masses[i];
            let contact = (s.damping + h.viscous_damping) / m + ((s.stiffness + k_hyd) / m).sqrt();
            rate = rate
                .max(1.0 / h.valve_time_constant)
                .max(ce * (h.leakage_coefficient + dqdp))
                .max(contact);
        }
        rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_table_round_trips() {
        let cfg = PlantConfig::default();
        cfg.validate().unwrap();
        let mut names = std::collections::HashSet::new();
        for p in PlantConfig::parameters() {
            assert!(names.insert(p.name), "duplicate {}", p.name);
            let mut c = cfg;
            let v = (p.get)(&c);
            assert!(
                v >= p.min && v <= p.max,
                "{} default {v} out of range",
                p.name
            );
            let w = if v == p.max {
                0.5 * (p.min + p.max)
            } else {
                (v + p.max) * 0.5
            };
            (p.set)(&mut c, w);
            assert_eq!((p.get)(&c), w, "{}", p.name);
            assert_ne!(c, cfg, "{} does not write the config", p.name);
        }
        assert_eq!(PlantConfig::parameters().len(), 56);
        assert_eq!(
            PlantConfig::parameter("supply_pressure2").map(|p| p.unit),
            Some("Pa")
        );
        assert!(PlantConfig::parameter("no_such_parameter").is_none());
    }

    #[test]
    fn cross_checks_catch_bad_configurations() {
        let mut c = PlantConfig::default();
        c.end_stops[0].limit = 0.028;
        assert!(c.validate().is_err(), "stop inside demand range");
        let mut c = PlantConfig::default();
        c.end_stops[1].limit = 0.039;
        assert!(c.validate().is_err(), "stop next to a dead point");
        let mut c = PlantConfig::default();
        c.start_position[0] = 0.033;
        assert!(c.validate().is_err(), "start outside stops");
        let mut c = PlantConfig::default();
        c.arm.forearm_with_load_inertia = 0.02;
        assert!(c.validate().is_err(), "I2f < I2");
        let mut c = PlantConfig::default();
        c.hydraulics[0].bulk_modulus = f64::NAN;
        assert!(c.validate().is_err(), "NaN");
        let mut c = PlantConfig::default();
        c.hydraulics[1].valve_time_constant = 1e-4;
        assert!(c.validate().is_err(), "step too coarse for the valve");
        c.internal_step = 1e-5;
        c.validate().unwrap();
        // The paper model's 1.5 kg on a stiff stop needs a finer step than the default allows.
        let mut c = PlantConfig {
            load_model: LoadModel::Paper,
            ..PlantConfig::default()
        };
        c.validate().unwrap();
        c.end_stops[1].stiffness = 1e9;
        assert!(c.validate().is_err(), "step outside RK4's stability region");
        c.internal_step = 20e-6;
        c.validate().unwrap();
    }
}

//! The paper's parameter tables as typed, SI defaults.
//!
//! * [`HydraulicParams`] — Table 1, one set per actuator.
//! * [`ArmParams`] — Table 2, the 2-DOF arm.
//!
//! Reading adopted for the valve flow ([reading 1](crate::readings)): the orifice law is carried as a
//! rated-flow parameter, `Q = Q_N · (x_v / x_v,N) · sqrt(Δp / Δp_N)` with `x_v,N = K_sv·u_max`.
//! Its default equals the paper's printed formula `Q = (C_d·w/ρ)·x_v·sqrt(p_s − sgn(x_v)·p_L)`
//! (ρ, not √ρ): 1.75e-4 m³/s (10.5 l/min) at 10 V and 40 bar, a realistic figure for the bench's
//! FF102 valve. The textbook `sqrt(2Δp/ρ)` would give ~300 l/min and need only ~0.1 V to track
//! the demands, contradicting the paper's reported voltages.

/// Hydraulic parameters of one servo-valve + cylinder actuator (Table 1), SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HydraulicParams {
    /// Supply pressure p_s (Pa). Table 1: 40 bar.
    pub supply_pressure: f64,
    /// Piston area A_p (m²). Table 1: 4.91 cm² (the bore area; the bench's cylinders are
    /// single-rod 25/16 mm, modelled as symmetric as in the paper).
    pub piston_area: f64,
    /// Half volume of the cylinder V_t (m³), as it enters 4β_e/V_t. Table 1: 8.74e-5 m³.
    pub half_volume: f64,
    /// Effective bulk modulus β_e (Pa). Table 1: 7e8 Pa.
    pub bulk_modulus: f64,
    /// Total leakage coefficient C_tl (m³/(s·Pa)). Table 1: 2.5e-11.
    pub leakage_coefficient: f64,
    /// Viscous damping b (N·s/m). Table 1: 2200.
    pub viscous_damping: f64,
    /// Load spring constant K (N/m). Table 1: 0.
    pub load_stiffness: f64,
    /// Servo-valve gain K_sv (m/V): spool travel per volt (counted once, [reading 2](crate::readings)).
    /// Table 1: 5e-4 m/V.
    pub valve_gain: f64,
    /// Servo-valve time constant T_sv (s). Table 1: 10 ms.
    pub valve_time_constant: f64,
    /// Rated valve flow Q_N (m³/s) at spool opening K_sv·u_max and pressure drop
    /// [`Self::rated_pressure_drop`]. Default: C_d·w/ρ · (K_sv·10 V) · sqrt(40 bar) with
    /// C_d = 0.62, w = 0.024 m, ρ = 850 kg/m³ (Table 1), i.e. 1.7506e-4 m³/s.
    pub rated_flow: f64,
    /// Pressure drop at which [`Self::rated_flow`] is rated, Δp_N (Pa). Default: 40 bar.
    pub rated_pressure_drop: f64,
    /// Valve input voltage at which [`Self::rated_flow`] is rated (V). Table 1: u_max = 10 V.
    pub rated_voltage: f64,
}

/// Table 1 constants that only enter through [`HydraulicParams::rated_flow`].
pub mod table1 {
    /// Discharge coefficient C_d (-).
    pub const DISCHARGE_COEFFICIENT: f64 = 0.62;
    /// Spool area gradient w (m).
    pub const AREA_GRADIENT: f64 = 0.024;
    /// Oil density ρ (kg/m³).
    pub const OIL_DENSITY: f64 = 850.0;
    /// Cylinder stroke the demands span, L_max (m): 58 mm.
    pub const STROKE: f64 = 0.058;
    /// Control voltage limit u_max (V).
    pub const U_MAX: f64 = 10.0;
}

impl Default for HydraulicParams {
    fn default() -> Self {
        let supply_pressure: f64 = 40e5;
        let valve_gain = 5e-4;
        let rated_voltage = table1::U_MAX;
        let rated_flow = table1::DISCHARGE_COEFFICIENT * table1::AREA_GRADIENT
            / table1::OIL_DENSITY
            * (valve_gain * rated_voltage)
            * supply_pressure.sqrt();
        Self {
            supply_pressure,
            piston_area: 4.91e-4,
            half_volume: 8.74e-5,
            bulk_modulus: 7e8,
            leakage_coefficient: 2.5e-11,
            viscous_damping: 2200.0,
            load_stiffness: 0.0,
            valve_gain,
            valve_time_constant: 0.010,
            rated_flow,
            rated_pressure_drop: supply_pressure,
            rated_voltage,
        }
    }
}

impl HydraulicParams {
    /// Flow coefficient k_q (m³/s per m of spool per √Pa) such that `Q = k_q·x_v·sqrt(Δp)`.
    /// With the defaults this equals C_d·w/ρ = 1.7506e-5 (the paper's printed g_i2 reading).
    pub fn flow_coefficient(&self) -> f64 {
        self.rated_flow / (self.valve_gain * self.rated_voltage * self.rated_pressure_drop.sqrt())
    }

    /// Hydraulic compliance factor 4β_e/V_t (Pa/m³).
    pub fn compliance_factor(&self) -> f64 {
        4.0 * self.bulk_modulus / self.half_volume
    }

    /// The hydraulic force on the rod, F = A_p·p_L − K·y − b·v (N), eq. (2) without the load, at
    /// position `y` (m), velocity `v` (m/s) and load pressure `load_pressure` (Pa).
    #[inline]
    pub fn net_force(&self, y: f64, v: f64, load_pressure: f64) -> f64 {
        self.piston_area * load_pressure - self.load_stiffness * y - self.viscous_damping * v
    }

    /// The model acceleration (A_p·p_L − K·y − b·v)/m (m/s²) of eq. (2) without the load, on a
    /// moving mass `mass` (kg): what the observers of eq. (47) and (51) and the model-aided
    /// velocity estimator predict, the load being what they estimate.
    #[inline]
    pub fn model_acceleration(&self, y: f64, v: f64, load_pressure: f64, mass: f64) -> f64 {
        self.net_force(y, v, load_pressure) / mass
    }
}

/// Legal ranges (inclusive, SI) of the hydraulic parameters: one set for the plant and for the
/// controllers' nominal model, so that any actuator the plant accepts can be described to the
/// controller and vice versa. Each range holds Table 1's value with at least a factor 2 either side
/// (the robustness envelope varies parameters by ×0.5…2 at most) and stops where the number no
/// longer describes a working servo-valve/cylinder actuator.
pub mod hydraulic_ranges {
    /// p_s (Pa): 1 bar … 500 bar. Industrial hydraulics stop at 350–420 bar; Table 1: 40 bar.
    pub const SUPPLY_PRESSURE: (f64, f64) = (1e5, 5e7);
    /// A_p (m²): 1 mm² … 0.1 m² (a 357 mm bore). Table 1: 4.91 cm².
    pub const PISTON_AREA: (f64, f64) = (1e-6, 0.1);
    /// V_t (m³): 0.01 cm³ … 100 l. Table 1: 8.74e-5 m³.
    pub const HALF_VOLUME: (f64, f64) = (1e-8, 0.1);
    /// β_e (Pa): from heavily aerated oil to several times stiff mineral oil (~1.8e9 Pa), which
    /// covers water-glycol and a rigid-line idealisation. Table 1: 7e8 Pa.
    pub const BULK_MODULUS: (f64, f64) = (1e6, 1e10);
    /// C_tl (m³/(s·Pa)): 0 … 40× Table 1's 2.5e-11. At the top the leakage at 40 bar is
    /// 240 l/min, twenty times the valve's rated 10.5 l/min: beyond that the cylinder is a
    /// bypass, not an actuator. (The controller used to accept 1e-6, i.e. 240 000 l/min.)
    pub const LEAKAGE_COEFFICIENT: (f64, f64) = (0.0, 1e-9);
    /// b (N·s/m): 0 … 450× Table 1's 2200; at the top 2 mm/s already costs the actuator's whole
    /// force A_p·p_s ≈ 1964 N.
    pub const VISCOUS_DAMPING: (f64, f64) = (0.0, 1e6);
    /// K (N/m): 0 (Table 1) … a stiffness of the order of an end stop's.
    pub const LOAD_STIFFNESS: (f64, f64) = (0.0, 1e9);
    /// K_sv (m/V): 0.1 µm/V … 0.1 m/V. Table 1: 5e-4 m/V.
    pub const VALVE_GAIN: (f64, f64) = (1e-7, 0.1);
    /// T_sv (s): 10 µs … 1 s. Table 1: 10 ms.
    pub const VALVE_TIME_CONSTANT: (f64, f64) = (1e-5, 1.0);
    /// Q_N (m³/s): 6 ml/min … 6000 l/min, the largest valves built. Default 1.75e-4 m³/s.
    pub const RATED_FLOW: (f64, f64) = (1e-7, 0.1);
    /// Δp_N (Pa): 0.1 bar … the top supply pressure. Default 40 bar.
    pub const RATED_PRESSURE_DROP: (f64, f64) = (1e4, 5e7);
    /// u_N (V): 0.1 V … 100 V. Default 10 V.
    pub const RATED_VOLTAGE: (f64, f64) = (0.1, 100.0);
}

/// One entry of [`hydraulic_parameters!`]: `($config, [path to the HydraulicParams], field,
/// name stem, unit, description, range, actuator number, note)`.
macro_rules! hydraulic_parameter {
    ($config:ty, [$($path:tt)+], $field:ident, $stem:literal, $unit:literal, $desc:literal, $range:ident, $n:literal, $note:literal) => {
        $crate::types::param_spec!(
            $config,
            [$($path)+ . $field],
            concat!($stem, $n),
            $unit,
            concat!($desc, " (actuator ", $n, ")", $note),
            $crate::params::hydraulic_ranges::$range
        )
    };
}

/// The hydraulic parameter catalogue: the twelve [`HydraulicParams`] of actuator `$n` ("1" or
/// "2") as FMU parameters of configuration type `$config`, whose `HydraulicParams` sits at
/// `c.$path`. Names, units, descriptions and [`hydraulic_ranges`] are written here once, for the
/// plant and the controller alike; `$note` is appended to each description.
macro_rules! hydraulic_parameters {
    ($config:ty, $n:literal, $note:literal, $($path:tt)+) => {
        [
            $crate::params::hydraulic_parameter!($config, [$($path)+], supply_pressure, "supply_pressure", "Pa", "Supply pressure p_s, eq. (2); Table 1: 40 bar", SUPPLY_PRESSURE, $n, $note),
            $crate::params::hydraulic_parameter!($config, [$($path)+], piston_area, "piston_area", "m2", "Piston area A_p, eq. (2); Table 1: 4.91 cm2", PISTON_AREA, $n, $note),
            $crate::params::hydraulic_parameter!($config, [$($path)+], half_volume, "half_volume", "m3", "Half volume of the cylinder V_t in 4*beta_e/V_t, eq. (2); Table 1: 8.74e-5 m3", HALF_VOLUME, $n, $note),
            $crate::params::hydraulic_parameter!($config, [$($path)+], bulk_modulus, "bulk_modulus", "Pa", "Effective bulk modulus beta_e, eq. (2); Table 1: 7e8 Pa", BULK_MODULUS, $n, $note),
            $crate::params::hydraulic_parameter!($config, [$($path)+], leakage_coefficient, "leakage_coefficient", "m3/(s.Pa)", "Total leakage coefficient C_tl, eq. (2); Table 1: 2.5e-11 m3/(s.Pa)", LEAKAGE_COEFFICIENT, $n, $note),
            $crate::params::hydraulic_parameter!($config, [$($path)+], viscous_damping, "viscous_damping", "N.s/m", "Viscous damping b, eq. (2); Table 1: 2200 N.s/m", VISCOUS_DAMPING, $n, $note),
            $crate::params::hydraulic_parameter!($config, [$($path)+], load_stiffness, "load_stiffness", "N/m", "Load spring constant K, eq. (2); Table 1: 0", LOAD_STIFFNESS, $n, $note),
            $crate::params::hydraulic_parameter!($config, [$($path)+], valve_gain, "valve_gain", "m/V", "Servo-valve gain K_sv (spool travel per volt, counted once), eq. (2); Table 1: 5e-4 m/V", VALVE_GAIN, $n, $note),
            $crate::params::hydraulic_parameter!($config, [$($path)+], valve_time_constant, "valve_time_constant", "s", "Servo-valve time constant T_sv, eq. (2); Table 1: 10 ms", VALVE_TIME_CONSTANT, $n, $note),
            $crate::params::hydraulic_parameter!($config, [$($path)+], rated_flow, "rated_flow", "m3/s", "Rated valve flow Q_N at K_sv*rated_voltage and rated_pressure_drop, which sets k_q of eq. (2); default C_d*w/rho*K_sv*10 V*sqrt(40 bar) (the paper's printed g_i2)", RATED_FLOW, $n, $note),
            $crate::params::hydraulic_parameter!($config, [$($path)+], rated_pressure_drop, "rated_pressure_drop", "Pa", "Pressure drop at which rated_flow is rated; default 40 bar", RATED_PRESSURE_DROP, $n, $note),
            $crate::params::hydraulic_parameter!($config, [$($path)+], rated_voltage, "rated_voltage", "V", "Valve voltage at which rated_flow is rated; default u_max = 10 V", RATED_VOLTAGE, $n, $note),
        ]
    };
}
pub(crate) use {hydraulic_parameter, hydraulic_parameters};

/// Default moving mass of one cylinder's rod and piston (kg), moved with the arm in the coupled load
/// model and in the controllers' equivalent mass: a 16 mm steel rod of ~0.2 m (0.32 kg) with the
/// 25 mm piston and the rod eye; negligible next to the reflected arm inertia anyway.
pub const ROD_MASS: f64 = 0.4;

/// The rod mass of actuator `$n` as a parameter of `$config` at `c.$path` (one name, range and
/// meaning for the plant and the controller; `$note` is appended to the description).
macro_rules! rod_mass_parameter {
    ($config:ty, $n:literal, $note:literal, $($path:tt)+) => {
        $crate::types::param_spec!(
            $config,
            [$($path)+],
            concat!("rod_mass", $n),
            "kg",
            concat!("Rod and piston mass of cylinder ", $n, ", moved with the arm (coupled load model); default 0.4 kg", $note),
            (1e-3, 100.0)
        )
    };
}

/// One [`ArmParams`] field as a parameter of `$config` at `c.$path.<field>`: the arm's catalogue
/// (names, units, meanings, ranges) for the plant and the controllers' nominal arm alike; `$note`
/// is appended to the description. Ranges: masses 1 g … 1 t, inertias 1e-6 … 1000 kg·m², lengths
/// 1 mm … 10 m, all with Table 2's values well inside.
macro_rules! arm_parameter {
    ($config:ty, $note:literal, upper_arm_mass, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . upper_arm_mass], "upper_arm_mass", "kg",
            concat!("Upper-arm mass m1 (Table 2: 3.347 kg)", $note), (1e-3, 1e3))
    };
    ($config:ty, $note:literal, forearm_mass, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . forearm_mass], "forearm_mass", "kg",
            concat!("Forearm mass m2 (Table 2: 1.498 kg)", $note), (1e-3, 1e3))
    };
    ($config:ty, $note:literal, disc_mass, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . disc_mass], "disc_mass", "kg",
            concat!("Disc load mass m_f at the forearm (Table 2: 1.068 kg)", $note), (0.0, 1e3))
    };
    ($config:ty, $note:literal, upper_arm_inertia, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . upper_arm_inertia], "upper_arm_inertia", "kg.m2",
            concat!("Upper-arm inertia about the shoulder I1 (Table 2: 0.134 kg.m2)", $note), (1e-6, 1e3))
    };
    ($config:ty, $note:literal, forearm_inertia, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . forearm_inertia], "forearm_inertia", "kg.m2",
            concat!("Forearm inertia about the elbow without the disc I2 (Table 2: 0.030 kg.m2); with I2f it places the disc", $note), (1e-6, 1e3))
    };
    ($config:ty, $note:literal, forearm_with_load_inertia, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . forearm_with_load_inertia], "forearm_with_load_inertia", "kg.m2",
            concat!("Forearm inertia about the elbow including the disc I2f (Table 2: 0.045 kg.m2)", $note), (1e-6, 1e3))
    };
    ($config:ty, $note:literal, upper_arm_length, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . upper_arm_length], "upper_arm_length", "m",
            concat!("Upper-arm length P1P2, shoulder to elbow (Table 2: 0.35 m)", $note), (1e-3, 10.0))
    };
    ($config:ty, $note:literal, upper_arm_centroid, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . upper_arm_centroid], "upper_arm_centroid", "m",
            concat!("Shoulder to upper-arm centroid P1Pm1 (Table 2: 0.16 m)", $note), (0.0, 10.0))
    };
    ($config:ty, $note:literal, forearm_centroid, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . forearm_centroid], "forearm_centroid", "m",
            concat!("Elbow to forearm centroid P2Pm2 (Table 2: 0.12 m)", $note), (0.0, 10.0))
    };
    ($config:ty, $note:literal, upper_arm_centroid_angle, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . upper_arm_centroid_angle], "upper_arm_centroid_angle", "rad",
            concat!("Eccentric angle of the upper-arm centroid epsilon_m1 (Table 2: 7.9 deg)", $note),
            (-std::f64::consts::PI, std::f64::consts::PI))
    };
    ($config:ty, $note:literal, gravity, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . gravity], "gravity", "m/s2",
            concat!("Gravitational acceleration g", $note), (0.0, 100.0))
    };
}
pub(crate) use {arm_parameter, rod_mass_parameter};

/// Mechanical parameters of the 2-DOF arm (Table 2), SI units.
///
/// Table 2 is garbled in the text dump; the pairing adopted (consistent with the inertias being
/// about the joints: I1 ≈ m1·(P1Pm1)² + own, I2f − I2 = m_f·l_f²) is listed field by field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmParams {
    /// Upper-arm mass m1 (kg): 3.347. Also the paper's lumped mass of actuator 1 in eq. (2).
    pub upper_arm_mass: f64,
    /// Forearm mass m2 (kg): 1.498. Also the paper's lumped mass of actuator 2 in eq. (2).
    pub forearm_mass: f64,
    /// Disc load mass m_f (kg): 1.068.
    pub disc_mass: f64,
    /// Upper-arm inertia about the shoulder I1 (kg·m²): 0.134.
    pub upper_arm_inertia: f64,
    /// Forearm inertia about the elbow I2 (kg·m²): 0.030.
    pub forearm_inertia: f64,
    /// Forearm inertia about the elbow including the disc load I2f (kg·m²): 0.045.
    pub forearm_with_load_inertia: f64,
    /// Upper-arm length P1P2, shoulder to elbow (m): 0.35.
    pub upper_arm_length: f64,
    /// Shoulder to upper-arm centroid P1Pm1 (m): 0.16.
    pub upper_arm_centroid: f64,
    /// Elbow to forearm centroid P2Pm2 (m): 0.12.
    pub forearm_centroid: f64,
    /// Eccentric angle of the upper-arm centroid ε_m1 (rad): 7.9°.
    pub upper_arm_centroid_angle: f64,
    /// Gravitational acceleration g (m/s²).
    pub gravity: f64,
}

impl ArmParams {
    /// The cross-check a range per field cannot express: I2f ≥ I2 (the disc adds inertia; the arm
    /// model places the disc at sqrt((I2f − I2)/m_f) from the elbow).
    pub fn validate(&self) -> Result<(), String> {
        if self.forearm_with_load_inertia < self.forearm_inertia {
            return Err(format!(
                "forearm_with_load_inertia ({}) must not be below forearm_inertia ({})",
                self.forearm_with_load_inertia, self.forearm_inertia
            ));
        }
        Ok(())
    }
}

impl Default for ArmParams {
    fn default() -> Self {
        Self {
            upper_arm_mass: 3.347,
            forearm_mass: 1.498,
            disc_mass: 1.068,
            upper_arm_inertia: 0.134,
            forearm_inertia: 0.030,
            forearm_with_load_inertia: 0.045,
            upper_arm_length: 0.35,
            upper_arm_centroid: 0.16,
            forearm_centroid: 0.12,
            upper_arm_centroid_angle: 7.9_f64.to_radians(),
            gravity: 9.81,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The catalogue's ranges hold every Table 1 default with the robustness envelope's factors
    /// (×0.5…2) to spare, and each entry reads and writes its own field.
    #[test]
    fn hydraulic_catalogue_holds_the_envelope_around_table1() {
        struct One(HydraulicParams);
        let table: [crate::types::ParamSpec<One>; 12] = hydraulic_parameters!(One, "1", "", 0);
        let defaults = One(HydraulicParams::default());
        let mut names = std::collections::HashSet::new();
        for (k, p) in table.iter().enumerate() {
            assert!(p.name.ends_with('1') && names.insert(p.name), "{}", p.name);
            let v = (p.get)(&defaults);
            assert!(
                p.min <= 0.5 * v && 2.0 * v <= p.max,
                "{}: {v} in [{}, {}]",
                p.name,
                p.min,
                p.max
            );
            let mut c = One(HydraulicParams::default());
            (p.set)(&mut c, 1000.0 + k as f64);
            assert_eq!((p.get)(&c), 1000.0 + k as f64, "{}", p.name);
            let changed = table
                .iter()
                .filter(|q| (q.get)(&c) != (q.get)(&defaults))
                .count();
            assert_eq!(changed, 1, "{} writes one field", p.name);
        }
    }

    #[test]
    fn default_flow_gain_is_the_papers_printed_formula() {
        let p = HydraulicParams::default();
        let kq = table1::DISCHARGE_COEFFICIENT * table1::AREA_GRADIENT / table1::OIL_DENSITY;
        assert!((p.flow_coefficient() - kq).abs() < 1e-12 * kq.max(1.0));
        // 10.5 l/min at 10 V and 40 bar.
        assert!((p.rated_flow * 60_000.0 - 10.5).abs() < 0.05);
    }
}

//! The plant: two electro-hydraulic actuators (eq. 2) driving the 2-DOF arm.
//!
//! State (8 reals, SI): cylinder positions y_i from mid-stroke (m), velocities v_i (m/s), load
//! pressures p_L,i (Pa) and spool positions x_v,i (m), i = 1 (shoulder), 2 (elbow). Per actuator,
//! eq. (2) with [readings 1–3](crate::readings):
//!
//! ```text
//! T_sv·ẋ_v = −x_v + K_sv·u                                   (K_sv counted once)
//! Q       = k_q·x_v·√(p_s − sgn(x_v)·p_L)                      (root guarded, actuator::signed_root)
//! ṗ_L     = (4β_e/V_t)·(Q − A_p·v − C_tl·p_L)
//! F_net   = A_p·p_L − K·y − b·v + F_stop                       (F_stop: one-sided end-stop contact)
//! ```
//!
//! and the mechanics depend on the [`LoadModel`]:
//!
//! * **Coupled** (default, physically exact). With R = diag(r_i(θ_i)) the moment arms,
//!   θ̇ = R⁻¹·ẏ and ÿ = R·θ̈ + Ṙ·θ̇, the rods (mass m_rod,i) and the arm M·θ̈ + C·θ̇ + G = R·F_arm give
//!   `(m_rod·I + R⁻¹·M·R⁻¹)·ÿ = F_net − R⁻¹·(C·θ̇ + G − M·R⁻¹·Ṙ·θ̇)`, one 2×2 system per evaluation.
//! * **Paper**. The arm's Lagrange loads on the *demanded* motion,
//!   F_L,i = τ_d,i / r_i(θ_d), τ_d = M(θ_d)·θ̈_d + C(θ_d,θ̇_d)·θ̇_d + G(θ_d), with θ_d, θ̇_d, θ̈_d from
//!   y_d, ẏ_d, ÿ_d through the geometry, act on the lumped mass m_i (Table 2's link masses):
//!   `m_i·v̇_i = F_net,i − F_L,i`. The demand is held over each step like the voltage.
//!
//! Outputs in both models: the load force F_L,i := F_net,i − m_i·a_i — the force the arm puts on
//! rod i measured against eq. (2)'s lumped-mass form, with m_i = Table 2's link mass — and the
//! disturbance d_i = F_L,i/m_i (m/s²) that the paper's observers estimate. In the paper model
//! F_L is exactly the applied load. Joint angles: θ1 absolute (upper arm from the horizontal),
//! θ2 relative (forearm to upper arm), see [`crate::arm_model::geometry`].
//!
//! The arm's kinematics and inertia (mount geometry, M, C, G, their cylinder-space form) are
//! [`crate::arm_model`], the same code the controllers' equivalent-mass model uses.
//!
//! Integration: classical RK4 with equal substeps of at most [`PlantConfig::internal_step`]
//! inside each [`Plant::step`], the last landing exactly on t + h.
//!
//! Public API (used by `fmu`, the lab's `eha_lab::sim` and the benches):
//!
//! ```text
//! pub enum LoadModel { Coupled = 1, Paper = 2 }            // fmi_enumeration!: name, from_name, from_i32, TYPE
//! pub struct PlantConfig { hydraulics: [HydraulicParams; 2], arm: ArmParams,
//!     geometry: MountGeometry, end_stops: [EndStop; 2], rod_mass: Vec2, load_model,
//!     internal_step, start_position: Vec2, valve_transition_pressure, voltage_limit }
//! impl Default for PlantConfig            // Table 1/2 defaults, coupled load model
//! impl PlantConfig { pub fn parameters() -> &'static [ParamSpec<PlantConfig>];  // every scalar
//!                    pub fn validate(&self) -> Result<(), String>; }
//! #[derive(Clone)] pub struct Plant       // no heap allocation inside
//! impl Plant {
//!     pub fn new(cfg: PlantConfig) -> Result<Plant, String>;
//!     pub fn config(&self) -> &PlantConfig;
//!     pub fn time(&self) -> f64;
//!     /// Advance over [t, t+h] with `u` (V) and `demand` held constant (zero-order hold).
//!     /// On Err the plant is unchanged (state and time).
//!     pub fn step(&mut self, u: Vec2, demand: &Demand, h: f64) -> Result<(), PlantError>;
//!     pub fn outputs(&self) -> PlantOutputs;
//!     pub fn holding_voltage(&self) -> Vec2;   // u that holds the start equilibrium
//!     pub fn reset(&mut self);                 // back to the state of Plant::new
//! }
//! impl VisitState for Plant                    // time, 8 states, held u, held paper load
//! pub struct PlantOutputs { pub measurement: Measurement, pub acceleration: Vec2,
//!     pub joint_angle: Vec2, pub load_force: Vec2, pub disturbance: Vec2, pub stop_force: Vec2 }
//! ```

pub mod actuator;
mod config;
pub mod integrator;
pub mod inverse;

pub use config::{EndStop, LoadModel, PlantConfig, MIN_MOMENT_ARM_FRACTION};

use crate::arm_model::{arm, ArmModel};
use crate::types::{Demand, Measurement, Vec2, VisitState};
use actuator::{end_stop_force, valve_flow, ActuatorKernel};
use nalgebra::{Matrix2, SVector};

/// The plant's state vector: [y1, y2, v1, v2, pL1, pL2, xv1, xv2] (m, m/s, Pa, m).
pub type State = SVector<f64, 8>;

const Y: usize = 0;
const V: usize = 2;
const P: usize = 4;
const XV: usize = 6;

/// Most RK4 substeps one [`Plant::step`] may take: a step that needs more (h / internal_step
/// above this) is refused with [`PlantError::TooManySubsteps`] before any work, so a host that
/// passes a huge step by mistake gets an answer within a bounded time (about 40 ms of work at
/// ~0.4 µs per substep), not a hang. At the default internal_step of 50 µs steps up to 5 s pass.
pub const MAX_SUBSTEPS: u32 = 100_000;

/// Largest speed (m/s) the plant state may hold: far beyond any hydraulic cylinder (the
/// arm's are below 1 m/s), so only a diverging integration or a crafted FMU state gets there.
pub const MAX_SPEED: f64 = 100.0;

/// Largest load pressure, as a multiple of the supply pressure: a load can push the pressure
/// above p_s, but not by orders of magnitude without bursting the cylinder.
pub const MAX_PRESSURE_RATIO: f64 = 100.0;

/// Largest spool travel, as a multiple of K_sv·voltage_limit (the first-order valve never
/// exceeds 1×, from a start within it).
pub const MAX_SPOOL_RATIO: f64 = 10.0;

/// Why a [`Plant::step`] was refused. The plant is left exactly as it was before the call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlantError {
    /// The step size (s) is not finite and positive.
    InvalidStep(f64),
    /// The step of `h` (s) needs `needed` substeps of at most `internal_step` (s), more than
    /// [`MAX_SUBSTEPS`].
    TooManySubsteps {
        /// Communication step (s).
        h: f64,
        /// Substeps it would need.
        needed: f64,
        /// The internal_step parameter (s).
        internal_step: f64,
    },
    /// A voltage, or a demand used by the paper load model, is NaN or infinite.
    NonFiniteInput,
    /// The integration produced a non-finite state, or one outside the physical range of
    /// [`Plant::check_state`] (at the given start time of the step).
    Diverged(f64),
}

impl std::fmt::Display for PlantError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::InvalidStep(h) => write!(f, "invalid plant step size {h} s"),
            Self::TooManySubsteps { h, needed, internal_step } => write!(
                f,
                "a step of {h} s needs {needed:.3e} RK4 substeps of internal_step = {internal_step} s, more than the {MAX_SUBSTEPS} one step may take: use a communication step of at most {} s, or a larger internal_step",
                MAX_SUBSTEPS as f64 * internal_step
            ),
            Self::NonFiniteInput => write!(f, "non-finite valve voltage or demand input"),
            Self::Diverged(t) => write!(f, "plant integration diverged in the step from t = {t} s"),
        }
    }
}

impl std::error::Error for PlantError {}

/// What the plant shows at the current instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantOutputs {
    /// Positions, velocities, load pressures and spool positions (SI).
    pub measurement: Measurement,
    /// Cylinder accelerations a_i = v̇_i (m/s²) under the held voltage (and demand).
    pub acceleration: Vec2,
    /// Joint angles (rad): θ1 absolute shoulder, θ2 relative elbow.
    pub joint_angle: Vec2,
    /// Load forces F_L,i (N) relative to eq. (2) with the lumped masses m_i (see module docs).
    pub load_force: Vec2,
    /// Disturbances d_i = F_L,i / m_i (m/s²).
    pub disturbance: Vec2,
    /// End-stop contact forces (N, positive pushing towards extension).
    pub stop_force: Vec2,
}

/// Everything one right-hand-side evaluation yields.
#[derive(Clone, Copy)]
struct Eval {
    dx: State,
    acc: Vec2,
    net: Vec2,
    stop: Vec2,
}

/// Two electro-hydraulic actuators driving the 2-DOF arm. See the module docs.
#[derive(Clone, Debug)]
pub struct Plant {
    cfg: PlantConfig,
    act: [ActuatorKernel; 2],
    /// The arm through the mounts, from the plant's (true) parameters.
    arm: ArmModel,
    /// Lumped masses m_i of eq. (2) (Table 2's link masses), for the paper model and F_L.
    lumped: Vec2,
    initial: State,
    initial_load: Vec2,
    hold_u: Vec2,
    x: State,
    t: f64,
    /// Voltage held over the last step (V, clipped).
    u: Vec2,
    /// Paper-model load held over the last step (N); zero in the coupled model.
    paper_load: Vec2,
}

impl Plant {
    /// Builds the plant at rest at `cfg.start_position`, with the load pressures that hold
    /// gravity there and the spool opened just enough to make up the leakage, i.e. a true
    /// equilibrium under the voltage [`Self::holding_voltage`]. Err if the configuration is
    /// invalid or gravity at the start position exceeds what the supply pressure can hold.
    pub fn new(cfg: PlantConfig) -> Result<Self, String> {
        cfg.validate()?;
        let act = [
            ActuatorKernel::new(&cfg.hydraulics[0]),
            ActuatorKernel::new(&cfg.hydraulics[1]),
        ];
        let mut plant = Self {
            cfg,
            act,
            arm: ArmModel::new(&cfg.arm, &cfg.geometry),
            lumped: Vec2::new(cfg.arm.upper_arm_mass, cfg.arm.forearm_mass),
            initial: State::zeros(),
            initial_load: Vec2::zeros(),
            hold_u: Vec2::zeros(),
            x: State::zeros(),
            t: 0.0,
            u: Vec2::zeros(),
            paper_load: Vec2::zeros(),
        };
        let y0 = cfg.start_position;
        // Static arm load at rest: the paper model's load on a demand at rest equals R⁻¹·G,
        // which is also what the coupled model's rods carry at rest.
        let f_static = plant.paper_loads(&Demand {
            position: y0,
            ..Demand::default()
        });
        let mut x = State::zeros();
        for i in 0..2 {
            let a = &plant.act[i];
            let p = (f_static[i] + a.h.load_stiffness * y0[i]) / a.h.piston_area;
            let dp = a.h.supply_pressure - p.abs();
            if dp <= cfg.valve_transition_pressure {
                return Err(format!(
                    "actuator {}: holding the arm at y{}_start = {} m needs {:.1} bar, beyond the supply pressure {:.1} bar",
                    i + 1,
                    i + 1,
                    y0[i],
                    p * 1e-5,
                    a.h.supply_pressure * 1e-5
                ));
            }
            let xv = a.h.leakage_coefficient * p / (a.kq * dp.sqrt());
            x[Y + i] = y0[i];
            x[P + i] = p;
            x[XV + i] = xv;
            plant.hold_u[i] = xv / a.h.valve_gain;
        }
        if plant.hold_u.amax() > cfg.voltage_limit {
            return Err(format!(
                "holding the start position needs {:?} V, beyond voltage_limit",
                plant.hold_u
            ));
        }
        plant.initial = x;
        plant.initial_load = match cfg.load_model {
            LoadModel::Paper => f_static,
            LoadModel::Coupled => Vec2::zeros(),
        };
        plant.reset();
        plant
            .check_state()
            .map_err(|e| format!("the start equilibrium is outside the plant's range: {e}"))?;
        Ok(plant)
    }

    /// Returns to the state of [`Self::new`]: time 0, the start equilibrium, the holding voltage.
    pub fn reset(&mut self) {
        self.x = self.initial;
        self.t = 0.0;
        self.u = self.hold_u;
        self.paper_load = self.initial_load;
    }

    /// The configuration the plant was built with.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The state vector [y1, y2, v1, v2, pL1, pL2, xv1, xv2] (SI).
    pub fn state(&self) -> &State {
        &self.x
    }

    /// The valve voltages (V) under which the start state is an equilibrium (spool open just
    /// enough for the flow to make up the leakage C_tl·p_L).
    pub fn holding_voltage(&self) -> Vec2 {
        self.hold_u
    }

    /// The arm model (dynamics through the mounts) the plant uses.
    pub fn arm_model(&self) -> &ArmModel {
        &self.arm
    }

    /// Advances over [t, t+h] (s) with the valve voltages `u` (V, clipped at ±voltage_limit) and
    /// `demand` held constant; the demand is used only by the paper load model. On Err nothing
    /// changes (state, time and held inputs are as before the call).
    pub fn step(&mut self, u: Vec2, demand: &Demand, h: f64) -> Result<(), PlantError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(PlantError::InvalidStep(h));
        }
        let n = integrator::substeps(h, self.cfg.internal_step);
        if n > MAX_SUBSTEPS {
            return Err(PlantError::TooManySubsteps {
                h,
                needed: (h / self.cfg.internal_step).ceil(),
                internal_step: self.cfg.internal_step,
            });
        }
        if !(u[0].is_finite() && u[1].is_finite()) {
            return Err(PlantError::NonFiniteInput);
        }
        let lim = self.cfg.voltage_limit;
        let u = u.map(|x| x.clamp(-lim, lim));
        let load = match self.cfg.load_model {
            LoadModel::Coupled => Vec2::zeros(),
            LoadModel::Paper => {
                let finite = |v: &Vec2| v[0].is_finite() && v[1].is_finite();
                if !(finite(&demand.position)
                    && finite(&demand.velocity)
                    && finite(&demand.acceleration))
                {
                    return Err(PlantError::NonFiniteInput);
                }
                self.paper_loads(demand)
            }
        };
        let dt = h / n as f64;
        let mut x = self.x;
        {
            let this = &*self;
            let mut f = |s: &State| this.eval(s, u, load).dx;
            for _ in 0..n {
                x = integrator::rk4_step(&mut f, &x, dt);
            }
        }
        if self.check_state_vector(&x).is_err() {
            return Err(PlantError::Diverged(self.t));
        }
        self.x = x;
        self.t += h;
        self.u = u;
        self.paper_load = load;
        Ok(())
    }

    /// Checks the state against the physical range the plant can reach: positions strictly
    /// between the mount's dead points (where the geometry, and so every load, is defined),
    /// |v| ≤ [`MAX_SPEED`], |p_L| ≤ [`MAX_PRESSURE_RATIO`]·p_s, |x_v| ≤
    /// [`MAX_SPOOL_RATIO`]·K_sv·voltage_limit, every value finite. [`Plant::step`] refuses to
    /// leave this range (as [`PlantError::Diverged`]), so every state the plant reaches passes;
    /// a restored FMU state is checked with it.
    pub fn check_state(&self) -> Result<(), String> {
        if !self.t.is_finite() {
            return Err(format!("plant time {} s is not finite", self.t));
        }
        let held = [self.u[0], self.u[1], self.paper_load[0], self.paper_load[1]];
        if !held.iter().all(|x| x.is_finite()) {
            return Err("held voltage or paper load is not finite".into());
        }
        let lim = self.cfg.voltage_limit;
        if self.u.iter().any(|u| u.abs() > lim) {
            return Err(format!(
                "held voltage {:?} V exceeds voltage_limit = {lim} V",
                [self.u[0], self.u[1]]
            ));
        }
        self.check_state_vector(&self.x)
    }

    fn check_state_vector(&self, x: &State) -> Result<(), String> {
        // False for NaN, which no range admits.
        let within = |x: f64, max: f64| x.abs() <= max;
        for i in 0..2 {
            let n = i + 1;
            let h = &self.cfg.hydraulics[i];
            let (lo, hi) = self.cfg.geometry.mounts[i].dead_points();
            let (y, v, p, xv) = (x[Y + i], x[V + i], x[P + i], x[XV + i]);
            if !(y > lo && y < hi) {
                return Err(format!(
                    "position y{n} = {y} m is not between the mount's dead points ({lo} m, {hi} m)"
                ));
            }
            if !within(v, MAX_SPEED) {
                return Err(format!("velocity v{n} = {v} m/s exceeds {MAX_SPEED} m/s"));
            }
            let p_max = MAX_PRESSURE_RATIO * h.supply_pressure;
            if !within(p, p_max) {
                return Err(format!("load pressure pL{n} = {p} Pa exceeds {p_max} Pa ({MAX_PRESSURE_RATIO} x supply_pressure{n})"));
            }
            let xv_max = MAX_SPOOL_RATIO * h.valve_gain * self.cfg.voltage_limit;
            if !within(xv, xv_max) {
                return Err(format!("spool position xv{n} = {xv} m exceeds {xv_max} m ({MAX_SPOOL_RATIO} x valve_gain{n} x voltage_limit)"));
            }
        }
        Ok(())
    }

    /// Outputs at the current state, under the voltage (and paper load) held over the last step.
    pub fn outputs(&self) -> PlantOutputs {
        let e = self.eval(&self.x, self.u, self.paper_load);
        let y = Vec2::new(self.x[Y], self.x[Y + 1]);
        let load_force = e.net - self.lumped.component_mul(&e.acc);
        PlantOutputs {
            measurement: Measurement {
                position: y,
                velocity: Vec2::new(self.x[V], self.x[V + 1]),
                load_pressure: Vec2::new(self.x[P], self.x[P + 1]),
                spool_position: Vec2::new(self.x[XV], self.x[XV + 1]),
            },
            acceleration: e.acc,
            joint_angle: self.cfg.geometry.joint_angles(y),
            load_force,
            disturbance: load_force.component_div(&self.lumped),
            stop_force: e.stop,
        }
    }

    /// The reflected arm inertia R⁻¹·M(θ)·R⁻¹ (kg) at cylinder positions `y` (m): the mass
    /// matrix the rods feel (without their own masses) in the coupled model.
    pub fn reflected_inertia(&self, y: Vec2) -> Matrix2<f64> {
        self.arm.reflected_inertia(&y)
    }

    /// Paper model: the arm's Lagrange loads on the demanded motion, F_L = R⁻¹·τ_d (N). The
    /// demanded position is clamped into the end stops (the geometry is only defined there).
    fn paper_loads(&self, d: &Demand) -> Vec2 {
        let y = Vec2::from_fn(|i, _| {
            let lim = self.cfg.end_stops[i].limit;
            d.position[i].clamp(-lim, lim)
        });
        self.arm.cylinder_forces(&y, &d.velocity, &d.acceleration)
    }

    /// The right-hand side of the plant at state `x` under voltage `u` and paper load `load`.
    #[inline]
    fn eval(&self, x: &State, u: Vec2, load: Vec2) -> Eval {
        let mut dx = State::zeros();
        let mut net = Vec2::zeros();
        let mut stop = Vec2::zeros();
        for i in 0..2 {
            let a = &self.act[i];
            let (y, v, p, xv) = (x[Y + i], x[V + i], x[P + i], x[XV + i]);
            let s = &self.cfg.end_stops[i];
            stop[i] = end_stop_force(y, v, s.limit, s.stiffness, s.damping);
            net[i] = a.h.net_force(y, v, p) + stop[i];
            let q = valve_flow(
                a.kq,
                a.h.supply_pressure,
                xv,
                p,
                self.cfg.valve_transition_pressure,
            );
            dx[Y + i] = v;
            dx[P + i] = a.ce * (q - a.h.piston_area * v - a.h.leakage_coefficient * p);
            dx[XV + i] = (a.h.valve_gain * u[i] - xv) * a.inv_tsv;
        }
        let acc = match self.cfg.load_model {
            LoadModel::Paper => (net - load).component_div(&self.lumped),
            LoadModel::Coupled => {
                let y = Vec2::new(x[Y], x[Y + 1]);
                let v = Vec2::new(x[V], x[V + 1]);
                let t = self.arm.cylinder_terms(&y, &v);
                let mut mass = t.inertia;
                mass[(0, 0)] += self.cfg.rod_mass[0];
                mass[(1, 1)] += self.cfg.rod_mass[1];
                arm::solve2(&mass, &(net - t.bias))
            }
        };
        dx[V] = acc[0];
        dx[V + 1] = acc[1];
        Eval { dx, acc, net, stop }
    }
}

impl VisitState for Plant {
    /// Order: time, the 8 states, the held voltage (2), the held paper load (2).
    fn visit_state(&mut self, v: &mut dyn crate::types::StateVisitor) {
        v.real(&mut self.t);
        for x in self.x.iter_mut() {
            v.real(x);
        }
        self.u.visit_state(v);
        self.paper_load.visit_state(v);
    }
}

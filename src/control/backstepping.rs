//! Backstepping position control with the (coupled) disturbance observer: eq. (14)–(17), (46)–(48).
//!
//! # The design, per actuator i
//!
//! Errors (14): `z_i1 = x_i1 − y_id`, `z_ij = x_ij − α_i(j−1)`; model functions (15), (16):
//!
//! ```text
//!   f_i1 = (−K·x_i1 − b·x_i2)/m_i                      g_i1 = A_p/m_i
//!   f_i2 = −(4β_e/V_t)·(A_p·x_i2 + C_tl·x_i3)          g_i2 = (4β_e/V_t)·k_q·K_sv·sqrt(p_s − tanh(k·x_i4)·x_i3)
//!   f_i3 = −x_i4/T_sv                                  g_i3 = 1/T_sv
//! ```
//!
//! and the virtual controls and control law (17)/(48):
//!
//! ```text
//!   α_i1 = −k_i1·z_i1 + ẏ_id
//!   α_i2 = (−k_i2·z_i2 − f_i1 − z_i1 + d̂_i + α̇_i1)/g_i1
//!   α_i3 = (−k_i3·z_i3 − g_i1·z_i2 − f_i2 + α̇_i2)/g_i2
//!   u_i  = (−k_i4·z_i4 − g_i2·z_i3 − f_i3 + α̇_i3)/g_i3,    saturated at ±u_max.
//! ```
//!
//! `k_q = Q_N/(K_sv·u_N·sqrt(Δp_N))` is the valve's flow coefficient ([reading 1](crate::readings), it equals the
//! paper's `C_d·w/ρ`), and `K_sv` is counted once (item 2): it only converts the spool into the
//! volt-equivalent coordinate below, hence `g_i3 = 1/T_sv`.
//!
//! # Units: the reading of eq. (17) ([reading 8](crate::readings))
//!
//! The Lyapunov function `V = Σ ½·z_ij² + ½·d̃_i²` adds squares of quantities in different units, so the
//! design, and in particular the cross terms `z_i1`, `g_i1·z_i2` and `g_i2·z_i3` that cancel the
//! couplings in V̇, depend on the units the states are written in. In SI the term `g_i2·z_i3/g_i3`
//! is ~2·10¹³ V per Pa of pressure error and the output is bang-bang at any sample rate. This
//! implementation keeps SI at its interface and writes the design in scaled coordinates:
//!
//! * position and velocity in units of `position_scale` σ_y (default 1 m, i.e. SI),
//! * load pressure in units of `pressure_scale` σ_p (default 1 MPa),
//! * spool position in volt-equivalent units `x_i4 = x_v/K_sv` (V), so that `g_i3 = 1/T_sv`,
//! * the disturbance in σ_y/s² (m/s² with the default).
//!
//! With Table 1 at mid pressure this gives `g_i1 = A_p·σ_p/(m_i·σ_y) ≈ 147 (m/s²)/MPa` (m_1 = 3.347 kg) and
//! `g_i2 ≈ 560 MPa/(s·V)`, and the paper's gains k_i1..k_i4 = 5000, 500, 50, 10 (1/s) place the nominal
//! error dynamics `ż = A·z`, `A = −diag(k) + skew(1, g_i1, g_i2)`, at about −5000, −455 and −30 ± 560j
//! rad/s: realisable at 10 kHz. Millimetres (σ_y = 1 mm) would raise the z2–z3 coupling to ~1.5·10⁵
//! rad/s and bar (σ_p = 0.1 MPa) the z3–z4 coupling to ~5600 rad/s, neither realisable at 10 kHz.
//! Every gain k_ij is therefore in 1/s *in these coordinates*.
//!
//! # tanh(k·x_i4) (Remark 3, [reading 8](crate::readings))
//!
//! `k` multiplies the volt-equivalent spool, so it is in 1/V. The default 10 /V makes the switch of
//! `sqrt(p_s ∓ p_L)` happen over about ±0.1 V (±1 % of the spool stroke, ±50 µm): narrow enough that
//! g_i2 matches the plant's `sgn` for any spool opening that carries flow, wide enough that a spool
//! crossing zero does not step g_i2 (up to ×1.4 at 14 bar) within one sample and kick α̇_i3.
//!
//! # Virtual-control derivatives (Remark 4, [reading 11](crate::readings))
//!
//! `α̇_i1 = −k_i1·(x_i2 − ẏ_id) + ÿ_id` is exact (the demand's acceleration is an input). `α̇_i2`, `α̇_i3`:
//! * [`DerivativeMethod::Difference`]: one-sample backward difference `(α[k] − α[k−1])/h` with h the
//!   time since the previous sample (zero at the first sample);
//! * [`DerivativeMethod::Dsc`]: dynamic surface control: each α_ij passes a first-order filter
//!   `τ·ᾱ̇ + ᾱ = α` (discretised exactly), the filtered ᾱ replaces α in the next error
//!   (`z_i(j+1) = x_i(j+1) − ᾱ_ij`) and `ᾱ̇ = (α − ᾱ)/τ` is used as the derivative. Choose τ of at
//!   least about two sampling periods (τ = 0.5 ms at 1 kHz chatters). The `coupled_arm` preset's
//!   5 ms is its setting for noisy sensors at 10 kHz; at 1 kHz it saturates the shoulder valve 8.7 %
//!   of the time in case 1 even with exact sensors (measured with `eha-closed-loop --rate 1000
//!   --derivative dsc`), see [`super::config`] for a 1 kHz setting.
//!
//! # Mass and disturbance convention
//!
//! The design mass `m_i` is the model mass of [`EquivalentMass`]: the lumped mass of eq. (2) for
//! the `paper` preset, the equivalent mass `m_rod,i + [R⁻¹·M(θ)·R⁻¹]_ii` evaluated from the measured
//! positions for the `coupled_arm` preset. The observer works with the same mass, so its `d̂'_i` is the
//! residual load per model mass. Optionally (`coupling_feedforward` w_c > 0) the off-diagonal inertia
//! `w_c·N_ij·ÿ_jd` of the other actuator's demanded acceleration is added to the model as a known
//! load, in α_i2 and in the observer's model acceleration alike. The reported estimate is converted to the plant's convention
//! `d_i = F_L,i/m_i` with `m_i` the lumped mass: `F̂_L,i = A_p·p_L − K·y − b·v − m_i·â_i`, `â_i` the
//! observer's model acceleration `x̂̇_i2` of eq. (47); equivalently `F̂_L = m'·(d̂' + c) + (m' − m_i)·â`
//! with `c` the coupling feed-forward per model mass (zero by default).
//!
//! # Coupled observer model (`observer_coupling` w_o, `observer_bias` w_b)
//!
//! On the coupled arm the rods obey `(m_rod·I + N(y))·ẍ = F − b(y, ẏ) − D` ([reading 6](crate::readings)),
//! with `F_i = A_p·p_L,i − K·y_i − b·v_i` the hydraulic force, `b` the arm's bias forces (gravity,
//! Coriolis, centrifugal: `R⁻¹·(C·θ̇ + G − M·R⁻¹·Ṙ·θ̇)`) and `D` whatever the nominal model misses.
//! The diagonal design mass leaves the observer the residual per design mass
//! `δ_i = F_i/m_i − ẍ_i = (N_12·ẍ_j + b_i + D_i)/m_i` (j ≠ i). The observer's model can take
//! over the first two terms: eq. (47) with
//!
//! ```text
//!   x̂̇_i2 = F_i/m_i − c_i − d̂_i,    c_i = (w_o·N_12·â_j + w_b·b_i)/m_i,
//!   â    = M_o⁻¹·(F − w_b·b − m∘d̂),    M_o = [m_1, w_o·N_12; w_o·N_12, m_2],
//! ```
//!
//! so that `d̂` estimates `D/m` alone: `c` is the off-diagonal inertia times the other actuator's
//! *estimated* acceleration `â` (the model's acceleration under the observer's own estimate, from
//! the measured forces; `d̂` taken from the previous sample, so no algebraic loop), plus the
//! nominal arm's bias forces at the measured positions and the velocity in use. The error
//! dynamics stay those of `−Kd` with `c` a known input (Theorem 1 unchanged). The law
//! compensates `d̂ + c` in α_i2, the residual per design mass the observer and its model
//! together estimate, which is [`ControlOutput::model_disturbance_estimate`] (m/s²). `c` is
//! computed from the measured pressures: `observer_coupling_bandwidth` low-passes it so that the
//! other actuator's pressure noise does not reach the pressure demand unfiltered through `N_12`.
//! `c` takes the place of the feed-forward on the demand above (the two are exclusive).
//! Measured (`eha-observer`, `target/observer/observer.md`): the off-diagonal inertia
//! alone lowers the observer error by 5–25 %, the whole arm model by 65–95 %.

use nalgebra::Matrix2;

use super::bench;
use super::equivalent_mass::{DesignInertia, EquivalentMass, MassModel};
use super::nominal::NominalActuator;
use super::observer::CoupledDisturbanceObserver;
use super::{saturate, ControlOutput, Controller, ControllerKind, DerivativeMethod, Preset};
use crate::tunables::tunables;
use crate::types::{Demand, Measurement, StateVisitor, Vec2, VisitState};

/// Smallest radicand of g_i2 as a fraction of p_s: keeps α_i3 = …/g_i2 finite if the measured
/// load pressure ever exceeds the supply pressure ([reading 3](crate::readings)).
const MIN_RADICAND_FRACTION: f64 = 1e-2;

tunables! {
    /// Gains and design settings of the backstepping controller with its disturbance observer.
    ///
    /// Presets: `paper` the paper's gains (Section 4.2): k_i1..k_i4 = 5000, 500, 50, 10;
    /// Kd11 = Kd22 = 100, Kd12 = 10, Kd21 = −10; with the scaling of the module docs (m, MPa, V),
    /// tanh k = 10 /V, τ_DSC = 0.5 ms. `bench`: see [`bench`](mod@bench) and
    /// [`bench::BACKSTEPPING_GAINS`]. `coupled_arm`, designed on the coupled plant:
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
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct BacksteppingGains, presets(preset: Preset, kind: ControllerKind) {
        /// `k[i] = [k_i1, k_i2, k_i3, k_i4]` (1/s, in the scaled coordinates of the module docs), eq. (17).
        #[fmu("1/s", 1e-9, 1e7, [
            ("k11", [[0][0]], "Backstepping gain k_11 of actuator 1, eq. (17) (scaled coordinates)"),
            ("k12", [[0][1]], "Backstepping gain k_12 of actuator 1, eq. (17) (scaled coordinates)"),
            ("k13", [[0][2]], "Backstepping gain k_13 of actuator 1, eq. (17) (scaled coordinates)"),
            ("k14", [[0][3]], "Backstepping gain k_14 of actuator 1, eq. (17) (scaled coordinates)"),
            ("k21", [[1][0]], "Backstepping gain k_21 of actuator 2, eq. (17) (scaled coordinates)"),
            ("k22", [[1][1]], "Backstepping gain k_22 of actuator 2, eq. (17) (scaled coordinates)"),
            ("k23", [[1][2]], "Backstepping gain k_23 of actuator 2, eq. (17) (scaled coordinates)"),
            ("k24", [[1][3]], "Backstepping gain k_24 of actuator 2, eq. (17) (scaled coordinates)"),
        ])]
        #[preset(
            Paper => [[5000.0, 500.0, 50.0, 10.0]; 2],
            CoupledArm => [[120.0, 120.0, 150.0, 150.0], [120.0, 120.0, 150.0, 150.0]],
            Bench => bench::BACKSTEPPING_GAINS,
        )]
        pub k: [[f64; 4]; 2],
        /// Observer gain matrix Kd (1/s), eq. (46): `d̂_i = Σ_j Kd_ij·(x̂_j2 − x_j2)`.
        #[fmu("1/s", -1e6, 1e6, [
            ("Kd11", [[(0, 0)]], "Disturbance-observer gain Kd_11, eq. (46)"),
            ("Kd12", [[(0, 1)]], "Disturbance-observer cross gain Kd_12, eq. (46) (ignored by hdob_backstepping)"),
            ("Kd21", [[(1, 0)]], "Disturbance-observer cross gain Kd_21, eq. (46) (ignored by hdob_backstepping)"),
            ("Kd22", [[(1, 1)]], "Disturbance-observer gain Kd_22, eq. (46)"),
        ])]
        #[preset(
            Paper => Matrix2::new(100.0, 10.0, -10.0, 100.0),
            CoupledArm | Bench => Matrix2::new(300.0, 30.0, -30.0, 300.0),
        )]
        pub kd: Matrix2<f64>,
        /// k of tanh(k*x_i4) replacing sgn(x_i4) in g_i2, Remark 3 (spool in volt-equivalent units)
        #[fmu("tanh_k", "1/V", 1e-3, 1e6)]
        #[preset(_ => 10.0)]
        pub tanh_k: f64,
        /// Time constant of the dynamic-surface filters on alpha_i2, alpha_i3 (derivative_method =
        /// dsc), Remark 4
        #[fmu("dsc_time_constant", "s", 1e-7, 1.0)]
        #[preset(Paper => 5e-4, CoupledArm => 5e-3, Bench => 1e-3)]
        pub dsc_time_constant: f64,
        /// Smallest time constant of the backstepping DSC filters in sampling periods: tau_eff =
        /// max(dsc_time_constant, n*h) (0: dsc_time_constant alone; bench: {bench})
        ///
        /// Lets one setting serve 10 kHz (τ governs) and 1 kHz (n·h governs), since a DSC filter
        /// faster than a couple of samples differentiates the sensor noise.
        #[fmu("dsc_min_periods", "1", 0.0, 1e6)]
        #[preset(Bench => bench::DSC_MIN_PERIODS, _ => 0.0)]
        pub dsc_min_periods: f64,
        /// Smallest time constant 1/k_i4 of the backstepping law's spool loop in sampling periods
        /// n: it uses min(k_i4, 1/(n*h)) (0: k_i4 at every rate; bench: {bench}, i.e. k_14 =
        /// {bench:k14} at 10 kHz, 500 at 1 kHz)
        ///
        /// The discrete spool loop x4\[k+1\] − x4\[k\] ≈ −h·k_i4·(T_sv,nominal/T_sv)·z4
        /// oscillates as h·k_i4 approaches 1 on a valve faster than modelled; the cap lets one
        /// gain serve 10 kHz and 1 kHz.
        #[fmu("spool_gain_min_periods", "1", 0.0, 1e6)]
        #[preset(Bench => bench::SPOOL_GAIN_MIN_PERIODS, _ => 0.0)]
        pub spool_gain_min_periods: f64,
        /// Position unit of the backstepping design coordinates (eq. 17 is unit-dependent)
        #[fmu("bs_position_scale", "m", 1e-6, 1e3)]
        #[preset(_ => 1.0)]
        pub position_scale: f64,
        /// Pressure unit of the backstepping design coordinates (eq. 17 is unit-dependent)
        #[fmu("bs_pressure_scale", "Pa", 1.0, 1e9)]
        #[preset(_ => 1e6)]
        pub pressure_scale: f64,
        /// Gain L_p of the backstepping law's pressure-stage observer of the model error in the
        /// load-pressure equation (0: off, as in the paper; bench: {bench})
        ///
        /// See the module docs, "Pressure-stage observer".
        #[fmu("pressure_observer_gain", "1/s", 0.0, 1e6)]
        #[preset(Bench => bench::PRESSURE_OBSERVER_GAIN, _ => 0.0)]
        pub pressure_observer_gain: f64,
        /// Gain L_s of the backstepping law's spool-stage observer of the model error in the
        /// servo-valve equation (0: off, as in the paper)
        #[fmu("spool_observer_gain", "1/s", 0.0, 1e6)]
        #[preset(Bench => bench::SPOOL_OBSERVER_GAIN, _ => 0.0)]
        pub spool_observer_gain: f64,
    }
}

impl BacksteppingGains {
    /// The paper's gains (Section 4.2).
    pub fn paper() -> Self {
        Self::preset(Preset::Paper, ControllerKind::CdobBackstepping)
    }
}

/// What the control law computed at the last sample, for diagnostics and tests.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BacksteppingDiagnostics {
    /// Design mass m_i per actuator (kg).
    pub model_mass: Vec2,
    /// Observer estimate d̂'_i per model mass (m/s²), before the convention change.
    pub raw_disturbance: Vec2,
    /// Load-pressure demand α_i2 (Pa).
    pub pressure_demand: Vec2,
    /// Spool demand α_i3 (m).
    pub spool_demand: Vec2,
}

/// The state of the coupled observer model (`observer_coupling` > 0): the first-order low-pass
/// `ẏ = ω·(x − y)` on its known coupling part (ω = `observer_coupling_bandwidth`, 0: none; each
/// new input taken as held over the period that led to it, exact discretisation, so no sample of
/// delay is added; it starts at its first input) and the observer's estimate d̂ at the previous
/// sample, from which the accelerations are estimated.
#[derive(Clone, Copy, Debug, PartialEq)]
struct CouplingState {
    /// ω (rad/s).
    bandwidth: f64,
    /// The filter's output (m/s²).
    filtered: Vec2,
    /// d̂ at the previous sample (m/s²).
    last_estimate: Vec2,
}

impl CouplingState {
    /// The filtered coupling part at this sample, `elapsed` (s) after the previous one.
    #[inline]
    fn filtered(&mut self, elapsed: f64, first: bool, x: &Vec2) -> Vec2 {
        if self.bandwidth <= 0.0 || first {
            self.filtered = *x;
        } else if elapsed > 0.0 {
            self.filtered += (x - self.filtered) * -(-self.bandwidth * elapsed).exp_m1();
        }
        self.filtered
    }
}

/// Per-actuator dynamic state of the virtual-control derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct AlphaState {
    /// Difference: α_i2[k−1], α_i3[k−1]. DSC: the filter states ᾱ_i2, ᾱ_i3. (scaled units)
    a2: f64,
    a3: f64,
}

/// Backstepping controller (eq. 17/48) with the coupled disturbance observer (eq. 46/47) for both
/// actuators. With `Kd12 = Kd21 = 0` it is the HDOB variant. No heap allocation per step.
#[derive(Clone, Debug)]
pub struct Backstepping {
    gains: BacksteppingGains,
    method: DerivativeMethod,
    u_max: f64,
    nominal: [NominalActuator; 2],
    mass: MassModel,
    observer: CoupledDisturbanceObserver,
    /// The pressure-stage observer, if L_p > 0.
    pressure_observer: Option<CoupledDisturbanceObserver>,
    /// The spool-stage observer, if L_s > 0.
    spool_observer: Option<CoupledDisturbanceObserver>,
    /// The coupled observer model's state, with `observer_coupling` > 0.
    coupling: Option<CouplingState>,
    /// The voltage applied over the period now ending (V), the spool observer's input.
    last_voltage: Vec2,
    alpha: [AlphaState; 2],
    /// Whether the derivative states hold values.
    started: bool,
    /// The sampling period passed at the previous sample (s): the interval the observer propagates over.
    last_period: f64,
    diag: BacksteppingDiagnostics,
}

impl Backstepping {
    /// A controller with the given gains, derivative method, saturation `u_max` (V), nominal
    /// actuators and mass model. Gains are not checked here: see [`super::theorem2::check`].
    pub fn new(
        gains: BacksteppingGains,
        method: DerivativeMethod,
        u_max: f64,
        nominal: [NominalActuator; 2],
        mass: EquivalentMass,
    ) -> Self {
        Self {
            gains,
            method,
            u_max,
            nominal,
            mass: MassModel::new(mass),
            observer: CoupledDisturbanceObserver::new(gains.kd),
            pressure_observer: (gains.pressure_observer_gain > 0.0).then(|| {
                CoupledDisturbanceObserver::decoupled(
                    gains.pressure_observer_gain,
                    gains.pressure_observer_gain,
                )
            }),
            spool_observer: (gains.spool_observer_gain > 0.0).then(|| {
                CoupledDisturbanceObserver::decoupled(
                    gains.spool_observer_gain,
                    gains.spool_observer_gain,
                )
            }),
            coupling: (mass.observer_coupling > 0.0 || mass.observer_bias > 0.0).then(|| {
                CouplingState {
                    bandwidth: mass.observer_coupling_bandwidth,
                    filtered: Vec2::zeros(),
                    last_estimate: Vec2::zeros(),
                }
            }),
            last_voltage: Vec2::zeros(),
            alpha: [AlphaState::default(); 2],
            started: false,
            last_period: 0.0,
            diag: BacksteppingDiagnostics::default(),
        }
    }

    /// The gains in use.
    pub fn gains(&self) -> &BacksteppingGains {
        &self.gains
    }

    /// The disturbance observer.
    pub fn observer(&self) -> &CoupledDisturbanceObserver {
        &self.observer
    }

    /// Internals of the last sample.
    pub fn diagnostics(&self) -> &BacksteppingDiagnostics {
        &self.diag
    }

    /// f_i2 and g_i2 of eq. (16) in the scaled coordinates (MPa/s and MPa/(s·V)) at the
    /// measurement `meas` of actuator `i`.
    #[inline]
    fn pressure_model(
        hy: &crate::params::HydraulicParams,
        g: &BacksteppingGains,
        meas: &Measurement,
        i: usize,
    ) -> (f64, f64) {
        let sp = g.pressure_scale;
        let (v, pl) = (meas.velocity[i], meas.load_pressure[i]);
        let x4 = meas.spool_position[i] / hy.valve_gain;
        let c = hy.compliance_factor();
        let f2 = -c * (hy.piston_area * v + hy.leakage_coefficient * pl) / sp;
        let ps = hy.supply_pressure;
        let radicand = (ps - (g.tanh_k * x4).tanh() * pl).max(MIN_RADICAND_FRACTION * ps);
        let g2 = c * hy.flow_coefficient() * hy.valve_gain * radicand.sqrt() / sp;
        (f2, g2)
    }

    /// The part of the residual `δ_i = F_i/m_i − ẍ_i` (m/s² per design mass) that the model
    /// knows, so that the observer only estimates the rest, as (feed-forward, inertia part): the
    /// feed-forward `w_c·N_12·ÿ_jd/m_i` on the demanded accelerations and, on the observer's 2×2
    /// inertia `M_o`, `w_o·N_12·â_j/m_i` with `â = M_o⁻¹·(F − m∘d̂)` the estimated accelerations
    /// (module docs, "Coupled observer model"; `F` the hydraulic forces (N) at this sample, `d̂`
    /// the observer's estimate at the previous one); each zero when its weight is. A singular
    /// `M_o` (not a mass matrix) falls back to the diagonal model.
    #[inline]
    fn known_coupling(
        inertia: &DesignInertia,
        force: &Vec2,
        demand_acc: &Vec2,
        last_estimate: &Vec2,
    ) -> (Vec2, Vec2) {
        let (m, nf, no) = (
            inertia.mass,
            inertia.feedforward_inertia,
            inertia.observer_inertia,
        );
        let feedforward = Vec2::new(nf * demand_acc[1] / m[0], nf * demand_acc[0] / m[1]);
        let bias = inertia.observer_bias;
        let mut part = bias.component_div(&m);
        if no != 0.0 {
            if let Some(inv) = inertia.observer_matrix().try_inverse() {
                let acc = inv * (force - bias - m.component_mul(last_estimate));
                part += Vec2::new(no * acc[1] / m[0], no * acc[0] / m[1]);
            }
        }
        (feedforward, part)
    }

    /// Derivative of a virtual control (scaled units) and the value to use in the next error:
    /// returns (α_used, α̇) and updates the stored state. `elapsed` (s) is the time since the
    /// previous sample (difference), `next` (s) the period now starting (DSC filter update).
    #[inline]
    fn derivative(
        method: DerivativeMethod,
        tau: f64,
        elapsed: f64,
        next: f64,
        first: bool,
        state: &mut f64,
        a: f64,
    ) -> (f64, f64) {
        match method {
            DerivativeMethod::Difference => {
                let d = if first || elapsed <= 0.0 {
                    0.0
                } else {
                    (a - *state) / elapsed
                };
                *state = a;
                (a, d)
            }
            DerivativeMethod::Dsc => {
                if first {
                    *state = a;
                }
                let used = *state;
                let d = (a - used) / tau;
                // exact update of τ·ᾱ̇ + ᾱ = α with α held over the coming period
                *state = used - (-next / tau).exp_m1() * (a - used);
                (used, d)
            }
        }
    }
}

impl Controller for Backstepping {
    fn step(&mut self, dt: f64, meas: &Measurement, demand: &Demand) -> ControlOutput {
        let g = &self.gains;
        let (sy, sp) = (g.position_scale, g.pressure_scale);
        let first = !self.started;
        let h = if dt > 0.0 && dt.is_finite() { dt } else { 0.0 };
        let elapsed = self.last_period;
        let tau = g.dsc_time_constant.max(g.dsc_min_periods * h);
        let spool_gain_cap = if g.spool_gain_min_periods > 0.0 && h > 0.0 {
            1.0 / (g.spool_gain_min_periods * h)
        } else {
            f64::INFINITY
        };
        let inertia = self
            .mass
            .evaluate(&self.nominal, &meas.position, &meas.velocity);
        let mass = inertia.mass;
        let mut force = Vec2::zeros();
        for i in 0..2 {
            let hy = &self.nominal[i].hydraulics;
            force[i] = hy.net_force(meas.position[i], meas.velocity[i], meas.load_pressure[i]);
        }
        let last_estimate = self.coupling.map_or(Vec2::zeros(), |c| c.last_estimate);
        let (feedforward, inertia_part) =
            Self::known_coupling(&inertia, &force, &demand.acceleration, &last_estimate);
        let coupling = feedforward
            + match &mut self.coupling {
                Some(c) => c.filtered(elapsed, first, &inertia_part),
                None => inertia_part,
            };
        // eq. (47): the observer's model acceleration (SI), from the measurements, less the
        // modelled coupling, which the observer then does not have to estimate.
        let model_acc = force.component_div(&mass) - coupling;
        let d_hat = self.observer.update(elapsed, &meas.velocity, &model_acc);
        if let Some(c) = &mut self.coupling {
            c.last_estimate = d_hat;
        }
        // The pressure-stage observer on the scaled pressures x_i3 with the model rate
        // f_i2 + g_i2·x_i4 (MPa/s): δ̂_i is what the pressure equation lacks.
        let delta_hat = match &mut self.pressure_observer {
            Some(po) => {
                let mut x3 = Vec2::zeros();
                let mut rate = Vec2::zeros();
                for i in 0..2 {
                    let hy = &self.nominal[i].hydraulics;
                    let (f2, g2) = Self::pressure_model(hy, g, meas, i);
                    x3[i] = meas.load_pressure[i] / sp;
                    rate[i] = f2 + g2 * meas.spool_position[i] / hy.valve_gain;
                }
                po.update(elapsed, &x3, &rate)
            }
            None => Vec2::zeros(),
        };
        // The spool-stage observer on x_i4 (V) with the model rate f_i3 + g_i3·u, u the voltage
        // held over the period now ending.
        let delta4_hat = match &mut self.spool_observer {
            Some(so) => {
                let mut x4 = Vec2::zeros();
                let mut rate = Vec2::zeros();
                for i in 0..2 {
                    let hy = &self.nominal[i].hydraulics;
                    x4[i] = meas.spool_position[i] / hy.valve_gain;
                    rate[i] = (self.last_voltage[i] - x4[i]) / hy.valve_time_constant;
                }
                so.update(elapsed, &x4, &rate)
            }
            None => Vec2::zeros(),
        };

        let mut out = ControlOutput::default();
        for i in 0..2 {
            let hy = &self.nominal[i].hydraulics;
            let k = &g.k[i];
            let m = mass[i];
            let (y, v, pl, xv) = (
                meas.position[i],
                meas.velocity[i],
                meas.load_pressure[i],
                meas.spool_position[i],
            );
            // scaled states and demand
            let x1 = y / sy;
            let x2 = v / sy;
            let x3 = pl / sp;
            let x4 = xv / hy.valve_gain;
            let yd = demand.position[i] / sy;
            let yd1 = demand.velocity[i] / sy;
            let yd2 = demand.acceleration[i] / sy;

            let f1 = (-hy.load_stiffness * x1 - hy.viscous_damping * x2) / m;
            let g1 = hy.piston_area * sp / (m * sy);
            let (f2, g2) = Self::pressure_model(hy, g, meas, i);
            let f3 = -x4 / hy.valve_time_constant;
            let g3 = 1.0 / hy.valve_time_constant;

            let z1 = x1 - yd;
            let a1 = -k[0] * z1 + yd1;
            let a1_dot = -k[0] * (x2 - yd1) + yd2;
            let z2 = x2 - a1;
            let a2 = (-k[1] * z2 - f1 - z1 + (d_hat[i] + coupling[i]) / sy + a1_dot) / g1;
            let st = &mut self.alpha[i];
            let (a2_used, a2_dot) =
                Self::derivative(self.method, tau, elapsed, h, first, &mut st.a2, a2);
            let z3 = x3 - a2_used;
            let a3 = (-k[2] * z3 - g1 * z2 - f2 + delta_hat[i] + a2_dot) / g2;
            let (a3_used, a3_dot) =
                Self::derivative(self.method, tau, elapsed, h, first, &mut st.a3, a3);
            let z4 = x4 - a3_used;
            let k4 = k[3].min(spool_gain_cap);
            let u = (-k4 * z4 - g2 * z3 - f3 + delta4_hat[i] + a3_dot) / g3;
            let (u, sat) = saturate(if u.is_finite() { u } else { 0.0 }, self.u_max);
            out.voltage[i] = u;
            out.saturated[i] = sat;
            self.last_voltage[i] = u;

            // the estimate in the plant's convention d_i = F_L,i / m_lumped,i
            let a_hat = model_acc[i] - d_hat[i];
            out.disturbance_estimate[i] =
                self.nominal[i].lumped_disturbance(m, d_hat[i] + coupling[i], a_hat);
            out.model_disturbance_estimate[i] = d_hat[i] + coupling[i];

            self.diag.pressure_demand[i] = a2_used * sp;
            self.diag.spool_demand[i] = a3_used * hy.valve_gain;
        }
        self.diag.model_mass = mass;
        self.diag.raw_disturbance = d_hat;
        out.model_mass = mass;
        self.last_period = h;
        self.started = true;
        out
    }

    fn reset(&mut self) {
        self.observer.reset();
        if let Some(po) = &mut self.pressure_observer {
            po.reset();
        }
        if let Some(so) = &mut self.spool_observer {
            so.reset();
        }
        if let Some(c) = &mut self.coupling {
            c.filtered = Vec2::zeros();
            c.last_estimate = Vec2::zeros();
        }
        self.last_voltage = Vec2::zeros();
        self.alpha = [AlphaState::default(); 2];
        self.started = false;
        self.last_period = 0.0;
        self.diag = BacksteppingDiagnostics::default();
    }
}

impl VisitState for Backstepping {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        self.observer.visit_state(v);
        if let Some(po) = &mut self.pressure_observer {
            po.visit_state(v);
        }
        if let Some(so) = &mut self.spool_observer {
            so.visit_state(v);
        }
        if let Some(c) = &mut self.coupling {
            c.filtered.visit_state(v);
            c.last_estimate.visit_state(v);
        }
        self.last_voltage.visit_state(v);
        for a in &mut self.alpha {
            v.real(&mut a.a2);
            v.real(&mut a.a3);
        }
        self.started.visit_state(v);
        v.real(&mut self.last_period);
    }
}

//! The native closed loop (no FMI): demand sources, sensor noise, metrics, the results table.
//!
//! Sampling (Gauss–Seidel, no added delay): at each sample instant t_k = k·T_c the controller sees
//! the plant's outputs at t_k (with sensor noise if configured) and the demand at t_k; its voltage
//! is held over [t_k, t_k + T_c] while the plant advances by T_c. The paper load model's demand is
//! held likewise.
//!
//! Metrics are taken at the sample instants inside the window t ∈ [`ClosedLoopConfig::metrics_start`,
//! duration) (default [1, 10) s), per actuator: max|e| and RMS e (mm) with e = y_d − y on the *true*
//! position, max|u| (V), the percentage of samples at which the controller saturated, max|d|
//! (m/s²) of the plant's disturbance d_i = F_L,i/m_i, the RMS observer error d̂ − d (m/s²), max|p_L|
//! (bar), and the percentage of samples in end-stop contact; and the valve activity of
//! [`crate::valve`]: the RMS and peak-to-peak of u above 50 Hz (V), the peak voltage the true
//! plant needs over the window (V) and the rail time caused by noise (%).

use eha::control::{AnyController, Controller, ControllerConfig};
use eha::plant::{LoadModel, Plant, PlantConfig, PlantError};
use eha::rng::NormalRng;
use eha::types::{Demand, DemandCase, Measurement, Vec2};
use std::fmt::Write as _;

/// Where the position demand comes from.
#[derive(Clone, Copy, Debug)]
pub enum DemandSource {
    /// One of the paper's cases with stroke L_max = 58 mm.
    Case(DemandCase),
    /// A user demand: t (s) → demand with its derivatives (m, m/s, m/s²). A controller with
    /// `reference_source = filtered` only uses the position.
    Function(fn(f64) -> Demand),
}

impl DemandSource {
    /// The demand at `t` (s).
    pub fn at(&self, t: f64) -> Demand {
        match self {
            Self::Case(c) => c.demand(t, eha::params::table1::STROKE),
            Self::Function(f) => f(t),
        }
    }

    /// Short name for tables ("case1", "case2", "user").
    pub fn name(&self) -> &'static str {
        match self {
            Self::Case(c) => c.name(),
            Self::Function(_) => "user",
        }
    }
}

/// The realistic sensor model: what the controller sees at each sample (the bench measures
/// positions and pressures). At every controller sample, Gaussian noise of RMS `position_rms` is
/// added to each position y_i and of RMS `pressure_rms` to each load pressure p_L,i (independent
/// draws, positions first: y1, pL1, y2, pL2), then each noisy position is quantised to the nearest
/// multiple of `position_quantum` (an encoder's count). Velocities and spool positions are passed
/// through unchanged: a controller meant for a rig estimates the velocity
/// (`velocity_source = estimated`) and never reads it. [`SensorNoise::channels`] switches
/// channels off (for finding where noise enters): an off channel still draws its number, so the
/// other channels see the same noise, but adds nothing and is not quantised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorNoise {
    /// RMS of the position noise (m). Default 1 µm.
    pub position_rms: f64,
    /// RMS of the load-pressure noise (Pa). Default 0.05 bar.
    pub pressure_rms: f64,
    /// Position quantum (m); 0 for none. Default 1 µm.
    pub position_quantum: f64,
    /// Seed of the deterministic generator.
    pub seed: u64,
    /// Which channels are noisy and quantised. Default all.
    pub channels: NoiseChannels,
}

/// The noisy channels of [`SensorNoise`], per actuator (index 0: actuator 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseChannels {
    /// Position y_i: noise, then quantisation.
    pub position: [bool; 2],
    /// Load pressure p_L,i: noise.
    pub pressure: [bool; 2],
}

impl Default for NoiseChannels {
    fn default() -> Self {
        Self {
            position: [true; 2],
            pressure: [true; 2],
        }
    }
}

impl NoiseChannels {
    /// The list [`Self::parse`] reads back: `all`, `none` or the noisy channels (`y1,pL1,…`).
    pub fn name(&self) -> String {
        if *self == Self::default() {
            return "all".into();
        }
        let on: Vec<&str> = [
            (self.position[0], "y1"),
            (self.pressure[0], "pL1"),
            (self.position[1], "y2"),
            (self.pressure[1], "pL2"),
        ]
        .into_iter()
        .filter_map(|(on, n)| on.then_some(n))
        .collect();
        if on.is_empty() {
            "none".into()
        } else {
            on.join(",")
        }
    }

    /// From a list such as `y1,pL2` (`all` for every channel, `none` for none).
    pub fn parse(s: &str) -> Result<Self, String> {
        let mut c = Self {
            position: [false; 2],
            pressure: [false; 2],
        };
        for name in s.split(',').map(str::trim) {
            match name {
                "all" => c = Self::default(),
                "none" => {}
                "y1" => c.position[0] = true,
                "y2" => c.position[1] = true,
                "pL1" => c.pressure[0] = true,
                "pL2" => c.pressure[1] = true,
                other => {
                    return Err(format!(
                        "noise channel {other:?} (y1, y2, pL1, pL2, all, none)"
                    ))
                }
            }
        }
        Ok(c)
    }
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self {
            position_rms: 1e-6,
            pressure_rms: 5e3,
            position_quantum: 1e-6,
            seed: 0x5eed_ea4a,
            channels: NoiseChannels::default(),
        }
    }
}

impl SensorNoise {
    /// What the controller sees of `exact`, drawing the noise from `rng` (see the type's docs).
    pub fn measure(&self, exact: &Measurement, rng: &mut NormalRng) -> Measurement {
        let mut m = *exact;
        for i in 0..2 {
            let (ny, np) = (rng.normal(), rng.normal());
            if self.channels.pressure[i] {
                m.load_pressure[i] += self.pressure_rms * np;
            }
            if !self.channels.position[i] {
                continue;
            }
            m.position[i] += self.position_rms * ny;
            if self.position_quantum > 0.0 {
                m.position[i] =
                    (m.position[i] / self.position_quantum).round() * self.position_quantum;
            }
        }
        m
    }
}

/// One closed-loop experiment.
#[derive(Clone, Copy, Debug)]
pub struct ClosedLoopConfig {
    /// The demand.
    pub demand: DemandSource,
    /// The plant, including its load model (`plant.load_model`).
    pub plant: PlantConfig,
    /// The controller.
    pub controller: ControllerConfig,
    /// Control (sampling) rate (Hz). Default 10 kHz.
    pub control_rate: f64,
    /// Simulated time (s). Default 10 s.
    pub duration: f64,
    /// Start of the metrics window (s). Default 1 s (the paper's transients are over by then).
    pub metrics_start: f64,
    /// Sensor noise, if any.
    pub noise: Option<SensorNoise>,
    /// Record a time series sample every this many control periods (0: none).
    pub record_every: usize,
}

impl ClosedLoopConfig {
    /// `case` with `controller` on the default plant with `load_model`, 10 kHz, 10 s, no noise.
    pub fn new(case: DemandCase, load_model: LoadModel, controller: ControllerConfig) -> Self {
        Self {
            demand: DemandSource::Case(case),
            plant: PlantConfig {
                load_model,
                ..PlantConfig::default()
            },
            controller,
            control_rate: 10_000.0,
            duration: 10.0,
            metrics_start: 1.0,
            noise: None,
            record_every: 0,
        }
    }
}

/// Metrics of one actuator over the metrics window (units in the field names).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActuatorMetrics {
    /// max|y_d − y| (mm).
    pub max_error_mm: f64,
    /// RMS(y_d − y) (mm).
    pub rms_error_mm: f64,
    /// max|u| (V).
    pub max_voltage: f64,
    /// Percentage of samples at which the controller's output saturated (%).
    pub saturated_pct: f64,
    /// max|d| of the plant's disturbance d = F_L/m (m/s²).
    pub max_disturbance: f64,
    /// RMS(d̂ − d) (m/s²); for controllers without an observer this is RMS(d).
    pub rms_observer_error: f64,
    /// RMS(δ̂ − δ) (m/s²) of the observer's own estimate against the residual per design mass
    /// δ = F/m_model − a (see [`model_residual`]); for controllers without an observer (no design
    /// mass, so m_model = m_i) this is RMS(d).
    pub rms_model_observer_error: f64,
    /// max|p_L| (bar).
    pub max_pressure_bar: f64,
    /// Percentage of samples in end-stop contact (%).
    pub stop_contact_pct: f64,
    /// max|y| over the *whole* run, start-up included (mm).
    pub max_abs_position_mm: f64,
    /// Samples in end-stop contact over the whole run, start-up included.
    pub stop_contact_samples: usize,
    /// RMS of u above 50 Hz over the window (V; [`crate::valve`]).
    pub hf_rms_voltage: f64,
    /// Peak-to-peak of u above 50 Hz over the window (V; [`crate::valve`]).
    pub hf_pp_voltage: f64,
    /// max|u_req| (V) the true plant needs to follow the demand over the window (NaN if unknown).
    pub required_voltage: f64,
    /// Rail time caused by noise (%): `saturated_pct` if `required_voltage` < u_max, else NaN
    /// ([`crate::valve::noise_rail_pct`]).
    pub noise_rail_pct: f64,
}

/// Recorded signals at the recorded sample instants (SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TimeSeries {
    /// Time (s).
    pub time: Vec<f64>,
    /// Demanded positions (m).
    pub demand: Vec<Vec2>,
    /// True positions (m).
    pub position: Vec<Vec2>,
    /// Controller voltages (V).
    pub voltage: Vec<Vec2>,
    /// Plant disturbances d (m/s²).
    pub disturbance: Vec<Vec2>,
    /// Observer estimates d̂ (m/s²).
    pub estimate: Vec<Vec2>,
    /// Load pressures (Pa).
    pub pressure: Vec<Vec2>,
}

impl TimeSeries {
    /// CSV with a header line; SI units, one row per recorded sample.
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "t_s,y1d_m,y2d_m,y1_m,y2_m,u1_V,u2_V,d1_m_s2,d2_m_s2,d1hat_m_s2,d2hat_m_s2,pL1_Pa,pL2_Pa\n",
        );
        for k in 0..self.time.len() {
            let _ = write!(s, "{}", self.time[k]);
            for v in [
                self.demand[k],
                self.position[k],
                self.voltage[k],
                self.disturbance[k],
                self.estimate[k],
                self.pressure[k],
            ] {
                let _ = write!(s, ",{},{}", v[0], v[1]);
            }
            s.push('\n');
        }
        s
    }
}

/// Result of one closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// Metrics per actuator.
    pub metrics: [ActuatorMetrics; 2],
    /// Number of samples in the metrics window.
    pub samples: usize,
    /// Recorded signals, if requested.
    pub series: Option<TimeSeries>,
    /// Warnings from the controller configuration's validation (e.g. Theorem 2 not satisfied).
    pub warnings: Vec<String>,
}

/// Why a run failed.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// The plant, controller or loop configuration is unusable.
    Config(String),
    /// The plant refused a step (non-finite voltage, divergence) at time `t` (s).
    Plant {
        /// Sample instant (s).
        t: f64,
        /// What the plant reported.
        error: PlantError,
    },
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Config(s) => write!(f, "configuration: {s}"),
            Self::Plant { t, error } => write!(f, "at t = {t} s: {error}"),
        }
    }
}

impl std::error::Error for SimError {}

/// What is watched over the whole run, start-up included.
#[derive(Clone, Copy, Default)]
struct WholeRun {
    max_y: f64,
    n_stop: usize,
}

#[derive(Clone, Copy, Default)]
struct Accumulator {
    max_e: f64,
    sum_e2: f64,
    max_u: f64,
    n_sat: usize,
    max_d: f64,
    sum_obs2: f64,
    sum_model_obs2: f64,
    max_p: f64,
    n_stop: usize,
}

/// The plant's true residual per design mass of actuator `i`, δ_i = F_i/m_model − a_i (m/s²),
/// the quantity a disturbance observer on the design mass `model_mass` (kg) estimates: F_i =
/// A_p·p_L − K·y − b·v (+ end-stop force) is the plant's hydraulic force on the rod, recovered from
/// its load force and acceleration as F_L,i + m_i·a_i with m_i = `lumped` (kg), the plant's link
/// mass. A `model_mass` that is not positive (no design mass) is taken as m_i, so δ_i = d_i.
pub fn model_residual(
    out: &eha::plant::PlantOutputs,
    lumped: f64,
    model_mass: f64,
    i: usize,
) -> f64 {
    let a = out.acceleration[i];
    let force = out.load_force[i] + lumped * a;
    let m = if model_mass > 0.0 { model_mass } else { lumped };
    force / m - a
}

/// Runs `cfg` with the controller it describes.
pub fn run(cfg: &ClosedLoopConfig) -> Result<RunResult, SimError> {
    let warnings = cfg.controller.validate().map_err(SimError::Config)?;
    let mut ctrl = AnyController::new(&cfg.controller).map_err(SimError::Config)?;
    let mut r = run_with(cfg, &mut ctrl)?;
    r.warnings = warnings;
    Ok(r)
}

/// Runs `cfg` with any controller (`cfg.controller` is ignored): the loop of the module docs.
pub fn run_with<C: Controller>(
    cfg: &ClosedLoopConfig,
    ctrl: &mut C,
) -> Result<RunResult, SimError> {
    if !(cfg.control_rate.is_finite() && cfg.control_rate > 0.0) {
        return Err(SimError::Config(format!(
            "control_rate = {} Hz",
            cfg.control_rate
        )));
    }
    if !(cfg.duration.is_finite() && cfg.duration > 0.0 && cfg.metrics_start.is_finite()) {
        return Err(SimError::Config(format!(
            "duration = {} s, metrics_start = {} s",
            cfg.duration, cfg.metrics_start
        )));
    }
    let mut plant = Plant::new(cfg.plant).map_err(SimError::Config)?;
    let tc = 1.0 / cfg.control_rate;
    let n = (cfg.duration * cfg.control_rate).round() as usize;
    let mut rng = cfg.noise.map(|nz| NormalRng::new(nz.seed));
    let mut acc = [Accumulator::default(); 2];
    let mut startup = [WholeRun::default(); 2];
    let mut samples = 0usize;
    let mut series = (cfg.record_every > 0).then(TimeSeries::default);
    let lumped = [cfg.plant.arm.upper_arm_mass, cfg.plant.arm.forearm_mass];
    let mut activity = [crate::valve::Activity::new(cfg.control_rate); 2];
    for k in 0..n {
        let t = k as f64 * tc;
        let out = plant.outputs();
        let demand = cfg.demand.at(t);
        let meas: Measurement = match (cfg.noise.as_ref(), rng.as_mut()) {
            (Some(nz), Some(rng)) => nz.measure(&out.measurement, rng),
            _ => out.measurement,
        };
        let u = ctrl.step(tc, &meas, &demand);
        for (i, s) in startup.iter_mut().enumerate() {
            s.max_y = s.max_y.max(out.measurement.position[i].abs());
            s.n_stop += usize::from(out.stop_force[i] != 0.0);
        }
        let in_window = t >= cfg.metrics_start - 1e-9 * tc;
        for (i, a) in activity.iter_mut().enumerate() {
            a.push(u.voltage[i], in_window);
        }
        if in_window {
            samples += 1;
            for (i, a) in acc.iter_mut().enumerate() {
                let e = demand.position[i] - out.measurement.position[i];
                a.max_e = a.max_e.max(e.abs());
                a.sum_e2 += e * e;
                a.max_u = a.max_u.max(u.voltage[i].abs());
                a.n_sat += usize::from(u.saturated[i]);
                a.max_d = a.max_d.max(out.disturbance[i].abs());
                let de = u.disturbance_estimate[i] - out.disturbance[i];
                a.sum_obs2 += de * de;
                let residual = model_residual(&out, lumped[i], u.model_mass[i], i);
                let dm = u.model_disturbance_estimate[i] - residual;
                a.sum_model_obs2 += dm * dm;
                a.max_p = a.max_p.max(out.measurement.load_pressure[i].abs());
                a.n_stop += usize::from(out.stop_force[i] != 0.0);
            }
        }
        if let Some(s) = series.as_mut() {
            if k % cfg.record_every == 0 {
                s.time.push(t);
                s.demand.push(demand.position);
                s.position.push(out.measurement.position);
                s.voltage.push(u.voltage);
                s.disturbance.push(out.disturbance);
                s.estimate.push(u.disturbance_estimate);
                s.pressure.push(out.measurement.load_pressure);
            }
        }
        plant
            .step(u.voltage, &demand, tc)
            .map_err(|error| SimError::Plant { t, error })?;
    }
    let m = samples.max(1) as f64;
    let mut metrics = acc.map(|a| ActuatorMetrics {
        max_error_mm: a.max_e * 1e3,
        rms_error_mm: (a.sum_e2 / m).sqrt() * 1e3,
        max_voltage: a.max_u,
        saturated_pct: 100.0 * a.n_sat as f64 / m,
        max_disturbance: a.max_d,
        rms_observer_error: (a.sum_obs2 / m).sqrt(),
        rms_model_observer_error: (a.sum_model_obs2 / m).sqrt(),
        max_pressure_bar: a.max_p * 1e-5,
        stop_contact_pct: 100.0 * a.n_stop as f64 / m,
        ..ActuatorMetrics::default()
    });
    let required = eha::plant::inverse::InversePlant::new(&cfg.plant)
        .map(|inv| {
            inv.feasibility(
                |t| cfg.demand.at(t),
                cfg.metrics_start,
                cfg.duration,
                crate::robustness::FEASIBILITY_STEP,
            )
            .peak_voltage
        })
        .unwrap_or(Vec2::new(f64::NAN, f64::NAN));
    for (i, (m, s)) in metrics.iter_mut().zip(startup).enumerate() {
        m.max_abs_position_mm = s.max_y * 1e3;
        m.stop_contact_samples = s.n_stop;
        m.hf_rms_voltage = activity[i].rms();
        m.hf_pp_voltage = activity[i].peak_to_peak();
        m.required_voltage = required[i];
        m.noise_rail_pct =
            crate::valve::noise_rail_pct(m.saturated_pct, required[i], cfg.controller.u_max);
    }
    Ok(RunResult {
        metrics,
        samples,
        series,
        warnings: Vec::new(),
    })
}

/// Evaluates `job(0..n)` over `threads` worker threads (at least one), each taking the next job
/// index as it becomes free; returns each result with its wall time (s), in index order.
pub fn run_parallel<T: Send>(
    n: usize,
    threads: usize,
    job: impl Fn(usize) -> T + Sync,
) -> Vec<(T, f64)> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut done: Vec<(usize, T, f64)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads.min(n).max(1))
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if k >= n {
                            break;
                        }
                        let t0 = std::time::Instant::now();
                        let r = job(k);
                        mine.push((k, r, t0.elapsed().as_secs_f64()));
                    }
                    mine
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("a simulation worker panicked"))
            .collect()
    });
    done.sort_by_key(|d| d.0);
    done.into_iter().map(|(_, r, t)| (r, t)).collect()
}

/// What identifies one row group of the results table.
#[derive(Clone, Debug, PartialEq)]
pub struct RunLabel {
    /// Demand name ("case1", "case2", "user").
    pub case: String,
    /// Controller name (the FMU's item name, e.g. "cdob_backstepping").
    pub controller: String,
    /// Gain preset name.
    pub preset: String,
    /// Load model name.
    pub load_model: String,
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Velocity source ("measured", "estimated").
    pub velocity: String,
    /// How the backstepping laws obtain α̇ ("difference", "dsc").
    pub derivative: String,
    /// Whether sensor noise was on.
    pub noise: bool,
}

impl RunLabel {
    /// The label of `cfg`.
    pub fn of(cfg: &ClosedLoopConfig) -> Self {
        Self {
            case: cfg.demand.name().into(),
            controller: cfg.controller.kind.name().into(),
            preset: cfg.controller.preset.name().into(),
            load_model: cfg.plant.load_model.name().into(),
            rate_hz: cfg.control_rate,
            velocity: cfg.controller.velocity_source.name().into(),
            derivative: cfg.controller.derivative_method.name().into(),
            noise: cfg.noise.is_some(),
        }
    }
}

/// One finished (or failed) run for the table.
#[derive(Clone, Debug, PartialEq)]
pub struct TableEntry {
    /// What ran.
    pub label: RunLabel,
    /// Its result, or the reason it failed.
    pub result: Result<RunResult, SimError>,
}

const HEADER: [&str; NCOL] = [
    "case",
    "controller",
    "preset",
    "load",
    "rate_Hz",
    "velocity",
    "alpha_dot",
    "noise",
    "act",
    "max|e|_mm",
    "rms_e_mm",
    "max|u|_V",
    "sat_%",
    "max|d|_m/s2",
    "rms(dhat-d)_m/s2",
    "max|pL|_bar",
    "stop_%",
    "u_hf_rms_V",
    "u_hf_pp_V",
    "u_req_V",
    "noise_rail_%",
];
const NCOL: usize = 21;
const NMETRIC: usize = NCOL - 9;

fn rows(entries: &[TableEntry]) -> Vec<[String; NCOL]> {
    let mut out = Vec::new();
    for e in entries {
        let l = &e.label;
        for i in 0..2 {
            let head = [
                l.case.clone(),
                l.controller.clone(),
                l.preset.clone(),
                l.load_model.clone(),
                format!("{}", l.rate_hz),
                l.velocity.clone(),
                l.derivative.clone(),
                if l.noise { "yes" } else { "no" }.into(),
                format!("{}", i + 1),
            ];
            let opt = |x: f64, digits: usize| {
                if x.is_nan() {
                    String::new()
                } else {
                    format!("{x:.digits$}")
                }
            };
            let tail: [String; NMETRIC] = match &e.result {
                Ok(r) => {
                    let m = &r.metrics[i];
                    [
                        format!("{:.4}", m.max_error_mm),
                        format!("{:.4}", m.rms_error_mm),
                        format!("{:.2}", m.max_voltage),
                        format!("{:.2}", m.saturated_pct),
                        format!("{:.1}", m.max_disturbance),
                        format!("{:.2}", m.rms_observer_error),
                        format!("{:.2}", m.max_pressure_bar),
                        format!("{:.2}", m.stop_contact_pct),
                        format!("{:.4}", m.hf_rms_voltage),
                        format!("{:.4}", m.hf_pp_voltage),
                        opt(m.required_voltage, 4),
                        opt(m.noise_rail_pct, 3),
                    ]
                }
                Err(err) => {
                    let mut t: [String; NMETRIC] = Default::default();
                    t[0] = format!("FAILED: {err}");
                    t
                }
            };
            let mut row: [String; NCOL] = Default::default();
            for (k, s) in head.into_iter().chain(tail).enumerate() {
                row[k] = s;
            }
            out.push(row);
        }
    }
    out
}

/// The table as aligned plain text for a terminal.
pub fn format_terminal(entries: &[TableEntry]) -> String {
    let rows = rows(entries);
    let mut w: Vec<usize> = HEADER.iter().map(|h| h.len()).collect();
    for r in &rows {
        for (k, s) in r.iter().enumerate() {
            // A failure message spans the metric columns; do not widen the column for it.
            if !s.starts_with("FAILED") {
                w[k] = w[k].max(s.chars().count());
            }
        }
    }
    let mut s = String::new();
    let line = |s: &mut String, cells: &[String]| {
        for (k, c) in cells.iter().enumerate() {
            let _ = write!(s, "{:>width$}  ", c, width = w[k]);
        }
        let trimmed = s.trim_end().len();
        s.truncate(trimmed);
        s.push('\n');
    };
    line(&mut s, &HEADER.map(String::from));
    for r in &rows {
        line(&mut s, r);
    }
    s
}

/// The table in GitHub Markdown.
pub fn format_markdown(entries: &[TableEntry]) -> String {
    // A literal '|' (as in "max|e|") would split a Markdown cell.
    let cell = |c: &str| c.replace('|', "\\|");
    let header: Vec<String> = HEADER.iter().map(|h| cell(h)).collect();
    let mut s = format!("| {} |\n|", header.join(" | "));
    for _ in HEADER {
        s.push_str("---|");
    }
    s.push('\n');
    for r in rows(entries) {
        let cells: Vec<String> = r.iter().map(|c| cell(c)).collect();
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    s
}

/// The table as CSV (numbers in the units of the header).
pub fn format_csv(entries: &[TableEntry]) -> String {
    let mut s = HEADER.join(",");
    s.push('\n');
    for r in rows(entries) {
        let cells: Vec<String> = r
            .iter()
            .map(|c| {
                if c.contains(',') || c.contains('"') {
                    format!("\"{}\"", c.replace('"', "\"\""))
                } else {
                    c.clone()
                }
            })
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sensor_model_adds_noise_then_quantises_the_position() {
        let nz = SensorNoise::default();
        let exact = Measurement {
            position: Vec2::new(0.012_345_678, -0.003_210_987),
            velocity: Vec2::new(0.1, -0.2),
            load_pressure: Vec2::new(1e6, -5e5),
            spool_position: Vec2::new(1e-4, 2e-4),
        };
        let mut rng = NormalRng::new(nz.seed);
        let n = 20_000;
        let (mut sy, mut sp) = (0.0, 0.0);
        for _ in 0..n {
            let m = nz.measure(&exact, &mut rng);
            for i in 0..2 {
                let counts = m.position[i] / nz.position_quantum;
                assert!((counts - counts.round()).abs() < 1e-6, "{}", m.position[i]);
                sy += (m.position[i] - exact.position[i]).powi(2);
                sp += (m.load_pressure[i] - exact.load_pressure[i]).powi(2);
            }
            assert_eq!(
                (m.velocity, m.spool_position),
                (exact.velocity, exact.spool_position)
            );
        }
        // RMS of noise + quantisation: sqrt(σ² + q²/12) = 1.04 µm; pressure 0.05 bar.
        let rms_y = (sy / (2 * n) as f64).sqrt();
        let rms_p = (sp / (2 * n) as f64).sqrt();
        assert!((rms_y - 1.041e-6).abs() < 0.03e-6, "{rms_y}");
        assert!((rms_p - 5e3).abs() < 150.0, "{rms_p}");
    }

    #[test]
    fn channels_switched_off_see_no_noise_and_leave_the_others_draws() {
        let exact = Measurement {
            position: Vec2::new(0.012_345_678, -0.003_210_987),
            velocity: Vec2::new(0.1, -0.2),
            load_pressure: Vec2::new(1e6, -5e5),
            spool_position: Vec2::new(1e-4, 2e-4),
        };
        let all = SensorNoise::default();
        let y1 = SensorNoise {
            channels: NoiseChannels::parse("y1").unwrap(),
            ..all
        };
        let none = SensorNoise {
            channels: NoiseChannels::parse("none").unwrap(),
            ..all
        };
        let (mut ra, mut r1, mut rn) = (
            NormalRng::new(all.seed),
            NormalRng::new(all.seed),
            NormalRng::new(all.seed),
        );
        for _ in 0..100 {
            let (a, o, n) = (
                all.measure(&exact, &mut ra),
                y1.measure(&exact, &mut r1),
                none.measure(&exact, &mut rn),
            );
            assert_eq!(n, exact);
            assert_eq!(o.position[0], a.position[0]);
            assert_eq!(o.position[1], exact.position[1]);
            assert_eq!(o.load_pressure, exact.load_pressure);
        }
        assert!(NoiseChannels::parse("y3").is_err());
        for s in ["all", "none", "y1", "y1,pL2"] {
            assert_eq!(NoiseChannels::parse(s).unwrap().name(), s);
        }
    }
}

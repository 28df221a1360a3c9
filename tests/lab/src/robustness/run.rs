//! One study run, and running many over worker threads.

use super::envelope::*;
use super::feasibility::*;
use crate::sim::{self, ClosedLoopConfig, NoiseChannels, RunResult, SensorNoise, SimError};
use eha::control::{ControllerConfig, ControllerKind, Preset, VelocitySource};
use eha::plant::inverse::{CapacityBound, Feasibility};
use eha::plant::LoadModel;
use eha::types::DemandCase;

/// One run of the study: what ran and what came out.
#[derive(Clone, Debug)]
pub struct Run {
    /// Controller law (the `bench` preset).
    pub kind: ControllerKind,
    /// Demand case.
    pub case: DemandCase,
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// "nominal", a corner name or "`mc<index>`".
    pub label: String,
    /// The plant perturbation.
    pub perturbation: Perturbation,
    /// The result.
    pub result: Result<RunResult, SimError>,
    /// What the true plant needs to follow the demand ([`feasibility`]), if the plant is valid.
    pub feasibility: Option<Feasibility>,
    /// The least max|e| the valve's limit forces on this plant and demand ([`capacity_bound`]),
    /// if the plant is valid.
    pub bound: Option<CapacityBound>,
    /// The run where the valve can follow the demand ([`Recovery`]), if it completed.
    pub recovery: Option<Recovery>,
    /// Wall time of the run (s).
    pub seconds: f64,
}

impl Run {
    /// max over both actuators of max|e| (mm), or infinity for a failed run.
    pub fn max_error_mm(&self) -> f64 {
        self.result.as_ref().map_or(f64::INFINITY, |r| {
            r.metrics[0].max_error_mm.max(r.metrics[1].max_error_mm)
        })
    }

    /// max over both actuators of the saturated share (%), 100 for a failed run.
    pub fn saturated_pct(&self) -> f64 {
        self.result.as_ref().map_or(100.0, |r| {
            r.metrics[0].saturated_pct.max(r.metrics[1].saturated_pct)
        })
    }

    /// max|y| over the whole run (mm), infinity for a failed run.
    pub fn max_abs_position_mm(&self) -> f64 {
        self.result.as_ref().map_or(f64::INFINITY, |r| {
            r.metrics[0]
                .max_abs_position_mm
                .max(r.metrics[1].max_abs_position_mm)
        })
    }

    /// max|e| (mm) over the settled samples (module docs), infinity for a failed run.
    pub fn settled_error_mm(&self) -> f64 {
        self.recovery.map_or(f64::INFINITY, |r| r.max_error_mm)
    }

    /// Stable: completed, and max|e| over the settled samples below [`STABLE_LIMIT_MM`] (module docs).
    pub fn stable(&self) -> bool {
        self.result.is_ok() && self.settled_error_mm() < STABLE_LIMIT_MM
    }

    /// Within [`STABLE_LIMIT_MM`] over the whole metrics window, infeasible stretches included.
    pub fn within_limit_everywhere(&self) -> bool {
        self.max_error_mm() < STABLE_LIMIT_MM
    }

    /// Saturated on more than [`CHATTER_PCT`] of the settled samples (module docs); a failed run
    /// counts.
    pub fn chatters(&self) -> bool {
        self.recovery.is_none_or(|r| r.saturated_pct > CHATTER_PCT)
    }

    /// The peak voltage (V) the true plant needs to follow the demand, both actuators;
    /// infinity if unknown.
    pub fn required_voltage(&self) -> f64 {
        self.feasibility.map_or(f64::INFINITY, |f| f.peak())
    }

    /// Whether the true plant can follow the demand within `limit` (V) of required voltage.
    pub fn feasible(&self, limit: f64) -> bool {
        self.required_voltage() <= limit
    }

    /// The least max|e| (mm) the valve's limit permits, both actuators ([`capacity_bound`]);
    /// NaN if unknown.
    pub fn bound_mm(&self) -> f64 {
        self.bound.map_or(f64::NAN, |b| b.max_error.amax() * 1e3)
    }

    /// The run's max|e| above what the valve's limit forces (mm), per actuator: max|e_i| −
    /// bound_i; NaN if either is unknown, infinity for a failed run.
    pub fn excess_mm(&self) -> [f64; 2] {
        let bound = self.bound.map_or([f64::NAN; 2], |b| {
            [b.max_error[0] * 1e3, b.max_error[1] * 1e3]
        });
        match &self.result {
            Ok(r) => [0, 1].map(|i| r.metrics[i].max_error_mm - bound[i]),
            Err(_) => [f64::INFINITY; 2],
        }
    }

    /// Any end-stop contact over the whole run (a failed run counts).
    pub fn end_stop(&self) -> bool {
        self.result.as_ref().map_or(true, |r| {
            r.metrics.iter().any(|m| m.stop_contact_samples > 0)
        })
    }
}

/// The closed-loop configuration of one study run: `kind` with the `bench` preset on the
/// coupled plant perturbed by `p`, realistic sensing with noise seed `seed`, `duration` (s).
pub fn config(
    kind: ControllerKind,
    case: DemandCase,
    rate_hz: f64,
    p: &Perturbation,
    seed: u64,
    duration: f64,
) -> Result<ClosedLoopConfig, String> {
    let mut cfg = ClosedLoopConfig::new(
        case,
        LoadModel::Coupled,
        ControllerConfig::new(kind, Preset::Bench),
    );
    cfg.plant = perturbed(&cfg.plant, p)?;
    cfg.control_rate = rate_hz;
    cfg.duration = duration;
    cfg.noise = Some(SensorNoise {
        seed,
        ..SensorNoise::default()
    });
    Ok(cfg)
}

/// What to run: the study's jobs before they run.
#[derive(Clone, Debug)]
pub struct Job {
    /// Controller law.
    pub kind: ControllerKind,
    /// Demand case.
    pub case: DemandCase,
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Run label.
    pub label: String,
    /// Plant perturbation.
    pub perturbation: Perturbation,
    /// Noise seed.
    pub seed: u64,
    /// Exact sensing with the measured velocity instead of the realistic sensing (no noise, no
    /// quantisation, `velocity_source = measured`): the best the law does, against which the
    /// capacity bound is checked.
    pub exact_sensing: bool,
    /// Controller parameters set over the `bench` preset's values, by FMU name
    /// ([`ControllerConfig::parameter`]), in order: the study's variants (`eha-robustness --set`).
    pub settings: Vec<(&'static str, f64)>,
    /// The noisy channels of the realistic sensing (`eha-robustness --noise`; default all).
    pub noise_channels: NoiseChannels,
}

/// Runs `jobs` of `duration` (s) each over `threads` worker threads; results in job order.
/// Each distinct (case, plant) also gets its [`feasibility`] over the metrics window, once.
pub fn run_jobs(jobs: &[Job], duration: f64, threads: usize) -> Vec<Run> {
    run_jobs_recorded(jobs, duration, threads, 0)
}

/// [`run_jobs`], recording each run's time series every `record_every` samples (0: none).
pub fn run_jobs_recorded(
    jobs: &[Job],
    duration: f64,
    threads: usize,
    record_every: usize,
) -> Vec<Run> {
    let cfgs: Vec<Result<ClosedLoopConfig, String>> = jobs
        .iter()
        .map(|j| {
            config(j.kind, j.case, j.rate_hz, &j.perturbation, j.seed, duration)
                .map(|mut c| {
                    c.record_every = record_every;
                    if let Some(nz) = c.noise.as_mut() {
                        nz.channels = j.noise_channels;
                    }
                    if j.exact_sensing {
                        c.noise = None;
                        c.controller.velocity_source = VelocitySource::Measured;
                    }
                    c
                })
                .and_then(|mut c| {
                    for &(name, value) in &j.settings {
                        let p = ControllerConfig::parameter(name)
                            .ok_or_else(|| format!("no controller parameter {name:?}"))?;
                        if !(p.min..=p.max).contains(&value) {
                            return Err(format!("{name} = {value} outside [{}, {}]", p.min, p.max));
                        }
                        (p.set)(&mut c.controller, value);
                    }
                    Ok(c)
                })
        })
        .collect();
    let mut plants: Vec<(DemandCase, Perturbation)> = Vec::new();
    let plant_of: Vec<usize> = jobs
        .iter()
        .map(|j| {
            let key = (j.case, j.perturbation.clone());
            plants.iter().position(|k| *k == key).unwrap_or_else(|| {
                plants.push(key);
                plants.len() - 1
            })
        })
        .collect();
    let metrics_start = ClosedLoopConfig::new(
        DemandCase::Case1,
        LoadModel::Coupled,
        ControllerConfig::default(),
    )
    .metrics_start;
    let limits: Vec<(Option<Feasibility>, Option<CapacityBound>)> =
        sim::run_parallel(plants.len(), threads, |k| {
            let (case, p) = &plants[k];
            (
                feasibility(*case, p, metrics_start, duration).ok(),
                capacity_bound(*case, p, metrics_start, duration).ok(),
            )
        })
        .into_iter()
        .map(|(f, _)| f)
        .collect();
    // Every run records every sample for its Recovery, then keeps every `record_every`-th.
    let run_one = |c: &ClosedLoopConfig| -> (Result<RunResult, SimError>, Option<Recovery>) {
        let mut full = *c;
        full.record_every = 1;
        let mut result = sim::run(&full);
        let recovery = result.as_ref().ok().and_then(|r| {
            let series = r.series.as_ref()?;
            let infeasible = infeasible_samples(
                &c.plant,
                &c.demand,
                c.metrics_start,
                c.duration,
                c.control_rate,
            )
            .ok()?;
            Some(Recovery::from_series(
                series,
                &infeasible,
                c.control_rate,
                c.metrics_start,
                c.controller.u_max,
            ))
        });
        if let Ok(r) = result.as_mut() {
            r.series = match (record_every, r.series.take()) {
                (0, _) | (_, None) => None,
                (n, Some(s)) => Some(sim::TimeSeries {
                    time: s.time.iter().step_by(n).copied().collect(),
                    demand: s.demand.iter().step_by(n).copied().collect(),
                    position: s.position.iter().step_by(n).copied().collect(),
                    voltage: s.voltage.iter().step_by(n).copied().collect(),
                    disturbance: s.disturbance.iter().step_by(n).copied().collect(),
                    estimate: s.estimate.iter().step_by(n).copied().collect(),
                    pressure: s.pressure.iter().step_by(n).copied().collect(),
                }),
            };
        }
        (result, recovery)
    };
    sim::run_parallel(cfgs.len(), threads, |k| match &cfgs[k] {
        Ok(c) => run_one(c),
        Err(e) => (Err(SimError::Config(e.clone())), None),
    })
    .into_iter()
    .zip(jobs)
    .zip(plant_of)
    .map(|((((result, recovery), seconds), j), plant)| Run {
        kind: j.kind,
        case: j.case,
        rate_hz: j.rate_hz,
        label: j.label.clone(),
        perturbation: j.perturbation.clone(),
        result,
        feasibility: limits[plant].0,
        bound: limits[plant].1,
        recovery,
        seconds,
    })
    .collect()
}

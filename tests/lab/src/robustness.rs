//! The robustness envelope (issue 8): plants perturbed from the nominal one while the controller
//! keeps its nominal parameters, run in the native closed loop of [`crate::sim`] with realistic
//! sensing ([`SensorNoise::default`]: 1 µm RMS on positions, 0.05 bar RMS on load pressures,
//! positions quantised to 1 µm, velocity not measured).
//!
//! # The envelope
//!
//! The envelope is the study file's ([`Envelope::from_toml`]; the main job's is
//! [`DEFAULT_STUDY`], the Dask study tool's default study, so that the native lab and the study
//! share one definition). Each entry of [`envelope`] names the plant FMU variable it changes (`EhaArmPlant`'s
//! modelDescription) and how: a factor on its nominal value or an offset (m) added to it. The
//! pseudo-variable `payload` is one factor p on the disc load: `disc_mass = p·1.068 kg` and
//! `forearm_with_load_inertia = forearm_inertia + p·(0.045 − 0.030) kg·m²` (Table 2; the disc
//! stays where it is, at sqrt((I2f − I2)/m_f) from the elbow). A *corner* sets every variable of
//! one group (e.g. `bulk_modulus` = `bulk_modulus1` and `bulk_modulus2`) to its low or its high
//! end, the others nominal; a *Monte Carlo* plant draws every entry independently and uniformly
//! over its range from a fixed seed.
//!
//! # Feasibility
//!
//! Whether a plant *can* follow a demand at all is a property of the plant, not of a
//! controller: [`feasibility`] runs the true (perturbed) plant's equations backwards
//! ([`eha::plant::inverse`]) and gives the valve voltage it needs to follow the demand
//! exactly, its peak and the share of the metrics window above the 10 V limit. A plant whose
//! required voltage exceeds the limit cannot be tracked by any controller; one within
//! [`FEASIBLE_MARGIN_V`] leaves a controller a margin for its own corrections (noise, model
//! error). The report gives the targets over all plants and over the feasible ones.
//!
//! How much error the valve's limit forces where it cannot follow is [`capacity_bound`]
//! ([`InversePlant::capacity_bound`]: the true plant from the demand's state
//! [`BOUND_HEAD_START`] before each infeasible stretch, the actuator that needs it on the rail);
//! each run reports it per actuator with its excess max|e_i| − bound_i, the controller's share.
//!
//! # Verdicts
//!
//! Where the demand is infeasible (the true plant needs more than the 10 V limit) no controller
//! tracks it, so a run is judged where the valve *can* follow: the *settled* samples of the
//! metrics window, those at least [`RECOVERY_TIME`] after the last instant at which the true plant
//! needed more than the limit ([`Recovery`]; on a feasible plant, every sample). A run is
//! *stable* if it completes (the plant accepts every step) and max|e| over its settled samples
//! stays below [`STABLE_LIMIT_MM`]: the loop stays bounded through the infeasible stretches and
//! is back on the demand within [`RECOVERY_TIME`] of each; a loop that diverges, winds up or
//! limit-cycles with amplitude is far above it, a working one far below. The run also reports
//! max|e| over the whole window (`max_error_mm`, infeasible stretches included) and whether it
//! *chatters*: saturated on more than [`CHATTER_PCT`] of its settled samples, i.e. on the valve
//! rail where the plant does not need the rail (a limit cycle of the loop, the controller's
//! fault, not the valve's). *End stop*: any sample in end-stop contact over the whole run,
//! start-up included.

use crate::sim::{self, ClosedLoopConfig, NoiseChannels, RunResult, SensorNoise, SimError};
use eha::control::{ControllerConfig, ControllerKind, Preset, VelocitySource};
use eha::plant::inverse::{CapacityBound, Feasibility, InversePlant};
use eha::plant::{LoadModel, PlantConfig};
use eha::rng::NormalRng;
use eha::types::DemandCase;
use std::fmt::Write as _;

/// How an envelope entry changes its plant variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Change {
    /// The nominal value times a factor in [low, high] (the study file's `relative`).
    Factor,
    /// The nominal value plus an offset in [low, high] (m; the study file's `offset`).
    Offset,
    /// The disc load's factor p (see the module docs): `disc_mass` and `forearm_with_load_inertia`
    /// (the study file's `disc_mass` with `forearm_with_load_inertia` drawn with it).
    Payload,
}

/// How a Monte Carlo plant draws an entry over [low, high] from a uniform number u ∈ [0, 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    /// low + (high − low)·u.
    Uniform,
    /// exp(ln low + (ln high − ln low)·u).
    LogUniform,
}

/// One perturbed plant variable.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvelopeEntry {
    /// The plant FMU variable (or `payload`, see the module docs).
    pub variable: String,
    /// The corner group it belongs to: the variable without its actuator's 1 or 2.
    pub group: String,
    /// How it is changed.
    pub change: Change,
    /// How a Monte Carlo plant draws it.
    pub distribution: Distribution,
    /// Low end of the range (factor, or offset in m).
    pub low: f64,
    /// High end of the range.
    pub high: f64,
}

impl EnvelopeEntry {
    /// The value drawn from the uniform number `u` ∈ [0, 1).
    pub fn draw(&self, u: f64) -> f64 {
        match self.distribution {
            Distribution::Uniform => self.low + (self.high - self.low) * u,
            Distribution::LogUniform => {
                let (a, b) = (self.low.ln(), self.high.ln());
                (a + (b - a) * u).exp()
            }
        }
    }
}

/// The robustness envelope: the plant distributions of a study file (see [`Envelope::from_toml`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    /// One entry per perturbed plant variable, in the file's order (the order the Monte Carlo
    /// draws in).
    pub entries: Vec<EnvelopeEntry>,
    /// The study file it was read from.
    pub source: String,
}

/// A study file the native lab cannot use: the message names the file and the key.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyFileError(pub String);

impl std::fmt::Display for StudyFileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for StudyFileError {}

/// The main job's study file, which defines the envelope of issue 8 (the Dask study tool's
/// default study, `tests/python/studies/default.toml`): `eha-robustness --study`'s default.
pub const DEFAULT_STUDY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../python/studies/default.toml"
);

/// [`DEFAULT_STUDY`]'s text, built in: the envelope of the library's users that name no study.
const DEFAULT_STUDY_TEXT: &str = include_str!("../../python/studies/default.toml");

/// The keys of a plant table the native envelope reads.
const PLANT_KEYS: [&str; 5] = ["distribution", "relative", "offset", "range", "draw_with"];

impl Envelope {
    /// The envelope a study file declares (the format of the Dask study tool,
    /// `tests/python/eha_validation/study/spec.py`), read from `path`.
    pub fn from_file(path: impl AsRef<std::path::Path>) -> Result<Self, StudyFileError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| {
            StudyFileError(format!(
                "{}: cannot read the study file ({e})",
                path.display()
            ))
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// The envelope of the study file text `text` (`source` names it in messages): its
    /// `[plant.NAME]` tables in file order, each a plant parameter drawn `uniform` or
    /// `log-uniform` over `relative = [lo, hi]` (a [`Change::Factor`]) or, uniform,
    /// `offset = [lo, hi]` ([`Change::Offset`]); `NAME1` and `NAME2` make the corner group `NAME`.
    /// `disc_mass` (relative) with `forearm_with_load_inertia` drawn with it (`draw_with =
    /// "disc_mass"`, `range` = forearm_inertia + [lo, hi]·(its start value − forearm_inertia))
    /// is the [`Change::Payload`] entry `payload`. The `[study]` and `[controller.NAME]` tables
    /// are the Dask tool's (the native runs, seeds and counts are `eha-robustness`'s arguments).
    pub fn from_toml(text: &str, source: &str) -> Result<Self, StudyFileError> {
        let err = |key: &str, msg: String| StudyFileError(format!("{source}: {key}: {msg}"));
        let doc: toml::Table = text
            .parse()
            .map_err(|e| StudyFileError(format!("{source}: not valid TOML ({e})")))?;
        let plant = match doc.get("plant") {
            Some(toml::Value::Table(t)) => t,
            Some(_) => return Err(err("plant", "expected tables [plant.NAME]".into())),
            None => {
                return Err(err(
                    "[plant]",
                    "missing: the envelope is the study's plant distributions".into(),
                ))
            }
        };
        let base = PlantConfig::default();
        let mut entries: Vec<EnvelopeEntry> = Vec::new();
        for (name, def) in plant {
            let key = format!("plant.{name}");
            let def = def
                .as_table()
                .ok_or_else(|| err(&key, "expected a table with a distribution".into()))?;
            let distribution = match def.get("distribution") {
                Some(toml::Value::String(d)) if d == "uniform" => Distribution::Uniform,
                Some(toml::Value::String(d)) if d == "log-uniform" => Distribution::LogUniform,
                Some(other) => {
                    return Err(err(
                        &format!("{key}.distribution"),
                        format!(
                        "the native lab draws uniform or log-uniform plant parameters, got {other}"
                    ),
                    ))
                }
                None => return Err(err(&format!("{key}.distribution"), "required".into())),
            };
            if let Some(k) = def.keys().find(|k| !PLANT_KEYS.contains(&k.as_str())) {
                return Err(err(
                    &format!("{key}.{k}"),
                    format!(
                        "unknown key for the native envelope; it takes {}",
                        PLANT_KEYS.join(", ")
                    ),
                ));
            }
            let given: Vec<&str> = ["relative", "offset", "range"]
                .into_iter()
                .filter(|k| def.contains_key(*k))
                .collect();
            let [kind] = given[..] else {
                return Err(err(
                    &key,
                    "give exactly one of relative = [lo, hi] (× start), offset = [lo, hi] (+ start), range = [lo, hi]".into(),
                ));
            };
            let bounds_key = format!("{key}.{kind}");
            let (low, high) = match def.get(kind).and_then(|v| v.as_array()).map(|a| {
                a.iter()
                    .map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
                    .collect::<Option<Vec<f64>>>()
            }) {
                Some(Some(v))
                    if v.len() == 2 && v.iter().all(|x| x.is_finite()) && v[0] <= v[1] =>
                {
                    (v[0], v[1])
                }
                _ => {
                    return Err(err(
                        &bounds_key,
                        format!("expected [lo, hi] (numbers, lo ≤ hi), got {}", def[kind]),
                    ))
                }
            };
            if distribution == Distribution::LogUniform && (kind == "offset" || low <= 0.0) {
                return Err(err(
                    &bounds_key,
                    "a log-uniform factor needs relative = [lo, hi] with lo > 0".into(),
                ));
            }
            if let Some(with) = def.get("draw_with") {
                let ok = name == "forearm_with_load_inertia"
                    && with.as_str() == Some("disc_mass")
                    && kind == "range";
                let leader = entries.iter_mut().find(|e| {
                    e.variable == "disc_mass"
                        && e.change == Change::Factor
                        && e.distribution == distribution
                });
                let (Some(leader), true) = (leader, ok) else {
                    return Err(err(
                        &format!("{key}.draw_with"),
                        "the native lab draws only forearm_with_load_inertia (range = [lo, hi]) \
                         with an earlier disc_mass (relative, the same distribution): its payload"
                            .into(),
                    ));
                };
                // The payload's inertia at the leader's factors: the forearm's own plus that
                // factor of the load's share of the start value.
                let (own, start) = (base.arm.forearm_inertia, base.arm.forearm_with_load_inertia);
                let at = |p: f64| own + (start - own) * p;
                let tol = 1e-9 * start;
                if (at(leader.low) - low).abs() > tol || (at(leader.high) - high).abs() > tol {
                    return Err(err(
                        &bounds_key,
                        format!(
                            "drawn with disc_mass (relative = [{}, {}]), the payload's inertia range is [{}, {}] (forearm_inertia + factor × (start − forearm_inertia)), got [{low}, {high}]",
                            leader.low,
                            leader.high,
                            at(leader.low),
                            at(leader.high)
                        ),
                    ));
                }
                leader.variable = "payload".into();
                leader.group = "payload".into();
                leader.change = Change::Payload;
                continue;
            }
            let change = match kind {
                "relative" => Change::Factor,
                "offset" => Change::Offset,
                _ => {
                    return Err(err(
                        &bounds_key,
                        "the native envelope takes relative or offset (range only for \
                         forearm_with_load_inertia drawn with disc_mass)"
                            .into(),
                    ))
                }
            };
            if PlantConfig::parameter(name).is_none() {
                return Err(err(&key, format!("the plant has no parameter {name}")));
            }
            entries.push(EnvelopeEntry {
                variable: name.clone(),
                group: name
                    .strip_suffix(['1', '2'])
                    .filter(|g| !g.is_empty())
                    .unwrap_or(name)
                    .to_string(),
                change,
                distribution,
                low,
                high,
            });
        }
        if entries.is_empty() {
            return Err(err("[plant]", "no plant distributions".into()));
        }
        Ok(Self {
            entries,
            source: source.to_string(),
        })
    }
}

static ENVELOPE: std::sync::OnceLock<Envelope> = std::sync::OnceLock::new();

/// The envelope this process runs: the one [`use_envelope`] set, or [`DEFAULT_STUDY`]'s.
pub fn envelope() -> &'static Envelope {
    ENVELOPE.get_or_init(|| {
        Envelope::from_toml(DEFAULT_STUDY_TEXT, DEFAULT_STUDY).unwrap_or_else(|e| panic!("{e}"))
    })
}

/// Makes `e` the envelope of this process ([`envelope`]); before anything uses it (a
/// binary's `--study`). Err if another one is in use already.
pub fn use_envelope(e: Envelope) -> Result<&'static Envelope, String> {
    match ENVELOPE.set(e) {
        Ok(()) => Ok(envelope()),
        Err(e) if *envelope() == e => Ok(envelope()),
        Err(e) => Err(format!(
            "the envelope of {} is in use already: {} comes too late",
            envelope().source,
            e.source
        )),
    }
}

/// The targets of issue 8 (item 3) for CDOB with the `bench` preset; metrics on t ∈ [1, 10] s.
pub mod targets {
    /// Nominal plant, realistic sensing: max|e| (mm) for [case 1, case 2] at 10 kHz.
    pub const NOMINAL_10KHZ_MM: [f64; 2] = [0.03, 0.05];
    /// The same at 1 kHz.
    pub const NOMINAL_1KHZ_MM: [f64; 2] = [0.1, 0.2];
    /// Nominal plant: saturated under this share of the time (%).
    pub const NOMINAL_SAT_PCT: f64 = 1.0;
    /// Every single-parameter corner, 10 kHz: saturated under this share (%).
    pub const CORNER_SAT_PCT: f64 = 2.0;
    /// Every single-parameter corner, 10 kHz, case 2: max|e| (mm).
    pub const CORNER_CASE2_MM: f64 = 0.3;
    /// Monte Carlo, 10 kHz, case 2: 95th percentile of max|e| (mm).
    pub const MC_P95_MM: f64 = 0.2;
    /// Monte Carlo, 10 kHz, case 2: worst max|e| (mm).
    pub const MC_WORST_MM: f64 = 0.5;
    /// Start-up from rest, either case: |y| never beyond this (mm).
    pub const STARTUP_MAX_Y_MM: f64 = 30.0;

    /// The nominal max|e| target (mm) for `case` (1 or 2) at `rate_hz`, if there is one.
    pub fn nominal_mm(case: usize, rate_hz: f64) -> Option<f64> {
        let i = case.checked_sub(1).filter(|&i| i < 2)?;
        if rate_hz == 10_000.0 {
            Some(NOMINAL_10KHZ_MM[i])
        } else if rate_hz == 1_000.0 {
            Some(NOMINAL_1KHZ_MM[i])
        } else {
            None
        }
    }
}

/// max|e| (mm) above which a run counts as unstable (see the module docs).
pub const STABLE_LIMIT_MM: f64 = 2.0;

/// Time (s) after the true plant last needed more than the voltage limit from which a run must
/// track again (see the module docs): 0.1 s, about eight time constants of the bench preset's
/// position loop (k_i1 = 80 1/s).
pub const RECOVERY_TIME: f64 = 0.25;

/// Share (%) of the settled samples above which a saturating run *chatters* (module docs): the
/// issue's 2 % saturation target for the envelope's corners.
pub const CHATTER_PCT: f64 = 2.0;

/// How a run behaves where the valve can follow the demand (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Recovery {
    /// Share of the metrics window's samples that are settled (%).
    pub settled_pct: f64,
    /// max|e| over the settled samples, both actuators (mm).
    pub max_error_mm: f64,
    /// Share of the settled samples at which either valve command saturated (%).
    pub saturated_pct: f64,
}

impl Recovery {
    /// From a run's time series recorded at every sample of rate `rate_hz` (Hz) from t = 0, and
    /// per sample of the metrics window (from t = `metrics_start`) whether the true plant needed
    /// more than the limit there; `u_max` (V) is the controller's saturation.
    pub fn from_series(
        series: &sim::TimeSeries,
        infeasible: &[bool],
        rate_hz: f64,
        metrics_start: f64,
        u_max: f64,
    ) -> Self {
        let first = (metrics_start * rate_hz).round() as usize;
        let hold = (RECOVERY_TIME * rate_hz).round() as usize;
        // Samples since the plant last needed more than the limit (the start-up ramp before
        // the window counts as feasible).
        let mut since = hold;
        let (mut settled, mut saturated, mut max_e) = (0usize, 0usize, 0.0f64);
        let mut window = 0usize;
        for (j, &over) in infeasible.iter().enumerate() {
            let k = first + j;
            if k >= series.time.len() {
                break;
            }
            window += 1;
            since = if over { 0 } else { since + 1 };
            if since >= hold {
                settled += 1;
                max_e = max_e.max((series.demand[k] - series.position[k]).amax());
                saturated += usize::from(series.voltage[k].amax() >= u_max);
            }
        }
        let pct = |n: usize, of: usize| 100.0 * n as f64 / of.max(1) as f64;
        Self {
            settled_pct: pct(settled, window),
            max_error_mm: max_e * 1e3,
            saturated_pct: pct(saturated, settled),
        }
    }
}

/// Per sample of the metrics window [`metrics_start`, `end`) at `rate_hz`, whether the true
/// plant `plant` needs more than its voltage limit to follow `demand` there.
pub fn infeasible_samples(
    plant: &PlantConfig,
    demand: &sim::DemandSource,
    metrics_start: f64,
    end: f64,
    rate_hz: f64,
) -> Result<Vec<bool>, String> {
    let limit = plant.voltage_limit;
    let mut out = Vec::new();
    InversePlant::new(plant)?.sweep(
        |t| demand.at(t),
        metrics_start,
        end,
        1.0 / rate_hz,
        |_, r| out.push(r.voltage.amax() > limit),
    );
    Ok(out)
}

/// Peak required voltage (V) up to which a plant counts as feasible *with margin* (see the
/// module docs): 0.5 V of the 10 V left for the controller's own corrections.
pub const FEASIBLE_MARGIN_V: f64 = 9.5;

/// Grid step (s) of the feasibility sweep: the 10 kHz sampling period.
pub const FEASIBILITY_STEP: f64 = 1e-4;

/// What the plant perturbed by `p` needs to follow `case` exactly over [`metrics_start`,
/// `end`] (s): the inverse dynamics of [`eha::plant::inverse`] on the coupled plant the study
/// runs ([`config`]). Err if the perturbed plant is not a valid one.
pub fn feasibility(
    case: DemandCase,
    p: &Perturbation,
    metrics_start: f64,
    end: f64,
) -> Result<Feasibility, String> {
    let plant = study_plant(p)?;
    let demand = sim::DemandSource::Case(case);
    Ok(InversePlant::new(&plant)?.feasibility(
        |t| demand.at(t),
        metrics_start,
        end,
        FEASIBILITY_STEP,
    ))
}

/// How long before each stretch of infeasibility the capacity bound's full-effort plant starts
/// from the demand (s): the bound holds for every controller that is on the demand at some
/// instant of the last 20 ms before the stretch ([`InversePlant::capacity_bound`]). With 0 (on
/// the demand exactly at the onset) CDOB with exact sensing beat the bound on 2 of the 36
/// infeasible Monte Carlo plants (mc107 by 0.185 mm, mc186 by 0.003 mm): a loop with a small
/// lag saturates ~10 ms before the plant formally needs the rail and reaches the onset with its
/// spool and pressure ahead of the demand's; from 20 ms none of the 200 plants' CDOB runs, exact
/// or realistic sensing, is below it (10 ms: one, mc107 by 0.099 mm).
pub const BOUND_HEAD_START: f64 = 0.02;

/// The least max|e| that the valve's voltage limit forces on the plant perturbed by `p` in
/// `case` over [`metrics_start`, `end`] (s), whatever the controller (without preview, on the
/// demand within [`BOUND_HEAD_START`] before each stretch of infeasibility begins):
/// [`InversePlant::capacity_bound`] on the coupled plant the study runs. 0 on a plant that can
/// follow the demand. Err if the perturbed plant is not a valid one.
pub fn capacity_bound(
    case: DemandCase,
    p: &Perturbation,
    metrics_start: f64,
    end: f64,
) -> Result<CapacityBound, String> {
    let plant = study_plant(p)?;
    let demand = sim::DemandSource::Case(case);
    InversePlant::new(&plant)?.capacity_bound(
        |t| demand.at(t),
        metrics_start,
        end,
        FEASIBILITY_STEP,
        BOUND_HEAD_START,
    )
}

/// The coupled plant of the study perturbed by `p`.
fn study_plant(p: &Perturbation) -> Result<PlantConfig, String> {
    perturbed(
        &PlantConfig {
            load_model: LoadModel::Coupled,
            ..PlantConfig::default()
        },
        p,
    )
}

/// A perturbed plant: one value (factor or offset) per [`envelope`] entry.
pub type Perturbation = Vec<f64>;

/// The nominal plant: factors 1, offsets 0.
pub fn nominal() -> Perturbation {
    envelope()
        .entries
        .iter()
        .map(|e| match e.change {
            Change::Factor | Change::Payload => 1.0,
            Change::Offset => 0.0,
        })
        .collect()
}

/// The corner groups in envelope order.
pub fn groups() -> Vec<&'static str> {
    let mut g: Vec<&'static str> = Vec::new();
    for e in &envelope().entries {
        if !g.contains(&e.group.as_str()) {
            g.push(&e.group);
        }
    }
    g
}

/// The corner of `group` at its low (`high = false`) or high end.
pub fn corner(group: &str, high: bool) -> Perturbation {
    let mut p = nominal();
    for (x, e) in p.iter_mut().zip(&envelope().entries) {
        if e.group == group {
            *x = if high { e.high } else { e.low };
        }
    }
    p
}

/// Every single-group corner: (name "group_low"/"group_high", perturbation).
pub fn corners() -> Vec<(String, Perturbation)> {
    groups()
        .into_iter()
        .flat_map(|g| {
            [
                (format!("{g}_low"), corner(g, false)),
                (format!("{g}_high"), corner(g, true)),
            ]
        })
        .collect()
}

/// The seed of the study's Monte Carlo plants (`eha-robustness`, `eha-observer`, `eha-linearise`
/// and the tests name a plant `mcK`, the K-th plant drawn from it; 532503 in decimal).
pub const MONTE_CARLO_SEED: u64 = 0x8_2017;

/// `n` plants drawn uniformly over the whole envelope from `seed`, and the number of draws
/// rejected on the way: a draw whose mount the plant model rejects (the combined geometry
/// offsets can put a dead point of the mount inside the ±32 mm stroke, a plant that cannot be
/// built) is discarded and drawn again, so the plants are uniform over the buildable part of
/// the envelope.
pub fn monte_carlo(n: usize, seed: u64) -> (Vec<Perturbation>, usize) {
    let mut rng = NormalRng::new(seed);
    let base = PlantConfig::default();
    let mut out = Vec::with_capacity(n);
    let mut rejected = 0;
    while out.len() < n {
        let p: Perturbation = envelope()
            .entries
            .iter()
            .map(|e| e.draw(rng.uniform()))
            .collect();
        if perturbed(&base, &p).and_then(|c| c.validate()).is_ok() {
            out.push(p);
        } else {
            rejected += 1;
        }
    }
    (out, rejected)
}

/// `base` with perturbation `p` applied. `Err` names a variable the plant does not have.
pub fn perturbed(base: &PlantConfig, p: &Perturbation) -> Result<PlantConfig, String> {
    let entries = &envelope().entries;
    if p.len() != entries.len() {
        return Err(format!(
            "a perturbation of {} values for an envelope of {}",
            p.len(),
            entries.len()
        ));
    }
    let mut c = *base;
    for (e, &x) in entries.iter().zip(p) {
        match e.change {
            Change::Payload => {
                let a = &mut c.arm;
                let nominal_load = base.arm.forearm_with_load_inertia - base.arm.forearm_inertia;
                a.disc_mass = base.arm.disc_mass * x;
                a.forearm_with_load_inertia = base.arm.forearm_inertia + nominal_load * x;
            }
            Change::Factor | Change::Offset => {
                let spec = PlantConfig::parameter(&e.variable)
                    .ok_or_else(|| format!("the plant has no parameter {}", e.variable))?;
                let v = (spec.get)(base);
                (spec.set)(
                    &mut c,
                    if e.change == Change::Factor {
                        v * x
                    } else {
                        v + x
                    },
                );
            }
        }
    }
    Ok(c)
}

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

/// The `q`-quantile (0…1, nearest rank) of `xs` (sorted here).
pub fn quantile(xs: &[f64], q: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

fn status(r: &Run) -> String {
    match &r.result {
        Ok(_) if r.stable() => "ok".into(),
        Ok(_) => "unstable".into(),
        Err(e) => format!("failed: {e}").replace(',', ";"),
    }
}

const METRIC_COLUMNS: &str =
    "max_e1_mm,max_e2_mm,rms_e1_mm,rms_e2_mm,max_u1_V,max_u2_V,sat1_pct,sat2_pct,\
max_abs_y1_mm,max_abs_y2_mm,stop_samples,rms_obs1_m_s2,rms_obs2_m_s2,stable,end_stop,status,\
u_req1_V,u_req2_V,u_req_over1_pct,u_req_over2_pct,feasible,feasible_with_margin,\
settled_pct,settled_max_e_mm,settled_sat_pct,chatters,\
bound_max_e1_mm,bound_max_e2_mm,excess_max_e1_mm,excess_max_e2_mm,\
hf_rms1_V,hf_rms2_V,hf_pp1_V,hf_pp2_V,noise_rail1_pct,noise_rail2_pct";

/// The valve-activity columns of a run ([`crate::valve`]; empty where unknown or not
/// applicable).
fn valve_cells(r: &Run) -> String {
    let cell = |x: f64| {
        if x.is_nan() {
            String::new()
        } else {
            format!("{x}")
        }
    };
    match &r.result {
        Ok(res) => {
            let [a, b] = &res.metrics;
            [
                a.hf_rms_voltage,
                b.hf_rms_voltage,
                a.hf_pp_voltage,
                b.hf_pp_voltage,
                a.noise_rail_pct,
                b.noise_rail_pct,
            ]
            .map(cell)
            .join(",")
        }
        Err(_) => ",,,,,".into(),
    }
}

/// The feasibility columns of a run: required peak voltages, shares above the limit, verdicts.
fn feasibility_cells(r: &Run) -> String {
    match &r.feasibility {
        Some(f) => format!(
            "{},{},{},{},{},{}",
            f.peak_voltage[0],
            f.peak_voltage[1],
            f.over_limit_pct[0],
            f.over_limit_pct[1],
            r.feasible(eha::params::table1::U_MAX),
            r.feasible(FEASIBLE_MARGIN_V)
        ),
        None => ",,,,false,false".into(),
    }
}

/// The capacity-bound columns of a run: the bound per actuator and the run's excess over it
/// (mm; empty where unknown).
fn bound_cells(r: &Run) -> String {
    let cell = |x: f64| {
        if x.is_nan() {
            String::new()
        } else {
            format!("{x}")
        }
    };
    let e = r.excess_mm();
    match &r.bound {
        Some(b) => format!(
            "{},{},{},{}",
            cell(b.max_error[0] * 1e3),
            cell(b.max_error[1] * 1e3),
            cell(e[0]),
            cell(e[1])
        ),
        None => ",,,".into(),
    }
}

/// The recovery columns of a run (see [`Recovery`]).
fn recovery_cells(r: &Run) -> String {
    match &r.recovery {
        Some(c) => format!(
            "{},{},{},{}",
            c.settled_pct,
            c.max_error_mm,
            c.saturated_pct,
            r.chatters()
        ),
        None => ",,,true".into(),
    }
}

fn metric_cells(r: &Run) -> String {
    match &r.result {
        Ok(res) => {
            let [a, b] = &res.metrics;
            format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                a.max_error_mm,
                b.max_error_mm,
                a.rms_error_mm,
                b.rms_error_mm,
                a.max_voltage,
                b.max_voltage,
                a.saturated_pct,
                b.saturated_pct,
                a.max_abs_position_mm,
                b.max_abs_position_mm,
                a.stop_contact_samples + b.stop_contact_samples,
                a.rms_observer_error,
                b.rms_observer_error,
                r.stable(),
                r.end_stop(),
                status(r)
            )
        }
        Err(_) => format!(",,,,,,,,,,,,,false,true,{}", status(r)),
    }
}

/// CSV of `runs`: controller, case, rate, label, one column per envelope variable (factor, or
/// offset in m: the column says which), then the metrics, every number at full precision
/// (shortest round trip), so that the report rendered from it
/// (`python -m eha_validation.robustness_report`) prints what the runs gave.
pub fn to_csv(runs: &[Run]) -> String {
    let mut s = String::from("controller,case,rate_Hz,label,");
    for e in &envelope().entries {
        let _ = write!(
            s,
            "{}_{},",
            e.variable,
            if e.change == Change::Offset {
                "offset_m"
            } else {
                "factor"
            }
        );
    }
    s.push_str(METRIC_COLUMNS);
    s.push('\n');
    for r in runs {
        let _ = write!(
            s,
            "{},{},{},{},",
            r.kind.name(),
            r.case.name(),
            r.rate_hz,
            r.label
        );
        for x in &r.perturbation {
            let _ = write!(s, "{x},");
        }
        s.push_str(&metric_cells(r));
        s.push(',');
        s.push_str(&feasibility_cells(r));
        s.push(',');
        s.push_str(&recovery_cells(r));
        s.push(',');
        s.push_str(&bound_cells(r));
        s.push(',');
        s.push_str(&valve_cells(r));
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_names_plant_variables_and_corners_cover_each_group() {
        let base = PlantConfig::default();
        for e in envelope()
            .entries
            .iter()
            .filter(|e| e.change != Change::Payload)
        {
            assert!(
                PlantConfig::parameter(&e.variable).is_some(),
                "{}",
                e.variable
            );
        }
        assert_eq!(perturbed(&base, &nominal()).unwrap(), base);
        assert_eq!(corners().len(), 2 * 11);
        let low = perturbed(&base, &corner("payload", false)).unwrap();
        assert_eq!(low.arm.disc_mass, 0.0);
        assert_eq!(low.arm.forearm_with_load_inertia, base.arm.forearm_inertia);
        let hi = perturbed(&base, &corner("rod_pin_radius", true)).unwrap();
        for i in 0..2 {
            let d = hi.geometry.mounts[i].rod_pin_radius - base.geometry.mounts[i].rod_pin_radius;
            assert!((d - 5e-3).abs() < 1e-15);
        }
        let bulk = perturbed(&base, &corner("bulk_modulus", false)).unwrap();
        assert_eq!(
            bulk.hydraulics[1].bulk_modulus,
            0.7 * base.hydraulics[1].bulk_modulus
        );
        // Every corner and draw is a plant the model accepts.
        for (name, p) in corners() {
            perturbed(&base, &p)
                .unwrap()
                .validate()
                .map_err(|e| format!("{name}: {e}"))
                .unwrap();
        }
        let (mc, rejected) = monte_carlo(200, 7);
        assert_eq!((mc.clone(), rejected), monte_carlo(200, 7));
        assert!(rejected < 200, "{rejected} rejected");
        for p in &mc {
            for (x, e) in p.iter().zip(&envelope().entries) {
                assert!(*x >= e.low && *x <= e.high);
            }
            perturbed(&base, p).unwrap().validate().unwrap();
        }
    }

    /// Settled samples start RECOVERY_TIME after the last infeasible one; errors and
    /// saturation are counted there only.
    #[test]
    fn recovery_counts_only_the_settled_samples() {
        use eha::types::Vec2;
        let rate = 100.0; // 10 ms samples: RECOVERY_TIME = 25 samples
        let n = 300;
        let mut s = sim::TimeSeries::default();
        for k in 0..n {
            s.time.push(k as f64 / rate);
            s.demand.push(Vec2::zeros());
            // 5 mm behind and on the rail while infeasible (samples 100..110) and just after.
            let behind = (100..130).contains(&k);
            s.position
                .push(Vec2::new(if behind { 5e-3 } else { 1e-5 }, 0.0));
            s.voltage
                .push(Vec2::new(if behind { 10.0 } else { 3.0 }, 0.0));
            s.disturbance.push(Vec2::zeros());
            s.estimate.push(Vec2::zeros());
            s.pressure.push(Vec2::zeros());
        }
        // The metrics window starts at sample 100 (t = 1 s); infeasible for its first 10.
        let infeasible: Vec<bool> = (0..200).map(|j| j < 10).collect();
        let r = Recovery::from_series(&s, &infeasible, rate, 1.0, 10.0);
        let hold = (RECOVERY_TIME * rate).round() as usize;
        let settled = 200 - 10 - (hold - 1);
        assert!(
            (r.settled_pct - 100.0 * settled as f64 / 200.0).abs() < 1e-9,
            "{r:?}"
        );
        assert!((r.max_error_mm - 0.01).abs() < 1e-9, "{r:?}");
        assert_eq!(r.saturated_pct, 0.0);
        // A loop still 5 mm behind after the hold is not settled: it counts.
        let late: Vec<bool> = (0..200).map(|j| j < 2).collect();
        let r = Recovery::from_series(&s, &late, rate, 1.0, 10.0);
        assert!((r.max_error_mm - 5.0).abs() < 1e-9, "{r:?}");
        assert!(r.saturated_pct > 0.0);
    }

    #[test]
    fn quantiles_by_nearest_rank() {
        let x: Vec<f64> = (1..=200).map(f64::from).collect();
        assert_eq!(quantile(&x, 0.95), 190.0);
        assert_eq!(quantile(&x, 1.0), 200.0);
        assert_eq!(quantile(&x, 0.0), 1.0);
    }
}

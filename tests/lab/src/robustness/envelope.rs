//! The envelope: the study file's plant distributions, its corners and Monte Carlo plants, and
//! the plant a perturbation gives (see the [module docs](super)).

use eha::plant::{LoadModel, PlantConfig};
use eha::rng::NormalRng;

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
const DEFAULT_STUDY_TEXT: &str = include_str!("../../../python/studies/default.toml");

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

/// The coupled plant of the study perturbed by `p`.
pub(crate) fn study_plant(p: &Perturbation) -> Result<PlantConfig, String> {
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

//! The robustness envelope and Monte Carlo of issue 8 in the native closed loop (see
//! `eha_lab::robustness`): CDOB, HDOB and flatness + PIDOB with the `bench` preset on the coupled
//! plant, realistic sensing (1 µm / 0.05 bar RMS noise, 1 µm position quantum, velocity
//! estimated), 10 s per run, metrics on t ∈ [1, 10] s.
//!
//! ```text
//! eha-robustness [--samples N] [--seed S] [--rates 10000,1000] [--threads N] [--out DIR]
//!                [--duration S] [--mc-cases 2] [--cases 1,2]
//!                [--controllers cdob_backstepping,hdob_backstepping,flatness_pidob]
//!                [--only LABEL,...] [--trace DIR] [--sensing realistic|exact]
//!                [--noise y1,pL1,y2,pL2|all] [--set NAME=VALUE,...] [--study FILE]
//! ```
//!
//! For iterating on a subset: `--controllers` (the controller FMU's item names), `--cases` (the
//! nominal and corner runs' cases), `--only` (run labels: `nominal`, a corner such as
//! `rated_flow_low`, `mcK`), `--samples 0` (no Monte Carlo). `--trace DIR` also writes every run's time series
//! (1 ms resolution) to `DIR/<controller>_<case>_<rate>_<label>.csv`. `--sensing exact` runs
//! every loop with exact sensing and the measured velocity instead (the best the laws do, against
//! which the capacity bound is checked; the targets are for realistic sensing). `--noise` keeps
//! the realistic sensing's noise (and quantisation) on the listed channels only, the others
//! exact (for finding where the noise enters; `eha_lab::sim::NoiseChannels`). `--set` sets
//! controller parameters (the controller FMU's names, e.g. `saturation_recovery_max_period=1e-3`)
//! over the bench preset's values in every run of the selected controllers, for measuring a
//! variant; the report's first paragraph names them (from `run.json`). `--study FILE` reads the
//! envelope from a study file (the Dask study tool's format,
//! `eha_lab::robustness::Envelope::from_toml`; default `tests/python/studies/default.toml`, the
//! main job's study, so that both share one definition).
//!
//! Runs the nominal plant and every single-group corner (cases 1 and 2, every rate), then `N`
//! (default 200) plants drawn uniformly over the whole envelope (`--mc-cases`, default case 2,
//! every rate). Writes the data only, into `DIR` (default `target/robustness`): `corners.csv`
//! (nominal and corner runs), `montecarlo.csv` (every number at full precision, see
//! `eha_lab::robustness::to_csv`) and `run.json` (what the CSVs do not say: the arguments, the
//! rejected draws, the timing, the envelope, the corner names and the targets and limits the
//! verdicts use); prints the run count and the binary's wall time. One renderer writes the
//! report from them: `python -m eha_validation.robustness_report --dir DIR` (the Python package
//! tests/python/eha_validation) writes `DIR/report.md` and the Monte Carlo figure
//! `DIR/montecarlo_max_error.png`; build/main.sh runs both. Exit code 0 whatever the targets say
//! (the report says it); 2 on bad arguments or a study file it cannot use (the message names the
//! file and the key), 1 if the output cannot be written.

mod args;

use eha::control::ControllerKind;
use eha::types::DemandCase;
use eha_lab::robustness::{self as rb, targets, Job};
use eha_lab::sim::NoiseChannels;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

struct Args {
    samples: usize,
    seed: u64,
    rates: Vec<f64>,
    threads: usize,
    out: PathBuf,
    duration: f64,
    mc_cases: Vec<DemandCase>,
    corner_cases: Vec<DemandCase>,
    kinds: Vec<ControllerKind>,
    only: Option<Vec<String>>,
    trace: Option<PathBuf>,
    exact: bool,
    settings: Vec<(&'static str, f64)>,
    study: PathBuf,
    noise: NoiseChannels,
}

const USAGE: &str = "usage: eha-robustness [--samples N] [--seed S] [--rates 10000,1000] \
[--threads N] [--out DIR] [--duration S] [--mc-cases 2] [--cases 1,2] \
[--controllers cdob_backstepping,hdob_backstepping,flatness_pidob] [--only LABEL,...] \
[--trace DIR] [--sensing realistic|exact] [--noise y1,pL1,y2,pL2|all] [--set NAME=VALUE,...] \
[--study FILE]
writes DIR/{corners.csv,montecarlo.csv,run.json}; then render report.md and the figure with
python -m eha_validation.robustness_report --dir DIR";

/// `NAME=VALUE,...` (`--set`): controller parameters by their FMU names, each within its range.
fn settings(s: &str) -> Result<Vec<(&'static str, f64)>, String> {
    s.split(',')
        .map(|item| {
            let (name, value) = item
                .split_once('=')
                .ok_or_else(|| format!("--set: {item:?} is not NAME=VALUE"))?;
            let p = eha::control::ControllerConfig::parameter(name.trim())
                .ok_or_else(|| format!("--set: no controller parameter {:?}", name.trim()))?;
            let v: f64 = value
                .trim()
                .parse()
                .map_err(|e| format!("--set {}: {e}", p.name))?;
            if !(p.min..=p.max).contains(&v) {
                return Err(format!(
                    "--set {}: {v} outside [{}, {}] {}",
                    p.name, p.min, p.max, p.unit
                ));
            }
            Ok((p.name, v))
        })
        .collect()
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        samples: 200,
        seed: rb::MONTE_CARLO_SEED,
        rates: vec![10_000.0, 1_000.0],
        threads: 2,
        out: PathBuf::from("target/robustness"),
        duration: 10.0,
        mc_cases: vec![DemandCase::Case2],
        corner_cases: vec![DemandCase::Case1, DemandCase::Case2],
        kinds: KINDS.to_vec(),
        only: None,
        trace: None,
        exact: false,
        settings: Vec::new(),
        study: PathBuf::from(rb::DEFAULT_STUDY),
        noise: NoiseChannels::default(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| it.next().ok_or_else(|| format!("{name} needs a value"));
        match arg.as_str() {
            "--samples" => {
                a.samples = value("--samples")?
                    .parse()
                    .map_err(|e| format!("--samples: {e}"))?
            }
            "--seed" => {
                a.seed = value("--seed")?
                    .parse()
                    .map_err(|e| format!("--seed: {e}"))?
            }
            "--rates" => a.rates = args::positive_list("--rates", &value("--rates")?)?,
            "--threads" => a.threads = args::threads(&value("--threads")?)?,
            "--out" => a.out = PathBuf::from(value("--out")?),
            "--duration" => a.duration = args::duration(&value("--duration")?)?,
            "--mc-cases" => a.mc_cases = args::cases(&value("--mc-cases")?)?,
            "--cases" => a.corner_cases = args::cases(&value("--cases")?)?,
            "--controllers" => {
                a.kinds = value("--controllers")?
                    .split(',')
                    .map(|k| controller(k.trim()))
                    .collect::<Result<_, _>>()?
            }
            "--only" => {
                a.only = Some(
                    value("--only")?
                        .split(',')
                        .map(|l| l.trim().to_string())
                        .collect(),
                )
            }
            "--set" => a.settings.extend(settings(&value("--set")?)?),
            "--study" => a.study = PathBuf::from(value("--study")?),
            "--noise" => a.noise = NoiseChannels::parse(&value("--noise")?)?,
            "--trace" => a.trace = Some(PathBuf::from(value("--trace")?)),
            "--sensing" => {
                a.exact = match value("--sensing")?.as_str() {
                    "realistic" => false,
                    "exact" => true,
                    other => return Err(format!("--sensing: {other:?} (realistic, exact)")),
                }
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument {other:?}\n{USAGE}")),
        }
    }
    Ok(a)
}

/// A `--controllers` value: a studied controller's FMU item name (`cdob_backstepping`,
/// `hdob_backstepping`, `flatness_pidob`).
fn controller(name: &str) -> Result<ControllerKind, String> {
    let studied = || KINDS.map(ControllerKind::name).join(", ");
    match ControllerKind::from_name(name) {
        Some(k) if KINDS.contains(&k) => Ok(k),
        Some(_) => Err(format!(
            "--controllers: {name:?} is not in the study (one of {})",
            studied()
        )),
        None => Err(format!(
            "--controllers: unknown controller {name:?} (one of {})",
            studied()
        )),
    }
}

/// The valve's voltage limit (V), Table 1.
const U_LIMIT: f64 = eha::params::table1::U_MAX;

const KINDS: [ControllerKind; 3] = [
    ControllerKind::CdobBackstepping,
    ControllerKind::HdobBackstepping,
    ControllerKind::FlatnessPidob,
];

/// A JSON string literal.
fn json_str(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A JSON number: `{}` (shortest round trip, never an exponent), `null` if not finite.
fn json_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".into()
    }
}

/// A JSON array of strings.
fn json_strs<S: AsRef<str>>(items: impl IntoIterator<Item = S>) -> String {
    let items: Vec<String> = items.into_iter().map(|s| json_str(s.as_ref())).collect();
    format!("[{}]", items.join(", "))
}

/// `run.json`: what the CSVs do not say and the report needs — the run's arguments, the
/// Monte Carlo draws rejected, the timing, the envelope, the corner names and the constants of
/// [`rb`] and [`targets`] the report's verdicts use (one definition, here).
fn run_json(args: &Args, rejected: usize, runs: usize, wall: f64, cpu: f64) -> String {
    let envelope = rb::envelope();
    let entries: Vec<String> = envelope
        .entries
        .iter()
        .map(|e| {
            format!(
                "    {{\"variable\": {}, \"group\": {}, \"change\": {}, \"distribution\": {}, \
                 \"low\": {}, \"high\": {}}}",
                json_str(&e.variable),
                json_str(&e.group),
                json_str(match e.change {
                    rb::Change::Factor => "factor",
                    rb::Change::Offset => "offset",
                    rb::Change::Payload => "payload",
                }),
                json_str(match e.distribution {
                    rb::Distribution::Uniform => "uniform",
                    rb::Distribution::LogUniform => "log-uniform",
                }),
                json_num(e.low),
                json_num(e.high)
            )
        })
        .collect();
    let settings: Vec<String> = args
        .settings
        .iter()
        .map(|(n, v)| format!("[{}, {}]", json_str(n), json_num(*v)))
        .collect();
    let cases = |cs: &[DemandCase]| json_strs(cs.iter().map(|c| c.name()));
    let constants = [
        ("u_limit_V", U_LIMIT),
        ("feasible_margin_V", rb::FEASIBLE_MARGIN_V),
        ("stable_limit_mm", rb::STABLE_LIMIT_MM),
        ("recovery_time_s", rb::RECOVERY_TIME),
        ("chatter_pct", rb::CHATTER_PCT),
        ("bound_head_start_s", rb::BOUND_HEAD_START),
        ("nominal_10kHz_mm_case1", targets::NOMINAL_10KHZ_MM[0]),
        ("nominal_10kHz_mm_case2", targets::NOMINAL_10KHZ_MM[1]),
        ("nominal_1kHz_mm_case1", targets::NOMINAL_1KHZ_MM[0]),
        ("nominal_1kHz_mm_case2", targets::NOMINAL_1KHZ_MM[1]),
        ("nominal_sat_pct", targets::NOMINAL_SAT_PCT),
        ("corner_sat_pct", targets::CORNER_SAT_PCT),
        ("corner_case2_mm", targets::CORNER_CASE2_MM),
        ("mc_p95_mm", targets::MC_P95_MM),
        ("mc_worst_mm", targets::MC_WORST_MM),
        ("startup_max_y_mm", targets::STARTUP_MAX_Y_MM),
    ]
    .map(|(k, v)| format!("    {}: {}", json_str(k), json_num(v)))
    .join(",\n");
    format!(
        "{{\n  \"seed\": {},\n  \"samples\": {},\n  \"rejected_draws\": {rejected},\n  \
         \"duration_s\": {},\n  \"sensing\": {},\n  \"noise_channels\": {},\n  \"settings\": [{}],\n  \"study\": {},\n  \
         \"threads\": {},\n  \"rates_Hz\": [{}],\n  \"cases\": {},\n  \"mc_cases\": {},\n  \
         \"controllers\": {},\n  \"corners\": {},\n  \"runs\": {runs},\n  \"wall_s\": {},\n  \
         \"run_s_summed\": {},\n  \"envelope\": [\n{}\n  ],\n  \
         \"constants\": {{\n{constants}\n  }}\n}}\n",
        args.seed,
        args.samples,
        json_num(args.duration),
        json_str(if args.exact { "exact" } else { "realistic" }),
        json_str(&args.noise.name()),
        settings.join(", "),
        json_str(&envelope.source),
        args.threads,
        args.rates
            .iter()
            .map(|&r| json_num(r))
            .collect::<Vec<_>>()
            .join(", "),
        cases(&args.corner_cases),
        cases(&args.mc_cases),
        json_strs(KINDS.iter().map(|k| k.name())),
        json_strs(rb::corners().into_iter().map(|c| c.0)),
        json_num(wall),
        json_num(cpu),
        entries.join(",\n"),
    )
}

fn main() {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    if let Err(e) = rb::Envelope::from_file(&args.study)
        .and_then(|e| rb::use_envelope(e).map_err(rb::StudyFileError))
    {
        eprintln!("{e}");
        std::process::exit(2);
    }
    let started = Instant::now();
    let mut jobs = Vec::new();
    let corners = rb::corners();
    for &kind in &args.kinds {
        for &case in &args.corner_cases {
            for &rate in &args.rates {
                let mut push = |label: String, p: rb::Perturbation, seed| {
                    jobs.push(Job {
                        kind,
                        case,
                        rate_hz: rate,
                        label,
                        perturbation: p,
                        seed,
                        exact_sensing: args.exact,
                        settings: args.settings.clone(),
                        noise_channels: args.noise,
                    })
                };
                push("nominal".into(), rb::nominal(), args.seed);
                for (name, p) in &corners {
                    push(name.clone(), p.clone(), args.seed);
                }
            }
        }
    }
    let n_corner_jobs = jobs.len();
    let (draws, rejected) = rb::monte_carlo(args.samples, args.seed);
    for &kind in &args.kinds {
        for &case in &args.mc_cases {
            for &rate in &args.rates {
                for (k, p) in draws.iter().enumerate() {
                    jobs.push(Job {
                        kind,
                        case,
                        rate_hz: rate,
                        label: format!("mc{k}"),
                        perturbation: p.clone(),
                        seed: args.seed.wrapping_add(1 + k as u64),
                        exact_sensing: args.exact,
                        settings: args.settings.clone(),
                        noise_channels: args.noise,
                    });
                }
            }
        }
    }
    let wanted = |j: &Job| args.only.as_ref().is_none_or(|o| o.contains(&j.label));
    let n_corner_jobs = jobs[..n_corner_jobs].iter().filter(|j| wanted(j)).count();
    jobs.retain(|j| wanted(j));
    let record_every = if args.trace.is_some() { 10 } else { 0 };
    let runs = rb::run_jobs_recorded(&jobs, args.duration, args.threads, record_every);
    if let Some(dir) = &args.trace {
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("cannot create {}: {e}", dir.display());
            std::process::exit(1);
        }
        for r in &runs {
            if let Ok(series) = r.result.as_ref().map(|res| res.series.as_ref()) {
                let name = format!(
                    "{}_{}_{}_{}.csv",
                    r.kind.name(),
                    r.case.name(),
                    r.rate_hz,
                    r.label
                );
                if let Some(series) = series {
                    if let Err(e) = std::fs::write(dir.join(&name), series.to_csv()) {
                        eprintln!("cannot write {name}: {e}");
                        std::process::exit(1);
                    }
                }
            }
        }
    }
    let cpu: f64 = runs.iter().map(|r| r.seconds).sum();
    let wall = started.elapsed().as_secs_f64();
    let write = |name: &str, body: String| {
        let p = args.out.join(name);
        if let Err(e) = std::fs::write(&p, body) {
            eprintln!("cannot write {}: {e}", p.display());
            std::process::exit(1);
        }
    };
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        eprintln!("cannot create {}: {e}", args.out.display());
        std::process::exit(1);
    }
    write("corners.csv", rb::to_csv(&runs[..n_corner_jobs]));
    write("montecarlo.csv", rb::to_csv(&runs[n_corner_jobs..]));
    write("run.json", run_json(&args, rejected, runs.len(), wall, cpu));
    println!(
        "{} runs in {wall:.1} s wall ({cpu:.1} s summed over runs, {} threads); wrote \
         {}/{{corners.csv,montecarlo.csv,run.json}}; the report: python -m \
         eha_validation.robustness_report --dir {}",
        runs.len(),
        args.threads,
        args.out.display(),
        args.out.display()
    );
}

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
//!                [--set NAME=VALUE,...] [--study FILE]
//! ```
//!
//! For iterating on a subset: `--controllers` (the controller FMU's item names), `--cases` (the
//! nominal and corner runs' cases), `--only` (run labels: `nominal`, a corner such as
//! `rated_flow_low`, `mcK`), `--samples 0` (no Monte Carlo). `--trace DIR` also writes every run's time series
//! (1 ms resolution) to `DIR/<controller>_<case>_<rate>_<label>.csv`. `--sensing exact` runs
//! every loop with exact sensing and the measured velocity instead (the best the laws do, against
//! which the capacity bound is checked; the targets are for realistic sensing). `--set` sets
//! controller parameters (the controller FMU's names, e.g. `saturation_recovery_max_period=1e-3`)
//! over the bench preset's values in every run of the selected controllers, for measuring a
//! variant; the report's first paragraph names them. `--study FILE` reads the envelope from a
//! study file (the Dask study tool's format, `eha_lab::robustness::Envelope::from_toml`; default
//! `tests/python/studies/default.toml`, the main job's study, so that both share one definition).
//!
//! Runs the nominal plant and every single-group corner (cases 1 and 2, every rate), then `N`
//! (default 200) plants drawn uniformly over the whole envelope (`--mc-cases`, default case 2,
//! every rate). Writes `report.md`, `corners.csv` (nominal and corner runs) and
//! `montecarlo.csv` into `DIR` (default `target/robustness`), prints the summary and the binary's
//! wall time. Exit code 0 whatever the targets say (the report says it); 2 on bad arguments or
//! a study file it cannot use (the message names the file and the key), 1 if the output cannot
//! be written.

mod args;

use eha::control::ControllerKind;
use eha::types::DemandCase;
use eha_lab::robustness::{self as rb, targets, Job, Run};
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
}

const USAGE: &str = "usage: eha-robustness [--samples N] [--seed S] [--rates 10000,1000] \
[--threads N] [--out DIR] [--duration S] [--mc-cases 2] [--cases 1,2] \
[--controllers cdob_backstepping,hdob_backstepping,flatness_pidob] [--only LABEL,...] \
[--trace DIR] [--sensing realistic|exact] [--set NAME=VALUE,...] [--study FILE]";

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

fn case_no(c: DemandCase) -> usize {
    match c {
        DemandCase::Case1 => 1,
        DemandCase::Case2 => 2,
    }
}

fn mark(ok: bool) -> &'static str {
    if ok {
        "✓"
    } else {
        "✗"
    }
}

/// A Markdown table from a header and rows.
fn table(head: &[&str], rows: &[Vec<String>]) -> String {
    // A literal '|' (as in "max|e|") would split a Markdown cell.
    let head: Vec<String> = head.iter().map(|h| h.replace('|', "\\|")).collect();
    let mut s = format!("| {} |\n|", head.join(" | "));
    for _ in head {
        s.push_str("---|");
    }
    s.push('\n');
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s
}

fn f(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "—".into()
    }
}

struct Report {
    text: String,
    checks: Vec<(bool, String)>,
}

impl Report {
    fn check(&mut self, ok: bool, what: String) {
        self.checks.push((ok, what));
    }
}

fn nominal_section(rep: &mut Report, runs: &[&Run]) {
    let mut rows = Vec::new();
    for r in runs {
        let req = r.feasibility.map_or("—".into(), |fz| {
            format!(
                "{} / {}",
                f(fz.peak_voltage[0], 2),
                f(fz.peak_voltage[1], 2)
            )
        });
        let (e, u, sat, y, obs) = match &r.result {
            Ok(res) => {
                let [a, b] = &res.metrics;
                (
                    format!("{} / {}", f(a.max_error_mm, 4), f(b.max_error_mm, 4)),
                    format!("{} / {}", f(a.max_voltage, 2), f(b.max_voltage, 2)),
                    format!("{} / {}", f(a.saturated_pct, 2), f(b.saturated_pct, 2)),
                    format!(
                        "{} / {}",
                        f(a.max_abs_position_mm, 2),
                        f(b.max_abs_position_mm, 2)
                    ),
                    format!(
                        "{} / {}",
                        f(a.rms_observer_error, 3),
                        f(b.rms_observer_error, 3)
                    ),
                )
            }
            Err(err) => (
                format!("failed: {err}"),
                "".into(),
                "".into(),
                "".into(),
                "".into(),
            ),
        };
        let target = targets::nominal_mm(case_no(r.case), r.rate_hz);
        let verdict = match target {
            Some(t) => {
                let ok = r.max_error_mm() <= t
                    && r.saturated_pct() < targets::NOMINAL_SAT_PCT
                    && r.max_abs_position_mm() <= targets::STARTUP_MAX_Y_MM
                    && !r.end_stop();
                if r.kind == ControllerKind::CdobBackstepping {
                    rep.check(
                        ok,
                        format!(
                            "nominal, CDOB, {}, {} Hz: max|e| {} ≤ {t} mm, sat {} < {} %, \
                             max|y| {} ≤ {} mm",
                            r.case.name(),
                            r.rate_hz,
                            f(r.max_error_mm(), 4),
                            f(r.saturated_pct(), 2),
                            targets::NOMINAL_SAT_PCT,
                            f(r.max_abs_position_mm(), 2),
                            targets::STARTUP_MAX_Y_MM
                        ),
                    );
                }
                format!("≤ {t} mm {}", mark(ok))
            }
            None => "".into(),
        };
        rows.push(vec![
            r.kind.name().to_string(),
            r.case.name().into(),
            format!("{}", r.rate_hz),
            e,
            u,
            req,
            sat,
            y,
            obs,
            verdict,
        ]);
    }
    let _ = write!(
        rep.text,
        "## Nominal plant, realistic sensing\n\n{}\n",
        table(
            &[
                "controller",
                "case",
                "rate (Hz)",
                "max|e| 1 / 2 (mm)",
                "max|u| 1 / 2 (V)",
                "required max|u| 1 / 2 (V)",
                "sat 1 / 2 (%)",
                "max|y| whole run 1 / 2 (mm)",
                "RMS(d̂−d) 1 / 2 (m/s²)",
                "target (CDOB)",
            ],
            &rows,
        )
    );
}

fn corner_section(rep: &mut Report, corners: &[&Run], rates: &[f64]) {
    let mut rows = Vec::new();
    for &kind in &KINDS {
        for case in [DemandCase::Case1, DemandCase::Case2] {
            for &rate in rates {
                let sel: Vec<&&Run> = corners
                    .iter()
                    .filter(|r| r.kind == kind && r.case == case && r.rate_hz == rate)
                    .collect();
                if sel.is_empty() {
                    continue;
                }
                let stable = sel.iter().filter(|r| r.stable()).count();
                let stops = sel.iter().filter(|r| r.end_stop()).count();
                let worst_e = sel
                    .iter()
                    .max_by(|a, b| a.max_error_mm().total_cmp(&b.max_error_mm()))
                    .unwrap();
                let worst_s = sel
                    .iter()
                    .max_by(|a, b| a.saturated_pct().total_cmp(&b.saturated_pct()))
                    .unwrap();
                let max_y = sel
                    .iter()
                    .map(|r| r.max_abs_position_mm())
                    .fold(0.0, f64::max);
                if kind == ControllerKind::CdobBackstepping && rate == 10_000.0 {
                    let mut ok = stable == sel.len()
                        && stops == 0
                        && worst_s.saturated_pct() < targets::CORNER_SAT_PCT;
                    let mut what = format!(
                        "corners, CDOB, {}, 10 kHz: {stable}/{} stable, {stops} with end stop, \
                         worst sat {} % ({}) < {} %",
                        case.name(),
                        sel.len(),
                        f(worst_s.saturated_pct(), 2),
                        worst_s.label,
                        targets::CORNER_SAT_PCT
                    );
                    let infeasible: Vec<&str> = sel
                        .iter()
                        .filter(|r| !r.feasible(U_LIMIT))
                        .map(|r| r.label.as_str())
                        .collect();
                    let _ = write!(
                        what,
                        "; {} infeasible (required voltage above {U_LIMIT} V){}",
                        infeasible.len(),
                        if infeasible.is_empty() {
                            String::new()
                        } else {
                            format!(": {}", infeasible.join(", "))
                        }
                    );
                    if case == DemandCase::Case2 {
                        let feasible_worst = sel
                            .iter()
                            .filter(|r| r.feasible(U_LIMIT))
                            .max_by(|a, b| a.max_error_mm().total_cmp(&b.max_error_mm()));
                        if let Some(w) = feasible_worst {
                            rep.check(
                                w.max_error_mm() <= targets::CORNER_CASE2_MM,
                                format!(
                                    "corners, CDOB, case2, 10 kHz, feasible corners only: worst \
                                     max|e| {} mm ({}) ≤ {} mm",
                                    f(w.max_error_mm(), 4),
                                    w.label,
                                    targets::CORNER_CASE2_MM
                                ),
                            );
                        }
                        ok &= worst_e.max_error_mm() <= targets::CORNER_CASE2_MM;
                        let _ = write!(
                            what,
                            ", worst max|e| {} mm ({}) ≤ {} mm",
                            f(worst_e.max_error_mm(), 4),
                            worst_e.label,
                            targets::CORNER_CASE2_MM
                        );
                    }
                    rep.check(ok, what);
                }
                rows.push(vec![
                    kind.name().to_string(),
                    case.name().into(),
                    format!("{rate}"),
                    format!("{stable}/{}", sel.len()),
                    format!("{}", sel.iter().filter(|r| r.chatters()).count()),
                    format!("{stops}"),
                    format!("{} ({})", f(worst_e.max_error_mm(), 4), worst_e.label),
                    format!("{} ({})", f(worst_s.saturated_pct(), 2), worst_s.label),
                    f(max_y, 2),
                ]);
            }
        }
    }
    let _ = write!(
        rep.text,
        "## Single-group corners of the envelope (realistic sensing)\n\n{}\n",
        table(
            &[
                "controller",
                "case",
                "rate (Hz)",
                "stable",
                "chattering",
                "end stop",
                "worst max|e| (mm)",
                "worst sat (%)",
                "max|y| (mm)",
            ],
            &rows,
        )
    );
    // Every corner, case 2 at the highest rate, controllers side by side.
    let rate = rates.iter().cloned().fold(0.0, f64::max);
    let names: Vec<String> = rb::corners().into_iter().map(|c| c.0).collect();
    let mut rows = Vec::new();
    for name in &names {
        let required = corners
            .iter()
            .find(|r| r.case == DemandCase::Case2 && &r.label == name)
            .and_then(|r| r.feasibility);
        let mut row = vec![
            name.clone(),
            required.map_or("—".into(), |fz| {
                format!(
                    "{} / {} ({} %)",
                    f(fz.peak_voltage[0], 2),
                    f(fz.peak_voltage[1], 2),
                    f(fz.over_limit_pct.amax(), 2)
                )
            }),
        ];
        for &kind in &KINDS {
            let r = corners.iter().find(|r| {
                r.kind == kind
                    && r.case == DemandCase::Case2
                    && r.rate_hz == rate
                    && &r.label == name
            });
            row.push(r.map_or("".into(), |r| {
                format!(
                    "{} / {}{}",
                    f(r.max_error_mm(), 4),
                    f(r.saturated_pct(), 2),
                    if r.end_stop() { " stop" } else { "" }
                )
            }));
        }
        rows.push(row);
    }
    let head = per_controller_head(&["corner", REQUIRED_COLUMN], "max|e| (mm) / sat (%)");
    let head: Vec<&str> = head.iter().map(String::as_str).collect();
    let _ = write!(
        rep.text,
        "### Every corner, case 2, {rate} Hz\n\n{}\n",
        table(&head, &rows)
    );
}

/// What the Monte Carlo tables say of a set of runs: how many, how many stable and with an end
/// stop, and the distribution of max|e| (mm) with the label of the worst run.
struct Summary {
    n: usize,
    stable: usize,
    stops: usize,
    errors: Vec<f64>,
    p95: f64,
    worst: f64,
    worst_label: String,
}

impl Summary {
    fn of(sel: &[&&Run]) -> Self {
        let errors: Vec<f64> = sel.iter().map(|r| r.max_error_mm()).collect();
        Self {
            n: sel.len(),
            stable: sel.iter().filter(|r| r.stable()).count(),
            stops: sel.iter().filter(|r| r.end_stop()).count(),
            p95: rb::quantile(&errors, 0.95),
            worst: rb::quantile(&errors, 1.0),
            worst_label: sel
                .iter()
                .max_by(|a, b| a.max_error_mm().total_cmp(&b.max_error_mm()))
                .map_or(String::new(), |r| r.label.clone()),
            errors,
        }
    }
}

fn mc_section(rep: &mut Report, mc: &[&Run], rates: &[f64], cases: &[DemandCase]) {
    let mut rows = Vec::new();
    for &kind in &KINDS {
        for &case in cases {
            for &rate in rates {
                let sel: Vec<&&Run> = mc
                    .iter()
                    .filter(|r| r.kind == kind && r.case == case && r.rate_hz == rate)
                    .collect();
                if sel.is_empty() {
                    continue;
                }
                let Summary {
                    n,
                    stable,
                    stops,
                    errors: e,
                    p95,
                    worst,
                    worst_label,
                } = Summary::of(&sel);
                let sat: Vec<f64> = sel.iter().map(|r| r.saturated_pct()).collect();
                let p50 = rb::quantile(&e, 0.5);
                if kind == ControllerKind::CdobBackstepping
                    && case == DemandCase::Case2
                    && rate == 10_000.0
                {
                    rep.check(
                        stable == n
                            && stops == 0
                            && p95 <= targets::MC_P95_MM
                            && worst <= targets::MC_WORST_MM,
                        format!(
                            "Monte Carlo, CDOB, case2, 10 kHz, {n} plants: {stable} stable, \
                             {stops} with end stop, p95 max|e| {} ≤ {} mm, worst {} ≤ {} mm ({worst_label})",
                            f(p95, 4),
                            targets::MC_P95_MM,
                            f(worst, 4),
                            targets::MC_WORST_MM
                        ),
                    );
                }
                rows.push(vec![
                    kind.name().to_string(),
                    case.name().into(),
                    format!("{rate}"),
                    format!("{n}"),
                    format!("{:.1}", 100.0 * stable as f64 / n as f64),
                    format!(
                        "{:.1}",
                        100.0 * sel.iter().filter(|r| r.within_limit_everywhere()).count() as f64
                            / n as f64
                    ),
                    format!("{}", sel.iter().filter(|r| r.chatters()).count()),
                    format!("{stops}"),
                    f(p50, 4),
                    f(p95, 4),
                    format!("{} ({worst_label})", f(worst, 4)),
                    f(rb::quantile(&sat, 0.95), 2),
                    f(rb::quantile(&sat, 1.0), 2),
                ]);
            }
        }
    }
    let _ = write!(
        rep.text,
        "## Monte Carlo over the whole envelope (realistic sensing)\n\n{}\n",
        table(
            &[
                "controller",
                "case",
                "rate (Hz)",
                "plants",
                "stable (%)",
                "max|e| < 2 mm throughout (%)",
                "chattering",
                "end stop",
                "p50 max|e| (mm)",
                "p95 max|e| (mm)",
                "worst max|e| (mm)",
                "p95 sat (%)",
                "worst sat (%)",
            ],
            &rows,
        )
    );
    mc_feasibility_section(rep, mc, rates, cases);
}

/// A run's excess over the capacity bound (mm): the larger of the two actuators' max|e_i| −
/// bound_i ([`Run::excess_mm`]).
fn excess(r: &Run) -> f64 {
    let [a, b] = r.excess_mm();
    a.max(b)
}

/// The largest entry of `runs` by `key` (NaN last), if any.
fn worst_by<'a>(runs: &[&'a Run], key: impl Fn(&Run) -> f64) -> Option<&'a Run> {
    runs.iter()
        .copied()
        .filter(|r| !key(r).is_nan())
        .max_by(|a, b| key(a).total_cmp(&key(b)))
}

/// What the valve's voltage limit forces ([`rb::capacity_bound`]): its distribution over the
/// Monte Carlo plants against the targets, and each controller's excess over it.
fn bound_section(
    rep: &mut Report,
    corners: &[&Run],
    mc: &[&Run],
    rates: &[f64],
    cases: &[DemandCase],
) {
    let _ = write!(
        rep.text,
        "## What the valve's limit forces: the capacity bound\n\n\
         Per plant and actuator, the least max|e| that the valve's {U_LIMIT} V permit by the \
         plant's physics, whatever the controller: {} ms before each stretch where the true \
         plant needs more than {U_LIMIT} V (its inverse dynamics), the true plant is started \
         exactly on the demand's state (positions, velocities, the inverse's pressures and \
         spools), the actuator that needs it is driven on the rail in the needed direction and \
         the other by its own required voltage, clipped; the bound is the largest lag until the \
         full-effort plant is back on the demand. It bounds every controller without preview of \
         the demand that is on the demand at some instant of those {} ms (0 on a feasible \
         plant). Excess = max|e_i| − bound_i, the larger of the two actuators.\n\n",
        rb::BOUND_HEAD_START * 1e3,
        rb::BOUND_HEAD_START * 1e3,
    );
    // The bound is a property of (case, plant): one value per Monte Carlo label.
    let mut rows = Vec::new();
    for &case in cases {
        let mut labels: Vec<&str> = Vec::new();
        let mut plants: Vec<&Run> = Vec::new();
        for r in mc.iter().filter(|r| r.case == case) {
            if !labels.contains(&r.label.as_str()) {
                labels.push(&r.label);
                plants.push(r);
            }
        }
        let bounds: Vec<f64> = plants.iter().map(|r| r.bound_mm()).collect();
        let known = bounds.iter().filter(|b| !b.is_nan()).count();
        if known == 0 {
            continue;
        }
        let (p50, p95) = (rb::quantile(&bounds, 0.5), rb::quantile(&bounds, 0.95));
        let worst = worst_by(&plants, Run::bound_mm).unwrap();
        let positive = bounds.iter().filter(|&&b| b > 0.0).count();
        if case == DemandCase::Case2 {
            let over_p95 = p95 - targets::MC_P95_MM;
            let over_worst = worst.bound_mm() - targets::MC_WORST_MM;
            let mut what = format!(
                "capacity bound, Monte Carlo, case2, {} plants ({positive} with a bound > 0): \
                 p95 {} ≤ {} mm, worst {} ≤ {} mm ({})",
                plants.len(),
                f(p95, 4),
                targets::MC_P95_MM,
                f(worst.bound_mm(), 4),
                targets::MC_WORST_MM,
                worst.label
            );
            if over_p95 > 0.0 || over_worst > 0.0 {
                let _ = write!(
                    what,
                    " — the Monte Carlo target is out of reach of any causal controller without \
                     preview: the bound's p95 exceeds it by {} mm, its worst by {} mm",
                    f(over_p95.max(0.0), 4),
                    f(over_worst.max(0.0), 4)
                );
            }
            rep.check(over_p95 <= 0.0 && over_worst <= 0.0, what);
        }
        rows.push(vec![
            case.name().into(),
            format!("{}", plants.len()),
            format!("{positive}"),
            f(p50, 4),
            f(p95, 4),
            format!("{} ({})", f(worst.bound_mm(), 4), worst.label),
        ]);
    }
    let _ = write!(
        rep.text,
        "### The bound over the Monte Carlo plants

{}
",
        table(
            &[
                "case",
                "plants",
                "bound > 0",
                "p50 bound (mm)",
                "p95 bound (mm)",
                "worst bound (mm)",
            ],
            &rows,
        )
    );
    let mut rows = Vec::new();
    for &kind in &KINDS {
        for &case in cases {
            for &rate in rates {
                let sel: Vec<&Run> = mc
                    .iter()
                    .copied()
                    .filter(|r| r.kind == kind && r.case == case && r.rate_hz == rate)
                    .collect();
                if sel.is_empty() {
                    continue;
                }
                let bounded: Vec<&Run> =
                    sel.iter().copied().filter(|r| r.bound_mm() > 0.0).collect();
                let ex: Vec<f64> = bounded.iter().map(|r| excess(r)).collect();
                let below: Vec<f64> = sel
                    .iter()
                    .map(|r| r.excess_mm().into_iter().fold(f64::INFINITY, f64::min))
                    .filter(|&x| x < 0.0)
                    .collect();
                let cell = |runs: &[&Run]| {
                    worst_by(runs, excess).map_or("—".into(), |w| {
                        format!("{} ({})", f(excess(w), 4), w.label)
                    })
                };
                rows.push(vec![
                    kind.name().to_string(),
                    case.name().into(),
                    format!("{rate}"),
                    format!("{}", bounded.len()),
                    f(rb::quantile(&ex, 0.5), 4),
                    f(rb::quantile(&ex, 0.95), 4),
                    cell(&bounded),
                    cell(&sel),
                    if below.is_empty() {
                        "0".into()
                    } else {
                        format!(
                            "{} (by up to {} mm)",
                            below.len(),
                            f(-rb::quantile(&below, 0.0), 4)
                        )
                    },
                ]);
            }
        }
    }
    let _ = write!(
        rep.text,
        "### Each controller's excess over the bound, Monte Carlo

{}
",
        table(
            &[
                "controller",
                "case",
                "rate (Hz)",
                "plants with bound > 0",
                "their p50 excess (mm)",
                "p95 excess (mm)",
                "worst excess (mm)",
                "worst excess, all plants (mm)",
                "runs below the bound (either actuator)",
            ],
            &rows,
        )
    );
    // Every bounded plant (corners and Monte Carlo, case 2, the highest rate), controllers side
    // by side.
    let rate = rates.iter().cloned().fold(0.0, f64::max);
    let mut rows = Vec::new();
    for set in [corners, mc] {
        let first = KINDS
            .iter()
            .find(|&&k| set.iter().any(|r| r.kind == k && r.rate_hz == rate));
        let Some(&first) = first else { continue };
        let mut plants: Vec<&Run> = set
            .iter()
            .copied()
            .filter(|r| {
                r.kind == first
                    && r.case == DemandCase::Case2
                    && r.rate_hz == rate
                    && r.bound_mm() > 0.0
            })
            .collect();
        plants.sort_by(|a, b| b.bound_mm().total_cmp(&a.bound_mm()));
        for p in plants {
            let b = p.bound.unwrap();
            let fz = p.feasibility.unwrap_or_default();
            let mut row = vec![
                p.label.clone(),
                format!(
                    "{} / {} ({} %)",
                    f(fz.peak_voltage[0], 2),
                    f(fz.peak_voltage[1], 2),
                    f(fz.over_limit_pct.amax(), 2)
                ),
                format!(
                    "{} / {}",
                    f(b.max_error[0] * 1e3, 4),
                    f(b.max_error[1] * 1e3, 4)
                ),
            ];
            for &kind in &KINDS {
                let r = set.iter().find(|r| {
                    r.kind == kind
                        && r.case == DemandCase::Case2
                        && r.rate_hz == rate
                        && r.label == p.label
                });
                row.push(r.map_or("".into(), |r| {
                    format!("{} / {}", f(r.max_error_mm(), 4), f(excess(r), 4))
                }));
            }
            rows.push(row);
        }
    }
    let head = per_controller_head(
        &["plant", REQUIRED_COLUMN, "bound 1 / 2 (mm)"],
        "max|e| / excess (mm)",
    );
    let head: Vec<&str> = head.iter().map(String::as_str).collect();
    let _ = write!(
        rep.text,
        "### Every plant with a bound > 0, case 2, {rate} Hz

{}
",
        table(&head, &rows)
    );
}

/// The Monte Carlo split by what the true plant needs ([`rb::feasibility`]): all plants, the
/// feasible ones (required voltage ≤ 10 V), those with margin (≤ 9.5 V), and the infeasible.
fn mc_feasibility_section(rep: &mut Report, mc: &[&Run], rates: &[f64], cases: &[DemandCase]) {
    type Subset = (&'static str, fn(&Run) -> bool);
    let subsets: [Subset; 4] = [
        ("all", |_| true),
        ("feasible (required ≤ 10 V)", |r| r.feasible(U_LIMIT)),
        ("with margin (required ≤ 9.5 V)", |r| {
            r.feasible(rb::FEASIBLE_MARGIN_V)
        }),
        ("infeasible (required > 10 V)", |r| !r.feasible(U_LIMIT)),
    ];
    let mut rows = Vec::new();
    for &kind in &KINDS {
        for &case in cases {
            for &rate in rates {
                for (name, keep) in subsets {
                    let sel: Vec<&&Run> = mc
                        .iter()
                        .filter(|r| r.kind == kind && r.case == case && r.rate_hz == rate)
                        .filter(|r| keep(r))
                        .collect();
                    let n = sel.len();
                    if n == 0 {
                        rows.push(vec![
                            kind.name().to_string(),
                            case.name().into(),
                            format!("{rate}"),
                            name.into(),
                            "0".into(),
                        ]);
                        continue;
                    }
                    let Summary {
                        stable,
                        stops,
                        errors: e,
                        p95,
                        worst,
                        worst_label,
                        ..
                    } = Summary::of(&sel);
                    if kind == ControllerKind::CdobBackstepping
                        && case == DemandCase::Case2
                        && rate == 10_000.0
                        && name.starts_with("with margin")
                    {
                        rep.check(
                            stable == n
                                && stops == 0
                                && p95 <= targets::MC_P95_MM
                                && worst <= targets::MC_WORST_MM,
                            format!(
                                "Monte Carlo, CDOB, case2, 10 kHz, the {n} plants feasible with \
                                 margin (required ≤ {} V): {stable} stable, {stops} with end stop, \
                                 p95 max|e| {} ≤ {} mm, worst {} ≤ {} mm ({worst_label})",
                                rb::FEASIBLE_MARGIN_V,
                                f(p95, 4),
                                targets::MC_P95_MM,
                                f(worst, 4),
                                targets::MC_WORST_MM
                            ),
                        );
                    }
                    let sat: Vec<f64> = sel.iter().map(|r| r.saturated_pct()).collect();
                    let settled: Vec<f64> = sel.iter().map(|r| r.settled_error_mm()).collect();
                    rows.push(vec![
                        kind.name().to_string(),
                        case.name().into(),
                        format!("{rate}"),
                        name.into(),
                        format!("{n}"),
                        format!("{:.1}", 100.0 * stable as f64 / n as f64),
                        format!("{stops}"),
                        f(rb::quantile(&e, 0.5), 4),
                        f(p95, 4),
                        format!("{} ({worst_label})", f(worst, 4)),
                        f(rb::quantile(&settled, 1.0), 4),
                        format!("{}", sel.iter().filter(|r| r.chatters()).count()),
                        f(rb::quantile(&sat, 1.0), 2),
                    ]);
                }
            }
        }
    }
    let _ = write!(
        rep.text,
        "### Monte Carlo by feasibility (the voltage the true plant needs to follow the demand \
         exactly, from its inverse dynamics)\n\n{}\n",
        table(
            &[
                "controller",
                "case",
                "rate (Hz)",
                "plants",
                "n",
                "stable (%)",
                "end stop",
                "p50 max|e| (mm)",
                "p95 max|e| (mm)",
                "worst max|e| (mm)",
                "worst settled max|e| (mm)",
                "chattering",
                "worst sat (%)",
            ],
            &rows,
        )
    );
}

fn envelope_section() -> String {
    let envelope = rb::envelope();
    let rows: Vec<Vec<String>> = envelope
        .entries
        .iter()
        .map(|e| {
            vec![
                format!("`{}`", e.variable),
                match e.change {
                    rb::Change::Factor if e.distribution == rb::Distribution::LogUniform => {
                        format!("× {} … {} (log-uniform)", e.low, e.high)
                    }
                    rb::Change::Factor => format!("× {} … {}", e.low, e.high),
                    rb::Change::Offset => format!("{:+} … {:+} mm", e.low * 1e3, e.high * 1e3),
                    rb::Change::Payload => format!(
                        "× {} … {} on `disc_mass` and on `forearm_with_load_inertia − forearm_inertia`",
                        e.low, e.high
                    ),
                },
            ]
        })
        .collect();
    format!(
        "## The envelope (plant FMU variables; the controller keeps its nominal values)\n\n\
         From the study file `{}`.\n\n{}\n",
        envelope.source,
        table(&["variable", "range"], &rows)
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
    let (fixed, mc) = runs.split_at(n_corner_jobs);
    let nominal: Vec<&Run> = fixed.iter().filter(|r| r.label == "nominal").collect();
    let corner_runs: Vec<&Run> = fixed.iter().filter(|r| r.label != "nominal").collect();
    let mc: Vec<&Run> = mc.iter().collect();

    let mut rep = Report {
        text: String::new(),
        checks: Vec::new(),
    };
    nominal_section(&mut rep, &nominal);
    corner_section(&mut rep, &corner_runs, &args.rates);
    mc_section(&mut rep, &mc, &args.rates, &args.mc_cases);
    bound_section(&mut rep, &corner_runs, &mc, &args.rates, &args.mc_cases);
    let wall = started.elapsed().as_secs_f64();
    let mut text = format!(
        "# Robustness of the bench preset (`eha-robustness`)\n\n\
         Native closed loop, coupled plant perturbed while the controllers keep their nominal \
         parameters; {} \
         {} s per run, metrics on t ∈ [1, {}] s, max|y| and end stops over the whole run. \
         Stable: the run completes with max|e| < {} mm over its settled samples, those at least \
         {} s after the true plant last needed more than the valve's 10 V (its inverse dynamics; \
         every sample of a feasible plant). Chattering: saturated on more than {} % of the \
         settled samples (on the rail where the plant does not need it). Seed {}, {} Monte Carlo plants drawn \
         uniformly over the envelope ({} further draws rejected: their combined mount offsets put \
         a dead point of the mount inside the ±32 mm stroke, a plant the model refuses).\n\n\
         {}## Targets (issue 8, CDOB)\n\n",
        if args.exact {
            "**exact sensing** (`--sensing exact`: no noise, no quantisation, the measured \
             velocity; the targets are for realistic sensing)."
        } else {
            "realistic sensing: Gaussian noise 1 µm RMS on y and 0.05 bar RMS on p_L at every \
             controller sample, y then quantised to 1 µm, velocity estimated (not measured)."
        },
        args.duration,
        args.duration,
        rb::STABLE_LIMIT_MM,
        rb::RECOVERY_TIME,
        rb::CHATTER_PCT,
        args.seed,
        args.samples,
        rejected,
        if args.settings.is_empty() {
            String::new()
        } else {
            format!(
                "**Not the bench preset**: set over it (`--set`): {}.\n\n",
                args.settings
                    .iter()
                    .map(|(n, v)| format!("`{n}` = {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    for (ok, what) in &rep.checks {
        let _ = writeln!(text, "* {} {what}", mark(*ok));
    }
    text.push('\n');
    text.push_str(&rep.text);
    text.push_str(&envelope_section());
    let _ = writeln!(
        text,
        "\n{} runs in {wall:.1} s wall ({cpu:.1} s summed over runs, {} threads).",
        runs.len(),
        args.threads
    );
    print!("{text}");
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
    write("report.md", text);
    write("corners.csv", rb::to_csv(fixed));
    write("montecarlo.csv", rb::to_csv(&runs[n_corner_jobs..]));
    println!(
        "wrote {}/{{report.md,corners.csv,montecarlo.csv}}",
        args.out.display()
    );
}

/// The required-voltage column of the per-plant tables.
const REQUIRED_COLUMN: &str = "required max|u| 1 / 2 (V) (time above 10 V)";

/// A per-plant table's header: the `fixed` columns, then one `column` per controller.
fn per_controller_head(fixed: &[&str], column: &str) -> Vec<String> {
    fixed
        .iter()
        .map(|c| c.to_string())
        .chain(KINDS.iter().map(|&k| format!("{}: {column}", k.name())))
        .collect()
}

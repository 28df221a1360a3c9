//! Native closed loop: cases 1 and 2 × every controller × both load models × both presets, and
//! the results table (metrics over t ∈ [1, 10] s; see `eha_lab::sim`; the last four columns are
//! the valve activity of `eha_lab::valve`: u above 50 Hz RMS and peak-to-peak, the voltage the
//! true plant needs, the rail time caused by noise).
//!
//! ```text
//! eha-closed-loop [--rate 10000|1000] [--duration S] [--cases 1,2] [--noise]
//!                 [--velocity measured|estimated] [--derivative difference|dsc]
//!                 [--out DIR] [--series] [--threads N]
//! ```
//!
//! `--out DIR` writes `results.csv` and `results.md` (and, with `--series`, one time-series CSV
//! per run, sampled at 1 kHz). Runs are spread over `--threads` worker threads (default 2).
//! `--derivative` overrides how the backstepping laws obtain α̇ (default: each preset's own);
//! with sensor noise the one-sample difference amplifies the position noise by 1/T_c, and
//! dynamic surface control (`dsc`) is the usable choice.

mod args;

use eha::control::{ControllerConfig, ControllerKind, DerivativeMethod, Preset, VelocitySource};
use eha::plant::LoadModel;
use eha::types::DemandCase;
use eha_lab::sim::{self, ClosedLoopConfig, RunLabel, SensorNoise, TableEntry};
use std::path::PathBuf;
use std::time::Instant;

struct Args {
    rate: f64,
    duration: f64,
    cases: Vec<DemandCase>,
    noise: bool,
    velocity: VelocitySource,
    derivative: Option<DerivativeMethod>,
    out: Option<PathBuf>,
    series: bool,
    threads: usize,
}

const USAGE: &str =
    "usage: eha-closed-loop [--rate 10000|1000] [--duration S] [--cases 1,2] [--noise] \
[--velocity measured|estimated] [--derivative difference|dsc] [--out DIR] [--series] [--threads N]";

fn parse() -> Result<Args, String> {
    let mut a = Args {
        rate: 10_000.0,
        duration: 10.0,
        cases: vec![DemandCase::Case1, DemandCase::Case2],
        noise: false,
        velocity: VelocitySource::Measured,
        derivative: None,
        out: None,
        series: false,
        threads: 2,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| it.next().ok_or_else(|| format!("{name} needs a value"));
        match arg.as_str() {
            "--rate" => {
                a.rate = value("--rate")?
                    .parse()
                    .map_err(|e| format!("--rate: {e}"))?;
                if !(a.rate.is_finite() && a.rate > 0.0) {
                    return Err("--rate must be positive".into());
                }
            }
            "--duration" => a.duration = args::duration(&value("--duration")?)?,
            "--cases" => a.cases = args::cases(&value("--cases")?)?,
            "--noise" => a.noise = true,
            "--velocity" => {
                a.velocity = value("--velocity")?
                    .parse()
                    .map_err(|e| format!("--velocity: {e}"))?
            }
            "--derivative" => {
                a.derivative = Some(
                    value("--derivative")?
                        .parse()
                        .map_err(|e| format!("--derivative: {e}"))?,
                )
            }
            "--out" => a.out = Some(PathBuf::from(value("--out")?)),
            "--series" => a.series = true,
            "--threads" => a.threads = args::threads(&value("--threads")?)?,
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument {other:?}\n{USAGE}")),
        }
    }
    Ok(a)
}

fn main() {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let mut jobs = Vec::new();
    for &case in &args.cases {
        for load in [LoadModel::Paper, LoadModel::Coupled] {
            for preset in [Preset::Paper, Preset::CoupledArm] {
                for &kind in ControllerKind::ALL {
                    let mut ctrl = ControllerConfig::new(kind, preset);
                    ctrl.velocity_source = args.velocity;
                    if let Some(d) = args.derivative {
                        ctrl.derivative_method = d;
                    }
                    let mut cfg = ClosedLoopConfig::new(case, load, ctrl);
                    cfg.control_rate = args.rate;
                    cfg.duration = args.duration;
                    cfg.noise = args.noise.then(SensorNoise::default);
                    if args.series {
                        cfg.record_every = ((args.rate / 1000.0).round() as usize).max(1);
                    }
                    jobs.push(cfg);
                }
            }
        }
    }
    let started = Instant::now();
    let done = sim::run_parallel(jobs.len(), args.threads, |k| {
        let cfg = &jobs[k];
        TableEntry {
            label: RunLabel::of(cfg),
            result: sim::run(cfg),
        }
    });
    let cpu: f64 = done.iter().map(|d| d.1).sum();
    let entries: Vec<TableEntry> = done.into_iter().map(|d| d.0).collect();
    print!("{}", sim::format_terminal(&entries));
    println!(
        "{} runs of {} s at {} Hz in {:.1} s wall ({:.1} s summed over runs, {} threads)",
        entries.len(),
        args.duration,
        args.rate,
        started.elapsed().as_secs_f64(),
        cpu,
        args.threads
    );
    for e in &entries {
        if let Ok(r) = &e.result {
            for w in &r.warnings {
                println!(
                    "warning [{} {} {} {}]: {w}",
                    e.label.case, e.label.controller, e.label.preset, e.label.load_model
                );
            }
        }
    }
    if let Some(dir) = &args.out {
        let write = |name: &str, text: String| {
            let p = dir.join(name);
            if let Err(e) = std::fs::write(&p, text) {
                eprintln!("cannot write {}: {e}", p.display());
                std::process::exit(1);
            }
        };
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("cannot create {}: {e}", dir.display());
            std::process::exit(1);
        }
        write("results.csv", sim::format_csv(&entries));
        write("results.md", sim::format_markdown(&entries));
        for e in &entries {
            if let Ok(r) = &e.result {
                if let Some(s) = &r.series {
                    let l = &e.label;
                    let name = format!(
                        "series_{}_{}_{}_{}_{}Hz.csv",
                        l.case, l.controller, l.preset, l.load_model, l.rate_hz
                    );
                    write(&name, s.to_csv());
                }
            }
        }
    }
    if entries.iter().any(|e| e.result.is_err()) {
        std::process::exit(3);
    }
}

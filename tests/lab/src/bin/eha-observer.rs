//! The coupled observer under noise-limited bandwidth (issue 8, item 4): HDOB, CDOB and both on
//! the full 2×2 inertia, swept over the observer gain, on the native closed loop (see
//! `eha_lab::observer_study`).
//!
//! ```text
//! eha-observer [--kd 30,60,100,200,300] [--cases 1,2] [--rates 10000,1000] [--duration S]
//!              [--sensing realistic|ideal] [--variants hdob,cdob,...]
//!              [--corners | --monte-carlo N] [--threads N] [--out DIR]
//! ```
//!
//! Prints, and writes to `DIR/observer.md` and `DIR/observer.csv` (default `target/observer`),
//! per case, rate, gain and variant: RMS(δ̂ − δ) and RMS(d̂ − d) (m/s²), max|e| (mm) and the
//! saturated share per actuator, and each variant's RMS(δ̂ − δ) relative to the HDOB's at the
//! same gain. Metrics on t ∈ [1, duration] s (default 10 s). Exit code 2 on bad arguments, 1 if a
//! run fails or the output cannot be written.

mod args;

use eha::types::DemandCase;
use eha_lab::observer_study::{self as study, ObserverVariant, Sensing};
use eha_lab::robustness::{self as rb, Perturbation};
use eha_lab::sim::{self, RunResult};
use std::fmt::Write as _;
use std::path::PathBuf;

struct Args {
    kd: Vec<f64>,
    cases: Vec<DemandCase>,
    rates: Vec<f64>,
    duration: f64,
    threads: usize,
    out: PathBuf,
    sensing: Sensing,
    variants: Vec<ObserverVariant>,
    corners: bool,
    monte_carlo: usize,
}

const USAGE: &str = "usage: eha-observer [--kd 30,60,100,200,300] [--cases 1,2] \
[--rates 10000,1000] [--duration S] [--sensing realistic|ideal] [--variants hdob,cdob,...] \
[--corners | --monte-carlo N] [--threads N] [--out DIR]";

fn parse() -> Result<Args, String> {
    let mut a = Args {
        kd: vec![30.0, 60.0, 100.0, 200.0, 300.0],
        cases: vec![DemandCase::Case1, DemandCase::Case2],
        rates: vec![10_000.0, 1_000.0],
        duration: 10.0,
        threads: 2,
        out: PathBuf::from("target/observer"),
        sensing: Sensing::Realistic,
        variants: ObserverVariant::ALL.to_vec(),
        corners: false,
        monte_carlo: 0,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| it.next().ok_or_else(|| format!("{name} needs a value"));
        match arg.as_str() {
            "--kd" => a.kd = args::positive_list("--kd", &value("--kd")?)?,
            "--rates" => a.rates = args::positive_list("--rates", &value("--rates")?)?,
            "--cases" => a.cases = args::cases(&value("--cases")?)?,
            "--duration" => a.duration = args::duration(&value("--duration")?)?,
            "--threads" => a.threads = args::threads(&value("--threads")?)?,
            "--out" => a.out = PathBuf::from(value("--out")?),
            "--corners" => a.corners = true,
            "--monte-carlo" => {
                a.monte_carlo = value("--monte-carlo")?
                    .parse()
                    .map_err(|e| format!("--monte-carlo: {e}"))?
            }
            "--variants" => {
                a.variants = value("--variants")?
                    .split(',')
                    .map(|v| {
                        ObserverVariant::from_key(v.trim())
                            .ok_or_else(|| format!("--variants: unknown {v:?}"))
                    })
                    .collect::<Result<_, _>>()?
            }
            "--sensing" => {
                a.sensing = match value("--sensing")?.as_str() {
                    "realistic" => Sensing::Realistic,
                    "ideal" => Sensing::Ideal,
                    other => return Err(format!("--sensing: {other:?} (realistic or ideal)")),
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

struct Job {
    case: DemandCase,
    rate: f64,
    kd: f64,
    variant: ObserverVariant,
    plant: usize,
}

/// One run's result, or why it failed.
type Outcome = Result<RunResult, String>;

fn main() {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("eha-observer: {e}");
            std::process::exit(2);
        }
    };
    let t0 = std::time::Instant::now();
    let plants: Vec<(String, Perturbation)> = if args.monte_carlo > 0 {
        rb::monte_carlo(args.monte_carlo, rb::MONTE_CARLO_SEED)
            .0
            .into_iter()
            .enumerate()
            .map(|(i, p)| (format!("mc{i}"), p))
            .collect()
    } else if args.corners {
        rb::corners()
    } else {
        vec![("nominal".to_string(), rb::nominal())]
    };
    let mut jobs = Vec::new();
    for &case in &args.cases {
        for &rate in &args.rates {
            for &kd in &args.kd {
                for &variant in &args.variants {
                    for plant in 0..plants.len() {
                        jobs.push(Job {
                            case,
                            rate,
                            kd,
                            variant,
                            plant,
                        });
                    }
                }
            }
        }
    }
    let results: Vec<Outcome> = sim::run_parallel(jobs.len(), args.threads, |k| {
        let j = &jobs[k];
        let cfg = study::config(
            j.variant,
            j.kd,
            j.case,
            j.rate,
            args.duration,
            args.sensing,
            &plants[j.plant].1,
        )?;
        sim::run(&cfg).map_err(|e| e.to_string())
    })
    .into_iter()
    .map(|(r, _)| r)
    .collect();
    let sensing = match args.sensing {
        Sensing::Realistic => "realistic",
        Sensing::Ideal => "ideal",
    };
    let command = format!(
        "eha-observer --kd {} --variants {} --duration {} --sensing {}{}",
        args.kd
            .iter()
            .map(|k| k.to_string())
            .collect::<Vec<_>>()
            .join(","),
        args.variants
            .iter()
            .map(|v| v.key())
            .collect::<Vec<_>>()
            .join(","),
        args.duration,
        sensing,
        if args.monte_carlo > 0 {
            format!(" --monte-carlo {}", args.monte_carlo)
        } else if args.corners {
            " --corners".to_string()
        } else {
            String::new()
        },
    );
    let md = if args.corners || args.monte_carlo > 0 {
        envelope_table(&command, &jobs, &results, &plants, args.duration)
    } else {
        nominal_table(&command, &jobs, &results, args.duration)
    };
    let mut csv = String::from(
        "case,rate_hz,kd,observer,plant,actuator,rms_model_observer_error,rms_observer_error,max_error_mm,rms_error_mm,saturated_pct,max_voltage,stop_contact_samples,hf_rms_voltage,hf_pp_voltage,noise_rail_pct\n",
    );
    let mut failed = false;
    for (j, r) in jobs.iter().zip(&results) {
        match r {
            Ok(r) => {
                for (i, a) in r.metrics.iter().enumerate() {
                    let _ = writeln!(
                        csv,
                        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                        j.case.name(),
                        j.rate,
                        j.kd,
                        j.variant.name(),
                        plants[j.plant].0,
                        i + 1,
                        a.rms_model_observer_error,
                        a.rms_observer_error,
                        a.max_error_mm,
                        a.rms_error_mm,
                        a.saturated_pct,
                        a.max_voltage,
                        a.stop_contact_samples,
                        a.hf_rms_voltage,
                        a.hf_pp_voltage,
                        if a.noise_rail_pct.is_nan() {
                            String::new()
                        } else {
                            a.noise_rail_pct.to_string()
                        }
                    );
                }
            }
            Err(e) => {
                eprintln!(
                    "eha-observer: {} {} Hz Kd {} {} {}: {e}",
                    j.case.name(),
                    j.rate,
                    j.kd,
                    j.variant.name(),
                    plants[j.plant].0
                );
                failed = true;
            }
        }
    }
    print!("{md}");
    println!(
        "\n{} runs in {:.1} s wall",
        jobs.len(),
        t0.elapsed().as_secs_f64()
    );
    let written = std::fs::create_dir_all(&args.out)
        .and_then(|_| std::fs::write(args.out.join("observer.md"), &md))
        .and_then(|_| std::fs::write(args.out.join("observer.csv"), &csv));
    if let Err(e) = written {
        eprintln!("eha-observer: cannot write {}: {e}", args.out.display());
        std::process::exit(1);
    }
    if failed {
        std::process::exit(1);
    }
}

/// The nominal plant's table: one row per run, each variant against the HDOB at the same gain.
fn nominal_table(command: &str, jobs: &[Job], results: &[Outcome], duration: f64) -> String {
    let mut md = format!(
        "# Observer error on the nominal coupled plant (bench preset)\n\n\
         `{command}`: {} runs. Per actuator (shoulder / elbow): RMS(δ̂ − δ) of the observer's \
         own estimate per design mass, its change against the HDOB's at the same gain and case \
         and rate, RMS(d̂ − d) in the plant's convention d = F_L/m_i, max|e| and the share of \
         samples saturated; the valve command's RMS above 50 Hz (`eha_lab::valve`). Metrics on \
         t ∈ [1, {duration}] s.\n\n\
         | case | rate (Hz) | Kd (1/s) | observer | RMS(δ̂−δ) (m/s²) | vs HDOB | RMS(d̂−d) (m/s²) | max\\|e\\| (mm) | sat (%) | u >50 Hz RMS (V) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        jobs.len(),
    );
    let mut hdob: Option<(DemandCase, f64, f64, [f64; 2])> = None;
    for (j, r) in jobs.iter().zip(results) {
        let Ok(r) = r else {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | failed | | | | | |",
                j.case.name(),
                j.rate,
                j.kd,
                j.variant.name()
            );
            continue;
        };
        let m = &r.metrics;
        let dm = [m[0].rms_model_observer_error, m[1].rms_model_observer_error];
        if j.variant == ObserverVariant::Hdob {
            hdob = Some((j.case, j.rate, j.kd, dm));
        }
        let rel = match hdob {
            Some((c, rate, kd, h)) if c == j.case && rate == j.rate && kd == j.kd => {
                format!("{:+.1} / {:+.1} %", pct(dm[0], h[0]), pct(dm[1], h[1]))
            }
            _ => "—".to_string(),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.4} / {:.4} | {} | {:.3} / {:.3} | {:.4} / {:.4} | {:.2} / {:.2} | {:.3} / {:.3} |",
            j.case.name(),
            j.rate,
            j.kd,
            j.variant.name(),
            dm[0],
            dm[1],
            rel,
            m[0].rms_observer_error,
            m[1].rms_observer_error,
            m[0].max_error_mm,
            m[1].max_error_mm,
            m[0].saturated_pct,
            m[1].saturated_pct,
            m[0].hf_rms_voltage,
            m[1].hf_rms_voltage,
        );
    }
    md
}

/// The envelope's table: per case, rate, gain and variant, the worst, 95th percentile and median
/// over the plants (corners or Monte Carlo).
fn envelope_table(
    command: &str,
    jobs: &[Job],
    results: &[Outcome],
    plants: &[(String, Perturbation)],
    duration: f64,
) -> String {
    let mut md = format!(
        "# Observer structures over the robustness envelope (bench preset)\n\n\
         `{command}`: {} runs ({} plants each). Over the plants, of the larger of the two \
         actuators: max|e| worst (and its plant), 95th percentile and median; worst share of \
         samples saturated; worst RMS(δ̂ − δ); runs with max|e| ≥ {} mm (unstable) and with \
         end-stop contact. Metrics on t ∈ [1, {duration}] s.\n\n\
         | case | rate (Hz) | Kd (1/s) | observer | worst max\\|e\\| (mm) | at | p95 (mm) | median (mm) | worst sat (%) | worst RMS(δ̂−δ) (m/s²) | unstable | end stop |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
        jobs.len(),
        plants.len(),
        rb::STABLE_LIMIT_MM,
    );
    let mut k = 0;
    while k < jobs.len() {
        let group = &jobs[k..k + plants.len()];
        let outcomes = &results[k..k + plants.len()];
        k += plants.len();
        let (mut worst_e, mut at, mut worst_sat, mut worst_dm) = (0.0f64, "", 0.0f64, 0.0f64);
        let (mut unstable, mut stops) = (0, 0);
        let mut errors = Vec::with_capacity(group.len());
        for (j, r) in group.iter().zip(outcomes) {
            let (e, sat, dm, stop) = match r {
                Ok(r) => {
                    let m = &r.metrics;
                    (
                        m[0].max_error_mm.max(m[1].max_error_mm),
                        m[0].saturated_pct.max(m[1].saturated_pct),
                        m[0].rms_model_observer_error
                            .max(m[1].rms_model_observer_error),
                        m.iter().any(|a| a.stop_contact_samples > 0),
                    )
                }
                Err(_) => (f64::INFINITY, 100.0, f64::INFINITY, true),
            };
            errors.push(e);
            if e > worst_e {
                worst_e = e;
                at = &plants[j.plant].0;
            }
            worst_sat = worst_sat.max(sat);
            worst_dm = worst_dm.max(dm);
            unstable += usize::from(e >= rb::STABLE_LIMIT_MM);
            stops += usize::from(stop);
        }
        let j = &group[0];
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.4} | {} | {:.4} | {:.4} | {:.2} | {:.4} | {} | {} |",
            j.case.name(),
            j.rate,
            j.kd,
            j.variant.name(),
            worst_e,
            at,
            rb::quantile(&errors, 0.95),
            rb::quantile(&errors, 0.5),
            worst_sat,
            worst_dm,
            unstable,
            stops
        );
    }
    md
}

/// (x/reference − 1) in percent.
fn pct(x: f64, reference: f64) -> f64 {
    100.0 * (x / reference - 1.0)
}

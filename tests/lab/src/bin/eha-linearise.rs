//! The sampled closed loop linearised along a noise-free run: which mode limit-cycles, and where.
//!
//! ```text
//! cargo run --release -p eha-lab --bin eha-linearise -- [LABEL] [--rate HZ] [--measured] [NAME=VALUE ...]
//! ```
//!
//! LABEL is a plant of the robustness study (`nominal`, a corner such as `rated_flow_low`, or
//! `mcK` of the 200 Monte Carlo draws of `eha-robustness`); CDOB with the `bench` preset, case 2,
//! exact sensing, `NAME=VALUE` overriding controller parameters (the FMU's names),
//! `--measured` for `velocity_source = measured`. At t = 2.00, 2.05, …, 3.30 s (one period of
//! the shoulder's 0.8 Hz demand) the one-sample map `x[k+1] = F(x[k])` of the whole loop (plant
//! and controller states, `save_state`) is differentiated by central differences, each state
//! perturbed by 1e-6 of its size, in coordinates scaled by that size (balanced, so that the
//! eigenvalues are computed accurately); the eigenvalues λ give s = ln(λ)/h. Printed per
//! instant: the shoulder's true reflected mass against the controller's design mass, and the
//! least damped modes (Re s in 1/s, frequency); last line: the most unstable one. The valve rail
//! is lifted in the controller (u_max = 1000 V); the plant keeps its 10 V, so a saturated sample
//! would show as a lost input (none on the runs this was written for, which need ≤ 8.6 V).
//! Exit code 2 on bad arguments.

mod args;

use eha::control::{AnyController, Controller, ControllerConfig, ControllerKind, VelocitySource};
use eha::plant::Plant;
use eha::types::{restore_state, save_state, DemandCase};
use eha_lab::robustness as rb;
use eha_lab::robustness::Perturbation;
use nalgebra::DMatrix;

/// Relative size of each state's perturbation (and its scale, floored at 1e-4 times it).
const EPS: f64 = 1e-6;

const USAGE: &str = "usage: eha-linearise [LABEL] [--rate HZ] [--measured] [NAME=VALUE ...]\n  \
LABEL: nominal (default), a corner of eha-robustness (e.g. rated_flow_low) or mcK (K < 1000);\n  \
NAME=VALUE: a Real controller parameter by its FMU name";

struct Args {
    label: String,
    plant: Perturbation,
    rate: f64,
    measured: bool,
    overrides: Vec<(String, f64)>,
}

fn parse() -> Result<Args, String> {
    let mut label = "nominal".to_string();
    let mut rate = 10_000.0;
    let mut measured = false;
    let mut overrides = Vec::new();
    let mut argv = std::env::args().skip(1);
    while let Some(a) = argv.next() {
        match a.as_str() {
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            "--rate" => {
                let v = argv.next().ok_or("--rate needs a value (Hz)")?;
                rate = match args::positive_list("--rate", &v)?.as_slice() {
                    [r] => *r,
                    _ => return Err("--rate takes one rate (Hz)".into()),
                };
            }
            "--measured" => measured = true,
            _ if a.contains('=') => {
                let (name, value) = a.split_once('=').unwrap_or_default();
                if ControllerConfig::parameter(name).is_none() {
                    return Err(format!("{name}: not a Real parameter of the controller"));
                }
                let value: f64 = value.parse().map_err(|e| format!("{name}: {e}"))?;
                overrides.push((name.to_string(), value));
            }
            _ if a.starts_with('-') => return Err(format!("unknown option {a}\n{USAGE}")),
            _ => label = a,
        }
    }
    let plant = if label == "nominal" {
        rb::nominal()
    } else if let Some(k) = label.strip_prefix("mc") {
        let k: usize = k
            .parse()
            .ok()
            .filter(|&k| k < 1000)
            .ok_or_else(|| format!("{label}: mcK with K a number below 1000"))?;
        rb::monte_carlo(k + 1, rb::MONTE_CARLO_SEED)
            .0
            .swap_remove(k)
    } else {
        rb::corners()
            .into_iter()
            .find(|(l, _)| *l == label)
            .ok_or_else(|| format!("no plant {label:?}\n{USAGE}"))?
            .1
    };
    Ok(Args {
        label,
        plant,
        rate,
        measured,
        overrides,
    })
}

fn fail(message: &str) -> ! {
    eprintln!("eha-linearise: {message}");
    std::process::exit(2)
}

fn main() {
    let Args {
        label,
        plant: p,
        rate,
        measured,
        overrides,
    } = match parse() {
        Ok(a) => a,
        Err(e) => fail(&e),
    };
    let case = DemandCase::Case2;
    let mut cfg = rb::config(ControllerKind::CdobBackstepping, case, rate, &p, 1, 10.0)
        .unwrap_or_else(|e| fail(&e.to_string()));
    cfg.controller.u_max = 1e3;
    if measured {
        cfg.controller.velocity_source = VelocitySource::Measured;
    }
    for (name, value) in &overrides {
        if let Some(spec) = ControllerConfig::parameter(name) {
            (spec.set)(&mut cfg.controller, *value);
        }
    }
    let mut plant = Plant::new(cfg.plant).unwrap_or_else(|e| fail(&e.to_string()));
    let mut ctrl = AnyController::new(&cfg.controller).unwrap_or_else(|e| fail(&e.to_string()));
    let h = 1.0 / rate;
    let instants: Vec<usize> = (0..27)
        .map(|k| ((2.0 + 0.05 * k as f64) * rate).round() as usize)
        .collect();
    let mut worst = (f64::NEG_INFINITY, 0.0, 0.0);
    for k in 0..=*instants.last().unwrap() {
        let t = k as f64 * h;
        let demand = case.demand(t, eha::params::table1::STROKE);
        if instants.contains(&k) {
            let modes = modes(&plant, &ctrl, h, &demand);
            let o = plant.outputs().measurement;
            let n = plant.reflected_inertia(o.position);
            let m = ctrl.backstepping().unwrap().diagnostics().model_mass;
            let top: Vec<String> = modes
                .iter()
                .take(3)
                .map(|(re, f)| format!("Re s {re:7.1} 1/s at {f:5.1} Hz"))
                .collect();
            println!(
                "t = {t:.2} s, y1 = {:6.2} mm, shoulder mass true {:5.1} / design {:5.1} kg: {}",
                o.position[0] * 1e3,
                n[(0, 0)] + cfg.plant.rod_mass[0],
                m[0],
                top.join(", ")
            );
            if modes[0].0 > worst.0 {
                worst = (modes[0].0, modes[0].1, t);
            }
        }
        let u = ctrl.step(h, &plant.outputs().measurement, &demand);
        plant.step(u.voltage, &demand, h).unwrap();
    }
    println!(
        "{label} at {rate} Hz: most unstable mode Re s = {:.1} 1/s at {:.1} Hz (t = {:.2} s)",
        worst.0, worst.1, worst.2
    );
}

/// The modes (Re s in 1/s, frequency in Hz) of the loop's one-sample map at the current state,
/// least damped first, without the integrators of time and sample counts (λ = 1).
fn modes(
    plant: &Plant,
    ctrl: &AnyController,
    h: f64,
    demand: &eha::types::Demand,
) -> Vec<(f64, f64)> {
    let (mut plant, mut ctrl) = (plant.clone(), ctrl.clone());
    let x0: Vec<f64> = save_state(&mut plant)
        .into_iter()
        .chain(save_state(&mut ctrl))
        .collect();
    let np = save_state(&mut plant).len();
    let n = x0.len();
    let scale: Vec<f64> = x0.iter().map(|x| EPS * (x.abs() + 1e-4)).collect();
    let mut map = |x: &[f64]| -> Vec<f64> {
        restore_state(&mut plant, &x[..np]).unwrap();
        restore_state(&mut ctrl, &x[np..]).unwrap();
        let u = ctrl.step(h, &plant.outputs().measurement, demand);
        plant.step(u.voltage, demand, h).unwrap();
        let mut y = save_state(&mut plant);
        y.extend(save_state(&mut ctrl));
        y
    };
    let mut j = DMatrix::<f64>::zeros(n, n);
    for c in 0..n {
        let mut xp = x0.clone();
        xp[c] += scale[c];
        let fp = map(&xp);
        let mut xm = x0.clone();
        xm[c] -= scale[c];
        let fm = map(&xm);
        for r in 0..n {
            j[(r, c)] = (fp[r] - fm[r]) / (2.0 * scale[r]);
        }
    }
    let mut modes: Vec<(f64, f64)> = j
        .complex_eigenvalues()
        .iter()
        .filter(|l| (l.re - 1.0).abs() > 1e-9 || l.im.abs() > 1e-9)
        .filter(|l| l.norm() > 0.0)
        .map(|l| {
            let s = l.ln() / h;
            (s.re, s.im.abs() / (2.0 * std::f64::consts::PI))
        })
        .collect();
    modes.sort_by(|a, b| b.0.total_cmp(&a.0));
    modes.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6);
    modes
}

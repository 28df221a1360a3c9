//! The H∞ controller's Tustin discretisation (eq. 50) against the continuous transfer function.

use eha::control::hinf::{HinfFilter, HinfGains, RobustHinf};
use eha::control::Controller;
use eha::types::{Demand, Measurement, Vec2};

fn paper_filter() -> HinfFilter {
    let (n, d) = HinfGains::default().continuous_polynomials();
    HinfFilter::from_transfer_function(n, d).unwrap()
}

/// |H_d(e^{jωh})| within 1 % and its phase within 1° of H(jω) for ω ≤ 0.1·Nyquist.
#[test]
fn discrete_frequency_response_matches_continuous_below_nyquist() {
    let f = paper_filter();
    for &dt in &[1e-3, 1e-4] {
        let nyquist = std::f64::consts::PI / dt;
        let (mut worst_mag, mut worst_ph) = (0.0f64, 0.0f64);
        let n = 400;
        for k in 0..=n {
            // 1e-3 rad/s … 0.1·Nyquist, log-spaced.
            let w = 1e-3 * (0.1 * nyquist / 1e-3).powf(k as f64 / n as f64);
            let hc = f.continuous_response(w);
            let hd = f.discrete_response(w, dt).unwrap();
            let mag = (hd.norm() / hc.norm() - 1.0).abs();
            let ph = (hd / hc).arg().to_degrees().abs();
            worst_mag = worst_mag.max(mag);
            worst_ph = worst_ph.max(ph);
        }
        println!(
            "dt={dt}: worst magnitude error {:.3e}, worst phase error {:.3e} deg",
            worst_mag, worst_ph
        );
        assert!(worst_mag < 0.01, "dt={dt}: magnitude error {worst_mag}");
        assert!(worst_ph < 1.0, "dt={dt}: phase error {worst_ph} deg");
    }
}

/// Controllable-canonical continuous realisation of N/D, integrated with RK4 at a fine step:
/// an independent reference (no root finding, no cascade).
fn continuous_step_reference(
    num: [f64; 5],
    den: [f64; 5],
    e: f64,
    t_end: f64,
    h: f64,
) -> Vec<(f64, f64)> {
    let lead = den[4];
    let a: Vec<f64> = den[..4].iter().map(|x| x / lead).collect();
    let b: Vec<f64> = num.iter().map(|x| x / lead).collect();
    let d = b[4];
    let c: Vec<f64> = (0..4).map(|k| b[k] - d * a[k]).collect();
    let f = |x: &[f64; 4]| -> [f64; 4] {
        [
            x[1],
            x[2],
            x[3],
            e - (0..4).map(|k| a[k] * x[k]).sum::<f64>(),
        ]
    };
    let mut x = [0.0; 4];
    let mut out = Vec::new();
    let steps = (t_end / h).round() as usize;
    let y = |x: &[f64; 4]| (0..4).map(|k| c[k] * x[k]).sum::<f64>() + d * e;
    out.push((0.0, y(&x)));
    for i in 1..=steps {
        let k1 = f(&x);
        let x2: [f64; 4] = std::array::from_fn(|j| x[j] + 0.5 * h * k1[j]);
        let k2 = f(&x2);
        let x3: [f64; 4] = std::array::from_fn(|j| x[j] + 0.5 * h * k2[j]);
        let k3 = f(&x3);
        let x4: [f64; 4] = std::array::from_fn(|j| x[j] + h * k3[j]);
        let k4 = f(&x4);
        for j in 0..4 {
            x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        out.push((i as f64 * h, y(&x)));
    }
    out
}

#[test]
fn step_response_matches_fine_continuous_reference() {
    let (num, den) = HinfGains::default().continuous_polynomials();
    let e = 1e-3; // 1 mm error step
    let h_ref = 1e-5;
    let t_end = 3.0;
    let reference = continuous_step_reference(num, den, e, t_end, h_ref);
    let umax = reference.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    for &dt in &[1e-3, 1e-4] {
        let mut f = paper_filter();
        let stride = (dt / h_ref).round() as usize;
        let mut worst = 0.0f64;
        for k in 0..=((t_end / dt).round() as usize) {
            let u = f.step(dt, e);
            let r = reference[k * stride].1;
            worst = worst.max((u - r).abs());
        }
        println!(
            "dt={dt}: step response max deviation {:.3e} V of max {:.3} V",
            worst, umax
        );
        assert!(
            worst < 1e-3 * umax,
            "dt={dt}: deviation {worst} V (max |u| {umax} V)"
        );
    }
}

/// The controller re-discretises when the period changes and then behaves like a fresh one.
#[test]
fn rediscretises_when_dt_changes() {
    let mut a = RobustHinf::new(HinfGains::default(), 10.0).unwrap();
    let mut b = RobustHinf::new(HinfGains::default(), 10.0).unwrap();
    let m = Measurement::default();
    let d = Demand {
        position: Vec2::new(2e-3, -1e-3),
        ..Default::default()
    };
    // `a` first runs at 1 kHz, is reset, then runs at 10 kHz; `b` only ever at 10 kHz.
    for _ in 0..50 {
        a.step(1e-3, &m, &d);
    }
    a.reset();
    for _ in 0..500 {
        let ua = a.step(1e-4, &m, &d);
        let ub = b.step(1e-4, &m, &d);
        // Exact: both discretise the same coefficients at the same period with the same code.
        assert_eq!(ua.voltage, ub.voltage);
        assert_eq!(ua.disturbance_estimate, Vec2::zeros());
    }
}

/// The paper's coefficients read as printed give a different (and, in closed loop, unstable)
/// controller: a check that the reading switch really changes the transfer function.
#[test]
fn printed_reading_differs() {
    let (n, d) = HinfGains::as_printed().continuous_polynomials();
    let p = HinfFilter::from_transfer_function(n, d).unwrap();
    let a = paper_filter();
    // DC gains: ascending 0.032/1 V/mm, printed 3.5/37.8 V/mm.
    assert!((a.continuous_response(1e-9).re - 32.0).abs() < 1e-6);
    assert!((p.continuous_response(1e-9).re - 3500.0 / 37.8).abs() < 1e-6);
}

/// Closed loop with the crate's plant (case 1, 10 kHz) over `t_end` through `eha::sim::run_with`:
/// returns (max|e| over t ≥ 1 s (m), saturated fraction over both actuators).
fn closed_loop(gains: HinfGains, load: eha::plant::LoadModel, t_end: f64) -> (f64, f64) {
    let m = closed_loop_case(gains, load, eha::types::DemandCase::Case1, t_end);
    (
        m[0].max_error_mm.max(m[1].max_error_mm) * 1e-3,
        0.5 * (m[0].saturated_pct + m[1].saturated_pct) * 1e-2,
    )
}

/// The metrics of `gains` in closed loop on `load`, `case`, 10 kHz, over `t_end` (s).
fn closed_loop_case(
    gains: HinfGains,
    load: eha::plant::LoadModel,
    case: eha::types::DemandCase,
    t_end: f64,
) -> [eha::sim::ActuatorMetrics; 2] {
    use eha::control::ControllerConfig;
    use eha::sim::{run_with, ClosedLoopConfig};
    let mut cfg = ClosedLoopConfig::new(case, load, ControllerConfig::default());
    cfg.duration = t_end;
    let mut c = RobustHinf::new(gains, 10.0).unwrap();
    run_with(&cfg, &mut c).unwrap().metrics
}

/// The synthesised controller (issue 8 item 7, `build/hinf/synthesise.py`) on the coupled arm
/// reaches the paper's levels where the printed one does not: over 10 s (`eha-closed-loop`)
/// 1.41 / 1.56 mm in case 1 (paper ~1 mm) and 3.79 / 3.23 mm in case 2 (paper ~5 mm), no
/// saturation, no end stop, against 5.0 / 2.7 mm and 11.7 / 6.2 mm with the end stop for the
/// printed coefficients. Checked here over 3 s (metrics on [1, 3] s).
#[test]
fn the_synthesised_controller_reaches_the_papers_levels_on_the_coupled_arm() {
    use eha::plant::LoadModel;
    use eha::types::DemandCase;
    for (case, limit_mm) in [(DemandCase::Case1, 2.0), (DemandCase::Case2, 5.0)] {
        let syn = closed_loop_case(HinfGains::synthesised(), LoadModel::Coupled, case, 3.0);
        let printed = closed_loop_case(HinfGains::default(), LoadModel::Coupled, case, 3.0);
        let worst = |m: &[eha::sim::ActuatorMetrics; 2]| m[0].max_error_mm.max(m[1].max_error_mm);
        println!(
            "{}: synthesised {:.3} mm, printed {:.3} mm",
            case.name(),
            worst(&syn),
            worst(&printed)
        );
        assert!(worst(&syn) <= limit_mm, "{case:?}: {syn:?}");
        assert!(worst(&printed) > 1.5 * worst(&syn), "{case:?}: {printed:?}");
        for m in &syn {
            assert_eq!(m.saturated_pct, 0.0, "{case:?}: {m:?}");
            assert_eq!(m.stop_contact_samples, 0, "{case:?}: {m:?}");
        }
    }
    assert_eq!(HinfGains::coupled_arm(), HinfGains::synthesised());
}

/// The adopted reading tracks case 1 to a few millimetres (measured over 10 s: 5.05 mm on the
/// shoulder, of which 2.5 mm is a mean sag under gravity and leakage that the controller's
/// 0.032 V/mm DC gain cannot remove; 2.65 mm on the elbow); the printed reading is ~3x worse
/// (14–15 mm: its closed-loop pole at +0.5…0.9 rad/s grows until the valve nonlinearity
/// bounds it). Same numbers, to 1 %, on the coupled arm (5.02 / 2.67 mm).
#[test]
fn closed_loop_readings_on_paper_load_model() {
    use eha::plant::LoadModel;
    let (asc, sat) = closed_loop(HinfGains::default(), LoadModel::Paper, 6.0);
    let (printed, _) = closed_loop(HinfGains::as_printed(), LoadModel::Paper, 6.0);
    println!(
        "H-infinity case 1, paper load: ascending {asc:.3e} m (sat {sat}), printed {printed:.3e} m"
    );
    assert!(asc > 1e-3 && asc < 7e-3, "{asc}");
    assert_eq!(sat, 0.0);
    assert!(printed > 2.0 * asc, "{printed} vs {asc}");
}

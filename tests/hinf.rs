//! The H∞ controller's Tustin discretisation (eq. 50) against the continuous transfer function.
//! Its closed loops on the crate's plant are the lab's (`tests/lab/tests/hinf_closed_loop.rs`).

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

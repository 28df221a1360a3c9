//! Issue 8, item 4 as assertions, on short horizons (metrics on t ∈ [1, 3] s; the sweeps over the
//! observer gain, both cases and both rates, the corners and the Monte Carlo are `eha-observer`):
//! the observer's structure under realistic sensing (1 µm / 0.05 bar RMS noise, 1 µm quantum,
//! velocity estimated) on the nominal coupled plant, bench preset, case 2, 10 kHz.
//!
//! What the measurement showed, and these tests hold: the cross gain of the CDOB does not lower the
//! observer error; the off-diagonal inertia alone (`observer_coupling`, the coupling `N_12·ẍ_j` on
//! the other actuator's estimated acceleration) lowers it by far less than 30 %; the observer on
//! the nominal arm model (`observer_coupling` + `observer_bias`: the 2×2 inertia and the gravity,
//! Coriolis and centrifugal forces) lowers it by more than 30 % at a bandwidth noise allows, and
//! tracks at least as well; and in the plant's convention d = F_L/m_i the error stays at the
//! pressure-noise floor A_p·σ_p/m_i whatever the observer.

use eha::params::{ArmParams, HydraulicParams};
use eha::types::DemandCase;
use eha_lab::observer_study::{self as study, ObserverVariant, Sensing};
use eha_lab::robustness as rb;
use eha_lab::sim::{self, RunResult};

const SHORT: f64 = 3.0;

fn run(variant: ObserverVariant, kd: f64, sensing: Sensing) -> RunResult {
    let cfg = study::config(
        variant,
        kd,
        DemandCase::Case2,
        10_000.0,
        SHORT,
        sensing,
        &rb::nominal(),
    )
    .unwrap();
    sim::run(&cfg).unwrap()
}

/// RMS(δ̂ − δ) per actuator (m/s²).
fn model_error(r: &RunResult) -> [f64; 2] {
    r.metrics.map(|m| m.rms_model_observer_error)
}

fn max_error(r: &RunResult) -> [f64; 2] {
    r.metrics.map(|m| m.max_error_mm)
}

/// The ordering under realistic sensing at Kd = 100 1/s (the 10 s figures are in
/// `target/observer/observer.md`, written by `eha-observer`).
#[test]
fn the_arm_model_observer_beats_the_decoupled_one_under_noise() {
    let kd = 100.0;
    let hdob = run(ObserverVariant::Hdob, kd, Sensing::Realistic);
    let cdob = run(ObserverVariant::Cdob, kd, Sensing::Realistic);
    let coupling = run(ObserverVariant::HdobCoupling, kd, Sensing::Realistic);
    let arm = run(ObserverVariant::CdobArm, kd, Sensing::Realistic);
    let (h, c, o, a) = (
        model_error(&hdob),
        model_error(&cdob),
        model_error(&coupling),
        model_error(&arm),
    );
    for i in 0..2 {
        let msg = format!(
            "actuator {}: HDOB {h:?}, CDOB {c:?}, coupling {o:?}, arm {a:?}",
            i + 1
        );
        // The cross gain: no gain worth the name (measured +21 / −2 % over this horizon).
        assert!(c[i] > 0.9 * h[i], "{msg}");
        // The off-diagonal inertia alone: short of the 30 % target (measured −5 / −15 % over
        // this horizon).
        assert!(o[i] > 0.7 * h[i], "{msg}");
        // The arm model: the target, ≥ 30 % lower (measured −47 / −68 %).
        assert!(a[i] <= 0.7 * h[i], "{msg}");
    }
    // And it tracks no worse (measured 0.011 / 0.033 mm against 0.018 / 0.052 mm).
    let (eh, ea) = (max_error(&hdob), max_error(&arm));
    assert!(ea[0] <= eh[0] && ea[1] <= eh[1], "{ea:?} vs {eh:?}");
}

/// With exact sensing the nominal arm model explains the residual δ almost entirely: what is left
/// is the discretisation and the velocity lag (measured −95 % at every gain).
#[test]
fn with_exact_sensing_the_arm_model_leaves_almost_nothing_to_estimate() {
    let hdob = model_error(&run(ObserverVariant::Hdob, 100.0, Sensing::Ideal));
    let arm = model_error(&run(ObserverVariant::HdobArm, 100.0, Sensing::Ideal));
    for i in 0..2 {
        assert!(arm[i] < 0.1 * hdob[i], "{arm:?} vs {hdob:?}");
    }
}

/// In the plant's convention the error is the measured force's noise over the lumped mass, for
/// every observer: RMS(d̂ − d) ≥ 0.95·A_p·σ_p/m_i (0.73 / 1.64 m/s²), and the best observer moves
/// it by under 5 %.
#[test]
fn the_plant_convention_error_sits_on_the_pressure_noise_floor() {
    let noise = sim::SensorNoise::default().pressure_rms;
    let arm = ArmParams::default();
    let masses = [arm.upper_arm_mass, arm.forearm_mass];
    let area = HydraulicParams::default().piston_area;
    let hdob = run(ObserverVariant::Hdob, 100.0, Sensing::Realistic);
    let best = run(ObserverVariant::CdobArm, 100.0, Sensing::Realistic);
    for (i, mass) in masses.into_iter().enumerate() {
        let floor = area * noise / mass;
        let (h, a) = (
            hdob.metrics[i].rms_observer_error,
            best.metrics[i].rms_observer_error,
        );
        assert!(h >= 0.95 * floor && a >= 0.95 * floor, "{h} {a} vs {floor}");
        assert!((a / h - 1.0).abs() < 0.05, "{h} {a}");
    }
}

//! Closed-loop tests of the controllers on the plant, through the native loop [`eha_lab::sim`] (short
//! horizons). The full 10 s results table is the closed-loop binary's job:
//! `cargo run --release -p eha-lab --bin eha-closed-loop` (add `--noise --velocity estimated
//! --derivative dsc` for the rows with the bench's sensors, `--rate 1000` for 1 kHz).
//!
//! Metrics are `eha_lab::sim`'s: over t ∈ [1 s, T], the controller sampled at the stated rate and its
//! output held over each period (the plant steps after the controller).

use eha::control::flatness::FlatnessGains;
use eha::control::velocity_estimator::VelocityEstimatorParams;
use eha::control::{
    AnyController, ControllerConfig, ControllerKind, DerivativeMethod, Preset, ReferenceSource,
    VelocitySource,
};
use eha::plant::LoadModel;
use eha::types::DemandCase;
use eha_lab::sim::{self, ClosedLoopConfig, RunResult, SensorNoise, SimError};

/// `cfg` on the plant with `load`, `case` at `rate` (Hz) for `t_end` (s), with the bench's sensor
/// noise ([`SensorNoise::default`]) if `noisy`.
fn run(
    load: LoadModel,
    cfg: &ControllerConfig,
    case: DemandCase,
    rate: f64,
    t_end: f64,
    noisy: bool,
) -> Result<RunResult, SimError> {
    let mut c = ClosedLoopConfig::new(case, load, *cfg);
    c.control_rate = rate;
    c.duration = t_end;
    c.noise = noisy.then(SensorNoise::default);
    sim::run(&c)
}

/// max|e| over both actuators (m).
fn worst_error(r: &RunResult) -> f64 {
    r.metrics[0].max_error_mm.max(r.metrics[1].max_error_mm) * 1e-3
}

/// Largest fraction of samples at which an output saturated.
fn worst_saturation(r: &RunResult) -> f64 {
    r.metrics[0].saturated_pct.max(r.metrics[1].saturated_pct) * 1e-2
}

const CASES: [DemandCase; 2] = [DemandCase::Case1, DemandCase::Case2];

#[test]
fn theorem2_violations_are_caught() {
    // Condition III broken: a warning, the controller still builds and reports it.
    let mut cfg = ControllerConfig::new(ControllerKind::CdobBackstepping, Preset::Paper);
    cfg.backstepping.kd[(1, 0)] = 10.0;
    let c = AnyController::new(&cfg).unwrap();
    assert_eq!(c.warnings().len(), 1, "{:?}", c.warnings());
    assert!(c.warnings()[0].contains("(III)"));
    // Condition II broken: Kd11 below 1/(4·k12).
    let mut cfg = ControllerConfig::new(ControllerKind::CdobBackstepping, Preset::Paper);
    cfg.backstepping.kd = nalgebra::Matrix2::new(1e-4, 0.0, 0.0, 100.0);
    let w = cfg.validate().unwrap();
    assert!(
        w.iter().any(|w| w.contains("(II)") && w.contains("Kd11")),
        "{w:?}"
    );
    // Not diagonally dominant.
    let mut cfg = ControllerConfig::new(ControllerKind::CdobBackstepping, Preset::Paper);
    cfg.backstepping.kd = nalgebra::Matrix2::new(100.0, 150.0, -150.0, 100.0);
    let w = cfg.validate().unwrap();
    assert!(
        w.iter()
            .filter(|w| w.contains("diagonally dominant"))
            .count()
            == 2,
        "{w:?}"
    );
    // Errors: an unstable observer and a non-positive backstepping gain.
    let mut cfg = ControllerConfig::new(ControllerKind::CdobBackstepping, Preset::CoupledArm);
    cfg.backstepping.kd[(1, 1)] = -5.0;
    assert!(AnyController::new(&cfg).is_err());
    let mut cfg = ControllerConfig::new(ControllerKind::HdobBackstepping, Preset::CoupledArm);
    cfg.backstepping.k[1][3] = -1.0;
    assert!(AnyController::new(&cfg).unwrap_err().contains("k24"));
    // Both presets satisfy the theorem.
    for preset in [Preset::Paper, Preset::CoupledArm] {
        for kind in [
            ControllerKind::CdobBackstepping,
            ControllerKind::HdobBackstepping,
        ] {
            let cfg = ControllerConfig::new(kind, preset);
            assert!(
                AnyController::new(&cfg).unwrap().warnings().is_empty(),
                "{kind:?} {preset:?}"
            );
        }
    }
}

#[test]
fn paper_ranking_on_the_paper_load_model() {
    let mut worst = [[0.0; 3]; 2];
    for (c, case) in CASES.into_iter().enumerate() {
        for (k, kind) in [
            ControllerKind::CdobBackstepping,
            ControllerKind::FlatnessPidob,
            ControllerKind::RobustHinf,
        ]
        .into_iter()
        .enumerate()
        {
            let cfg = ControllerConfig::new(kind, Preset::Paper);
            let r = run(LoadModel::Paper, &cfg, case, 10_000.0, 3.0, false).unwrap();
            if kind == ControllerKind::CdobBackstepping {
                assert!(worst_saturation(&r) < 0.01, "{case:?}: {:?}", r.metrics);
            }
            worst[c][k] = worst_error(&r);
        }
    }
    let [cdob1, flat1, hinf1] = worst[0];
    let [cdob2, flat2, hinf2] = worst[1];
    // targets: 0.1 mm (case 1) and 0.5 mm (case 2); the ranking CDOB ≤ flatness < H∞
    assert!(cdob1 <= 0.1e-3 && cdob2 <= 0.5e-3, "{worst:?}");
    assert!(cdob1 <= flat1 && flat1 < hinf1, "case 1 ranking {worst:?}");
    assert!(cdob2 <= flat2 && flat2 < hinf2, "case 2 ranking {worst:?}");
}

/// The `coupled_arm` targets: CDOB, true velocity, |u| ≤ 10 V, saturated < 1 %; max|e| ≤ 0.02 /
/// 0.05 mm at 10 kHz and ≤ 0.05 / 0.1 mm at 1 kHz. The paper's preset on the same plant must fail
/// them by far: the check discriminates.
#[test]
fn coupled_arm_targets() {
    for (rate, limits) in [(10_000.0, [0.02e-3, 0.05e-3]), (1_000.0, [0.05e-3, 0.1e-3])] {
        for (case, limit) in CASES.into_iter().zip(limits) {
            let cfg = ControllerConfig::new(ControllerKind::CdobBackstepping, Preset::CoupledArm);
            let r = run(LoadModel::Coupled, &cfg, case, rate, 3.0, false).unwrap();
            assert!(
                worst_error(&r) <= limit,
                "{rate} Hz {case:?}: {:?}",
                r.metrics
            );
            assert!(
                worst_saturation(&r) < 0.01,
                "{rate} Hz {case:?}: {:?}",
                r.metrics
            );
            // the reported d̂ follows the plant's d = F_L/m_i to a few percent of its range
            for m in &r.metrics {
                assert!(m.rms_observer_error < 0.05 * m.max_disturbance, "{m:?}");
            }
        }
        let paper = ControllerConfig::new(ControllerKind::CdobBackstepping, Preset::Paper);
        let r = run(
            LoadModel::Coupled,
            &paper,
            DemandCase::Case1,
            rate,
            3.0,
            false,
        )
        .unwrap();
        assert!(
            worst_error(&r) > 10.0 * 0.02e-3 || worst_saturation(&r) > 0.1,
            "{:?}",
            r.metrics
        );
    }
}

#[test]
fn filtered_reference_keeps_the_coupled_arm_accurate() {
    let mut cfg = ControllerConfig::new(ControllerKind::CdobBackstepping, Preset::CoupledArm);
    cfg.reference_source = ReferenceSource::Filtered;
    let r = run(
        LoadModel::Coupled,
        &cfg,
        DemandCase::Case2,
        10_000.0,
        3.0,
        false,
    )
    .unwrap();
    assert!(worst_saturation(&r) < 0.01, "{:?}", r.metrics);
    assert!(worst_error(&r) < 0.05e-3, "{:?}", r.metrics);
}

#[test]
fn noisy_sensors_with_estimated_velocity_stay_stable() {
    let mut cfg = ControllerConfig::new(ControllerKind::CdobBackstepping, Preset::CoupledArm);
    cfg.velocity_source = VelocitySource::Estimated;
    cfg.derivative_method = eha::control::DerivativeMethod::Dsc;
    for case in CASES {
        let r = run(LoadModel::Coupled, &cfg, case, 10_000.0, 3.0, true).unwrap();
        assert!(
            worst_error(&r) < 0.15e-3 && worst_saturation(&r) < 0.01,
            "{case:?}: {:?}",
            r.metrics
        );
    }
    // The model-aided velocity estimator is what makes this work: the kinematic one at the same
    // bandwidth does visibly worse.
    let mut kinematic = cfg;
    kinematic.velocity_estimator_model_weight = 0.0;
    let a = run(
        LoadModel::Coupled,
        &cfg,
        DemandCase::Case1,
        10_000.0,
        3.0,
        true,
    )
    .unwrap();
    let b = run(
        LoadModel::Coupled,
        &kinematic,
        DemandCase::Case1,
        10_000.0,
        3.0,
        true,
    )
    .unwrap();
    assert!(
        worst_error(&b) > 2.0 * worst_error(&a),
        "{:?} vs {:?}",
        a.metrics,
        b.metrics
    );
}

/// [`FlatnessGains::coupled_arm`] with the equivalent mass and DSC on the coupled plant, case 2,
/// at 10 kHz and 1 kHz, and with the bench's sensor noise and the velocity estimated (kinematic
/// at 500 rad/s; model-aided at 300 rad/s): under 0.08 mm, saturated under 1 % of the time.
#[test]
fn flatness_coupled_arm_gains_on_coupled_arm() {
    let kinematic = Some((VelocityEstimatorParams::default(), 0.0));
    let hydraulic = Some((VelocityEstimatorParams::coupled_arm(), 1.0));
    for (rate, estimator) in [
        (10_000.0, None),
        (1_000.0, None),
        (10_000.0, kinematic),
        (10_000.0, hydraulic),
        (1_000.0, hydraulic),
    ] {
        let mut cfg = ControllerConfig::new(ControllerKind::FlatnessPidob, Preset::CoupledArm);
        cfg.flatness = FlatnessGains::coupled_arm();
        cfg.derivative_method = DerivativeMethod::Dsc;
        if let Some((params, weight)) = estimator {
            cfg.velocity_source = VelocitySource::Estimated;
            cfg.velocity_estimator = params;
            cfg.velocity_estimator_model_weight = weight;
        }
        let noisy = estimator.is_some();
        let r = run(
            LoadModel::Coupled,
            &cfg,
            DemandCase::Case2,
            rate,
            3.0,
            noisy,
        )
        .unwrap();
        println!(
            "flatness coupled_arm gains, case 2, {rate} Hz, estimator {estimator:?}: max|e| = {:.3e} m, saturated {:.4}",
            worst_error(&r),
            worst_saturation(&r)
        );
        assert!(
            worst_error(&r) < 0.08e-3 && worst_saturation(&r) < 0.01,
            "{rate} Hz, estimator {estimator:?}: {:?}",
            r.metrics
        );
    }
}

/// The flatness law with the paper's gains and lumped masses, case 1 at 10 kHz: on the paper's load
/// model well under 0.15 mm (measured over 10 s: 0.031 / 0.070 mm) and unsaturated; on the coupled
/// arm it saturates (measured over 10 s with `eha-closed-loop`: 13.4 mm, 43 % of the time on the
/// shoulder): the coupled arm needs the equivalent mass.
#[test]
fn flatness_paper_preset_tracks_the_paper_model_and_fails_on_the_coupled_arm() {
    let cfg = ControllerConfig::new(ControllerKind::FlatnessPidob, Preset::Paper);
    let [paper, coupled] = [LoadModel::Paper, LoadModel::Coupled]
        .map(|load| run(load, &cfg, DemandCase::Case1, 10_000.0, 3.0, false).unwrap());
    println!(
        "flatness, paper preset, case 1: max|e| = {:.3e} m on the paper model, {:.3e} m on the coupled arm",
        worst_error(&paper),
        worst_error(&coupled)
    );
    assert!(worst_error(&paper) < 0.15e-3, "{:?}", paper.metrics);
    assert_eq!(worst_saturation(&paper), 0.0);
    assert!(
        worst_error(&coupled) > 1e-3 && worst_saturation(&coupled) > 0.1,
        "{:?}",
        coupled.metrics
    );
}

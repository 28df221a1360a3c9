//! Closed loop with every controller: both cases, both load models, both presets — bounded, no
//! NaN — and the loop machinery itself (metrics window, determinism of the sensor noise).

use eha::control::{ControllerConfig, ControllerKind, Preset, VelocitySource};
use eha::plant::LoadModel;
use eha::types::DemandCase;
use eha_lab::sim::{self, ClosedLoopConfig, RunResult, SensorNoise};

const KINDS: [ControllerKind; 4] = [
    ControllerKind::CdobBackstepping,
    ControllerKind::HdobBackstepping,
    ControllerKind::FlatnessPidob,
    ControllerKind::RobustHinf,
];

fn short(
    case: DemandCase,
    load: LoadModel,
    kind: ControllerKind,
    preset: Preset,
    seconds: f64,
) -> ClosedLoopConfig {
    let mut cfg = ClosedLoopConfig::new(case, load, ControllerConfig::new(kind, preset));
    cfg.duration = seconds;
    cfg.metrics_start = 0.5;
    cfg
}

fn finite(r: &RunResult) -> bool {
    r.metrics.iter().all(|m| {
        [
            m.max_error_mm,
            m.rms_error_mm,
            m.max_voltage,
            m.saturated_pct,
            m.max_disturbance,
            m.rms_observer_error,
            m.max_pressure_bar,
            m.stop_contact_pct,
        ]
        .iter()
        .all(|x| x.is_finite())
    })
}

#[test]
fn every_controller_stays_bounded_on_both_load_models() {
    for case in [DemandCase::Case1, DemandCase::Case2] {
        for load in [LoadModel::Paper, LoadModel::Coupled] {
            for preset in [Preset::Paper, Preset::CoupledArm] {
                for kind in KINDS {
                    let mut cfg = short(case, load, kind, preset, 2.0);
                    cfg.record_every = 1;
                    let tag = format!("{case:?} {load:?} {preset:?} {kind:?}");
                    let r = sim::run(&cfg).unwrap_or_else(|e| panic!("{tag}: {e}"));
                    assert!(finite(&r), "{tag}: non-finite metrics {:?}", r.metrics);
                    // Over the whole run, start-up included: within the 32 mm end stops plus
                    // their contact compression.
                    let series = r.series.as_ref().expect("recorded");
                    let y_max = series.position.iter().map(|y| y.amax()).fold(0.0, f64::max);
                    assert!(y_max < 0.034, "{tag}: max|y| {y_max} m");
                    for m in &r.metrics {
                        assert!(
                            m.max_voltage <= 10.0 + 1e-9,
                            "{tag}: |u| {} V",
                            m.max_voltage
                        );
                        // Bounded: never beyond the ±29 mm demand plus the 32 mm stop and a
                        // millimetre of contact penetration.
                        assert!(
                            m.max_error_mm < 29.0 + 33.0,
                            "{tag}: max|e| {} mm",
                            m.max_error_mm
                        );
                        // Overrunning loads may push p_L a little past p_s (the valve then
                        // returns flow to the supply), never far.
                        assert!(
                            m.max_pressure_bar <= 40.0 * 1.5,
                            "{tag}: max|pL| {} bar",
                            m.max_pressure_bar
                        );
                    }
                    // A preset on the load model it was designed for actually tracks.
                    let designed = matches!(
                        (preset, load),
                        (Preset::Paper, LoadModel::Paper)
                            | (Preset::CoupledArm, LoadModel::Coupled)
                    );
                    if designed {
                        for m in &r.metrics {
                            assert!(m.max_error_mm < 10.0, "{tag}: max|e| {} mm", m.max_error_mm);
                            assert!(m.stop_contact_pct == 0.0, "{tag}: end-stop contact");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn one_kilohertz_and_estimated_velocity_with_noise_stay_bounded() {
    for kind in KINDS {
        let mut cfg = short(
            DemandCase::Case1,
            LoadModel::Coupled,
            kind,
            Preset::CoupledArm,
            2.0,
        );
        cfg.control_rate = 1_000.0;
        let r = sim::run(&cfg).unwrap_or_else(|e| panic!("{kind:?} 1 kHz: {e}"));
        assert!(
            finite(&r) && r.metrics.iter().all(|m| m.max_error_mm < 10.0),
            "{kind:?} 1 kHz: {:?}",
            r.metrics
        );
        let mut cfg = short(
            DemandCase::Case1,
            LoadModel::Coupled,
            kind,
            Preset::CoupledArm,
            2.0,
        );
        cfg.controller.velocity_source = VelocitySource::Estimated;
        cfg.noise = Some(SensorNoise::default());
        let r = sim::run(&cfg).unwrap_or_else(|e| panic!("{kind:?} noisy: {e}"));
        // Bounded and finite; how well each controller tracks with noise is the controllers'
        // business (and the results table's).
        assert!(
            finite(&r) && r.metrics.iter().all(|m| m.max_error_mm < 29.0 + 33.0),
            "{kind:?} noisy: {:?}",
            r.metrics
        );
    }
}

#[test]
fn metrics_window_and_noise_are_deterministic() {
    let mut cfg = short(
        DemandCase::Case2,
        LoadModel::Coupled,
        ControllerKind::CdobBackstepping,
        Preset::CoupledArm,
        1.5,
    );
    cfg.noise = Some(SensorNoise::default());
    cfg.record_every = 10;
    let a = sim::run(&cfg).unwrap();
    let b = sim::run(&cfg).unwrap();
    // Exact: the same binary on the same inputs, and the noise comes from our own generator.
    assert_eq!(a, b, "same seed, same run");
    // Samples at t = 0.5, 0.5001, …, 1.4999 s.
    assert_eq!(a.samples, 10_000);
    let s = a.series.as_ref().unwrap();
    assert_eq!(s.time.len(), 1_500);
    assert!((s.time[1] - 1e-3).abs() < 1e-12);
    assert_eq!(s.to_csv().lines().count(), 1_501);
    cfg.noise = Some(SensorNoise {
        seed: 1,
        ..SensorNoise::default()
    });
    let c = sim::run(&cfg).unwrap();
    assert_ne!(a.metrics, c.metrics, "another seed, another noise sequence");
}

#[test]
fn results_table_formats() {
    let cfg = short(
        DemandCase::Case1,
        LoadModel::Paper,
        ControllerKind::CdobBackstepping,
        Preset::Paper,
        1.0,
    );
    let entries = vec![sim::TableEntry {
        label: sim::RunLabel::of(&cfg),
        result: sim::run(&cfg),
    }];
    let csv = sim::format_csv(&entries);
    assert_eq!(csv.lines().count(), 3, "header + one row per actuator");
    assert!(csv.lines().all(|l| l.split(',').count() == 21));
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .ends_with(",stop_%,u_hf_rms_V,u_hf_pp_V,u_req_V,noise_rail_%"));
    let md = sim::format_markdown(&entries);
    assert_eq!(md.lines().count(), 4);
    // 21 cells per line: 22 unescaped '|' separators.
    for line in md.lines() {
        let seps = line.replace("\\|", "").matches('|').count();
        assert_eq!(seps, 22, "{line}");
    }
    assert!(sim::format_terminal(&entries).contains("cdob_backstepping"));
}

#[test]
fn tracked_coupled_arm_loads_match_the_paper_model() {
    // When the rods follow the demand, the coupled arm's rod loads are the arm's Lagrange loads on
    // the demanded motion (plus the tiny rod inertia): the two load models must then agree.
    let mut max_d = Vec::new();
    for load in [LoadModel::Paper, LoadModel::Coupled] {
        let preset = match load {
            LoadModel::Paper => Preset::Paper,
            LoadModel::Coupled => Preset::CoupledArm,
        };
        let r = sim::run(&short(
            DemandCase::Case1,
            load,
            ControllerKind::CdobBackstepping,
            preset,
            3.0,
        ))
        .unwrap();
        assert!(
            r.metrics.iter().all(|m| m.max_error_mm < 0.1),
            "{load:?} tracks: {:?}",
            r.metrics
        );
        max_d.push([r.metrics[0].max_disturbance, r.metrics[1].max_disturbance]);
    }
    for (i, (paper, coupled)) in max_d[0].iter().zip(&max_d[1]).enumerate() {
        let rel = (paper - coupled).abs() / paper;
        assert!(
            rel < 0.02,
            "actuator {i}: max|d| paper {paper} vs coupled {coupled}"
        );
    }
}

#[test]
fn cdob_with_noise_estimated_velocity_and_dsc_tracks_the_coupled_arm() {
    // The bench's situation: positions and pressures only, with noise. A one-sample difference
    // of the virtual controls amplifies the position noise by 1/T_c (measured over 10 s: the
    // shoulder saturated 85-98 % of the time); dynamic surface control filters it. Measured
    // over 10 s at 10 kHz with DSC: 0.012 / 0.046 mm (case 1), 0.010 / 0.073 mm (case 2).
    for case in [DemandCase::Case1, DemandCase::Case2] {
        let mut cfg = short(
            case,
            LoadModel::Coupled,
            ControllerKind::CdobBackstepping,
            Preset::CoupledArm,
            2.0,
        );
        cfg.controller.velocity_source = VelocitySource::Estimated;
        cfg.controller.derivative_method = eha::control::DerivativeMethod::Dsc;
        cfg.noise = Some(SensorNoise::default());
        // The start-up transient is over by 1 s, as in the full table's window.
        cfg.duration = 2.5;
        cfg.metrics_start = 1.0;
        let r = sim::run(&cfg).unwrap();
        for m in &r.metrics {
            assert!(
                m.max_error_mm < 0.2 && m.saturated_pct < 1.0,
                "{case:?}: {m:?}"
            );
        }
    }
}

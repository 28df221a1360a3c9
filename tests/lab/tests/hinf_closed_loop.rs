//! The H∞ controller in closed loop with the crate's plant through the lab's native loop
//! (`eha_lab::sim`): the synthesised and the paper's coefficients against the paper's levels. Its
//! discretisation against the continuous transfer function is the product's test `tests/hinf.rs`.

use eha::control::hinf::{HinfGains, RobustHinf};

/// Closed loop with the crate's plant (case 1, 10 kHz) over `t_end` through `eha_lab::sim::run_with`:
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
) -> [eha_lab::sim::ActuatorMetrics; 2] {
    use eha::control::ControllerConfig;
    use eha_lab::sim::{run_with, ClosedLoopConfig};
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
        let worst =
            |m: &[eha_lab::sim::ActuatorMetrics; 2]| m[0].max_error_mm.max(m[1].max_error_mm);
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

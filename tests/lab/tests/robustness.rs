//! Issue 8 targets as assertions, on short horizons (metrics on t ∈ [1, 3] s instead of [1, 10] s;
//! the full 10 s study with every corner and 200 Monte Carlo plants is `eha-robustness`, run by
//! `build/main.sh`): the `bench` preset with realistic sensing (1 µm / 0.05 bar RMS noise, 1 µm
//! position quantum, velocity estimated) on the coupled plant.

use eha::control::theorem2;
use eha::control::{AnyController, ControllerConfig, ControllerKind, Preset, VelocitySource};
use eha::types::DemandCase;
use eha_lab::robustness::{self as rb, targets};
use eha_lab::sim;

const SHORT: f64 = 3.0;

/// The run of the valve-limit test: long enough to hold a stretch where the low-flow plant
/// cannot follow case 2 and the recovery after it.
const LIMIT_RUN: f64 = 5.0;

fn run(kind: ControllerKind, case: DemandCase, rate: f64, p: &rb::Perturbation) -> rb::Run {
    let jobs = [rb::Job {
        kind,
        case,
        rate_hz: rate,
        label: "test".into(),
        perturbation: p.clone(),
        seed: rb::MONTE_CARLO_SEED,
        exact_sensing: false,
        settings: Vec::new(),
        noise_channels: Default::default(),
    }];
    rb::run_jobs(&jobs, SHORT, 1).pop().unwrap()
}

fn describe(r: &rb::Run) -> String {
    format!(
        "{} {} {} Hz {}: max|e| {:.4} mm, sat {:.2} %, max|y| {:.2} mm, end stop {}",
        r.kind.name(),
        r.case.name(),
        r.rate_hz,
        r.label,
        r.max_error_mm(),
        r.saturated_pct(),
        r.max_abs_position_mm(),
        r.end_stop()
    )
}

/// The bench preset is the default, estimates the velocity and satisfies Theorem 2's sufficient
/// conditions without a single warning (CDOB and HDOB).
#[test]
fn bench_is_the_default_and_satisfies_theorem_2() {
    let c = ControllerConfig::default();
    assert_eq!(c.preset, Preset::Bench);
    assert_eq!(c.velocity_source, VelocitySource::Estimated);
    assert!(theorem2::check(&c.backstepping.k, &c.backstepping.kd)
        .unwrap()
        .is_empty());
    for kind in [
        ControllerKind::CdobBackstepping,
        ControllerKind::HdobBackstepping,
    ] {
        let c = ControllerConfig::new(kind, Preset::Bench);
        assert_eq!(c.validate(), Ok(vec![]), "{kind:?}");
        assert!(AnyController::new(&c).unwrap().warnings().is_empty());
    }
}

/// Nominal plant, realistic sensing, CDOB: max|e| within the targets (0.03 / 0.05 mm at 10 kHz,
/// 0.1 / 0.2 mm at 1 kHz for case 1 / case 2), saturated under 1 % of the time at both rates
/// (at 1 kHz thanks to the velocity estimator's rate cap, `bench::VELOCITY_MIN_PERIODS`), and
/// the start-up from rest never beyond 30 mm.
#[test]
fn nominal_realistic_sensing_targets() {
    for (case, rate) in [
        (DemandCase::Case1, 10_000.0),
        (DemandCase::Case2, 10_000.0),
        (DemandCase::Case1, 1_000.0),
        (DemandCase::Case2, 1_000.0),
    ] {
        let r = run(ControllerKind::CdobBackstepping, case, rate, &rb::nominal());
        eprintln!("{}", describe(&r));
        let n = if case == DemandCase::Case1 { 1 } else { 2 };
        let target = targets::nominal_mm(n, rate).unwrap();
        assert!(r.max_error_mm() <= target, "{}", describe(&r));
        assert!(
            r.saturated_pct() < targets::NOMINAL_SAT_PCT,
            "{}",
            describe(&r)
        );
        assert!(
            r.max_abs_position_mm() <= targets::STARTUP_MAX_Y_MM,
            "{}",
            describe(&r)
        );
        assert!(!r.end_stop(), "{}", describe(&r));
    }
}

/// The ramp-in starts from wherever the plant rests: started off centre at +20 mm / −20 mm,
/// case 2 stays within ±30 mm with no end-stop contact over its first 1.5 s.
#[test]
fn startup_from_an_off_centre_rest_stays_inside_the_stroke() {
    let mut cfg = rb::config(
        ControllerKind::CdobBackstepping,
        DemandCase::Case2,
        10_000.0,
        &rb::nominal(),
        1,
        1.5,
    )
    .unwrap();
    cfg.plant.start_position = eha::types::Vec2::new(0.02, -0.02);
    let r = sim::run(&cfg).unwrap();
    for m in &r.metrics {
        assert!(m.max_abs_position_mm <= targets::STARTUP_MAX_Y_MM, "{m:?}");
        assert_eq!(m.stop_contact_samples, 0);
    }
}

/// A handful of single-group corners of the envelope, case 2 at 10 kHz: stable, no end stop,
/// saturated under 2 %, max|e| ≤ 0.3 mm.
#[test]
fn envelope_corners_hold_the_targets() {
    for (group, high) in [
        ("leakage_coefficient", false),
        ("valve_gain", false),
        ("valve_time_constant", false),
        ("valve_time_constant", true),
        ("payload", true),
        ("rod_pin_radius", false),
    ] {
        let mut r = run(
            ControllerKind::CdobBackstepping,
            DemandCase::Case2,
            10_000.0,
            &rb::corner(group, high),
        );
        r.label = format!("{group} {}", if high { "high" } else { "low" });
        eprintln!("{}", describe(&r));
        assert!(r.stable() && !r.end_stop(), "{}", describe(&r));
        assert!(
            r.saturated_pct() < targets::CORNER_SAT_PCT,
            "{}",
            describe(&r)
        );
        assert!(
            r.max_error_mm() <= targets::CORNER_CASE2_MM,
            "{}",
            describe(&r)
        );
    }
}

/// Feasibility from the true plant's inverse dynamics (`eha::plant::inverse`): the nominal plant
/// can follow both demands with the 0.5 V margin of `FEASIBLE_MARGIN_V` (measured: 8.60 V peak
/// on the shoulder in case 2), 20 % less rated flow cannot follow case 2 at all (10.75 V needed),
/// and the required voltage is what a controller with exact sensing really applies: CDOB with the
/// measured velocity and no sensor noise on the nominal plant peaks within 2 % of it.
#[test]
fn feasibility_is_the_true_plants_inverse() {
    // The inverse dynamics are cheap (~10 ms for 9 s): over the whole metrics window, whose
    // worst posture (demands of 0.8 Hz and 1 Hz, in phase every 5 s) a short one misses.
    const FULL: f64 = 10.0;
    let margin = rb::FEASIBLE_MARGIN_V;
    let limit = eha::params::table1::U_MAX;
    for case in [DemandCase::Case1, DemandCase::Case2] {
        let f = rb::feasibility(case, &rb::nominal(), 1.0, FULL).unwrap();
        eprintln!("nominal {}: {f:?}", case.name());
        assert!(f.within(margin), "{f:?}");
        assert_eq!(f.over_limit_pct, eha::types::Vec2::zeros());
    }
    let low_flow = rb::corner("rated_flow", false);
    let f = rb::feasibility(DemandCase::Case2, &low_flow, 1.0, FULL).unwrap();
    eprintln!("rated_flow x0.8, case2: {f:?}");
    assert!(!f.within(limit) && f.over_limit_pct[0] > 0.0, "{f:?}");
    // The closed loop with exact sensing applies what the inverse says.
    let mut cfg = rb::config(
        ControllerKind::CdobBackstepping,
        DemandCase::Case2,
        10_000.0,
        &rb::nominal(),
        1,
        SHORT,
    )
    .unwrap();
    cfg.noise = None;
    cfg.controller.velocity_source = VelocitySource::Measured;
    let r = sim::run(&cfg).unwrap();
    let f = rb::feasibility(DemandCase::Case2, &rb::nominal(), 1.0, SHORT).unwrap();
    for i in 0..2 {
        let applied = r.metrics[i].max_voltage;
        let required = f.peak_voltage[i];
        eprintln!(
            "actuator {}: applied {applied:.3} V, required {required:.3} V",
            i + 1
        );
        assert!(
            (applied - required).abs() < 0.02 * required,
            "actuator {}: applied {applied} V, required {required} V",
            i + 1
        );
    }
}

/// Graceful at the valve limit: with 20 % less rated flow, case 2 is infeasible (the true plant
/// needs more than 10 V, see `feasibility_is_the_true_plants_inverse`), so the valve saturates
/// and the error grows while it is; the loop must stay bounded (no end stop), not limit-cycle on
/// the rail where the plant does not need it (no chattering) and be back within the corner
/// target (0.3 mm) once the plant has needed ≤ 10 V for `RECOVERY_TIME`.
#[test]
fn graceful_at_the_valve_limit() {
    let mut r = rb::run_jobs(
        &[rb::Job {
            kind: ControllerKind::CdobBackstepping,
            case: DemandCase::Case2,
            rate_hz: 10_000.0,
            label: "rated_flow low".into(),
            perturbation: rb::corner("rated_flow", false),
            seed: rb::MONTE_CARLO_SEED,
            exact_sensing: false,
            settings: Vec::new(),
            noise_channels: Default::default(),
        }],
        LIMIT_RUN,
        1,
    )
    .pop()
    .unwrap();
    r.label = "rated_flow low".into();
    let rec = r.recovery.unwrap();
    eprintln!("{}; {rec:?}; {:?}", describe(&r), r.feasibility);
    assert!(r.feasibility.unwrap().over_limit_pct[0] > 0.0, "infeasible");
    assert!(r.saturated_pct() > 0.0, "{}", describe(&r));
    assert!(!r.end_stop() && r.stable() && !r.chatters(), "{rec:?}");
    assert!(rec.max_error_mm <= targets::CORNER_CASE2_MM, "{rec:?}");
    // No run beats what the valve's limit forces.
    let [e1, e2] = r.excess_mm();
    assert!(
        e1 >= 0.0 && e2 >= 0.0,
        "excess {e1} / {e2} mm: {:?}",
        r.bound
    );
}

/// The spool-gain cap (`bench::SPOOL_GAIN_MIN_PERIODS`): the shoulder's k_14 = 900 1/s serves
/// 10 kHz, and at 1 kHz the law uses 500 1/s, so a valve twice as fast as modelled does not
/// limit-cycle there (measured, case 1 over 3 s: saturated 0 % with the cap, 51 % without).
#[test]
fn spool_gain_cap_keeps_1_khz_off_the_rail_with_a_fast_valve() {
    let p = rb::corner("valve_time_constant", false);
    let r = run(
        ControllerKind::CdobBackstepping,
        DemandCase::Case1,
        1_000.0,
        &p,
    );
    eprintln!("{}", describe(&r));
    assert!(
        r.saturated_pct() < targets::NOMINAL_SAT_PCT,
        "{}",
        describe(&r)
    );
    let mut cfg = rb::config(
        ControllerKind::CdobBackstepping,
        DemandCase::Case1,
        1_000.0,
        &p,
        rb::MONTE_CARLO_SEED,
        SHORT,
    )
    .unwrap();
    cfg.controller.backstepping.spool_gain_min_periods = 0.0;
    let uncapped = sim::run(&cfg).unwrap();
    let sat = uncapped.metrics[0].saturated_pct;
    eprintln!("without the cap: saturated {sat:.2} %");
    assert!(sat > 10.0 * targets::NOMINAL_SAT_PCT, "{sat}");
}

/// The capacity bound (`eha::plant::inverse::InversePlant::capacity_bound`): 0 on the nominal
/// plant (feasible in both cases), > 0 on the corner with 20 % less rated flow in case 2, and
/// continuous at the edge of feasibility: a plant whose rated flow makes the peak required
/// voltage exceed the limit by 0.1 % (the required voltage scales as 1/rated_flow exactly, the
/// spool opening as 1/k_q) is forced to a lag under 1 % of the low-flow corner's.
#[test]
fn capacity_bound_is_zero_when_feasible_and_grows_with_the_shortfall() {
    const FULL: f64 = 10.0;
    let limit = eha::params::table1::U_MAX;
    for case in [DemandCase::Case1, DemandCase::Case2] {
        let b = rb::capacity_bound(case, &rb::nominal(), 1.0, FULL).unwrap();
        eprintln!("nominal {}: {b:?}", case.name());
        assert_eq!(b.max_error, eha::types::Vec2::zeros(), "{b:?}");
        assert_eq!(b.stretches, [0, 0]);
    }
    let low_flow = rb::corner("rated_flow", false);
    let low = rb::capacity_bound(DemandCase::Case2, &low_flow, 1.0, FULL).unwrap();
    eprintln!("rated_flow x0.8, case2: {low:?}");
    assert!(low.max_error[0] > 0.0 && low.stretches[0] > 0, "{low:?}");
    let nominal_peak = rb::feasibility(DemandCase::Case2, &rb::nominal(), 1.0, FULL)
        .unwrap()
        .peak();
    let flow = rb::envelope()
        .entries
        .iter()
        .position(|e| e.group == "rated_flow")
        .unwrap();
    let mut hair = rb::nominal();
    for x in &mut hair[flow..flow + 2] {
        *x = nominal_peak / (limit * 1.001);
    }
    let f = rb::feasibility(DemandCase::Case2, &hair, 1.0, FULL).unwrap();
    let b = rb::capacity_bound(DemandCase::Case2, &hair, 1.0, FULL).unwrap();
    eprintln!(
        "rated_flow x{:.4}: peak {:.4} V, {b:?}",
        hair[flow],
        f.peak()
    );
    assert!(f.peak() > limit && f.peak() < limit * 1.002, "{f:?}");
    assert!(b.stretches[0] > 0, "{b:?}");
    assert!(b.max_error[0] < 0.01 * low.max_error[0], "{b:?} vs {low:?}");
}

/// The bound is a lower bound: on the low-flow corner in case 2, CDOB with exact sensing and the
/// measured velocity (the best the law does) is, on each actuator, at or above it over the same
/// window; and so is the bench run with realistic sensing.
#[test]
fn capacity_bound_never_exceeds_what_cdob_achieves() {
    let low_flow = rb::corner("rated_flow", false);
    let b = rb::capacity_bound(DemandCase::Case2, &low_flow, 1.0, LIMIT_RUN).unwrap();
    let mut cfg = rb::config(
        ControllerKind::CdobBackstepping,
        DemandCase::Case2,
        10_000.0,
        &low_flow,
        1,
        LIMIT_RUN,
    )
    .unwrap();
    cfg.noise = None;
    cfg.controller.velocity_source = VelocitySource::Measured;
    let exact = sim::run(&cfg).unwrap();
    for i in 0..2 {
        let e = exact.metrics[i].max_error_mm;
        let bound = b.max_error[i] * 1e3;
        eprintln!(
            "actuator {}: bound {bound:.4} mm, CDOB exact sensing {e:.4} mm",
            i + 1
        );
        assert!(bound <= e, "actuator {}: bound {bound} > {e} mm", i + 1);
    }
    assert!(b.max_error[0] > 0.0);
}

/// The saturation-recovery governor (`eha::control::saturation_recovery`, the bench preset's
/// for CDOB/HDOB at 10 kHz and 1 kHz) on the Monte Carlo plant mc33, case 2: the shoulder falls
/// 2.3 mm behind in the stretch at t ≈ 4.90–5.09 s where the plant needs up to 13 V (capacity
/// bound 2.10 mm over the 10 s window). With the governor the lag peaks within 0.3 mm (10 kHz)
/// or 0.45 mm (1 kHz) of the bound (measured over 10 s: 2.32 / 2.43 mm) and the return never
/// crosses the demand by more than the loop's own error off the limit (measured over 6 s:
/// 0.020 / 0.144 mm; its settled max|e| over 10 s is 0.27 / 0.24 mm); without it the law asks the lag back at k_11 on
/// top of the demand's velocity and overshoots at the demand's next turn (measured over 6 s:
/// max|e1| 5.74 mm, 5.74 mm past the demand after the stretch, at 10 kHz; at 1 kHz max|e1|
/// 7.33 mm, 1.45 mm past the demand after the stretch).
#[test]
fn saturation_recovery_returns_to_the_demand_without_overshoot() {
    const RUN: f64 = 6.0;
    let (draws, _) = rb::monte_carlo(200, rb::MONTE_CARLO_SEED);
    let mc33 = draws[33].clone();
    let bound = rb::capacity_bound(DemandCase::Case2, &mc33, 1.0, RUN).unwrap();
    let run = |rate: f64, governor: bool| {
        let mut cfg = rb::config(
            ControllerKind::CdobBackstepping,
            DemandCase::Case2,
            rate,
            &mc33,
            rb::MONTE_CARLO_SEED + 34,
            RUN,
        )
        .unwrap();
        assert!(cfg.controller.saturation_recovery.bandwidth > 0.0);
        if !governor {
            cfg.controller.saturation_recovery =
                eha::control::saturation_recovery::SaturationRecoveryParams::OFF;
        }
        cfg.record_every = 1;
        let r = sim::run(&cfg).unwrap();
        let s = r.series.unwrap();
        // Shoulder error from t = 4.8 s: its peak lag, then the most it crosses the demand.
        let e: Vec<f64> = s
            .time
            .iter()
            .zip(s.demand.iter().zip(&s.position))
            .filter(|(t, _)| **t >= 4.8)
            .map(|(_, (d, y))| (d[0] - y[0]) * 1e3)
            .collect();
        let peak = (0..e.len()).max_by(|&a, &b| e[a].total_cmp(&e[b])).unwrap();
        let crossing = e[peak..].iter().cloned().fold(f64::INFINITY, f64::min);
        (e[peak], crossing, r.metrics[0].max_error_mm)
    };
    let b = bound.max_error[0] * 1e3;
    assert!(b > 1.0, "the stretch is infeasible: bound {b} mm");
    for (rate, margin, crossing_tolerance) in [(10_000.0, 0.3, 0.05), (1_000.0, 0.45, 0.25)] {
        let (peak, crossing, max_e) = run(rate, true);
        eprintln!("{rate} Hz, governor: bound {b:.3} mm, peak lag {peak:.3} mm, then {crossing:.3} mm, max|e1| {max_e:.3} mm");
        assert!(
            peak >= b && max_e <= b + margin,
            "{rate} Hz: {peak} {max_e} vs {b}"
        );
        assert!(
            crossing > -crossing_tolerance,
            "{rate} Hz: overshoot {crossing} mm"
        );
        let (peak, crossing, max_e) = run(rate, false);
        eprintln!("{rate} Hz, without: peak lag {peak:.3} mm, then {crossing:.3} mm, max|e1| {max_e:.3} mm");
        assert!(
            crossing < -1.0 && max_e > b + 2.0,
            "{rate} Hz: {crossing} {max_e}"
        );
    }
}

/// Monte Carlo plant `k` of the study (`eha-robustness`'s draws and noise seed), `rate` (Hz),
/// case 2, over [`SHORT`], with `change` applied to the bench configuration: the larger of the
/// two actuators' saturated shares (%).
fn monte_carlo_saturation(k: usize, rate: f64, change: impl Fn(&mut ControllerConfig)) -> f64 {
    let seed = rb::MONTE_CARLO_SEED;
    let p = rb::monte_carlo(k + 1, seed).0.swap_remove(k);
    let mut cfg = rb::config(
        ControllerKind::CdobBackstepping,
        DemandCase::Case2,
        rate,
        &p,
        seed.wrapping_add(1 + k as u64),
        SHORT,
    )
    .unwrap();
    change(&mut cfg.controller);
    let m = sim::run(&cfg).unwrap().metrics;
    eprintln!(
        "mc{k} at {rate} Hz: max|e| {:.4} / {:.4} mm, saturated {:.2} / {:.2} %",
        m[0].max_error_mm, m[1].max_error_mm, m[0].saturated_pct, m[1].saturated_pct
    );
    m[0].saturated_pct.max(m[1].saturated_pct)
}

/// The limit cycle on feasible plants (`bench::VELOCITY_MODEL_WEIGHT`, `bench::DSC_MIN_PERIODS`):
/// mc63 (a shoulder 0.58 times as heavy as the design mass, a valve 1.7 times as slow; needs
/// 6.1 V) limit-cycled at 10 kHz with the estimator on the design mass (measured over 3 s:
/// 10.5 % saturated, 12 % with the pressure-stage observer at 100 1/s; 0 % with the lighter
/// estimator mass), and mc45 on the elbow at 1 kHz with the DSC filters at one sampling period
/// (21.7 %, 27.5 % at 100 1/s; 0 % at two periods).
#[test]
fn formerly_chattering_plants_stay_off_the_rail() {
    let bench = |_: &mut ControllerConfig| {};
    let sat = monte_carlo_saturation(63, 10_000.0, bench);
    assert!(sat < rb::CHATTER_PCT, "mc63, 10 kHz: {sat} %");
    let sat = monte_carlo_saturation(63, 10_000.0, |c| c.velocity_estimator_model_weight = 1.0);
    assert!(
        sat > 2.0 * rb::CHATTER_PCT,
        "mc63, 10 kHz, design mass: {sat} %"
    );
    let sat = monte_carlo_saturation(45, 1_000.0, bench);
    assert!(sat < rb::CHATTER_PCT, "mc45, 1 kHz: {sat} %");
    let sat = monte_carlo_saturation(45, 1_000.0, |c| c.backstepping.dsc_min_periods = 1.0);
    assert!(
        sat > 2.0 * rb::CHATTER_PCT,
        "mc45, 1 kHz, DSC at one period: {sat} %"
    );
}

/// `velocity_source = measured` (a rig with a velocity sensor) does not read the estimator, so
/// its weight changes nothing there, bit for bit; and that path holds mc63 off the rail too, and
/// mc20 (payload × 1.9), which limit-cycled there with the pressure-stage observer at 100 1/s
/// (measured over 3 s: 10.5 % saturated; 0 % at the bench's 200 1/s).
#[test]
fn measured_velocity_path_ignores_the_estimator_weight() {
    let to_measured = |c: &mut ControllerConfig| c.velocity_source = VelocitySource::Measured;
    let sat = monte_carlo_saturation(20, 10_000.0, to_measured);
    assert!(sat < rb::CHATTER_PCT, "mc20, measured velocity: {sat} %");
    let sat = monte_carlo_saturation(20, 10_000.0, |c| {
        to_measured(c);
        c.backstepping.pressure_observer_gain = 100.0;
    });
    assert!(
        sat > 2.0 * rb::CHATTER_PCT,
        "mc20, measured velocity, L_p = 100: {sat} %"
    );
    let measured = |weight: f64| {
        let p = rb::monte_carlo(64, rb::MONTE_CARLO_SEED).0.swap_remove(63);
        let mut cfg = rb::config(
            ControllerKind::CdobBackstepping,
            DemandCase::Case2,
            10_000.0,
            &p,
            rb::MONTE_CARLO_SEED + 64,
            SHORT,
        )
        .unwrap();
        cfg.controller.velocity_source = VelocitySource::Measured;
        cfg.controller.velocity_estimator_model_weight = weight;
        sim::run(&cfg).unwrap().metrics
    };
    let bench = measured(eha::control::bench::VELOCITY_MODEL_WEIGHT);
    assert_eq!(bench, measured(1.0));
    eprintln!(
        "mc63, measured velocity: max|e| {:.4} / {:.4} mm, saturated {:.2} / {:.2} %",
        bench[0].max_error_mm,
        bench[1].max_error_mm,
        bench[0].saturated_pct,
        bench[1].saturated_pct
    );
    assert!(bench[0].saturated_pct.max(bench[1].saturated_pct) < rb::CHATTER_PCT);
}

/// Flatness + PIDOB on a valve twice as fast as modelled (the T_sv × 0.5 corner), case 2, 10 kHz
/// and 1 kHz, over [`SHORT`]: the law inverts the valve open-loop (eq. 54), and with the former
/// bench numbers (k3 = 300 1/s, velocity estimate at 400 rad/s; measured over 10 s: 48 % / 45 %
/// saturated, 2.25 / 2.48 mm) it limit-cycles on the rail; with `bench::FLATNESS_PRESSURE_GAIN`
/// and `bench::FLATNESS_VELOCITY_BANDWIDTH` it holds the corner targets (measured over 10 s:
/// 0.030 mm, 0 % at 10 kHz; 0.030 mm, 0.01 % at 1 kHz).
#[test]
fn flatness_holds_the_fast_valve_corner() {
    let corner = rb::corner("valve_time_constant", false);
    for rate in [10_000.0, 1_000.0] {
        let run = |former: bool| {
            let mut cfg = rb::config(
                ControllerKind::FlatnessPidob,
                DemandCase::Case2,
                rate,
                &corner,
                0x8_2017,
                SHORT,
            )
            .unwrap();
            if former {
                cfg.controller.flatness.k3 = 300.0;
                cfg.controller.velocity_estimator.bandwidth = 400.0;
            }
            let m = sim::run(&cfg).unwrap().metrics;
            let (e, sat) = (
                m[0].max_error_mm.max(m[1].max_error_mm),
                m[0].saturated_pct.max(m[1].saturated_pct),
            );
            eprintln!("flatness, T_sv x 0.5, {rate} Hz, former {former}: max|e| {e:.4} mm, saturated {sat:.2} %");
            (e, sat)
        };
        let (e, sat) = run(false);
        assert!(
            e <= targets::CORNER_CASE2_MM && sat < targets::CORNER_SAT_PCT,
            "{rate} Hz: {e} mm, {sat} %"
        );
        let (e, sat) = run(true);
        assert!(
            e > targets::CORNER_CASE2_MM && sat > 5.0 * targets::CORNER_SAT_PCT,
            "{rate} Hz, former: {e} mm, {sat} %"
        );
    }
}

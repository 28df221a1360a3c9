//! The packaged FMUs through an independent importer: rust-fmi's `fmi` crate loads
//! `EhaController.fmu` and `EhaArmPlant.fmu` (unzips them, parses their modelDescription,
//! dlopens the binaries), and a Gauss–Seidel master wires them in closed loop on the paper's
//! demand case 1 for 1.5 s at a 1e-4 s communication step: plant outputs at t → controller,
//! controller `fmi2DoStep(t, h)`, controller `u` → plant, plant `fmi2DoStep(t, h)`. By the FMUs'
//! sampling convention this loop is the native closed loop of the core library, sampled at the
//! same instants; the test checks that the two agree.
//!
//! Tolerance. Both sides run the same Rust code on the same inputs, but the FMU binaries are a
//! separate build (release profile, LTO, remapped paths) from this test (test profile). Rust
//! keeps IEEE-754 semantics at every optimisation level (no fast-math, no implicit FMA) and both
//! call the same system libm, so the results are expected to be identical; what a different
//! build may legitimately change is the few-ulp result of intrinsics that are not correctly
//! rounded (`powi`). A closed loop that tracks contracts such perturbations instead of amplifying
//! them, so after 10⁴ steps they stay far below 1 nm (ulps of a 29 mm stroke are ~1e-18 m). The
//! bounds, 1 nm on positions and errors, 1 µV on voltages, 1e-6 m/s² on disturbance estimates,
//! are 10⁻⁵ of the paper's 0.1 mm accuracy and of the ~6 V control levels: any modelling or
//! wiring difference between the FMUs and the library (a missed input, a delay of one sample, a
//! different default) is orders of magnitude larger. The measured differences are printed.
//!
//! The FMUs come from `$EHA_FMU_DIR`, else `<workspace>/target/fmu`; build them with
//! `cargo run --release -p eha-packager` (build/test.sh does so before `cargo test`).

#[path = "../../support/packaged_fmus.rs"]
mod packaged_fmus;
use packaged_fmus::fmu_path;
#[path = "../../support/closed_loop_signals.rs"]
mod closed_loop_signals;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::{FmiImport, FmiInstance};

use eha::control::{AnyController, Controller, ControllerConfig};
use eha::plant::{Plant, PlantConfig};
use eha::types::{Demand, DemandCase};

const H: f64 = 1e-4;
const STEPS: usize = 15_000;
/// The default (bench) preset ramps the demand in over its first second.
const RAMP_STEPS: usize = 10_000;

struct Fmu {
    // Field order matters: the instance must be freed before its import (the unpacked folder).
    instance: InstanceCS,
    import: Fmi2Import,
}

impl Fmu {
    fn open(model_identifier: &str) -> Fmu {
        let import: Fmi2Import = fmi::import::from_path(fmu_path(model_identifier))
            .unwrap_or_else(|e| panic!("{model_identifier}: import failed: {e}"));
        let md = import.model_description();
        assert_eq!(md.fmi_version, "2.0");
        let mut instance = import
            .instantiate_cs(model_identifier, false, false)
            .unwrap_or_else(|e| panic!("{model_identifier}: fmi2Instantiate failed: {e}"));
        assert_eq!(Common::get_version(&instance), "2.0");
        assert_eq!(instance.get_types_platform(), "default");
        // fmi2SetupExperiment(start 0, no tolerance, no stop time) + EnterInitializationMode.
        FmiInstance::enter_initialization_mode(&mut instance, None, 0.0, None)
            .unwrap_or_else(|e| panic!("{model_identifier}: initialisation failed: {e:?}"));
        FmiInstance::exit_initialization_mode(&mut instance)
            .unwrap_or_else(|e| panic!("{model_identifier}: initialisation failed: {e:?}"));
        Fmu { instance, import }
    }

    fn vrs(&self, names: &[&str]) -> Vec<u32> {
        let md = self.import.model_description();
        names
            .iter()
            .map(|n| {
                md.model_variable_by_name(n)
                    .unwrap_or_else(|e| panic!("no variable {n}: {e}"))
                    .value_reference
            })
            .collect()
    }
}

/// One sample of the closed loop, at t = k·H.
#[derive(Clone, Copy, Debug, Default)]
struct Sample {
    /// Positions y1, y2 (m) at t.
    y: [f64; 2],
    /// Voltages u1, u2 (V) held over [t, t+H].
    u: [f64; 2],
    /// Tracking errors e1, e2 (m) at t.
    e: [f64; 2],
    /// Disturbance estimates (m/s²) at t.
    d_hat: [f64; 2],
}

fn case1(t: f64) -> Demand {
    DemandCase::Case1.demand(t, eha::params::table1::STROKE)
}

fn demand_inputs(d: &Demand) -> [f64; 6] {
    [
        d.position[0],
        d.position[1],
        d.velocity[0],
        d.velocity[1],
        d.acceleration[0],
        d.acceleration[1],
    ]
}

/// The core library's closed loop with the FMUs' defaults (coupled plant, CDOB + backstepping
/// with the bench preset: estimated velocity, DSC, 1 s start-up ramp-in): controller sampled at t, voltage held over [t, t+H].
fn native_closed_loop() -> Vec<Sample> {
    let mut plant = Plant::new(PlantConfig::default()).expect("default plant");
    let mut ctrl = AnyController::new(&ControllerConfig::default()).expect("default controller");
    let mut trace = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        let t = k as f64 * H;
        let d = case1(t);
        let m = plant.outputs().measurement;
        let out = ctrl.step(H, &m, &d);
        plant.step(out.voltage, &d, H).expect("plant step");
        let e = m.position - d.position;
        trace.push(Sample {
            y: [m.position[0], m.position[1]],
            u: [out.voltage[0], out.voltage[1]],
            e: [e[0], e[1]],
            d_hat: [out.disturbance_estimate[0], out.disturbance_estimate[1]],
        });
    }
    trace
}

fn fmu_closed_loop() -> Vec<Sample> {
    let mut ctl = Fmu::open("EhaController");
    let mut plant = Fmu::open("EhaArmPlant");
    let (measurements, demand) = (
        closed_loop_signals::measurements(),
        closed_loop_signals::demand(),
    );
    let meas_p = plant.vrs(&measurements);
    let index_of = |name: &str| measurements.iter().position(|m| *m == name).unwrap();
    let (y1_at, y2_at) = (index_of("y1"), index_of("y2"));
    let meas_c = ctl.vrs(&measurements);
    let ref_c = ctl.vrs(&demand);
    let ref_p = plant.vrs(&demand);
    let out_c = ctl.vrs(&["u1", "u2", "e1", "e2", "d1_hat", "d2_hat"]);
    let u_p = plant.vrs(&["u1", "u2"]);

    let mut y = [0.0; 8];
    let mut c_out = [0.0; 6];
    let mut trace = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        let t = k as f64 * H;
        let r = demand_inputs(&case1(t));
        plant
            .instance
            .get_real(&meas_p, &mut y)
            .expect("plant fmi2GetReal");
        ctl.instance
            .set_real(&meas_c, &y)
            .expect("controller fmi2SetReal");
        ctl.instance
            .set_real(&ref_c, &r)
            .expect("controller fmi2SetReal");
        ctl.instance
            .do_step(t, H, true)
            .expect("controller fmi2DoStep");
        ctl.instance
            .get_real(&out_c, &mut c_out)
            .expect("controller fmi2GetReal");
        plant
            .instance
            .set_real(&u_p, &c_out[..2])
            .expect("plant fmi2SetReal");
        plant
            .instance
            .set_real(&ref_p, &r)
            .expect("plant fmi2SetReal");
        plant
            .instance
            .do_step(t, H, true)
            .expect("plant fmi2DoStep");
        trace.push(Sample {
            y: [y[y1_at], y[y2_at]],
            u: [c_out[0], c_out[1]],
            e: [c_out[2], c_out[3]],
            d_hat: [c_out[4], c_out[5]],
        });
    }
    FmiInstance::terminate(&mut ctl.instance).expect("controller fmi2Terminate");
    FmiInstance::terminate(&mut plant.instance).expect("plant fmi2Terminate");
    trace
}

fn max_abs_diff(a: &[Sample], b: &[Sample], f: impl Fn(&Sample) -> [f64; 2]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| {
            let (fx, fy) = (f(x), f(y));
            [(fx[0] - fy[0]).abs(), (fx[1] - fy[1]).abs()]
        })
        .fold(0.0, f64::max)
}

#[test]
fn packaged_fmus_in_closed_loop_match_the_native_loop() {
    let fmu = fmu_closed_loop();
    let native = native_closed_loop();
    assert_eq!(fmu.len(), STEPS);

    // The comparison means something only if the loop works: once the start-up ramp-in is over
    // it tracks case 1 to within a tenth of a millimetre (the paper's case-1 accuracy), and
    // every voltage is within the ±10 V saturation.
    let settled = &native[RAMP_STEPS..];
    let worst_e = settled
        .iter()
        .flat_map(|s| s.e)
        .map(f64::abs)
        .fold(0.0, f64::max);
    assert!(
        worst_e < 1e-4,
        "native loop does not track: max |e| = {worst_e} m"
    );
    assert!(native
        .iter()
        .flat_map(|s| s.u)
        .all(|u| u.is_finite() && u.abs() <= 10.0));
    assert!(
        native.iter().flat_map(|s| s.u).any(|u| u.abs() > 0.1),
        "controller idle"
    );

    let dy = max_abs_diff(&fmu, &native, |s| s.y);
    let de = max_abs_diff(&fmu, &native, |s| s.e);
    let du = max_abs_diff(&fmu, &native, |s| s.u);
    let dd = max_abs_diff(&fmu, &native, |s| s.d_hat);
    eprintln!(
        "rust-fmi closed loop vs native over {} s: max|dy| = {dy:e} m, max|de| = {de:e} m, \
         max|du| = {du:e} V, max|dd_hat| = {dd:e} m/s2 (native settled max|e| = {worst_e:.3e} m)",
        STEPS as f64 * H
    );
    assert!(dy <= 1e-9, "positions differ by {dy} m");
    assert!(de <= 1e-9, "tracking errors differ by {de} m");
    assert!(du <= 1e-6, "voltages differ by {du} V");
    assert!(dd <= 1e-6, "disturbance estimates differ by {dd} m/s2");
}

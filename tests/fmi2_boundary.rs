//! The FMI boundary on the two real models: the generic suite (`boundary_suite`, the same rules
//! the layer's own tests check on a toy model in `src/fmi2/tests/boundary.rs`) and the rules
//! particular to each FMU.

#[path = "../src/fmi2/tests/common/mod.rs"]
mod fmi2_common;

/// A parameter set baked into the FMU's resources: the rules of fmi2Instantiate, fmi2Reset and
/// FMU states for it, on the controller (a module of this test binary, not a binary of its own).
#[path = "fmi2_boundary/baked.rs"]
mod baked;

use eha::fmi2::types::*;
use fmi2_common::*;

fn plant_drive() -> Drive {
    use eha::fmi2::Model;
    let first = 8u32;
    Drive {
        inputs: vec![0, 1],
        outputs: (first..first + 16).collect(),
        h: 1e-3,
        input_at: |t, k| {
            if k == 0 {
                2.0 * (20.0 * t).sin()
            } else {
                -1.5 * (30.0 * t).cos()
            }
        },
        param: (
            eha::fmu::EhaArmPlant::variables()
                .iter()
                .find(|v| v.name == "supply_pressure1")
                .unwrap()
                .vr,
            1.0,
            35e5,
        ),
    }
}

#[test]
fn generic_suite_plant() {
    boundary_suite::<eha::fmu::EhaArmPlant>(&plant_drive());
}

fn controller_drive() -> Drive {
    use eha::fmi2::Model;
    Drive {
        inputs: (0..14).collect(),
        outputs: (14..20).collect(),
        h: 1e-4,
        input_at: |t, k| {
            let w = (3.0 * t + k as f64).sin();
            match k / 2 {
                0 | 3 | 4 => 1e-3 * w,
                1 | 5 => 1e-2 * w,
                2 => 1e5 * w,
                _ => 0.1 * w,
            }
        },
        // k11 rather than u_max: the default (bench) preset ramps the demand in, so the first
        // samples stay far below any voltage limit, while k11 enters u at every sample.
        param: (
            eha::fmu::EhaController::variables()
                .iter()
                .find(|v| v.name == "k11")
                .unwrap()
                .vr,
            0.0,
            200.0,
        ),
    }
}

#[test]
fn generic_suite_controller() {
    boundary_suite::<eha::fmu::EhaController>(&controller_drive());
}

// ---------------------------------------------------------------------------------------------
// Model-specific rules of the two FMUs.
// ---------------------------------------------------------------------------------------------

mod controller_fmu {
    use super::*;
    use eha::control::{
        AnyController, Controller, ControllerConfig, ControllerKind, DerivativeMethod, Preset,
        VelocitySource,
    };
    use eha::fmu::EhaController as C;
    use eha::types::{Demand, Measurement, Vec2};

    fn param(cfg: &ControllerConfig, name: &str) -> f64 {
        (ControllerConfig::parameter(name).unwrap().get)(cfg)
    }

    /// The default preset is `bench` (code 3), with its Enumeration defaults (dsc, estimated
    /// velocity); another preset brings its own defaults back unless the user set them.
    #[test]
    fn the_default_preset_is_bench_and_carries_its_enumeration_defaults() {
        let (preset, dm, vs) = (
            vr_of::<C>("preset"),
            vr_of::<C>("derivative_method"),
            vr_of::<C>("velocity_source"),
        );
        let f = Fmu::<C>::new("c", false);
        assert_eq!(f.enter(), fmi2OK);
        assert_eq!(f.integer(preset), (fmi2OK, Preset::Bench as i32));
        assert_eq!(f.integer(dm), (fmi2OK, DerivativeMethod::Dsc as i32));
        assert_eq!(f.integer(vs), (fmi2OK, VelocitySource::Estimated as i32));
        let bench = ControllerConfig::default();
        assert_eq!(bench.preset, Preset::Bench);
        assert_eq!(f.get_real(vr_of::<C>("k11")), param(&bench, "k11"));
        assert_eq!(f.get_real(vr_of::<C>("startup_ramp_time")), 1.0);
        assert_eq!(f.set_integer(preset, Preset::CoupledArm as i32), fmi2OK);
        assert_eq!(f.integer(dm), (fmi2OK, DerivativeMethod::Difference as i32));
        assert_eq!(f.integer(vs), (fmi2OK, VelocitySource::Measured as i32));
        assert_eq!(f.get_real(vr_of::<C>("startup_ramp_time")), 0.0);
        // An explicit velocity_source survives any preset change; derivative_method follows.
        assert_eq!(f.set_integer(vs, VelocitySource::Measured as i32), fmi2OK);
        assert_eq!(f.set_integer(preset, Preset::Bench as i32), fmi2OK);
        assert_eq!(f.integer(dm), (fmi2OK, DerivativeMethod::Dsc as i32));
        assert_eq!(f.integer(vs), (fmi2OK, VelocitySource::Measured as i32));
        init_ok_after_enter(&f);
        assert_eq!(f.integer(vs), (fmi2OK, VelocitySource::Measured as i32));
    }

    #[test]
    fn an_explicit_gain_overrides_the_preset_in_either_order() {
        let paper = ControllerConfig::new(ControllerKind::CdobBackstepping, Preset::Paper);
        let (k11, k12, preset) = (vr_of::<C>("k11"), vr_of::<C>("k12"), vr_of::<C>("preset"));
        for preset_first in [true, false] {
            let f = Fmu::<C>::new("c", false);
            if preset_first {
                assert_eq!(f.set_integer(preset, 2), fmi2OK);
            }
            assert_eq!(f.set_real(k11, 123.0), fmi2OK);
            if !preset_first {
                assert_eq!(f.set_integer(preset, 2), fmi2OK);
            }
            assert_eq!(f.enter(), fmi2OK);
            assert_eq!(f.get_reals(&[k11, k12]), [123.0, param(&paper, "k12")]);
            init_ok_after_enter(&f);
            assert_eq!(f.get_reals(&[k11, k12]), [123.0, param(&paper, "k12")]);
        }
        // Switching back to the default preset (bench) restores its values, but keeps the
        // explicit one; so does switching to coupled_arm.
        for back in [Preset::Bench, Preset::CoupledArm] {
            let f = Fmu::<C>::new("c", false);
            let expected = ControllerConfig::new(ControllerKind::CdobBackstepping, back);
            assert_eq!(f.set_real(k11, 7.0), fmi2OK);
            assert_eq!(f.set_integer(preset, 2), fmi2OK);
            assert_eq!(f.set_integer(preset, back as i32), fmi2OK);
            assert_eq!(f.enter(), fmi2OK);
            assert_eq!(f.get_reals(&[k11, k12]), [7.0, param(&expected, "k12")]);
        }
    }

    fn init_ok_after_enter(f: &Fmu<C>) {
        let s = f.exit();
        assert!(s == fmi2OK || s == fmi2Warning, "{:?}", f.messages());
    }

    #[test]
    fn theorem2_violations_are_warnings_and_unusable_gains_errors() {
        let f = Fmu::<C>::new("c", false);
        assert_eq!(
            f.set_reals(&[vr_of::<C>("Kd12"), vr_of::<C>("Kd21")], &[10.0, 10.0]),
            fmi2OK
        );
        assert_eq!(f.init(), fmi2Warning);
        assert!(f.messages().iter().any(|e| e.status == fmi2Warning
            && e.category == "logStatusWarning"
            && e.message.contains("fmi2ExitInitializationMode")));
        assert_eq!(
            f.step(0.0, 1e-4),
            fmi2OK,
            "a warning leaves a usable controller"
        );
        // An observer gain that makes the observer unstable is rejected.
        let f = Fmu::<C>::new("c", false);
        assert_eq!(
            f.set_reals(
                &[vr_of::<C>("Kd11"), vr_of::<C>("Kd12"), vr_of::<C>("Kd21")],
                &[1.0, 100.0, 100.0]
            ),
            fmi2OK
        );
        assert_eq!(f.init(), fmi2Error);
        assert!(f.logged(fmi2Error, &["fmi2ExitInitializationMode", "unstable"]));
    }

    #[test]
    fn enumerations_accept_only_their_items() {
        let f = Fmu::<C>::new("c", false);
        for (name, bad) in [
            ("controller", 5),
            ("controller", 0),
            ("preset", 4),
            ("preset", 0),
            ("reference_source", 0),
            ("derivative_method", 3),
            ("velocity_source", -1),
        ] {
            assert_eq!(f.set_integer(vr_of::<C>(name), bad), fmi2Error);
            assert!(f.logged(fmi2Error, &[&format!("'{name}'"), "not an item"]));
            assert_eq!(f.reset(), fmi2OK);
        }
    }

    #[test]
    fn do_step_samples_the_inputs_at_t_and_holds_the_control_over_the_step() {
        for kind in [
            ControllerKind::CdobBackstepping,
            ControllerKind::HdobBackstepping,
            ControllerKind::FlatnessPidob,
            ControllerKind::RobustHinf,
        ] {
            let f = Fmu::<C>::new("c", false);
            assert_eq!(f.set_integer(vr_of::<C>("controller"), kind as i32), fmi2OK);
            assert_eq!(f.set_real(vr_of::<C>("y1_ref"), 0.004), fmi2OK);
            assert_eq!(f.enter(), fmi2OK);
            // Before the first sample: no voltage, error of the current inputs.
            let out = ["u1", "u2", "d1_hat", "d2_hat", "e1", "e2"].map(vr_of::<C>);
            assert_eq!(f.get_reals(&out), [0.0, 0.0, 0.0, 0.0, -0.004, 0.0]);
            init_ok_after_enter(&f);
            let mut native =
                AnyController::new(&ControllerConfig::new(kind, Preset::Bench)).unwrap();
            let h = 1e-4;
            for i in 0..200 {
                let t = i as f64 * h;
                let meas = Measurement {
                    position: Vec2::new(0.002 * (5.0 * t).sin(), -0.001 * t),
                    velocity: Vec2::new(0.01 * (5.0 * t).cos(), -0.001),
                    load_pressure: Vec2::new(3e5, -2e5),
                    spool_position: Vec2::new(1e-5, 0.0),
                };
                let demand = Demand {
                    position: Vec2::new(0.004 * (3.0 * t).sin(), 0.0),
                    velocity: Vec2::new(0.012 * (3.0 * t).cos(), 0.0),
                    acceleration: Vec2::new(-0.036 * (3.0 * t).sin(), 0.0),
                };
                let inputs = [
                    meas.position[0],
                    meas.position[1],
                    meas.velocity[0],
                    meas.velocity[1],
                    meas.load_pressure[0],
                    meas.load_pressure[1],
                    meas.spool_position[0],
                    meas.spool_position[1],
                    demand.position[0],
                    demand.position[1],
                    demand.velocity[0],
                    demand.velocity[1],
                    demand.acceleration[0],
                    demand.acceleration[1],
                ];
                let vrs: Vec<u32> = (0..14).collect();
                assert_eq!(f.set_reals(&vrs, &inputs), fmi2OK);
                assert_eq!(f.step(t, h), fmi2OK);
                let o = native.step(h, &meas, &demand);
                let e = meas.position - demand.position;
                let expect = [
                    o.voltage[0],
                    o.voltage[1],
                    o.disturbance_estimate[0],
                    o.disturbance_estimate[1],
                    e[0],
                    e[1],
                ];
                assert_eq!(
                    f.get_reals(&out)
                        .iter()
                        .map(|x| x.to_bits())
                        .collect::<Vec<_>>(),
                    expect.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    "{kind:?} at step {i}"
                );
                // Setting the next inputs does not change the held outputs.
                assert_eq!(f.set_real(0, 0.02), fmi2OK);
                assert_eq!(f.get_reals(&out[..2]), expect[..2]);
            }
        }
    }
}

mod plant_fmu {
    use super::*;
    use eha::fmu::EhaArmPlant as P;
    use eha::plant::{LoadModel, Plant, PlantConfig};
    use eha::types::Vec2;

    #[test]
    fn do_step_equals_the_native_plant_with_held_inputs() {
        for load in [LoadModel::Coupled, LoadModel::Paper] {
            let f = Fmu::<P>::new("p", false);
            assert_eq!(f.set_integer(vr_of::<P>("load_model"), load as i32), fmi2OK);
            assert_eq!(f.set_real(vr_of::<P>("y1_start"), 0.005), fmi2OK);
            assert_eq!(f.init(), fmi2OK);
            let cfg = PlantConfig {
                load_model: load,
                start_position: Vec2::new(0.005, 0.0),
                ..PlantConfig::default()
            };
            let mut native = Plant::new(cfg).unwrap();
            let names = [
                "y1", "v1", "pL1", "xv1", "y2", "v2", "pL2", "xv2", "a1", "a2", "theta1", "theta2",
                "FL1", "FL2", "d1", "d2",
            ];
            let out: Vec<u32> = names.iter().map(|n| vr_of::<P>(n)).collect();
            let h = 1e-3;
            for i in 0..100 {
                let t = i as f64 * h;
                let u = Vec2::new(3.0 * (10.0 * t).sin(), -2.0 * (7.0 * t).cos());
                let d = eha::types::DemandCase::Case1.demand(t, eha::params::table1::STROKE);
                let inputs = [
                    u[0],
                    u[1],
                    d.position[0],
                    d.position[1],
                    d.velocity[0],
                    d.velocity[1],
                    d.acceleration[0],
                    d.acceleration[1],
                ];
                assert_eq!(f.set_reals(&(0..8).collect::<Vec<u32>>(), &inputs), fmi2OK);
                assert_eq!(f.step(t, h), fmi2OK);
                native.step(u, &d, h).unwrap();
                let o = native.outputs();
                let m = o.measurement;
                let expect = [
                    m.position[0],
                    m.velocity[0],
                    m.load_pressure[0],
                    m.spool_position[0],
                    m.position[1],
                    m.velocity[1],
                    m.load_pressure[1],
                    m.spool_position[1],
                    o.acceleration[0],
                    o.acceleration[1],
                    o.joint_angle[0],
                    o.joint_angle[1],
                    o.load_force[0],
                    o.load_force[1],
                    o.disturbance[0],
                    o.disturbance[1],
                ];
                let got = f.get_reals(&out);
                for (k, (g, e)) in got.iter().zip(expect).enumerate() {
                    assert_eq!(g.to_bits(), e.to_bits(), "{load:?} step {i}: {}", names[k]);
                }
            }
        }
    }

    #[test]
    fn an_unusable_configuration_fails_initialization_with_the_reason() {
        let f = Fmu::<P>::new("p", false);
        // Inside the end stops' range check but beyond them: the plant refuses to start there.
        assert_eq!(f.set_real(vr_of::<P>("y1_start"), 0.5), fmi2OK);
        assert_eq!(f.enter(), fmi2OK);
        assert_eq!(f.exit(), fmi2Error);
        assert!(
            f.logged(fmi2Error, &["fmi2ExitInitializationMode", "y1_start"]),
            "{:?}",
            f.messages()
        );
    }
}

mod closed_loop {
    use super::*;
    use eha::control::{AnyController, Controller, ControllerConfig};
    use eha::fmu::{EhaArmPlant as P, EhaController as C};
    use eha::plant::{Plant, PlantConfig};
    use eha::types::DemandCase;

    /// The two FMUs wired Gauss-Seidel (controller first, plant second, same communication point)
    /// reproduce the native loop bit for bit: the sampling convention adds no delay.
    #[test]
    fn gauss_seidel_coupling_equals_the_native_loop_bit_for_bit() {
        let (h, n, l_max) = (1e-4, 3000, eha::params::table1::STROKE);
        let mut plant = Plant::new(PlantConfig::default()).unwrap();
        // The default (bench) preset without its 1 s start-up ramp-in, so that the 0.3 s run can
        // show that the loop tracks the demand itself (the ramp is compared sample by sample in
        // `do_step_samples_the_inputs_at_t_and_holds_the_control_over_the_step`).
        let mut ctrl = AnyController::new(&ControllerConfig {
            startup_ramp_time: 0.0,
            ..ControllerConfig::default()
        })
        .unwrap();
        let c = Fmu::<C>::new("ctrl", false);
        let p = Fmu::<P>::new("plant", false);
        assert_eq!(c.set_real(vr_of::<C>("startup_ramp_time"), 0.0), fmi2OK);
        init_ok(&c);
        init_ok(&p);
        let meas_names = ["y1", "y2", "v1", "v2", "pL1", "pL2", "xv1", "xv2"];
        let p_meas: Vec<u32> = meas_names.iter().map(|s| vr_of::<P>(s)).collect();
        let c_meas: Vec<u32> = meas_names.iter().map(|s| vr_of::<C>(s)).collect();
        let dem_names = [
            "y1_ref",
            "y2_ref",
            "y1_ref_der",
            "y2_ref_der",
            "y1_ref_der2",
            "y2_ref_der2",
        ];
        let c_dem: Vec<u32> = dem_names.iter().map(|s| vr_of::<C>(s)).collect();
        let p_dem: Vec<u32> = dem_names.iter().map(|s| vr_of::<P>(s)).collect();
        let (c_u, p_u) = (
            [vr_of::<C>("u1"), vr_of::<C>("u2")],
            [vr_of::<P>("u1"), vr_of::<P>("u2")],
        );
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let t = i as f64 * h;
            let d = DemandCase::Case1.demand(t, l_max);
            // Native.
            let m = plant.outputs().measurement;
            let u = ctrl.step(h, &m, &d).voltage;
            plant.step(u, &d, h).unwrap();
            // FMUs.
            let y = p.get_reals(&p_meas);
            assert_eq!(c.set_reals(&c_meas, &y), fmi2OK);
            let dv = [
                d.position[0],
                d.position[1],
                d.velocity[0],
                d.velocity[1],
                d.acceleration[0],
                d.acceleration[1],
            ];
            assert_eq!(c.set_reals(&c_dem, &dv), fmi2OK);
            assert_eq!(c.step(t, h), fmi2OK);
            let uf = c.get_reals(&c_u);
            assert_eq!(p.set_reals(&p_u, &uf), fmi2OK);
            assert_eq!(p.set_reals(&p_dem, &dv), fmi2OK);
            assert_eq!(p.step(t, h), fmi2OK);
            assert_eq!(
                [uf[0].to_bits(), uf[1].to_bits()],
                [u[0].to_bits(), u[1].to_bits()],
                "u at step {i}"
            );
            let yn = plant.outputs().measurement.position;
            let yf = p.get_reals(&p_meas[..2]);
            assert_eq!(
                [yf[0].to_bits(), yf[1].to_bits()],
                [yn[0].to_bits(), yn[1].to_bits()],
                "y at step {i}"
            );
            worst = worst.max((yn - d.position).amax());
        }
        // The loop actually tracks (a coupling test on a diverging loop would prove little).
        eprintln!(
            "closed loop: worst tracking error over {} s = {worst:.3e} m",
            n as f64 * h
        );
        assert!(worst < 2e-3, "tracking error {worst} m");
    }
}

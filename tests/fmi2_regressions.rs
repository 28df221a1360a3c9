//! Issue 9's defects, one test each, reproducing the repro through the generic ABI
//! functions (the fuzzer, `tests/fmi2_fuzz/`, looks for more of their kind in the packaged
//! libraries).

#[path = "../src/fmi2/tests/common/mod.rs"]
mod fmi2_common;

use eha::fmi2::types::*;
use eha::fmi2::Model;
use eha::fmu::{EhaArmPlant, EhaController};
use fmi2_common::*;

type Ctl = Fmu<EhaController>;
type Plant = Fmu<EhaArmPlant>;

const CONTROLLER_OUTPUTS: [&str; 6] = ["u1", "u2", "d1_hat", "d2_hat", "e1", "e2"];

fn vrs<M: Model>(names: &[&str]) -> Vec<u32> {
    names.iter().map(|n| vr_of::<M>(n)).collect()
}

/// A controller with the given Enumerations, initialized.
fn controller(enums: &[(&str, i32)]) -> Ctl {
    let f = Ctl::new("ctl", false);
    for &(name, x) in enums {
        assert_eq!(f.set_integer(vr_of::<EhaController>(name), x), fmi2OK);
    }
    init_ok(&f);
    f
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// (Enumeration, its value, an input to set, whether a good step comes first, h.)
type Repro = (&'static str, i32, Option<(&'static str, f64)>, bool, f64);

/// Defect 1: after a discarded step GetReal answered fmi2OK with NaN (d1_hat, d2_hat). Now the
/// outputs read after fmi2Discard are those of the last successful step (here: of
/// initialization, as no step succeeded), for each of the three repros and for each
/// controller with an observer.
#[test]
fn outputs_after_a_discarded_step_are_the_last_successful_ones() {
    let outputs = vrs::<EhaController>(&CONTROLLER_OUTPUTS);
    for controller_kind in 1..=3 {
        let repros: [Repro; 3] = [
            ("velocity_source", 2, None, false, 4.9e-324),
            ("reference_source", 2, None, false, 1e-300),
            ("velocity_source", 1, Some(("y1", 1e308)), true, 1e-4),
        ];
        for (enum_name, value, input, good_step_first, h) in repros {
            let f = controller(&[("controller", controller_kind), (enum_name, value)]);
            let mut t = 0.0;
            if good_step_first {
                assert_eq!(f.set_real(vr_of::<EhaController>("y1"), 1e-3), fmi2OK);
                assert_eq!(f.step(0.0, 1e-4), fmi2OK);
                t = 1e-4;
            }
            let good = f.get_reals(&outputs);
            if let Some((name, x)) = input {
                assert_eq!(f.set_real(vr_of::<EhaController>(name), x), fmi2OK);
            }
            let s = f.step(t, h);
            assert_eq!(
                s,
                fmi2Discard,
                "controller {controller_kind}, {enum_name} = {value}, h = {h}: {:?}",
                f.messages()
            );
            let after = f.get_reals(&outputs);
            assert!(after.iter().all(|x| x.is_finite()), "{after:?}");
            assert_eq!(
                bits(&after),
                bits(&good),
                "outputs after fmi2Discard are the last successful step's"
            );
            // The failed state itself can be saved, serialized and restored elsewhere, and shows
            // the same outputs.
            let st = f.get_state();
            let bytes = f.serialize(st);
            let g = Ctl::new("other", false);
            let (ds, gs) = g.deserialize(&bytes);
            assert_eq!(ds, fmi2OK, "{:?}", g.messages());
            assert_eq!(g.set_state(gs), fmi2OK);
            assert_eq!(bits(&g.get_reals(&outputs)), bits(&good));
        }
    }
}

/// Defect 2: with velocity_source = estimated or reference_source = filtered, a state saved after
/// initialization and before the first step held NaN placeholders and was refused. Now every one
/// of the 64 Enumeration combinations serializes there, deserializes in the same and in a fresh
/// instance, and continues bit for bit.
#[test]
fn every_controller_state_before_the_first_step_deserializes() {
    let inputs = vrs::<EhaController>(&["y1", "y2", "pL1", "pL2", "y1_ref", "y2_ref"]);
    let outputs = vrs::<EhaController>(&CONTROLLER_OUTPUTS);
    let run = |f: &Ctl| -> Vec<u64> {
        let mut out = Vec::new();
        for k in 0..5 {
            let t = k as f64 * 1e-4;
            let x: Vec<f64> = (0..inputs.len())
                .map(|i| 1e-3 * (t * 50.0 + i as f64).sin())
                .collect();
            assert_eq!(
                f.set_reals(&inputs, &[x[0], x[1], 1e5 * x[2], 1e5 * x[3], x[4], x[5]]),
                fmi2OK
            );
            assert_eq!(f.step(t, 1e-4), fmi2OK, "{:?}", f.messages());
            out.extend(bits(&f.get_reals(&outputs)));
        }
        out
    };
    let mut combinations = 0;
    for kind in 1..=4 {
        for preset in 1..=2 {
            for reference in 1..=2 {
                for derivative in 1..=2 {
                    for velocity in 1..=2 {
                        let f = controller(&[
                            ("controller", kind),
                            ("preset", preset),
                            ("reference_source", reference),
                            ("derivative_method", derivative),
                            ("velocity_source", velocity),
                        ]);
                        let st = f.get_state();
                        let bytes = f.serialize(st);
                        let expect = run(&f);
                        let (s, same) = f.deserialize(&bytes);
                        assert_eq!(
                            s,
                            fmi2OK,
                            "{kind} {preset} {reference} {derivative} {velocity}: {:?}",
                            f.messages()
                        );
                        assert_eq!(f.set_state(same), fmi2OK);
                        assert_eq!(run(&f), expect);
                        let g = Ctl::new("fresh", false);
                        let (s, fresh) = g.deserialize(&bytes);
                        assert_eq!(s, fmi2OK, "{:?}", g.messages());
                        assert_eq!(g.set_state(fresh), fmi2OK);
                        assert_eq!(run(&g), expect);
                        combinations += 1;
                    }
                }
            }
        }
    }
    assert_eq!(combinations, 64);
}

/// Defect 3: a crafted plant state (one dynamic-state value set to ~1.8e308, length and checksum
/// fixed) was accepted, and GetReal then answered fmi2OK with a1 = NaN. Now deserialization
/// checks the dynamic state against the plant's physical range and refuses it, naming the value.
#[test]
fn a_crafted_plant_state_outside_the_physical_range_is_refused() {
    let f = Plant::new("plant", false);
    init_ok(&f);
    assert_eq!(f.step(0.0, 1e-4), fmi2OK);
    let bytes = f.serialize(f.get_state());
    // Dynamic state: time, then y1 y2 v1 v2 pL1 pL2 xv1 xv2, then the held voltages and loads.
    for (index, name, value) in [
        (1, "y1", f64::MAX),
        (3, "v1", 1e10),
        (5, "pL1", -1e300),
        (7, "xv1", 1.0),
        (2, "y2", 0.5),
    ] {
        let crafted = serialized::with_dynamic(&bytes, index, value);
        let (s, _) = f.deserialize(&crafted);
        assert_eq!(s, fmi2Error, "{name} = {value} accepted");
        assert!(
            f.logged(fmi2Error, &["outside the model's range", name]),
            "{:?}",
            f.messages()
        );
        assert_eq!(f.reset(), fmi2OK);
        init_ok(&f);
    }
    // The untouched state (sealed the same way) is accepted: the refusal is about the value.
    let resealed = serialized::with_dynamic(
        &bytes,
        1,
        f64::from_bits(u64::from_le_bytes(
            bytes[serialized::layout(&bytes).unwrap().1[1]..][..8]
                .try_into()
                .unwrap(),
        )),
    );
    assert_eq!(f.deserialize(&resealed).0, fmi2OK, "{:?}", f.messages());
}

/// Defect 4: the plant's DoStep work grew with h / internal_step without bound (h = 100 s took
/// 2.8 s, h = 2499.9 s 50 s). Now a step needing more than `MAX_SUBSTEPS` substeps is discarded
/// before any work, with a message naming internal_step and the largest step that passes; the
/// outputs stay those of the last successful step.
#[test]
fn a_plant_step_needing_too_many_substeps_is_discarded_naming_the_parameter() {
    let outputs: Vec<u32> = EhaArmPlant::variables()
        .iter()
        .filter(|v| v.causality == eha::fmi2::Causality::Output)
        .map(|v| v.vr)
        .collect();
    let limit = eha::plant::MAX_SUBSTEPS as f64;
    for (internal_step, h) in [
        (None, 100.0),
        (None, 2499.9),
        (None, 1e308),
        (Some(1e-7), 5.0),
    ] {
        let f = Plant::new("plant", false);
        if let Some(dt) = internal_step {
            assert_eq!(
                f.set_real(vr_of::<EhaArmPlant>("internal_step"), dt),
                fmi2OK
            );
        }
        init_ok(&f);
        let before = f.get_reals(&outputs);
        assert_eq!(f.step(0.0, h), fmi2Discard, "h = {h}");
        assert!(
            f.logged(
                fmi2Discard,
                &["internal_step", "communication step", "substeps"]
            ),
            "{:?}",
            f.messages()
        );
        assert_eq!(bits(&f.get_reals(&outputs)), bits(&before));
        let mut last = 0.0;
        assert_eq!(
            unsafe {
                eha::fmi2::abi::get_real_status::<EhaArmPlant>(
                    f.c,
                    fmi2LastSuccessfulTime,
                    &mut last,
                )
            },
            fmi2OK
        );
        assert_eq!(last, 0.0);
    }
    // The largest step the bound admits at the default internal_step (50 µs) still runs.
    let f = Plant::new("plant", false);
    init_ok(&f);
    let default_internal_step = f.get_real(vr_of::<EhaArmPlant>("internal_step"));
    assert_eq!(
        f.step(0.0, limit * default_internal_step),
        fmi2OK,
        "{:?}",
        f.messages()
    );
}

/// Defect 5: a whitespace-only instanceName was accepted, and '#' in text from the environment
/// reached the logger unescaped (FMI 2.0 §2.1.5 reserves '#' for value references: a literal '#'
/// is written "##").
#[test]
fn blank_instance_names_are_refused_and_hash_is_escaped() {
    for name in [" ", "\t", " \t \n"] {
        let f = Ctl::try_new(name, &guid_c::<EhaController>(), fmi2CoSimulation, false);
        assert!(f.c.is_null(), "{name:?} accepted");
        assert!(
            f.logged(fmi2Error, &["instanceName", "whitespace"]),
            "{:?}",
            f.messages()
        );
    }
    // Text from the environment in a message: the resource location of a refused instance.
    let f = Ctl::try_new_with_resources(
        "arm#1",
        c"{00000000-0000-0000-0000-000000000000}",
        fmi2CoSimulation,
        true,
        Some(c"file:///tmp/arm#1/resources"),
    );
    assert!(f.c.is_null());
    assert!(
        f.logged(fmi2Error, &["'file:///tmp/arm##1/resources'"]),
        "{:?}",
        f.messages()
    );
    let f = Ctl::new("arm#1", true);
    assert_eq!(f.debug_logging(true, &["log#%x"]), fmi2Error);
    assert!(f.logged(fmi2Error, &["'log##%%x'"]), "{:?}", f.messages());
    for e in f.messages() {
        assert!(
            !e.message.replace("##", "").contains('#'),
            "unescaped '#': {:?}",
            e.message
        );
    }
}

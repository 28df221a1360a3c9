//! A parameter set baked into the controller's resources (`eha::fmi2::baked`, issue 12 part 5):
//! fmi2Instantiate applies it and accepts exactly the GUID derived from it; fmi2Reset and a
//! de-serialized FMU state return to it; the unbaked GUID with baked resources, the baked GUID
//! without them, a changed value and a set of another build are refused with a message.

use crate::fmi2_common::*;
use eha::fmi2::baked::{Assignment, BakedSet, Value, FILE};
use eha::fmi2::types::*;
use eha::fmi2::{Model, VarType};
use eha::fmu::EhaController;
use std::ffi::CString;
use std::path::{Path, PathBuf};

type Ctl = Fmu<EhaController>;

/// preset = paper (not the default), an Enumeration and two Reals overridden.
fn the_set() -> BakedSet<EhaController> {
    let a = |name: &str, v: Value| Assignment::new(name, v).unwrap();
    BakedSet::new(
        "Acme arm controller",
        "AcmeArmController",
        vec![
            a("preset", Value::Integer(2)),
            a("controller", Value::Integer(2)),
            a("u_max", Value::Real(9.5)),
            a("k11", Value::Real(120.0)),
        ],
    )
    .unwrap()
}

/// A resources folder holding `text` as the baked set, removed on drop.
struct Resources(PathBuf);

impl Resources {
    fn new(tag: &str, text: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("eha baked {tag} {}/resources", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(FILE), text).unwrap();
        Resources(dir)
    }
    /// The folder as a `file:` URI, the space percent-encoded as importers write it.
    fn uri(&self) -> CString {
        CString::new(format!(
            "file://{}",
            self.0.to_str().unwrap().replace(' ', "%20")
        ))
        .unwrap()
    }
}

impl Drop for Resources {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(self.0.parent().unwrap_or(Path::new("/nonexistent")));
    }
}

fn instantiate(guid: &str, resources: Option<&Resources>) -> Ctl {
    let guid = CString::new(guid).unwrap();
    let uri = resources.map(Resources::uri);
    Ctl::try_new_with_resources("ctl", &guid, fmi2CoSimulation, false, uri.as_deref())
}

/// Initialises the instance (fmi2Get* needs Initialization Mode) and answers every parameter's
/// value as it was then, as bits (Reals) or codes.
fn initialise(f: &Ctl) -> Vec<(String, u64)> {
    assert_eq!(f.setup(0.0), fmi2OK);
    assert_eq!(f.enter(), fmi2OK);
    let values = EhaController::variables()
        .iter()
        .filter(|v| v.causality == eha::fmi2::Causality::Parameter)
        .map(|v| {
            let x = match v.ty {
                VarType::Real { .. } => f.get_real(v.vr).to_bits(),
                _ => {
                    let (s, x) = f.integer(v.vr);
                    assert_eq!(s, fmi2OK, "{}: {:?}", v.name, f.messages());
                    x as u64
                }
            };
            (v.name.to_owned(), x)
        })
        .collect();
    assert_eq!(f.exit(), fmi2OK, "{:?}", f.messages());
    values
}

/// The same values from a model: the start values the baked modelDescription declares.
fn parameters_of(m: &EhaController) -> Vec<(String, u64)> {
    EhaController::variables()
        .iter()
        .filter(|v| v.causality == eha::fmi2::Causality::Parameter)
        .map(|v| {
            let x = match v.ty {
                VarType::Real { .. } => v.get_real(m).to_bits(),
                _ => v.get_integer(m) as u64,
            };
            (v.name.to_owned(), x)
        })
        .collect()
}

/// 200 steps of 0.1 ms of an initialised instance on a sine demand with the plant at rest; the
/// outputs' bits.
fn run(f: &Ctl) -> Vec<u64> {
    let meas: Vec<u32> = ["y1", "v1", "pL1", "xv1", "y2", "v2", "pL2", "xv2"]
        .iter()
        .map(|n| vr_of::<EhaController>(n))
        .collect();
    let refs: Vec<u32> = [
        "y1_ref",
        "y1_ref_der",
        "y1_ref_der2",
        "y2_ref",
        "y2_ref_der",
        "y2_ref_der2",
    ]
    .iter()
    .map(|n| vr_of::<EhaController>(n))
    .collect();
    let outs: Vec<u32> = ["u1", "u2", "d1_hat", "d2_hat", "e1", "e2"]
        .iter()
        .map(|n| vr_of::<EhaController>(n))
        .collect();
    let h = 1e-4;
    let mut bits = Vec::new();
    for k in 0..200 {
        let t = k as f64 * h;
        let w = std::f64::consts::PI;
        let r = [
            0.01 * (w * t).sin(),
            0.01 * w * (w * t).cos(),
            -0.01 * w * w * (w * t).sin(),
            0.005 * (w * t).sin(),
            0.005 * w * (w * t).cos(),
            -0.005 * w * w * (w * t).sin(),
        ];
        assert_eq!(
            f.set_reals(&meas, &[1e-4, 0.0, 1e5, 0.0, -1e-4, 0.0, 5e4, 0.0]),
            fmi2OK
        );
        assert_eq!(f.set_reals(&refs, &r), fmi2OK);
        assert_eq!(f.step(t, h), fmi2OK, "{:?}", f.messages());
        bits.extend(f.get_reals(&outs).iter().map(|x| x.to_bits()));
    }
    bits
}

/// An instance of the set baked into resources of its own, initialised: its parameters must be
/// the set's start values (those the baked modelDescription declares). Also answers them.
fn baked_instance(tag: &str) -> (BakedSet<EhaController>, Resources, Ctl, Vec<(String, u64)>) {
    let set = the_set();
    let res = Resources::new(tag, &set.to_text());
    let f = instantiate(&set.guid(), Some(&res));
    assert!(!f.c.is_null(), "{:?}", f.messages());
    let starts = parameters_of(&set.model().unwrap());
    assert_eq!(initialise(&f), starts);
    (set, res, f, starts)
}

#[test]
fn a_baked_instance_starts_at_the_set_and_steps_like_explicit_sets() {
    // Its parameters are the declared start values, the set's ...
    let (set, _res, baked, starts) = baked_instance("starts");
    // ... which are not the unbaked FMU's.
    assert_ne!(starts, parameters_of(&EhaController::new()));
    // The unbaked FMU with the same values set explicitly steps bit for bit alike.
    let explicit = Ctl::new("ctl", false);
    for a in &set.assignments {
        let st = match a.value {
            Value::Real(x) => explicit.set_real(a.variable.vr, x),
            Value::Integer(x) => explicit.set_integer(a.variable.vr, x),
            Value::Boolean(b) => explicit.set_boolean(a.variable.vr, b as i32),
        };
        assert_eq!(st, fmi2OK);
    }
    assert_eq!(initialise(&explicit), starts);
    let (b, e) = (run(&baked), run(&explicit));
    assert_eq!(b, e);
    let plain = Ctl::new("ctl", false);
    initialise(&plain);
    assert_ne!(run(&plain), b, "the set changes nothing: a weak test");
}

#[test]
fn reset_and_deserialized_states_return_to_the_baked_values() {
    let (_set, _res, f, starts) = baked_instance("reset");
    let first = run(&f);
    let s = f.get_state();
    let saved = f.serialize(s);
    assert_eq!(f.reset(), fmi2OK);
    let u_max = vr_of::<EhaController>("u_max");
    assert_eq!(f.set_real(u_max, 5.0), fmi2OK);
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(initialise(&f), starts);
    assert_eq!(f.get_real(u_max), 9.5);
    assert_eq!(run(&f), first, "a run after reset differs from the first");
    // A state it serialized restores in a baked instance, not in the unbaked FMU.
    let (st, mut restored) = f.deserialize(&saved);
    assert_eq!(st, fmi2OK, "{:?}", f.messages());
    assert_eq!(f.free_state(&mut restored), fmi2OK);
    let plain = Ctl::new("plain", false);
    let (st, _) = plain.deserialize(&saved);
    assert_eq!(st, fmi2Error);
    let mut s = s;
    assert_eq!(f.free_state(&mut s), fmi2OK);
}

#[test]
fn guids_that_do_not_match_the_binary_and_the_resources_are_refused() {
    let set = the_set();
    let own = eha::fmi2::guid::<EhaController>().unwrap();
    let res = Resources::new("guids", &set.to_text());
    // The unbaked modelDescription's GUID with the baked resources.
    let f = instantiate(&own, Some(&res));
    assert!(f.c.is_null());
    assert!(
        f.logged(
            fmi2Error,
            &[
                "is the one of the unbaked EhaController",
                "Acme arm controller"
            ]
        ),
        "{:?}",
        f.messages()
    );
    // The baked GUID without the resources (an importer that passes none, or the unbaked FMU's
    // binary under a baked modelDescription).
    let f = instantiate(&set.guid(), None);
    assert!(f.c.is_null());
    assert!(
        f.logged(
            fmi2Error,
            &["does not match", FILE, "fmuResourceLocation was NULL"]
        ),
        "{:?}",
        f.messages()
    );
    // The unbaked FMU is unaffected: its GUID, no baked file in its resources.
    let empty = Resources::new("empty", "");
    std::fs::remove_file(empty.0.join(FILE)).unwrap();
    let f = instantiate(&own, Some(&empty));
    assert!(!f.c.is_null(), "{:?}", f.messages());
    assert_eq!(initialise(&f), parameters_of(&EhaController::new()));
}

#[test]
fn a_changed_or_foreign_parameter_set_is_refused() {
    let set = the_set();
    let text = set.to_text();
    let guid = set.guid();
    let cases = [
        // A changed value: a valid set, but not the one the GUID was derived from.
        (text.replace("u_max = 9.5", "u_max = 9.6"), "does not match"),
        // A value outside the variable's range.
        (
            text.replace("u_max = 9.5", "u_max = 1e9"),
            "outside its range",
        ),
        (
            text.replace("k11 = 120", "k_11 = 120"),
            "no variable named 'k_11'",
        ),
        (
            text.replace("controller = hdob_backstepping", "controller = pid"),
            "'pid' is not an item",
        ),
        (
            text.replace("[parameters]\n", "[parameters]\ny1 = 0\n"),
            "'y1' is not a parameter",
        ),
        (
            text.replace(&set.base_guid, "{00000000-0000-0000-0000-000000000000}"),
            "rebake it",
        ),
        (text.replace("format = ", "format = x"), "format is"),
    ];
    for (i, (bad, expected)) in cases.iter().enumerate() {
        let res = Resources::new(&format!("bad{i}"), bad);
        let f = instantiate(&guid, Some(&res));
        assert!(f.c.is_null(), "accepted:\n{bad}");
        assert!(
            f.logged(fmi2Error, &[expected]),
            "{expected}: {:?}",
            f.messages()
        );
    }
}

#[test]
fn the_baked_model_description_is_generated_from_the_same_table() {
    let set = the_set();
    let xml = set.model_description().unwrap();
    assert!(xml.contains(&format!("guid=\"{}\"", set.guid())));
    assert!(xml.contains("modelName=\"Acme arm controller\""));
    assert!(xml.contains("modelIdentifier=\"AcmeArmController\""));
    assert!(xml.contains("<Real unit=\"V\" min=\"1e-3\" max=\"1e3\" start=\"9.5\"/>"));
    // Apart from identity and start values it is the unbaked modelDescription.
    let ours = eha::fmi2::model_description_xml::<EhaController>().unwrap();
    let strip = |x: &str| -> Vec<String> {
        x.lines()
            .filter(|l| {
                !(l.contains("start=")
                    || l.contains("modelName=")
                    || l.contains("guid=")
                    || l.contains("modelIdentifier="))
            })
            .map(str::to_owned)
            .collect()
    };
    assert_eq!(strip(&xml), strip(&ours));
    // The same set, parsed back from its text, is the same set.
    let again = BakedSet::<EhaController>::parse(&set.to_text()).unwrap();
    assert_eq!(again.to_text(), set.to_text());
    assert_eq!(again.guid(), set.guid());
    // The unbaked FMU's own modelIdentifier cannot be baked.
    let e = BakedSet::<EhaController>::new("X", "EhaController", vec![])
        .err()
        .unwrap();
    assert!(e.contains("the unbaked FMU's own"), "{e}");
}

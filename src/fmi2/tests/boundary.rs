//! The FMI boundary, rule by rule, against the toy model: every illegal input must answer the
//! standard's status with a message that names the call or the variable, store nothing, and
//! leave the process alive; and the generic suite (`boundary_suite`) on the toy. The product's
//! `tests/fmi2_boundary.rs` runs the same suite on the real models.

mod common;

use common::*;
use eha_fmi2::abi;
use eha_fmi2::types::*;
use std::ffi::CString;

type F = Fmu<Toy>;

fn ready() -> F {
    let f = F::new("toy", false);
    assert_eq!(f.init(), fmi2OK);
    f
}

/// Runs `n` steps of `h` from t = 0 with input u(t) = sin(t), returning every output (bits).
fn run(f: &F, t0: f64, n: usize, h: f64) -> Vec<u64> {
    let mut out = Vec::new();
    for i in 0..n {
        let t = t0 + i as f64 * h;
        assert_eq!(f.set_real(U, t.sin()), fmi2OK);
        assert_eq!(f.step(t, h), fmi2OK, "{:?}", f.messages());
        for x in f.get_reals(&[X, Y]) {
            out.push(x.to_bits());
        }
        out.push(f.integer(STEPS).1 as u64);
    }
    out
}

#[test]
fn model_description_is_deterministic_and_carries_the_guid() {
    let a = eha_fmi2::model_description_xml::<Toy>().unwrap();
    let b = eha_fmi2::model_description_xml::<Toy>().unwrap();
    assert_eq!(a, b);
    let guid = eha_fmi2::guid::<Toy>().unwrap();
    assert!(a.contains(&format!("guid=\"{guid}\"")));
    assert_eq!(guid.len(), 38);
    for needle in [
        "fmiVersion=\"2.0\"",
        "canHandleVariableCommunicationStepSize=\"true\"",
        "canGetAndSetFMUstate=\"true\"",
        "canSerializeFMUstate=\"true\"",
        "canBeInstantiatedOnlyOncePerProcess=\"false\"",
        "providesDirectionalDerivative=\"false\"",
        "<Unit name=\"m2/V2\"><BaseUnit kg=\"-2\" m=\"-2\" s=\"6\" A=\"2\"/></Unit>",
        "<Category name=\"logStatusError\"",
        "<DefaultExperiment startTime=\"0\" stopTime=\"10\" stepSize=\"1e-4\"/>",
        "<Unknown index=\"8\" dependencies=\"\"/>",
        "<Unknown index=\"9\" dependencies=\"1\"/>",
        "<Enumeration declaredType=\"ToyMode\" start=\"2\"/>",
    ] {
        assert!(a.contains(needle), "missing {needle} in\n{a}");
    }
    // InitialUnknowns: the calculated outputs and the calculated parameter, nothing else.
    let iu = &a[a.find("<InitialUnknowns>").unwrap()..a.find("</InitialUnknowns>").unwrap()];
    let idx: Vec<&str> = iu
        .match_indices("index=\"")
        .map(|(i, _)| &iu[i + 7..i + 7 + iu[i + 7..].find('"').unwrap()])
        .collect();
    assert_eq!(idx, ["8", "9", "10", "11"]);
    // Outputs with initial="calculated" carry no start value; inputs carry one.
    let y = &a[a.find("name=\"y\"").unwrap()..];
    assert!(!y[..y.find("</ScalarVariable>").unwrap()].contains("start="));
}

#[test]
fn instantiate_rejects_wrong_arguments_with_a_logged_reason() {
    let f = F::try_new(
        "toy",
        &CString::new("{00000000-0000-0000-0000-000000000000}").unwrap(),
        fmi2CoSimulation,
        false,
    );
    assert!(f.c.is_null());
    assert!(f.logged(
        fmi2Error,
        &[
            "GUID",
            "{00000000-0000-0000-0000-000000000000}",
            "different builds"
        ]
    ));

    let f = F::try_new("toy", &guid_c::<Toy>(), fmi2ModelExchange, false);
    assert!(f.c.is_null());
    assert!(f.logged(fmi2Error, &["fmuType", "Co-Simulation only"]));

    let f = F::try_new("toy", &guid_c::<Toy>(), 7, false);
    assert!(f.c.is_null());

    let f = F::try_new("", &guid_c::<Toy>(), fmi2CoSimulation, false);
    assert!(f.c.is_null());
    assert!(f.logged(fmi2Error, &["instanceName"]));

    let sink = Box::new(Sink::default());
    let cb = recording_callbacks(&sink);
    let g = guid_c::<Toy>();
    unsafe {
        // NULL instance name, NULL GUID.
        assert!(abi::instantiate::<Toy>(
            std::ptr::null(),
            fmi2CoSimulation,
            g.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0
        )
        .is_null());
        assert!(abi::instantiate::<Toy>(
            c"a".as_ptr(),
            fmi2CoSimulation,
            std::ptr::null(),
            std::ptr::null(),
            &cb,
            0,
            0
        )
        .is_null());
        // NULL callbacks, NULL logger: NULL without a crash.
        assert!(abi::instantiate::<Toy>(
            c"a".as_ptr(),
            fmi2CoSimulation,
            g.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0
        )
        .is_null());
        let no_logger = fmi2CallbackFunctions { logger: None, ..cb };
        assert!(abi::instantiate::<Toy>(
            c"a".as_ptr(),
            fmi2CoSimulation,
            g.as_ptr(),
            std::ptr::null(),
            &no_logger,
            0,
            0
        )
        .is_null());
    }
    assert_eq!(sink.0.borrow().len(), 2);
    assert!(sink.0.borrow().iter().all(|e| e.status == fmi2Error));
}

#[test]
fn illegal_call_sequences_answer_error_naming_call_and_state() {
    let f = F::new("toy", false);
    assert_eq!(f.step(0.0, 0.1), fmi2Error);
    assert!(f.logged(
        fmi2Error,
        &["fmi2DoStep", "illegal call sequence", "Instantiated"]
    ));
    // Now in Error: DoStep, Enter are illegal; Get, Reset are allowed.
    assert_eq!(f.enter(), fmi2Error);
    assert!(f.logged(fmi2Error, &["fmi2EnterInitializationMode", "state Error"]));
    assert_eq!(f.real(U).0, fmi2OK);
    assert_eq!(f.reset(), fmi2OK);

    // Get* is not allowed in Instantiated.
    assert_eq!(f.real(X).0, fmi2Error);
    assert!(f.logged(fmi2Error, &["fmi2GetReal", "Instantiated"]));
    assert_eq!(f.reset(), fmi2OK);
    // Exit without Enter; Terminate before init; SetupExperiment in InitializationMode.
    assert_eq!(f.exit(), fmi2Error);
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.terminate(), fmi2Error);
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.enter(), fmi2OK);
    assert_eq!(f.setup(0.0), fmi2Error);
    assert!(f.logged(fmi2Error, &["fmi2SetupExperiment", "InitializationMode"]));
    assert_eq!(f.reset(), fmi2OK);

    // After Terminate only Get*, Reset, Free, FMU-state functions.
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(f.terminate(), fmi2OK);
    assert_eq!(f.real(X).0, fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2Error);
    assert!(f.logged(fmi2Error, &["fmi2DoStep", "Terminated"]));
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
}

#[test]
fn null_pointers_are_rejected_and_null_component_is_harmless() {
    let nul = std::ptr::null_mut();
    let mut x = 0.0;
    let vr = 0u32;
    unsafe {
        assert_eq!(abi::do_step::<Toy>(nul, 0.0, 0.1, 0), fmi2Error);
        assert_eq!(abi::get_real::<Toy>(nul, &vr, 1, &mut x), fmi2Error);
        assert_eq!(abi::reset::<Toy>(nul), fmi2Error);
        assert_eq!(abi::enter_initialization_mode::<Toy>(nul), fmi2Error);
        assert_eq!(
            abi::set_debug_logging::<Toy>(nul, 1, 0, std::ptr::null()),
            fmi2Error
        );
        abi::free_instance::<Toy>(nul);
    }
    let f = ready();
    unsafe {
        assert_eq!(
            abi::get_real::<Toy>(f.c, std::ptr::null(), 1, &mut x),
            fmi2Error
        );
        assert!(f.logged(fmi2Error, &["vr[] is NULL"]));
        assert_eq!(f.reset(), fmi2OK);
        assert_eq!(
            abi::set_real::<Toy>(f.c, &vr, 1, std::ptr::null()),
            fmi2Error
        );
        assert!(f.logged(fmi2Error, &["value[] is NULL"]));
        assert_eq!(f.reset(), fmi2OK);
        // nvr = 0 with NULL arrays is legal.
        assert_eq!(
            abi::set_real::<Toy>(f.c, std::ptr::null(), 0, std::ptr::null()),
            fmi2OK
        );
        assert_eq!(
            abi::get_fmu_state::<Toy>(f.c, std::ptr::null_mut()),
            fmi2Error
        );
        assert_eq!(f.reset(), fmi2OK);
        let mut n = 0usize;
        assert_eq!(
            abi::serialized_fmu_state_size::<Toy>(f.c, std::ptr::null_mut(), &mut n),
            fmi2Error
        );
        assert_eq!(f.reset(), fmi2OK);
        assert_eq!(
            abi::set_debug_logging::<Toy>(f.c, 1, 2, std::ptr::null()),
            fmi2Error
        );
        assert_eq!(f.reset(), fmi2OK);
        assert_eq!(f.init(), fmi2OK);
        assert_eq!(
            abi::get_real_status::<Toy>(f.c, fmi2LastSuccessfulTime, std::ptr::null_mut()),
            fmi2Error
        );
    }
}

#[test]
fn unknown_and_wrong_type_references_are_rejected_and_nothing_is_stored() {
    let f = F::new("toy", false);
    assert_eq!(f.set_real(99, 1.0), fmi2Error);
    assert!(f.logged(fmi2Error, &["unknown value reference 99"]));
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.set_integer(K, 3), fmi2Error);
    assert!(f.logged(fmi2Error, &["'k'", "Real, not Integer"]));
    assert_eq!(f.reset(), fmi2OK);
    // A valid first element does not get stored when a later one is rejected.
    assert_eq!(f.set_reals(&[K, 99], &[7.0, 1.0]), fmi2Error);
    assert!(f.logged(fmi2Error, &["nothing was set"]));
    assert_eq!(f.get_reals(&[K]), [2.0]);
    assert_eq!(f.reset(), fmi2OK);
    // Outputs and calculated parameters cannot be set.
    assert_eq!(f.set_real(X, 1.0), fmi2Error);
    assert!(f.logged(fmi2Error, &["'x'", "output"]));
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.set_real(GAIN_SQ, 1.0), fmi2Error);
    assert!(f.logged(fmi2Error, &["'gain_sq'", "calculated parameter"]));
    assert_eq!(f.reset(), fmi2OK);
    // String functions: no String variables.
    let vr = U;
    let mut s: fmi2String = std::ptr::null();
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(
        unsafe { abi::get_string::<Toy>(f.c, &vr, 1, &mut s) },
        fmi2Error
    );
    assert!(f.logged(fmi2Error, &["'u'", "Real, not String"]));
}

#[test]
fn non_finite_and_out_of_range_values_are_rejected() {
    let f = F::new("toy", false);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(f.set_real(U, bad), fmi2Error);
        assert!(f.logged(fmi2Error, &["non-finite", "'u'"]));
        assert_eq!(f.get_reals(&[U]), [0.0], "nothing stored");
        assert_eq!(f.reset(), fmi2OK);
    }
    assert_eq!(f.set_real(K, 100.5), fmi2Error);
    assert!(f.logged(fmi2Error, &["'k'", "outside its range [0, 100]"]));
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.set_real(TAU, 0.0), fmi2Error);
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.set_integer(MODE, 3), fmi2Error);
    assert!(f.logged(
        fmi2Error,
        &[
            "'mode'",
            "not an item of enumeration ToyMode",
            "1 euler, 2 exact"
        ]
    ));
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.set_integer(FAIL_AT, -1), fmi2Error);
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.set_boolean(INVERT, 2), fmi2Error);
    assert!(f.logged(fmi2Error, &["fmi2Boolean", "'invert'"]));
    assert_eq!(f.reset(), fmi2OK);
    // Legal values pass.
    assert_eq!(f.set_real(K, 100.0), fmi2OK);
    assert_eq!(f.set_integer(MODE, 1), fmi2OK);
    assert_eq!(f.set_boolean(INVERT, fmi2True), fmi2OK);
}

#[test]
fn fixed_parameters_are_frozen_after_initialization_tunables_are_not() {
    let f = ready();
    assert_eq!(f.set_real(OFFSET, 0.5), fmi2OK);
    assert_eq!(f.get_real(Y), 0.5);
    assert_eq!(f.set_real(K, 3.0), fmi2Error);
    assert!(f.logged(fmi2Error, &["'k'", "fixed parameter"]));
}

#[test]
fn initialization_mode_reads_the_calculated_parameter_from_the_values_set() {
    let f = F::new("toy", false);
    assert_eq!(f.enter(), fmi2OK);
    assert_eq!(f.set_real(K, 3.0), fmi2OK);
    assert_eq!(f.get_real(GAIN_SQ), 9.0);
    assert_eq!(f.exit(), fmi2OK);
}

#[test]
fn exit_initialization_reports_warnings_and_rejects_unusable_configurations() {
    let f = F::new("toy", false);
    assert_eq!(f.set_real(TAU, 0.005), fmi2OK);
    assert_eq!(f.init(), fmi2Warning);
    // The '%' of the model's text reaches the printf-like logger escaped.
    assert!(f.logged(
        fmi2Warning,
        &["fmi2ExitInitializationMode", "below 1%% of a second"]
    ));
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.set_real(K, 0.0), fmi2OK);
    assert_eq!(f.init(), fmi2Error);
    assert!(f.logged(fmi2Error, &["fmi2ExitInitializationMode", "k = 0"]));
}

#[test]
fn bad_step_sizes_and_communication_points_are_rejected() {
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let f = ready();
        assert_eq!(f.step(0.0, h), fmi2Error);
        assert!(f.logged(fmi2Error, &["communicationStepSize", "finite and > 0"]));
    }
    let f = ready();
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    assert_eq!(f.step(0.2, 0.1), fmi2Error);
    assert!(f.logged(fmi2Error, &["currentCommunicationPoint 0.2", "0.1"]));
    let f = ready();
    assert_eq!(f.step(f64::NAN, 0.1), fmi2Error);
    // Rounding noise within 1e-9·max(1,|t|) is accepted; variable step sizes are.
    let f = ready();
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    assert_eq!(f.step(0.1 + 1e-12, 0.05), fmi2OK);
    assert_eq!(f.step(0.15, 0.3), fmi2OK);
    // A defined stop time is not passed.
    let f = F::new("toy", false);
    assert_eq!(
        unsafe { abi::setup_experiment::<Toy>(f.c, 0, 0.0, 0.0, 1, 0.25) },
        fmi2OK
    );
    assert_eq!(f.enter(), fmi2OK);
    assert_eq!(f.exit(), fmi2OK);
    assert_eq!(f.step(0.0, 0.25), fmi2OK);
    assert_eq!(f.step(0.25, 0.01), fmi2Error);
    assert!(f.logged(fmi2Error, &["stopTime"]));
}

#[test]
fn a_failed_step_is_discarded_and_the_status_functions_answer() {
    let f = F::new("toy", false);
    assert_eq!(f.set_integer(FAIL_AT, 3), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    assert_eq!(f.step(0.1, 0.1), fmi2OK);
    assert_eq!(f.step(0.2, 0.1), fmi2Discard);
    assert!(f.logged(fmi2Discard, &["fmi2DoStep", "failure requested at step 3"]));
    let mut t = f64::NAN;
    assert_eq!(
        unsafe { abi::get_real_status::<Toy>(f.c, fmi2LastSuccessfulTime, &mut t) },
        fmi2OK
    );
    assert!((t - 0.2).abs() < 1e-15);
    let mut term = 0;
    assert_eq!(
        unsafe { abi::get_boolean_status::<Toy>(f.c, fmi2Terminated, &mut term) },
        fmi2OK
    );
    assert_eq!(term, fmi2True);
    let mut st = 0;
    assert_eq!(
        unsafe { abi::get_status::<Toy>(f.c, fmi2DoStepStatus, &mut st) },
        fmi2Discard
    );
    assert_eq!(
        unsafe { abi::get_status::<Toy>(f.c, 42, &mut st) },
        fmi2Error
    );
    // In StepFailed: no further step; Get and Terminate are allowed.
    let f = F::new("toy", false);
    assert_eq!(f.set_integer(FAIL_AT, 1), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2Discard);
    assert_eq!(f.real(X).0, fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2Error);
    let f = F::new("toy", false);
    assert_eq!(f.set_integer(FAIL_AT, 1), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2Discard);
    assert_eq!(f.terminate(), fmi2OK);
}

#[test]
fn a_non_finite_output_is_caught_after_the_step() {
    let f = F::new("toy", false);
    assert_eq!(f.set_real(K, 100.0), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(f.set_real(U, 1e308), fmi2OK);
    assert_eq!(f.step(0.0, 10.0), fmi2Discard);
    assert!(f.logged(fmi2Discard, &["non-finite output", "'x'"]));
}

#[test]
fn unsupported_capabilities_answer_error_with_a_reason() {
    let f = ready();
    unsafe {
        assert_eq!(abi::cancel_step::<Toy>(f.c), fmi2Error);
        assert!(f.logged(fmi2Error, &["fmi2CancelStep", "canRunAsynchronuously"]));
        assert_eq!(f.reset(), fmi2OK);
        assert_eq!(f.init(), fmi2OK);
        let (vr, mut d) = (X, 0.0);
        assert_eq!(
            abi::get_directional_derivative::<Toy>(f.c, &vr, 1, &vr, 1, &1.0, &mut d),
            fmi2Error
        );
        assert!(f.logged(fmi2Error, &["providesDirectionalDerivative"]));
        assert_eq!(f.reset(), fmi2OK);
        assert_eq!(
            abi::set_real_input_derivatives::<Toy>(f.c, &U, 1, &1, &1.0),
            fmi2Error
        );
        assert!(f.logged(fmi2Error, &["canInterpolateInputs"]));
        assert_eq!(f.reset(), fmi2OK);
        assert_eq!(f.init(), fmi2OK);
        assert_eq!(
            abi::get_real_output_derivatives::<Toy>(f.c, &X, 1, &1, &mut d),
            fmi2Error
        );
        assert!(f.logged(fmi2Error, &["maxOutputDerivativeOrder"]));
    }
    assert_eq!(
        unsafe { std::ffi::CStr::from_ptr(abi::get_version()) }.to_bytes(),
        b"2.0"
    );
    assert_eq!(
        unsafe { std::ffi::CStr::from_ptr(abi::get_types_platform()) }.to_bytes(),
        b"default"
    );
}

#[test]
fn a_panic_in_the_model_is_contained_as_fatal() {
    let f = F::new("toy", false);
    assert_eq!(f.set_integer(FAIL_AT, PANIC_AT), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let s = f.step(0.0, 0.1);
    std::panic::set_hook(hook);
    assert_eq!(s, fmi2Fatal);
    assert!(f.logged(fmi2Fatal, &["fmi2DoStep", "panic", "on purpose"]));
    assert_eq!(f.reset(), fmi2Fatal);
    assert_eq!(f.real(X).0, fmi2Fatal);
    // Drop frees the instance: FreeInstance is the one call still allowed.
}

#[test]
fn logging_honours_set_debug_logging_and_escapes_percent() {
    let f = F::new("toy", false);
    assert_eq!(f.init(), fmi2OK);
    assert!(
        f.messages().is_empty(),
        "no debug messages while logging is off"
    );
    assert_eq!(f.debug_logging(true, &["logCalls"]), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    assert!(f.messages().iter().any(|e| e.category == "logCalls"
        && e.message.contains("fmi2DoStep(currentCommunicationPoint=0")));
    assert!(f.messages().iter().all(|e| e.instance == "toy"));
    assert_eq!(f.debug_logging(false, &[]), fmi2OK);
    f.clear();
    assert_eq!(f.step(0.1, 0.1), fmi2OK);
    assert!(f.messages().is_empty());
    // An unknown category is an error, and the message's '%' is escaped.
    assert_eq!(f.debug_logging(true, &["100%"]), fmi2Error);
    let e = f
        .messages()
        .into_iter()
        .find(|e| e.status == fmi2Error)
        .unwrap();
    assert!(e.message.contains("'100%%'"), "{e:?}");
    assert_eq!(e.category, "logStatusError");
    assert!(!e.message.replace("%%", "").contains('%'));
    // Errors are reported even with every category disabled.
    let f = F::new("toy", true);
    assert_eq!(f.debug_logging(false, &["logAll"]), fmi2OK);
    f.clear();
    assert_eq!(f.step(0.0, 0.1), fmi2Error);
    assert_eq!(f.messages().len(), 1);
}

#[test]
fn logging_on_sends_status_messages_but_no_trace_until_logcalls_is_named() {
    let calls = |f: &F| {
        f.messages()
            .into_iter()
            .filter(|e| e.category == "logCalls")
            .map(|e| e.message)
            .collect::<Vec<_>>()
    };
    let f = F::new("toy", true);
    assert_eq!(f.set_real(TAU, 0.005), fmi2OK);
    assert_eq!(f.init(), fmi2Warning);
    assert!(
        f.logged(fmi2Warning, &["fmi2ExitInitializationMode", "below 1%%"]),
        "warnings are sent with loggingOn = fmi2True"
    );
    assert_eq!(f.set_real(U, 0.5), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    assert_eq!(f.get_reals(&[X, Y]).len(), 2);
    assert!(calls(&f).is_empty(), "no trace unasked: {:?}", calls(&f));
    assert_eq!(f.step(5.0, 0.1), fmi2Error);
    assert!(f.logged(fmi2Error, &["fmi2DoStep", "does not continue"]));
    assert!(calls(&f).is_empty());
    // A discarded step is reported too.
    let f = F::new("toy", true);
    assert_eq!(f.set_integer(FAIL_AT, 1), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2Discard);
    assert!(f.logged(fmi2Discard, &["fmi2DoStep", "failure requested at step 1"]));
    assert!(calls(&f).is_empty());

    // Naming logCalls turns the trace on (and only it: the listed categories are the filter).
    let f = F::new("toy", true);
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(f.debug_logging(true, &["logCalls"]), fmi2OK);
    f.clear();
    assert_eq!(f.set_real(U, 0.5), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    f.get_reals(&[X]);
    let trace = calls(&f);
    assert_eq!(trace.len(), 3, "{trace:?}");
    assert!(trace[0].starts_with("fmi2SetReal(nvr=1)"), "{trace:?}");
    assert!(trace[1].starts_with("fmi2DoStep(currentCommunicationPoint=0"));
    assert!(trace[2].starts_with("fmi2GetReal(nvr=1)"));
    // Reset restores the categories of instantiation: no trace.
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    f.clear();
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    assert!(calls(&f).is_empty());

    // nCategories = 0 with loggingOn = fmi2True: "all debug messages shall be output" (FMI 2.0
    // §2.1.5), the trace included; with fmi2False: none, and errors are still sent.
    assert_eq!(f.debug_logging(true, &[]), fmi2OK);
    f.clear();
    assert_eq!(f.step(0.1, 0.1), fmi2OK);
    assert_eq!(calls(&f).len(), 1);
    assert_eq!(f.debug_logging(false, &[]), fmi2OK);
    f.clear();
    assert_eq!(f.step(0.2, 0.1), fmi2OK);
    assert!(f.messages().is_empty());
    assert_eq!(f.step(9.0, 0.1), fmi2Error);
    assert!(f.logged(fmi2Error, &["fmi2DoStep"]));

    // loggingOn = fmi2False: no trace either, errors sent; the trace only when named.
    let f = F::new("toy", false);
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
    assert!(f.messages().is_empty());
    assert_eq!(
        f.debug_logging(true, &["logStatusWarning", "logCalls"]),
        fmi2OK
    );
    assert_eq!(f.step(0.1, 0.1), fmi2OK);
    assert_eq!(calls(&f).len(), 2, "the SetDebugLogging call and the step");
    assert_eq!(f.debug_logging(false, &["logCalls"]), fmi2OK);
    f.clear();
    assert_eq!(f.step(0.2, 0.1), fmi2OK);
    assert!(f.messages().is_empty());
}

#[test]
fn fmu_state_round_trip_is_bit_exact() {
    let f = ready();
    run(&f, 0.0, 50, 0.01);
    let s = f.get_state();
    let first = run(&f, 0.5, 50, 0.01);
    assert_eq!(f.set_state(s), fmi2OK);
    assert_eq!(run(&f, 0.5, 50, 0.01), first);
    // Overwriting a state in place, then restoring it.
    let mut s2 = s;
    assert_eq!(unsafe { abi::get_fmu_state::<Toy>(f.c, &mut s2) }, fmi2OK);
    assert_eq!(s2, s);
    let second = run(&f, 1.0, 20, 0.01);
    assert_eq!(f.set_state(s), fmi2OK);
    assert_eq!(run(&f, 1.0, 20, 0.01), second);

    // Serialized into another instance (with different parameters set before).
    let bytes = f.serialize(s);
    let g = F::new("other", false);
    assert_eq!(g.set_real(K, 50.0), fmi2OK);
    let (st, gs) = g.deserialize(&bytes);
    assert_eq!(st, fmi2OK, "{:?}", g.messages());
    assert_eq!(g.set_state(gs), fmi2OK);
    assert_eq!(run(&g, 1.0, 20, 0.01), second);
    let mut s = s;
    assert_eq!(f.free_state(&mut s), fmi2OK);
    assert!(s.is_null());
    assert_eq!(f.free_state(&mut s), fmi2OK, "freeing NULL is a no-op");
    // A freed or foreign state is rejected.
    assert_eq!(f.set_state(s2), fmi2Error);
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.set_state(gs), fmi2Error);
    assert!(f.logged(
        fmi2Error,
        &["fmi2SetFMUstate", "not a live FMU state of this instance"]
    ));
}

#[test]
fn a_state_saved_before_an_error_restores_the_instance() {
    let f = ready();
    run(&f, 0.0, 10, 0.01);
    let s = f.get_state();
    let expect = run(&f, 0.1, 10, 0.01);
    assert_eq!(f.set_state(s), fmi2OK);
    assert_eq!(f.step(7.0, 0.01), fmi2Error);
    assert_eq!(f.set_state(s), fmi2OK);
    assert_eq!(run(&f, 0.1, 10, 0.01), expect);
}

#[test]
fn truncated_extended_or_corrupted_serialized_states_are_rejected() {
    let f = ready();
    run(&f, 0.0, 10, 0.01);
    let s = f.get_state();
    let bytes = f.serialize(s);
    assert_eq!(f.deserialize(&bytes).0, fmi2OK);
    let g = ready();
    let mut cases: Vec<(String, Vec<u8>)> = Vec::new();
    for n in [0, 1, 10, eha_fmi2::serialize::HEADER_LEN, bytes.len() - 1] {
        cases.push((format!("truncated to {n}"), bytes[..n].to_vec()));
    }
    let mut ext = bytes.clone();
    ext.push(0);
    cases.push(("extended".into(), ext));
    for i in 0..bytes.len() {
        let mut c = bytes.clone();
        c[i] ^= 0x5a;
        cases.push((format!("byte {i} flipped"), c));
    }
    for (what, c) in cases {
        g.clear();
        let (st, p) = g.deserialize(&c);
        assert_eq!(st, fmi2Error, "{what} was accepted");
        assert!(p.is_null());
        assert!(
            g.logged(fmi2Error, &["fmi2DeSerializeFMUstate"]),
            "{what}: {:?}",
            g.messages()
        );
        assert_eq!(g.reset(), fmi2OK);
    }
    // A state of another model type is rejected (GUID hash).
    let mut other = bytes.clone();
    other[12..20].copy_from_slice(&0u64.to_le_bytes());
    let (st, _) = g.deserialize(&other);
    assert_eq!(st, fmi2Error);
    assert!(g.logged(fmi2Error, &["another model or build"]));
}

#[test]
fn reset_equals_a_fresh_instance_bit_for_bit() {
    let fresh = ready();
    let expect = run(&fresh, 0.0, 100, 0.01);
    let f = F::new("toy", true);
    assert_eq!(f.set_real(K, 7.0), fmi2OK);
    assert_eq!(f.set_boolean(INVERT, 1), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    run(&f, 0.0, 33, 0.01);
    assert_eq!(f.debug_logging(true, &["logCalls"]), fmi2OK);
    assert_eq!(f.reset(), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    assert_eq!(run(&f, 0.0, 100, 0.01), expect);
    // Parameters are back at their start values.
    assert_eq!(f.get_reals(&[K, TAU, OFFSET]), [2.0, 0.5, 0.0]);
}

#[test]
fn two_interleaved_instances_equal_solo_runs() {
    let solo = |k: f64| {
        let f = F::new("solo", false);
        assert_eq!(f.set_real(K, k), fmi2OK);
        assert_eq!(f.init(), fmi2OK);
        run(&f, 0.0, 200, 0.005)
    };
    let (ea, eb) = (solo(3.0), solo(0.25));
    let a = F::new("a", false);
    let b = F::new("b", false);
    assert_eq!(a.set_real(K, 3.0), fmi2OK);
    assert_eq!(b.set_real(K, 0.25), fmi2OK);
    assert_eq!(a.init(), fmi2OK);
    assert_eq!(b.init(), fmi2OK);
    let (mut ra, mut rb) = (Vec::new(), Vec::new());
    for i in 0..200 {
        ra.extend(run(&a, i as f64 * 0.005, 1, 0.005));
        rb.extend(run(&b, i as f64 * 0.005, 1, 0.005));
    }
    assert_eq!(ra, ea);
    assert_eq!(rb, eb);
}

#[test]
fn a_thousand_instantiate_free_cycles_with_states_left_behind() {
    for i in 0..1000 {
        let f = F::new(&format!("cycle{i}"), i % 2 == 0);
        assert_eq!(f.init(), fmi2OK);
        assert_eq!(f.step(0.0, 0.01), fmi2OK);
        let _leaked_to_free_instance = f.get_state();
    }
}

fn toy_drive() -> Drive {
    Drive {
        inputs: vec![U],
        outputs: vec![X, Y],
        h: 0.01,
        input_at: |t, _| t.sin(),
        param: (K, 101.0, 5.0),
    }
}

#[test]
fn generic_suite_toy() {
    boundary_suite::<Toy>(&toy_drive());
}

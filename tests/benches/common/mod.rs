//! Shared by the benchmarks: a host that drives any [`Model`] through the generic
//! `eha::fmi2::abi` functions exactly as an FMI master calls an FMU's exports, a feedthrough
//! model that measures what the FMI layer itself costs, a recorded closed-loop trajectory
//! that puts controllers and plant in a realistic state, and the floors printed beside the
//! figures.
#![allow(dead_code)]

use eha::control::{AnyController, Controller, ControllerConfig, ControllerKind, Preset};
use eha::fmi2::abi;
use eha::fmi2::types::*;
use eha::fmi2::{
    positions, positions_len, Access, Dependencies, Model, ModelInfo, TypeDefinition, VarType,
    Variability, Variable, VariableTable,
};
use eha::params::table1::STROKE;
use eha::plant::{LoadModel, Plant, PlantConfig};
use eha::types::{Demand, DemandCase, Measurement, StateVisitor, Vec2};
use std::ffi::CString;
use std::marker::PhantomData;

/// Control (and communication) period of every benchmark (s): 10 kHz.
pub const DT: f64 = 1e-4;

/// Criterion settings short enough for a full `cargo bench` to take a few minutes.
pub fn criterion() -> criterion::Criterion {
    criterion::Criterion::default()
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(3))
        .sample_size(50)
        .configure_from_args()
}

// ---------------------------------------------------------------------------------------------
// The host.
// ---------------------------------------------------------------------------------------------

/// Discards every message; the benchmarks run with logging off, so it is only called for
/// errors, which the host's status checks report.
extern "C" fn quiet_logger(
    _: fmi2ComponentEnvironment,
    _: fmi2String,
    _: fmi2Status,
    _: fmi2String,
    _: fmi2String,
) {
}

/// `quiet_logger` as the variadic `fmi2CallbackLogger`. Passing only the fixed arguments, a
/// call through the variadic pointer type uses the same registers as the fixed-argument call
/// on the System V x86-64 and AArch64 ABIs (the layer never passes variadic arguments).
fn logger() -> fmi2CallbackLogger {
    type Fixed =
        extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String);
    let f: Fixed = quiet_logger;
    // SAFETY: see the doc comment: identical argument passing for the fixed arguments.
    Some(unsafe { std::mem::transmute::<Fixed, eha::fmi2::log::LoggerFn>(f) })
}

/// One FMU instance driven through the generic C ABI functions of `M`.
pub struct Host<M: Model> {
    c: fmi2Component,
    _callbacks: Box<fmi2CallbackFunctions>,
    /// Current communication point (s).
    pub t: f64,
    _m: PhantomData<M>,
}

impl<M: Model> Host<M> {
    /// Instantiates (logging off) and sets the Integer/Enumeration parameters `ints`, then
    /// runs SetupExperiment(0) + Enter/ExitInitializationMode. Panics on any failure.
    pub fn new(ints: &[(u32, i32)]) -> Self {
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: logger(),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        let guid = CString::new(eha::fmi2::guid::<M>().expect("guid")).unwrap();
        // SAFETY: valid strings and callbacks that outlive the instance (kept in `self`).
        let c = unsafe {
            abi::instantiate::<M>(
                c"bench".as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &*callbacks,
                fmi2False,
                fmi2False,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate failed");
        let h = Self {
            c,
            _callbacks: callbacks,
            t: 0.0,
            _m: PhantomData,
        };
        // SAFETY: `c` is a live instance of M; the arrays hold the stated counts.
        unsafe {
            for &(vr, v) in ints {
                assert_eq!(abi::set_integer::<M>(c, &vr, 1, &v), fmi2OK);
            }
            assert_eq!(
                abi::setup_experiment::<M>(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2OK
            );
            assert_eq!(abi::enter_initialization_mode::<M>(c), fmi2OK);
            let s = abi::exit_initialization_mode::<M>(c);
            assert!(s == fmi2OK || s == fmi2Warning, "exit init: {s}");
        }
        h
    }

    /// fmi2SetReal.
    #[inline]
    pub fn set_reals(&self, vr: &[u32], x: &[f64]) -> fmi2Status {
        debug_assert_eq!(vr.len(), x.len());
        // SAFETY: live instance; both arrays hold vr.len() elements.
        unsafe { abi::set_real::<M>(self.c, vr.as_ptr(), vr.len(), x.as_ptr()) }
    }

    /// fmi2GetReal.
    #[inline]
    pub fn get_reals(&self, vr: &[u32], x: &mut [f64]) -> fmi2Status {
        debug_assert_eq!(vr.len(), x.len());
        // SAFETY: live instance; both arrays hold vr.len() elements.
        unsafe { abi::get_real::<M>(self.c, vr.as_ptr(), vr.len(), x.as_mut_ptr()) }
    }

    /// fmi2DoStep(t, h), advancing `t` on success.
    #[inline]
    pub fn do_step(&mut self, h: f64) -> fmi2Status {
        // SAFETY: live instance.
        let s = unsafe { abi::do_step::<M>(self.c, self.t, h, fmi2True) };
        if s == fmi2OK {
            self.t += h;
        }
        s
    }

    /// One host round trip: SetReal(inputs), DoStep(h), GetReal(outputs). Panics unless every
    /// call answers fmi2OK, so a benchmark cannot silently time a failing FMU.
    #[inline]
    pub fn round_trip(&mut self, in_vr: &[u32], inputs: &[f64], out_vr: &[u32], out: &mut [f64]) {
        let a = self.set_reals(in_vr, inputs);
        let b = self.do_step(DT);
        let c = self.get_reals(out_vr, out);
        assert!(
            a == fmi2OK && b == fmi2OK && c == fmi2OK,
            "round trip at t = {}: SetReal {a}, DoStep {b}, GetReal {c}",
            self.t
        );
    }

    /// fmi2GetFMUstate: a snapshot to rewind to.
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: live instance, valid out pointer.
        assert_eq!(unsafe { abi::get_fmu_state::<M>(self.c, &mut s) }, fmi2OK);
        s
    }

    /// fmi2SetFMUstate back to `s` taken at time `t`.
    pub fn set_state(&mut self, s: fmi2FMUstate, t: f64) {
        // SAFETY: live instance, `s` from get_state of this instance.
        assert_eq!(unsafe { abi::set_fmu_state::<M>(self.c, s) }, fmi2OK);
        self.t = t;
    }
}

impl<M: Model> Drop for Host<M> {
    fn drop(&mut self) {
        // SAFETY: live instance, freed once (frees its FMU states too).
        unsafe { abi::free_instance::<M>(self.c) };
    }
}

// ---------------------------------------------------------------------------------------------
// The feedthrough floor: the same traffic as the controller FMU (14 Real inputs, 6 Real
// outputs) through the same generic layer, with no computation behind it.
// ---------------------------------------------------------------------------------------------

/// Inputs of [`Feedthrough`] (as many as the controller FMU has).
pub const FT_INPUTS: usize = 14;
/// Outputs of [`Feedthrough`] (as many as the controller FMU has).
pub const FT_OUTPUTS: usize = 6;

/// A model whose DoStep copies its first six inputs to its six outputs.
#[derive(Clone, Debug)]
pub struct Feedthrough {
    inputs: [f64; FT_INPUTS],
    outputs: [f64; FT_OUTPUTS],
}

const FT_IN_NAMES: [&str; FT_INPUTS] = [
    "in0", "in1", "in2", "in3", "in4", "in5", "in6", "in7", "in8", "in9", "in10", "in11", "in12",
    "in13",
];
const FT_OUT_NAMES: [&str; FT_OUTPUTS] = ["out0", "out1", "out2", "out3", "out4", "out5"];
const FT_DEPS: [[&str; 1]; FT_OUTPUTS] = [["in0"], ["in1"], ["in2"], ["in3"], ["in4"], ["in5"]];

static FT_VARS: [Variable<Feedthrough>; FT_INPUTS + FT_OUTPUTS] = {
    let blank = Variable::output(
        0,
        "",
        VarType::real(""),
        Variability::Continuous,
        "",
        Dependencies::AllInputs,
        |_| 0.0,
    );
    let mut v = [blank; FT_INPUTS + FT_OUTPUTS];
    let mut i = 0;
    while i < FT_INPUTS {
        v[i] = Variable {
            access: Access::RealAt {
                index: i,
                get: |m: &Feedthrough, i| m.inputs[i],
                set: Some(|m: &mut Feedthrough, i, x| m.inputs[i] = x),
            },
            ..Variable::input(
                i as u32,
                FT_IN_NAMES[i],
                VarType::real(""),
                "input copied to the output of the same index",
                |_| 0.0,
                |_, _| {},
            )
        };
        i += 1;
    }
    let mut k = 0;
    while k < FT_OUTPUTS {
        let j = FT_INPUTS + k;
        v[j] = Variable {
            access: Access::RealAt {
                index: k,
                get: |m: &Feedthrough, k| m.outputs[k],
                set: None,
            },
            ..Variable::output(
                j as u32,
                FT_OUT_NAMES[k],
                VarType::real(""),
                Variability::Continuous,
                "the input of the same index at the last DoStep",
                Dependencies::Only(&FT_DEPS[k]),
                |_| 0.0,
            )
        };
        k += 1;
    }
    v
};
static FT_POSITIONS: [u16; positions_len(&FT_VARS)] = positions(&FT_VARS);
static FT_TABLE: VariableTable<Feedthrough> = VariableTable::new(&FT_VARS, &FT_POSITIONS);

impl Model for Feedthrough {
    fn info() -> ModelInfo {
        ModelInfo {
            model_identifier: "Feedthrough",
            model_name: "Feedthrough",
            description: "benchmark floor: copies inputs to outputs",
            author: "eha contributors",
            version: "1",
            copyright: "eha contributors",
            license: "MIT OR Apache-2.0",
        }
    }
    fn variables() -> &'static VariableTable<Self> {
        &FT_TABLE
    }
    fn type_definitions() -> &'static [TypeDefinition] {
        &[]
    }
    fn new() -> Self {
        Self {
            inputs: [0.0; FT_INPUTS],
            outputs: [0.0; FT_OUTPUTS],
        }
    }
    fn update_initial_outputs(&mut self) -> Result<(), String> {
        Ok(())
    }
    fn exit_initialization(&mut self, _start_time: f64) -> Result<Vec<String>, String> {
        Ok(Vec::new())
    }
    fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), String> {
        self.outputs.copy_from_slice(&self.inputs[..FT_OUTPUTS]);
        Ok(())
    }
    fn rebuild(&mut self, _initialized: bool) -> Result<(), String> {
        Ok(())
    }
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        for x in &mut self.outputs {
            v.real(x);
        }
    }
}

/// Value references of the feedthrough's inputs and outputs.
pub fn feedthrough_vrs() -> ([u32; FT_INPUTS], [u32; FT_OUTPUTS]) {
    (
        std::array::from_fn(|i| i as u32),
        std::array::from_fn(|k| (FT_INPUTS + k) as u32),
    )
}

/// The cheapest call into a shared library: an out-of-line `extern "C"` function with the
/// signature of fmi2DoStep that does nothing but answer fmi2OK.
#[inline(never)]
pub extern "C" fn empty_do_step(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    no_prior: fmi2Boolean,
) -> fmi2Status {
    std::hint::black_box((c, t, h, no_prior));
    fmi2OK
}

// ---------------------------------------------------------------------------------------------
// The realistic state: a recorded closed loop.
// ---------------------------------------------------------------------------------------------

/// The four controller kinds with their benchmark labels.
pub const KINDS: [(ControllerKind, &str); 4] = [
    (ControllerKind::CdobBackstepping, "cdob_backstepping"),
    (ControllerKind::HdobBackstepping, "hdob_backstepping"),
    (ControllerKind::FlatnessPidob, "flatness_pidob"),
    (ControllerKind::RobustHinf, "robust_hinf"),
];

/// Closed-loop samples run before the replayed window, so observers and filters have left
/// their initial transient (0.03 s at 10 kHz).
pub const SETTLE: usize = 300;
/// Samples of the settled closed loop replayed by a benchmark (0.2 s at 10 kHz).
pub const REPLAY: usize = 2000;

/// One sample of a recorded closed loop.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// What the controller saw at the sample.
    pub meas: Measurement,
    /// The demand at the sample.
    pub demand: Demand,
    /// The voltage the controller answered (V), held by the plant over the next period.
    pub voltage: Vec2,
}

/// A closed loop of one controller (coupled-arm preset) on a default plant, demand case 1, at
/// 10 kHz from t = 0, recorded for [`SETTLE`] + [`REPLAY`] samples.
pub struct Recording {
    /// The controller before sample [`SETTLE`].
    pub controller: AnyController,
    /// The plant at sample [`SETTLE`].
    pub plant: Plant,
    /// Every sample from t = 0; the replayed window is `samples[SETTLE..]`.
    pub samples: Vec<Sample>,
}

impl Recording {
    /// The replayed window.
    pub fn window(&self) -> &[Sample] {
        &self.samples[SETTLE..]
    }
}

/// A default plant with the given load model.
pub fn plant(load: LoadModel) -> Plant {
    Plant::new(PlantConfig {
        load_model: load,
        ..PlantConfig::default()
    })
    .expect("default plant")
}

/// The benchmark controller of `kind`: the coupled-arm preset, everything else default.
pub fn controller(kind: ControllerKind) -> AnyController {
    AnyController::new(&ControllerConfig::new(kind, Preset::CoupledArm)).expect("controller")
}

/// The demand of the benchmarks at time `t` (s): the paper's case 1 over the full stroke.
pub fn demand(t: f64) -> Demand {
    DemandCase::Case1.demand(t, STROKE)
}

/// One closed-loop sample: measure, control, and hold the voltage over [t, t + DT].
#[inline]
pub fn closed_loop_step<C: Controller>(c: &mut C, p: &mut Plant, t: f64) -> Sample {
    let meas = p.outputs().measurement;
    let d = demand(t);
    let u = c.step(DT, &meas, &d).voltage;
    p.step(u, &d, DT).expect("closed-loop plant step");
    Sample {
        meas,
        demand: d,
        voltage: u,
    }
}

/// Runs the closed loop of `kind` on a plant of `load` and records it.
pub fn record(kind: ControllerKind, load: LoadModel) -> Recording {
    let mut c = controller(kind);
    let mut p = plant(load);
    let mut samples = Vec::with_capacity(SETTLE + REPLAY);
    let mut start = None;
    for k in 0..SETTLE + REPLAY {
        if k == SETTLE {
            start = Some((c.clone(), p.clone()));
        }
        samples.push(closed_loop_step(&mut c, &mut p, k as f64 * DT));
    }
    let (controller, plant) = start.expect("SETTLE < SETTLE + REPLAY");
    Recording {
        controller,
        plant,
        samples,
    }
}

/// The value references of the variables `names` of model `M` (panics on an unknown name).
pub fn vrs<M: Model, const N: usize>(names: [&str; N]) -> [u32; N] {
    names.map(|n| {
        M::variables()
            .by_name(n)
            .unwrap_or_else(|| panic!("no variable {n}"))
            .vr
    })
}

/// The controller FMU's inputs, in the order of [`controller_inputs`].
pub const CONTROLLER_INPUTS: [&str; 14] = [
    "y1",
    "y2",
    "v1",
    "v2",
    "pL1",
    "pL2",
    "xv1",
    "xv2",
    "y1_ref",
    "y2_ref",
    "y1_ref_der",
    "y2_ref_der",
    "y1_ref_der2",
    "y2_ref_der2",
];

/// The controller FMU's outputs.
pub const CONTROLLER_OUTPUTS: [&str; 6] = ["u1", "u2", "d1_hat", "d2_hat", "e1", "e2"];

/// The plant FMU's inputs, in the order of [`plant_inputs`].
pub const PLANT_INPUTS: [&str; 8] = [
    "u1",
    "u2",
    "y1_ref",
    "y2_ref",
    "y1_ref_der",
    "y2_ref_der",
    "y1_ref_der2",
    "y2_ref_der2",
];

/// The plant FMU's measured outputs.
pub const PLANT_OUTPUTS: [&str; 8] = ["y1", "v1", "pL1", "xv1", "y2", "v2", "pL2", "xv2"];

/// The controller FMU's 14 inputs of a sample, in value-reference order
/// (y1 y2 v1 v2 pL1 pL2 xv1 xv2 y1_ref y2_ref y1_ref_der y2_ref_der y1_ref_der2 y2_ref_der2).
pub fn controller_inputs(s: &Sample) -> [f64; 14] {
    let m = &s.meas;
    let d = &s.demand;
    [
        m.position[0],
        m.position[1],
        m.velocity[0],
        m.velocity[1],
        m.load_pressure[0],
        m.load_pressure[1],
        m.spool_position[0],
        m.spool_position[1],
        d.position[0],
        d.position[1],
        d.velocity[0],
        d.velocity[1],
        d.acceleration[0],
        d.acceleration[1],
    ]
}

/// The plant FMU's 8 inputs of a sample, in value-reference order
/// (u1 u2 y1_ref y2_ref y1_ref_der y2_ref_der y1_ref_der2 y2_ref_der2).
pub fn plant_inputs(s: &Sample) -> [f64; 8] {
    let d = &s.demand;
    [
        s.voltage[0],
        s.voltage[1],
        d.position[0],
        d.position[1],
        d.velocity[0],
        d.velocity[1],
        d.acceleration[0],
        d.acceleration[1],
    ]
}

/// An FMU replaying a recorded window in a loop: `inputs[..SETTLE]` bring it into the
/// recorded state at construction, then every [`Self::round_trip`] sends the next input set of
/// the window, and at the window's end the FMU is rewound with fmi2SetFMUstate (one rewind per
/// [`REPLAY`] round trips, which the figure includes).
pub struct Replay<M: Model, const N: usize> {
    host: Host<M>,
    in_vr: [u32; N],
    inputs: Vec<[f64; N]>,
    snapshot: fmi2FMUstate,
    t0: f64,
    k: usize,
}

impl<M: Model, const N: usize> Replay<M, N> {
    /// `inputs`: one input set per sample from t = 0 ([`SETTLE`] + [`REPLAY`] of them).
    pub fn new(mut host: Host<M>, in_vr: [u32; N], inputs: Vec<[f64; N]>, out_vr: &[u32]) -> Self {
        let mut out = vec![0.0; out_vr.len()];
        for x in &inputs[..SETTLE] {
            host.round_trip(&in_vr, x, out_vr, &mut out);
        }
        let snapshot = host.get_state();
        let t0 = host.t;
        Self {
            host,
            in_vr,
            inputs,
            snapshot,
            t0,
            k: SETTLE,
        }
    }

    /// One host round trip with the next recorded inputs. Out of line so that a profiler
    /// (`valgrind --tool=callgrind`) reports its inclusive cost and call count.
    #[inline(never)]
    pub fn round_trip(&mut self, out_vr: &[u32], out: &mut [f64]) {
        self.host
            .round_trip(&self.in_vr, &self.inputs[self.k], out_vr, out);
        self.k += 1;
        if self.k == self.inputs.len() {
            self.host.set_state(self.snapshot, self.t0);
            self.k = SETTLE;
        }
    }
}

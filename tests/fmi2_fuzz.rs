//! Call-sequence fuzzer for the two packaged FMUs (issue 9).
//!
//! Each FMU's shared library is taken out of its `.fmu` (`$EHA_FMU_DIR`, else `target/fmu`:
//! `cargo run --release -p eha-packager` or `build/test.sh` writes them), loaded with `dlopen`
//! and driven through its exported C symbols only, as a simulation tool would. A sequence is a
//! stateful random walk over the whole API: it mostly follows the calls a master makes in the
//! instance's current state (so it reaches deep states), and one call in six is hostile: NULL
//! pointers, unknown and duplicate value references, NaN, ±inf, denormals, ±1e308, huge and tiny
//! step sizes, calls out of order, crafted serialized states (a value replaced and the length and
//! checksum fixed up), debug-logging categories with '#' and '%' in them, NULL components.
//!
//! Each sequence runs in a forked child with a time limit. Checked on every call:
//! * no crash (signal), no hang (time limit), no status outside the six legal values;
//! * no non-finite value returned with fmi2OK (GetReal, GetRealStatus), Integer and Boolean
//!   values within their declared ranges;
//! * after fmi2Discard the outputs are those of the last successful step, and
//!   fmi2LastSuccessfulTime is the start of the discarded step;
//! * fmi2Instantiate refuses an empty/blank/NULL name, a wrong GUID or type, NULL callbacks;
//!   every function answers fmi2Error for a NULL component;
//! * every message reaching the logger has a legal status and a declared category, and is a
//!   printf-safe, FMI-escaped string ('%' only as "%%", '#' only as "##", FMI 2.0 §2.1.5);
//! * every FMU state the FMU hands out (fmi2GetFMUstate, fmi2DeSerializeFMUstate) is restored by
//!   fmi2SetFMUstate, survives fmi2SerializeFMUstate + fmi2DeSerializeFMUstate in the same and in
//!   a fresh instance, and in all three cases reproduces the variables and the next three steps
//!   bit for bit.
//!
//! A failing sequence is minimised (delta debugging over its call list, each candidate replayed
//! in a fresh child) and printed call by call with the seed that replays it.
//!
//! Environment: `EHA_FUZZ_SEQUENCES` sequences per FMU (default [`DEFAULT_SEQUENCES`]),
//! `EHA_FUZZ_SEED` (a number, or `random`; default fixed so CI is reproducible),
//! `EHA_FUZZ_FIRST` the index of the first sequence (to replay one: `EHA_FUZZ_FIRST=k
//! EHA_FUZZ_SEQUENCES=1`), `EHA_FUZZ_TIMEOUT_MS` the time limit of one sequence.

// The standard's C names (fmi2OK, ...) are matched as constants.
#![allow(non_upper_case_globals)]

#[path = "../src/fmi2/tests/common/mod.rs"]
mod fmi2_common;
mod fmi2_packaged;

use eha::fmi2::types::*;
use eha::fmi2::xml::LOG_CATEGORIES;
use eha::fmi2::{BaseType, Causality, Model, TypeDefinition, VarType, Variable};
use eha::rng::NormalRng;
use fmi2_common::{recording_logger, serialized, Sink};
use fmi2_packaged::{packaged_library, Api};
use std::ffi::{c_void, CStr, CString};
use std::fmt::Write as _;
use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Sequences per FMU in the default test run.
const DEFAULT_SEQUENCES: usize = 2000;
/// Seed of the default run.
const DEFAULT_SEED: u64 = 0x0915_5eed;
/// Time limit of one sequence (a loaded 2-core CI machine; a sequence takes milliseconds).
const DEFAULT_TIMEOUT_MS: u64 = 20_000;
/// Most calls in one sequence (the shared record buffer).
const MAX_CALLS: usize = 160;
/// Most value references in one Get/Set call.
const MAXV: usize = 16;
/// Communication step of the state-verification probe (s).
const PROBE_H: f64 = 1e-4;

// ---------------------------------------------------------------------------------------------
// The library, through its exported symbols.
// ---------------------------------------------------------------------------------------------

/// What the fuzzer needs to know of one variable (from the model's table).
struct VarInfo {
    name: &'static str,
    ty: VarType,
}

/// One FMU under test: its library and what its variable table says.
struct Target {
    id: &'static str,
    /// By value reference.
    vars: std::collections::BTreeMap<u32, VarInfo>,
    /// Every value reference, in table order.
    all: Vec<u32>,
    types: &'static [TypeDefinition],
    guid: CString,
    api: Api,
    reals: Vec<u32>,
    integers: Vec<u32>,
    inputs: Vec<u32>,
    outputs: Vec<u32>,
    real_params: Vec<u32>,
    integer_params: Vec<u32>,
}

impl Target {
    /// Unpacks `<id>.fmu`'s linux64 binary, checks it is the build of this source tree (same
    /// GUID as the library's variable table) and loads it.
    fn open<M: Model>() -> Target {
        let id = M::info().model_identifier;
        let types = M::type_definitions();
        let guid = eha::fmi2::guid::<M>().unwrap();
        let dir = std::env::temp_dir().join(format!("eha-fuzz-{}-{id}", std::process::id()));
        let lib_path = packaged_library::<M>(&dir);
        let c_path = CString::new(lib_path.to_str().unwrap()).unwrap();
        // SAFETY: loading a shared library; its initialisers are Rust's (none with side effects).
        let lib = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        assert!(!lib.is_null(), "dlopen {} failed", lib_path.display());
        let _ = std::fs::remove_dir_all(&dir);
        // SAFETY: the library exports the FMI 2.0 CS functions (the importer test checks the
        // signatures against the standard's headers).
        let api = unsafe { Api::load(lib) };
        let of = |f: &dyn Fn(&Variable<M>) -> bool| -> Vec<u32> {
            M::variables()
                .iter()
                .filter(|v| f(v))
                .map(|v| v.vr)
                .collect()
        };
        let base = |v: &Variable<M>| v.ty.base();
        Target {
            id,
            vars: M::variables()
                .iter()
                .map(|v| {
                    (
                        v.vr,
                        VarInfo {
                            name: v.name,
                            ty: v.ty,
                        },
                    )
                })
                .collect(),
            all: of(&|_| true),
            types,
            guid: CString::new(guid).unwrap(),
            api,
            reals: of(&|v| base(v) == BaseType::Real),
            integers: of(&|v| base(v) == BaseType::Integer),
            inputs: of(&|v| v.causality == Causality::Input && base(v) == BaseType::Real),
            outputs: of(&|v| v.causality == Causality::Output && base(v) == BaseType::Real),
            real_params: of(&|v| v.causality == Causality::Parameter && base(v) == BaseType::Real),
            integer_params: of(&|v| {
                v.causality == Causality::Parameter && base(v) == BaseType::Integer
            }),
        }
    }

    fn name(&self, vr: u32) -> &str {
        self.vars.get(&vr).map_or("?", |v| v.name)
    }

    fn enum_items(&self, vr: u32) -> Vec<i32> {
        let Some(VarType::Enumeration(t)) = self.vars.get(&vr).map(|v| v.ty) else {
            return Vec::new();
        };
        self.types
            .iter()
            .find_map(|d| match d {
                TypeDefinition::Enumeration { name, items, .. } if *name == t => {
                    Some(items.iter().map(|i| i.value).collect())
                }
                _ => None,
            })
            .unwrap_or_default()
    }

    /// Whether an Integer value returned for `vr` is one the table allows.
    fn integer_legal(&self, vr: u32, x: i32) -> bool {
        match self.vars.get(&vr).map(|v| v.ty) {
            Some(VarType::Enumeration(_)) => self.enum_items(vr).contains(&x),
            Some(VarType::Integer { min, max }) => {
                min.is_none_or(|m| x >= m) && max.is_none_or(|m| x <= m)
            }
            _ => true,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Calls: plain data (Copy), so a child can record them in shared memory before running them.
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq)]
enum Name {
    Plain,
    Empty,
    Blank,
    Null,
    Hash,
    Percent,
    Long,
}

impl Name {
    fn text(self) -> Option<String> {
        Some(match self {
            Name::Plain => "fuzz".into(),
            Name::Empty => String::new(),
            Name::Blank => " \t ".into(),
            Name::Null => return None,
            Name::Hash => "arm#1 #r3#".into(),
            Name::Percent => "100%s %n %%".into(),
            Name::Long => "x".repeat(3000),
        })
    }
    /// fmi2Instantiate must refuse it.
    fn illegal(self) -> bool {
        matches!(self, Name::Empty | Name::Blank | Name::Null)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Guid {
    Right,
    Wrong,
    Null,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Time {
    /// The instance's communication point as the fuzzer tracks it.
    Current,
    /// The tracked point plus an offset.
    Offset(f64),
    /// An absolute value.
    At(f64),
}

/// An FMU state argument: one handed out earlier (by the id of the call that made it), NULL, or
/// a pointer the FMU never handed out.
#[derive(Clone, Copy, Debug, PartialEq)]
enum StateRef {
    Live(u16),
    Null,
    Bogus,
}

/// How a serialized buffer is altered before fmi2DeSerializeFMUstate. The value replacements
/// fix up the length and checksum, so only the FMU's own checks of the values stand between the
/// buffer and the model.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mutation {
    None,
    Truncate(u16),
    Extend(u8),
    Flip(u32),
    /// Replace dynamic-state entry `idx` (modulo their count).
    Dynamic {
        idx: u16,
        bits: u64,
    },
    /// Replace the value of parameter/input entry `idx`.
    Param {
        idx: u16,
        bits: u64,
    },
    /// Replace the saved communication point.
    Time(u64),
    /// Replace the saved state-machine state.
    MachineState(u8),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Base {
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Call {
    Instantiate {
        name: Name,
        guid: Guid,
        ty: u32,
        logging: bool,
        null_callbacks: bool,
    },
    Free,
    DebugLogging {
        on: bool,
        /// Bit i: LOG_CATEGORIES[i]; bit 7: an undeclared category with '#' and '%'.
        cats: u8,
        null_array: bool,
    },
    Setup {
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    },
    Enter,
    Exit,
    Terminate,
    Reset,
    Get {
        base: Base,
        n: u8,
        vrs: [u32; MAXV],
        null_vr: bool,
        null_value: bool,
    },
    Set {
        base: Base,
        n: u8,
        vrs: [u32; MAXV],
        /// f64 bits for Real, the i32 for Integer and Boolean.
        values: [u64; MAXV],
        null_vr: bool,
        null_value: bool,
    },
    Step {
        t: Time,
        h: f64,
        no_prior: bool,
    },
    GetState {
        into: StateRef,
        null_pointer: bool,
    },
    SetState(StateRef),
    FreeState(StateRef),
    Serialize {
        state: StateRef,
        /// Bytes less than needed offered to fmi2SerializeFMUstate.
        short: u8,
    },
    DeSerialize {
        /// The id of the Serialize call whose buffer is used.
        buffer: u16,
        mutation: Mutation,
        into: StateRef,
    },
    Status {
        function: u8,
        kind: u32,
        null_value: bool,
    },
    Unsupported(u8),
    NullComponent(u8),
    Platform,
}

/// A recorded call: the instance slot it targets and its id (its position in the original
/// sequence, which references to FMU states and buffers use, so that they survive minimisation).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rec {
    id: u16,
    slot: u8,
    call: Call,
}

fn show_f(x: f64) -> String {
    if x.is_nan() {
        "f64::NAN".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            "f64::INFINITY"
        } else {
            "f64::NEG_INFINITY"
        }
        .into()
    } else {
        format!("{x:e}")
    }
}

fn show_state(s: StateRef) -> String {
    match s {
        StateRef::Live(id) => format!("state_{id}"),
        StateRef::Null => "NULL".into(),
        StateRef::Bogus => "&not_a_state".into(),
    }
}

impl Rec {
    /// The call as a line of C-like pseudocode (value references with their names).
    fn show(&self, t: &Target) -> String {
        let c = format!("c{}", self.slot);
        let vr_list = |n: u8, vrs: &[u32; MAXV], null: bool| {
            if null {
                return "NULL".to_string();
            }
            let v: Vec<String> = vrs[..n as usize]
                .iter()
                .map(|&r| format!("{r} /*{}*/", t.name(r)))
                .collect();
            format!("[{}]", v.join(", "))
        };
        match self.call {
            Call::Instantiate { name, guid, ty, logging, null_callbacks } => format!(
                "{c} = fmi2Instantiate({}, fmuType={ty}, {}, NULL, {}, visible=false, loggingOn={logging});",
                name.text().map_or("NULL".into(), |s| format!("{:?}", if s.len() > 40 { format!("{}... ({} chars)", &s[..8], s.len()) } else { s })),
                match guid { Guid::Right => "GUID", Guid::Wrong => "\"{wrong-guid}\"", Guid::Null => "NULL" },
                if null_callbacks { "NULL" } else { "&callbacks" },
            ),
            Call::Free => format!("fmi2FreeInstance({c});"),
            Call::DebugLogging { on, cats, null_array } => {
                let mut names: Vec<&str> = LOG_CATEGORIES
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| cats & (1 << i) != 0)
                    .map(|(_, c)| c.0)
                    .collect();
                if cats & 0x80 != 0 {
                    names.push("log#%s");
                }
                let arr = if null_array { "NULL".into() } else { format!("{names:?}") };
                format!("fmi2SetDebugLogging({c}, {on}, {}, {arr});", names.len())
            }
            Call::Setup { tolerance, start, stop } => format!(
                "fmi2SetupExperiment({c}, {}, {}, {}, {}, {});",
                tolerance.is_some(),
                show_f(tolerance.unwrap_or(0.0)),
                show_f(start),
                stop.is_some(),
                show_f(stop.unwrap_or(0.0))
            ),
            Call::Enter => format!("fmi2EnterInitializationMode({c});"),
            Call::Exit => format!("fmi2ExitInitializationMode({c});"),
            Call::Terminate => format!("fmi2Terminate({c});"),
            Call::Reset => format!("fmi2Reset({c});"),
            Call::Get { base, n, vrs, null_vr, null_value } => format!(
                "fmi2Get{base:?}({c}, {}, {n}, {});",
                vr_list(n, &vrs, null_vr),
                if null_value { "NULL" } else { "out" }
            ),
            Call::Set { base, n, vrs, values, null_vr, null_value } => {
                let vals: Vec<String> = values[..n as usize]
                    .iter()
                    .map(|&b| match base {
                        Base::Real => show_f(f64::from_bits(b)),
                        _ => (b as i32).to_string(),
                    })
                    .collect();
                format!(
                    "fmi2Set{base:?}({c}, {}, {n}, {});",
                    vr_list(n, &vrs, null_vr),
                    if null_value { "NULL".into() } else { format!("[{}]", vals.join(", ")) }
                )
            }
            Call::Step { t: time, h, no_prior } => format!(
                "fmi2DoStep({c}, {}, {}, {no_prior});",
                match time {
                    Time::Current => "t".into(),
                    Time::Offset(d) => format!("t + {}", show_f(d)),
                    Time::At(x) => show_f(x),
                },
                show_f(h)
            ),
            Call::GetState { into, null_pointer } => {
                if null_pointer {
                    format!("fmi2GetFMUstate({c}, NULL);")
                } else {
                    format!(
                        "state_{} = {}; fmi2GetFMUstate({c}, &state_{});",
                        self.id,
                        show_state(into),
                        self.id
                    )
                }
            }
            Call::SetState(s) => format!("fmi2SetFMUstate({c}, {});", show_state(s)),
            Call::FreeState(s) => format!("fmi2FreeFMUstate({c}, &{});", show_state(s)),
            Call::Serialize { state, short } => format!(
                "fmi2SerializedFMUstateSize({c}, {s}, &n); buffer_{} = malloc(n - {short}); fmi2SerializeFMUstate({c}, {s}, buffer_{}, n - {short});",
                self.id,
                self.id,
                s = show_state(state)
            ),
            Call::DeSerialize { buffer, mutation, into } => format!(
                "state_{} = {}; fmi2DeSerializeFMUstate({c}, mutate(buffer_{buffer}, {mutation:?}), len, &state_{});",
                self.id,
                show_state(into),
                self.id
            ),
            Call::Status { function, kind, null_value } => format!(
                "{}({c}, kind={kind}, {});",
                ["fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus"][function as usize % 5],
                if null_value { "NULL" } else { "&value" }
            ),
            Call::Unsupported(k) => format!(
                "{}({c}, ...);",
                ["fmi2CancelStep", "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives"][k as usize % 4]
            ),
            Call::NullComponent(k) => format!("{}(NULL, ...);", NULL_COMPONENT_CALLS[k as usize % NULL_COMPONENT_CALLS.len()]),
            Call::Platform => "fmi2GetTypesPlatform(); fmi2GetVersion();".into(),
        }
    }
}

const NULL_COMPONENT_CALLS: [&str; 10] = [
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2DoStep",
    "fmi2GetReal",
    "fmi2SetReal",
    "fmi2GetFMUstate",
    "fmi2Reset",
    "fmi2SetDebugLogging",
    "fmi2GetBooleanStatus",
];

// ---------------------------------------------------------------------------------------------
// Failures.
// ---------------------------------------------------------------------------------------------

/// Which rule a sequence broke (a minimised sequence must break the same one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
enum Rule {
    IllegalStatus = 1,
    NonFiniteOk = 2,
    ValueOutOfRange = 3,
    DiscardedOutputs = 4,
    StateRestore = 5,
    Logger = 6,
    Instantiate = 7,
    NullComponent = 8,
    Platform = 9,
}

impl Rule {
    fn from_u32(x: u32) -> Option<Rule> {
        use Rule::*;
        [
            IllegalStatus,
            NonFiniteOk,
            ValueOutOfRange,
            DiscardedOutputs,
            StateRestore,
            Logger,
            Instantiate,
            NullComponent,
            Platform,
        ]
        .into_iter()
        .find(|r| *r as u32 == x)
    }
}

struct Fail {
    rule: Rule,
    msg: String,
}

fn fail<T>(rule: Rule, msg: String) -> Result<T, Fail> {
    Err(Fail { rule, msg })
}

// ---------------------------------------------------------------------------------------------
// The executor (runs in the child).
// ---------------------------------------------------------------------------------------------

/// Where an instance is in the FMI 2.0 CS state machine, as the fuzzer infers it from the answers.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Instantiated,
    Initialization,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
}

/// A live instance with the logger sink and callbacks it points to.
struct Instance {
    c: fmi2Component,
    sink: Box<Sink>,
    _callbacks: Box<fmi2CallbackFunctions>,
    seen: usize,
    phase: Phase,
    time: f64,
}

struct LiveState {
    id: u16,
    slot: u8,
    handle: fmi2FMUstate,
    phase: Phase,
    time: f64,
}

struct Buffer {
    id: u16,
    bytes: Vec<u8>,
    phase: Phase,
    time: f64,
}

struct Exec<'t> {
    t: &'t Target,
    slots: [Option<Instance>; 2],
    states: Vec<LiveState>,
    buffers: Vec<Buffer>,
}

fn st_ok(s: fmi2Status) -> bool {
    s == fmi2OK
}

impl<'t> Exec<'t> {
    fn new(t: &'t Target) -> Self {
        Exec {
            t,
            slots: [None, None],
            states: Vec::new(),
            buffers: Vec::new(),
        }
    }

    fn status(&self, what: &str, s: fmi2Status) -> Result<fmi2Status, Fail> {
        if s > fmi2Pending {
            return fail(
                Rule::IllegalStatus,
                format!("{what} answered {s}, not one of the six fmi2Status values"),
            );
        }
        Ok(s)
    }

    /// A new instance with a recording logger (`None` if fmi2Instantiate refused).
    fn instantiate(
        &self,
        name: Name,
        guid: Guid,
        ty: u32,
        logging: bool,
        null_callbacks: bool,
    ) -> Option<Instance> {
        let sink = Box::new(Sink::default());
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: recording_logger(),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &*sink as *const Sink as fmi2ComponentEnvironment,
        });
        let name = name.text().map(|s| CString::new(s).unwrap());
        let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
        let guid_p = match guid {
            Guid::Right => self.t.guid.as_ptr(),
            Guid::Wrong => wrong.as_ptr(),
            Guid::Null => std::ptr::null(),
        };
        // SAFETY: every pointer is NULL or valid for the call.
        let c = unsafe {
            (self.t.api.instantiate)(
                name.as_ref().map_or(std::ptr::null(), |n| n.as_ptr()),
                ty,
                guid_p,
                std::ptr::null(),
                if null_callbacks {
                    std::ptr::null()
                } else {
                    &*callbacks
                },
                fmi2False,
                logging as fmi2Boolean,
            )
        };
        (!c.is_null()).then_some(Instance {
            c,
            sink,
            _callbacks: callbacks,
            seen: 0,
            phase: Phase::Instantiated,
            time: 0.0,
        })
    }

    /// Checks the messages an instance logged since the last check.
    fn check_log(inst: &mut Instance) -> Result<(), Fail> {
        let entries = inst.sink.0.borrow();
        for e in &entries[inst.seen..] {
            if e.status > fmi2Pending {
                return fail(
                    Rule::Logger,
                    format!("logger called with status {}: {:?}", e.status, e.message),
                );
            }
            if !LOG_CATEGORIES.iter().any(|c| c.0 == e.category) {
                return fail(
                    Rule::Logger,
                    format!(
                        "logger called with undeclared category {:?}: {:?}",
                        e.category, e.message
                    ),
                );
            }
            for (ch, rule) in [
                ("%", "printf-like logger: a literal '%' is written \"%%\""),
                ("#", "FMI 2.0 §2.1.5: a literal '#' is written \"##\""),
            ] {
                if e.message.replace(&ch.repeat(2), "").contains(ch) {
                    return fail(
                        Rule::Logger,
                        format!(
                            "unescaped '{ch}' in a logged message ({rule}): {:?}",
                            e.message
                        ),
                    );
                }
            }
        }
        drop(entries);
        inst.seen = inst.sink.0.borrow().len();
        Ok(())
    }

    fn recent_messages(inst: &Instance) -> String {
        let e = inst.sink.0.borrow();
        let from = e.len().saturating_sub(4);
        e[from..]
            .iter()
            .map(|e| format!("\n      [{}] {}", e.status, e.message))
            .collect()
    }

    /// fmi2GetReal with the checks; `None` when the call did not answer fmi2OK.
    fn get_real(&self, c: fmi2Component, vrs: &[u32]) -> Result<(fmi2Status, Vec<f64>), Fail> {
        let mut out = vec![f64::from_bits(0x7ff4_dead_beef_0000); vrs.len()];
        // SAFETY: arrays of vrs.len() elements.
        let s = unsafe { (self.t.api.get_real)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        let s = self.status("fmi2GetReal", s)?;
        if st_ok(s) {
            for (&vr, &x) in vrs.iter().zip(&out) {
                if !x.is_finite() {
                    return fail(
                        Rule::NonFiniteOk,
                        format!("fmi2GetReal answered fmi2OK with {} = {x}", self.t.name(vr)),
                    );
                }
            }
        }
        Ok((s, out))
    }

    fn get_integer(&self, c: fmi2Component, vrs: &[u32]) -> Result<(fmi2Status, Vec<i32>), Fail> {
        let mut out = vec![i32::MIN; vrs.len()];
        // SAFETY: arrays of vrs.len() elements.
        let s = unsafe { (self.t.api.get_integer)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        let s = self.status("fmi2GetInteger", s)?;
        if st_ok(s) {
            for (&vr, &x) in vrs.iter().zip(&out) {
                if !self.t.integer_legal(vr, x) {
                    return fail(Rule::ValueOutOfRange, format!("fmi2GetInteger answered fmi2OK with {} = {x}, outside its declared range", self.t.name(vr)));
                }
            }
        }
        Ok((s, out))
    }

    fn real_status(&self, c: fmi2Component) -> Result<(fmi2Status, f64), Fail> {
        let mut x = f64::NAN;
        // SAFETY: valid out pointer.
        let s = self.status("fmi2GetRealStatus", unsafe {
            (self.t.api.real_status)(c, fmi2LastSuccessfulTime, &mut x)
        })?;
        if st_ok(s) && !x.is_finite() {
            return fail(
                Rule::NonFiniteOk,
                format!("fmi2GetRealStatus(fmi2LastSuccessfulTime) answered fmi2OK with {x}"),
            );
        }
        Ok((s, x))
    }

    /// Deterministic probe inputs for the k-th verification step.
    fn probe_inputs(&self, k: usize) -> Vec<f64> {
        self.t
            .inputs
            .iter()
            .enumerate()
            .map(|(i, &vr)| {
                let unit = match self.t.vars[&vr].ty {
                    VarType::Real { unit, .. } => unit,
                    _ => "",
                };
                let scale = match unit {
                    "Pa" => 1e5,
                    "V" => 1.0,
                    "m/s2" => 0.1,
                    "m/s" => 1e-3,
                    _ => 1e-3,
                };
                scale * (0.3 * (i as f64) + k as f64).sin()
            })
            .collect()
    }

    /// Everything observable: every variable's value and the next three steps (statuses and
    /// output bits). May move the instance anywhere (the caller restores it).
    fn observe(&self, c: fmi2Component, t0: f64) -> Result<Vec<u64>, Fail> {
        let mut o = Vec::new();
        let (s, x) = self.get_real(c, &self.t.reals)?;
        o.push(s as u64);
        if st_ok(s) {
            o.extend(x.iter().map(|v| v.to_bits()));
        }
        let (s, x) = self.get_integer(c, &self.t.integers)?;
        o.push(s as u64);
        if st_ok(s) {
            o.extend(x.iter().map(|&v| v as u64));
        }
        for k in 0..3 {
            let u = self.probe_inputs(k);
            // SAFETY: arrays of matching length.
            let s =
                unsafe { (self.t.api.set_real)(c, self.t.inputs.as_ptr(), u.len(), u.as_ptr()) };
            o.push(self.status("fmi2SetReal", s)? as u64);
            // SAFETY: valid component.
            let s = unsafe { (self.t.api.do_step)(c, t0 + k as f64 * PROBE_H, PROBE_H, fmi2False) };
            o.push(self.status("fmi2DoStep", s)? as u64);
            let (s, x) = self.get_real(c, &self.t.outputs)?;
            o.push(s as u64);
            if st_ok(s) {
                o.extend(x.iter().map(|v| v.to_bits()));
            }
        }
        let (s, x) = self.real_status(c)?;
        o.push(s as u64);
        if st_ok(s) {
            o.push(x.to_bits());
        }
        Ok(o)
    }

    fn serialize(&self, c: fmi2Component, h: fmi2FMUstate) -> Result<(fmi2Status, Vec<u8>), Fail> {
        let mut n = 0usize;
        // SAFETY: valid pointers.
        let s = self.status("fmi2SerializedFMUstateSize", unsafe {
            (self.t.api.state_size)(c, h, &mut n)
        })?;
        if !st_ok(s) {
            return Ok((s, Vec::new()));
        }
        let mut buf = vec![0u8; n];
        // SAFETY: buffer of n bytes.
        let s = self.status("fmi2SerializeFMUstate", unsafe {
            (self.t.api.serialize)(c, h, buf.as_mut_ptr() as *mut fmi2Byte, n)
        })?;
        Ok((s, buf))
    }

    fn deserialize(
        &self,
        c: fmi2Component,
        bytes: &[u8],
        into: fmi2FMUstate,
    ) -> Result<(fmi2Status, fmi2FMUstate), Fail> {
        let mut h = into;
        // SAFETY: buffer of bytes.len() bytes, valid out pointer.
        let s = self.status("fmi2DeSerializeFMUstate", unsafe {
            (self.t.api.deserialize)(c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut h)
        })?;
        Ok((s, h))
    }

    /// The round trips every FMU state must survive (see the module docs). The reference is the
    /// instance as it is (`live`: the state was just taken from it) or as the state first sets
    /// it. Leaves the instance in `slot` restored to the state.
    fn verify_state(
        &self,
        slot: usize,
        handle: fmi2FMUstate,
        t0: f64,
        live: bool,
    ) -> Result<(), Fail> {
        let c = self.slots[slot].as_ref().map(|i| i.c).unwrap();
        let api = &self.t.api;
        let restore = |what: &str, inst: fmi2Component, h: fmi2FMUstate| -> Result<(), Fail> {
            // SAFETY: a live state of `inst`.
            let s = self.status("fmi2SetFMUstate", unsafe { (api.set_state)(inst, h) })?;
            if !st_ok(s) {
                return fail(
                    Rule::StateRestore,
                    format!("fmi2SetFMUstate of {what} answered {s}"),
                );
            }
            Ok(())
        };
        let compare = |what: &str, a: &[u64], b: &[u64]| -> Result<(), Fail> {
            if a != b {
                let i = a
                    .iter()
                    .zip(b)
                    .position(|(x, y)| x != y)
                    .unwrap_or(a.len().min(b.len()));
                return fail(Rule::StateRestore, format!("{what} does not reproduce the state: observations differ at entry {i} of {}/{}", a.len(), b.len()));
            }
            Ok(())
        };
        if !live {
            restore("a state this instance deserialized", c, handle)?;
        }
        let reference = self.observe(c, t0)?;
        restore("a state this instance handed out", c, handle)?;
        compare("fmi2SetFMUstate", &reference, &self.observe(c, t0)?)?;
        let (s, bytes) = self.serialize(c, handle)?;
        if !st_ok(s) {
            return fail(
                Rule::StateRestore,
                format!(
                    "fmi2SerializeFMUstate of a live state answered {s}{}",
                    Self::recent_messages(self.slots[slot].as_ref().unwrap())
                ),
            );
        }
        let (s, h2) = self.deserialize(c, &bytes, std::ptr::null_mut())?;
        if !st_ok(s) {
            return fail(Rule::StateRestore, format!("the instance refuses its own serialized state: fmi2DeSerializeFMUstate answered {s}{}", Self::recent_messages(self.slots[slot].as_ref().unwrap())));
        }
        restore("a deserialized state", c, h2)?;
        compare(
            "serialize + deserialize in the same instance",
            &reference,
            &self.observe(c, t0)?,
        )?;
        let mut h2m = h2;
        // SAFETY: a live state of c.
        self.status("fmi2FreeFMUstate", unsafe { (api.free_state)(c, &mut h2m) })?;
        let mut fresh = self
            .instantiate(Name::Plain, Guid::Right, fmi2CoSimulation, false, false)
            .ok_or_else(|| Fail {
                rule: Rule::Instantiate,
                msg: "fmi2Instantiate with legal arguments answered NULL".into(),
            })?;
        let result = (|| {
            let (s, h3) = self.deserialize(fresh.c, &bytes, std::ptr::null_mut())?;
            if !st_ok(s) {
                return fail(Rule::StateRestore, format!("a fresh instance refuses the serialized state: fmi2DeSerializeFMUstate answered {s}{}", Self::recent_messages(&fresh)));
            }
            restore("a deserialized state in a fresh instance", fresh.c, h3)?;
            compare(
                "deserialize in a fresh instance",
                &reference,
                &self.observe(fresh.c, t0)?,
            )
        })();
        Self::check_log(&mut fresh)?;
        // SAFETY: a live instance, freed once.
        unsafe { (api.free_instance)(fresh.c) };
        result?;
        restore("the verified state", c, handle)
    }

    fn slot_c(&self, slot: usize) -> Option<fmi2Component> {
        self.slots[slot].as_ref().map(|i| i.c)
    }

    /// Books a state the FMU handed out: a new one (`cur` NULL) is added, an overwritten one
    /// (`cur` reused) takes the phase and time it now holds.
    fn record_state(
        &mut self,
        id: u16,
        slot: usize,
        cur: fmi2FMUstate,
        handle: fmi2FMUstate,
        phase: Phase,
        time: f64,
    ) {
        if cur.is_null() {
            self.states.push(LiveState {
                id,
                slot: slot as u8,
                handle,
                phase,
                time,
            });
        } else if let Some(ls) = self.states.iter_mut().find(|s| s.handle == cur) {
            (ls.phase, ls.time) = (phase, time);
        }
    }

    fn state_of(&self, r: StateRef) -> Option<fmi2FMUstate> {
        static BOGUS: u64 = 0;
        match r {
            StateRef::Live(id) => self.states.iter().find(|s| s.id == id).map(|s| s.handle),
            StateRef::Null => Some(std::ptr::null_mut()),
            StateRef::Bogus => Some(&BOGUS as *const u64 as fmi2FMUstate),
        }
    }

    fn free_slot(&mut self, slot: usize) {
        if let Some(inst) = self.slots[slot].take() {
            // SAFETY: a live instance, freed once (its FMU states go with it).
            unsafe { (self.t.api.free_instance)(inst.c) };
            self.states.retain(|s| s.slot as usize != slot);
        }
    }

    /// Runs one call and checks the answers. Calls whose instance, state or buffer does not
    /// exist (a minimised sequence dropped the call that made it) are skipped.
    fn run(&mut self, rec: &Rec) -> Result<(), Fail> {
        let slot = rec.slot as usize % 2;
        let target = self.t;
        let api = &target.api;
        if let Call::Instantiate {
            name,
            guid,
            ty,
            logging,
            null_callbacks,
        } = rec.call
        {
            self.free_slot(slot);
            let inst = self.instantiate(name, guid, ty, logging, null_callbacks);
            let must_refuse =
                name.illegal() || guid != Guid::Right || ty != fmi2CoSimulation || null_callbacks;
            if must_refuse && inst.is_some() {
                return fail(
                    Rule::Instantiate,
                    format!(
                        "fmi2Instantiate accepted illegal arguments: {}",
                        rec.show(self.t)
                    ),
                );
            }
            if !must_refuse && inst.is_none() {
                return fail(
                    Rule::Instantiate,
                    "fmi2Instantiate with legal arguments answered NULL".into(),
                );
            }
            self.slots[slot] = inst;
            if let Some(i) = self.slots[slot].as_mut() {
                Self::check_log(i)?;
            }
            return Ok(());
        }
        if let Call::NullComponent(k) = rec.call {
            return self.null_component(k);
        }
        if let Call::Platform = rec.call {
            // SAFETY: static strings.
            let (p, v) = unsafe {
                (
                    CStr::from_ptr((api.types_platform)()),
                    CStr::from_ptr((api.version)()),
                )
            };
            if p.to_bytes() != b"default" || v.to_bytes() != b"2.0" {
                return fail(
                    Rule::Platform,
                    format!("fmi2GetTypesPlatform/fmi2GetVersion answered {p:?}/{v:?}"),
                );
            }
            return Ok(());
        }
        let Some(c) = self.slot_c(slot) else {
            return Ok(());
        };
        let before = self.slots[slot]
            .as_ref()
            .map(|i| (i.phase, i.time))
            .unwrap();
        let s = match rec.call {
            Call::Free => {
                self.free_slot(slot);
                return Ok(());
            }
            Call::DebugLogging {
                on,
                cats,
                null_array,
            } => {
                let mut names: Vec<CString> = LOG_CATEGORIES
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| cats & (1 << i) != 0)
                    .map(|(_, c)| CString::new(c.0).unwrap())
                    .collect();
                if cats & 0x80 != 0 {
                    names.push(CString::new("log#%s").unwrap());
                }
                let ptrs: Vec<fmi2String> = names.iter().map(|n| n.as_ptr()).collect();
                let arr = if null_array || ptrs.is_empty() {
                    std::ptr::null()
                } else {
                    ptrs.as_ptr()
                };
                // SAFETY: NULL or an array of ptrs.len() strings.
                unsafe { (api.debug_logging)(c, on as i32, ptrs.len(), arr) }
            }
            Call::Setup {
                tolerance,
                start,
                stop,
            } => unsafe {
                // SAFETY: valid component.
                (api.setup)(
                    c,
                    tolerance.is_some() as i32,
                    tolerance.unwrap_or(0.0),
                    start,
                    stop.is_some() as i32,
                    stop.unwrap_or(0.0),
                )
            },
            Call::Enter => unsafe { (api.enter)(c) },
            Call::Exit => unsafe { (api.exit)(c) },
            Call::Terminate => unsafe { (api.terminate)(c) },
            Call::Reset => unsafe { (api.reset)(c) },
            Call::Get {
                base,
                n,
                vrs,
                null_vr,
                null_value,
            } => {
                let n = n as usize;
                let vr_p = if null_vr {
                    std::ptr::null()
                } else {
                    vrs.as_ptr()
                };
                match base {
                    Base::Real if !null_vr && !null_value => self.get_real(c, &vrs[..n])?.0,
                    Base::Integer if !null_vr && !null_value => self.get_integer(c, &vrs[..n])?.0,
                    Base::Boolean if !null_vr && !null_value => {
                        let mut out = [7i32; MAXV];
                        // SAFETY: arrays of n <= MAXV elements.
                        let s = self.status("fmi2GetBoolean", unsafe {
                            (api.get_boolean)(c, vr_p, n, out.as_mut_ptr())
                        })?;
                        if st_ok(s) && out[..n].iter().any(|&b| b != fmi2True && b != fmi2False) {
                            return fail(Rule::ValueOutOfRange, format!("fmi2GetBoolean answered fmi2OK with a value other than 0/1: {:?}", &out[..n]));
                        }
                        s
                    }
                    _ => {
                        let mut buf = [0u64; MAXV];
                        let out = if null_value {
                            std::ptr::null_mut()
                        } else {
                            buf.as_mut_ptr()
                        };
                        // SAFETY: NULL or arrays of n <= MAXV elements (8 bytes each suffice for every type).
                        unsafe {
                            match base {
                                Base::Real => (api.get_real)(c, vr_p, n, out as *mut f64),
                                Base::Integer => (api.get_integer)(c, vr_p, n, out as *mut i32),
                                Base::Boolean => (api.get_boolean)(c, vr_p, n, out as *mut i32),
                                Base::String => {
                                    (api.get_string)(c, vr_p, n, out as *mut fmi2String)
                                }
                            }
                        }
                    }
                }
            }
            Call::Set {
                base,
                n,
                vrs,
                values,
                null_vr,
                null_value,
            } => {
                let n = n as usize;
                let vr_p = if null_vr {
                    std::ptr::null()
                } else {
                    vrs.as_ptr()
                };
                let reals: Vec<f64> = values.iter().map(|&b| f64::from_bits(b)).collect();
                let ints: Vec<i32> = values.iter().map(|&b| b as i32).collect();
                let strs: Vec<fmi2String> = vec![c"x".as_ptr(); MAXV];
                // SAFETY: NULL or arrays of n <= MAXV elements.
                unsafe {
                    match (base, null_value) {
                        (Base::Real, false) => (api.set_real)(c, vr_p, n, reals.as_ptr()),
                        (Base::Real, true) => (api.set_real)(c, vr_p, n, std::ptr::null()),
                        (Base::Integer, false) => (api.set_integer)(c, vr_p, n, ints.as_ptr()),
                        (Base::Integer, true) => (api.set_integer)(c, vr_p, n, std::ptr::null()),
                        (Base::Boolean, false) => (api.set_boolean)(c, vr_p, n, ints.as_ptr()),
                        (Base::Boolean, true) => (api.set_boolean)(c, vr_p, n, std::ptr::null()),
                        (Base::String, false) => (api.set_string)(c, vr_p, n, strs.as_ptr()),
                        (Base::String, true) => (api.set_string)(c, vr_p, n, std::ptr::null()),
                    }
                }
            }
            Call::Step { t, h, no_prior } => {
                let now = before.1;
                let t = match t {
                    Time::Current => now,
                    Time::Offset(d) => now + d,
                    Time::At(x) => x,
                };
                let held = if before.0 == Phase::StepComplete {
                    let (s, x) = self.get_real(c, &self.t.outputs)?;
                    st_ok(s).then_some(x)
                } else {
                    None
                };
                // SAFETY: valid component.
                let s = self.status("fmi2DoStep", unsafe {
                    (api.do_step)(c, t, h, no_prior as i32)
                })?;
                if s == fmi2Discard {
                    if let Some(held) = held {
                        let (gs, now) = self.get_real(c, &self.t.outputs)?;
                        if st_ok(gs) {
                            if let Some(i) =
                                (0..held.len()).find(|&i| held[i].to_bits() != now[i].to_bits())
                            {
                                return fail(Rule::DiscardedOutputs, format!(
                                    "after fmi2Discard, {} = {} is not the value of the last successful step ({})",
                                    self.t.name(self.t.outputs[i]), now[i], held[i]
                                ));
                            }
                        }
                        let (rs, last) = self.real_status(c)?;
                        if st_ok(rs) && last.to_bits() != t.to_bits() {
                            return fail(Rule::DiscardedOutputs, format!("after fmi2Discard of the step from {t}, fmi2LastSuccessfulTime is {last}"));
                        }
                    }
                }
                if st_ok(s) {
                    let inst = self.slots[slot].as_mut().unwrap();
                    inst.time = t + h;
                }
                s
            }
            Call::GetState { into, null_pointer } => {
                let Some(cur) = self.state_of(into) else {
                    return Ok(());
                };
                let mut h = cur;
                let p = if null_pointer {
                    std::ptr::null_mut()
                } else {
                    &mut h as *mut fmi2FMUstate
                };
                // SAFETY: NULL or a valid out pointer.
                let s = self.status("fmi2GetFMUstate", unsafe { (api.get_state)(c, p) })?;
                if st_ok(s) && !null_pointer {
                    let (phase, time) = before;
                    self.record_state(rec.id, slot, cur, h, phase, time);
                    self.verify_state(slot, h, time, true)?;
                }
                s
            }
            Call::SetState(r) => {
                let Some(h) = self.state_of(r) else {
                    return Ok(());
                };
                // SAFETY: a live state, NULL, or a pointer the FMU only compares.
                let s = self.status("fmi2SetFMUstate", unsafe { (api.set_state)(c, h) })?;
                if st_ok(s) {
                    let ls = self
                        .states
                        .iter()
                        .find(|s| s.handle == h)
                        .map(|s| (s.phase, s.time));
                    if let (Some((phase, time)), Some(inst)) = (ls, self.slots[slot].as_mut()) {
                        inst.phase = phase;
                        inst.time = time;
                    }
                    Self::check_log(self.slots[slot].as_mut().unwrap())?;
                    return Ok(());
                }
                s
            }
            Call::FreeState(r) => {
                let Some(h) = self.state_of(r) else {
                    return Ok(());
                };
                let mut hm = h;
                // SAFETY: valid pointer to a state handle.
                let s = self.status("fmi2FreeFMUstate", unsafe { (api.free_state)(c, &mut hm) })?;
                if st_ok(s) && !h.is_null() {
                    self.states.retain(|s| s.handle != h);
                }
                s
            }
            Call::Serialize { state, short } => {
                let Some(h) = self.state_of(state) else {
                    return Ok(());
                };
                let mut n = 0usize;
                // SAFETY: valid pointers.
                let s = self.status("fmi2SerializedFMUstateSize", unsafe {
                    (api.state_size)(c, h, &mut n)
                })?;
                if st_ok(s) {
                    let m = n.saturating_sub(short as usize);
                    let mut buf = vec![0u8; m.max(1)];
                    // SAFETY: a buffer of at least m bytes.
                    let s = self.status("fmi2SerializeFMUstate", unsafe {
                        (api.serialize)(c, h, buf.as_mut_ptr() as *mut fmi2Byte, m)
                    })?;
                    if st_ok(s) {
                        buf.truncate(m);
                        let ls = self
                            .states
                            .iter()
                            .find(|s| s.handle == h)
                            .map(|s| (s.phase, s.time));
                        let (phase, time) = ls.unwrap_or(before);
                        self.buffers.push(Buffer {
                            id: rec.id,
                            bytes: buf,
                            phase,
                            time,
                        });
                        if self.buffers.len() > 4 {
                            self.buffers.remove(0);
                        }
                    }
                    s
                } else {
                    s
                }
            }
            Call::DeSerialize {
                buffer,
                mutation,
                into,
            } => {
                let Some(b) = self.buffers.iter().find(|b| b.id == buffer) else {
                    return Ok(());
                };
                let Some(cur) = self.state_of(into) else {
                    return Ok(());
                };
                let (phase, time) = (b.phase, b.time);
                let bytes = mutate(&b.bytes, mutation);
                let (s, h) = self.deserialize(c, &bytes, cur)?;
                if st_ok(s) {
                    self.record_state(rec.id, slot, cur, h, phase, time);
                    // Verification restores the instance to the new state; put it back where
                    // the sequence had it.
                    let keep = self.states.len();
                    let mut back: fmi2FMUstate = std::ptr::null_mut();
                    // SAFETY: valid out pointer.
                    let gs =
                        self.status("fmi2GetFMUstate", unsafe { (api.get_state)(c, &mut back) })?;
                    self.verify_state(slot, h, time, false)?;
                    if st_ok(gs) {
                        // SAFETY: `back` is a live state of c.
                        unsafe {
                            self.status("fmi2SetFMUstate", (api.set_state)(c, back))?;
                            self.status("fmi2FreeFMUstate", (api.free_state)(c, &mut back))?;
                        }
                    }
                    debug_assert_eq!(keep, self.states.len());
                }
                s
            }
            Call::Status {
                function,
                kind,
                null_value,
            } => {
                let mut buf = [0u64; 1];
                let p = if null_value {
                    std::ptr::null_mut()
                } else {
                    buf.as_mut_ptr() as *mut c_void
                };
                // SAFETY: NULL or a pointer to 8 writable bytes (enough for every status type).
                let s = unsafe {
                    match function % 5 {
                        0 => (api.status)(c, kind, p as *mut fmi2Status),
                        1 => (api.real_status)(c, kind, p as *mut f64),
                        2 => (api.integer_status)(c, kind, p as *mut i32),
                        3 => (api.boolean_status)(c, kind, p as *mut i32),
                        _ => (api.string_status)(c, kind, p as *mut fmi2String),
                    }
                };
                let s = self.status("fmi2Get*Status", s)?;
                if st_ok(s) && !null_value {
                    if function % 5 == 1 && !f64::from_bits(buf[0]).is_finite() {
                        return fail(
                            Rule::NonFiniteOk,
                            format!(
                                "fmi2GetRealStatus answered fmi2OK with {}",
                                f64::from_bits(buf[0])
                            ),
                        );
                    }
                    if function % 5 == 3 && ![fmi2True, fmi2False].contains(&(buf[0] as i32)) {
                        return fail(
                            Rule::ValueOutOfRange,
                            format!(
                                "fmi2GetBooleanStatus answered fmi2OK with {}",
                                buf[0] as i32
                            ),
                        );
                    }
                }
                s
            }
            Call::Unsupported(k) => {
                let vr = [self.t.outputs[0]];
                let (mut out, order, val) = ([0.0f64; 1], [1i32], [0.0f64]);
                // SAFETY: arrays of one element.
                unsafe {
                    match k % 4 {
                        0 => (api.cancel_step)(c),
                        1 => (api.directional)(
                            c,
                            vr.as_ptr(),
                            1,
                            self.t.inputs.as_ptr(),
                            1,
                            val.as_ptr(),
                            out.as_mut_ptr(),
                        ),
                        2 => (api.input_derivatives)(
                            c,
                            self.t.inputs.as_ptr(),
                            1,
                            order.as_ptr(),
                            val.as_ptr(),
                        ),
                        _ => (api.output_derivatives)(
                            c,
                            vr.as_ptr(),
                            1,
                            order.as_ptr(),
                            out.as_mut_ptr(),
                        ),
                    }
                }
            }
            Call::Instantiate { .. } | Call::NullComponent(_) | Call::Platform => unreachable!(),
        };
        let s = self.status(&format!("{:?}", std::mem::discriminant(&rec.call)), s)?;
        // Follow the state machine from the answer.
        if let Some(inst) = self.slots[slot].as_mut() {
            inst.phase = match (s, rec.call) {
                (fmi2Fatal, _) => Phase::Fatal,
                (fmi2Error, _) => Phase::Error,
                (fmi2OK | fmi2Warning, Call::Enter) => Phase::Initialization,
                (fmi2OK | fmi2Warning, Call::Exit) => Phase::StepComplete,
                (fmi2OK, Call::Step { .. }) => Phase::StepComplete,
                (fmi2Discard, Call::Step { .. }) => Phase::StepFailed,
                (fmi2OK, Call::Terminate) => Phase::Terminated,
                (fmi2OK, Call::Reset) => Phase::Instantiated,
                _ => inst.phase,
            };
            match (s, rec.call) {
                (fmi2OK, Call::Reset) => inst.time = 0.0,
                (fmi2OK, Call::Setup { start, .. }) => inst.time = start,
                _ => {}
            }
            Self::check_log(inst)?;
        }
        Ok(())
    }

    fn null_component(&self, k: u8) -> Result<(), Fail> {
        let api = &self.t.api;
        let n = std::ptr::null_mut();
        let (vr, mut x, y) = ([0u32], [0.0f64], [0.0f64]);
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        let mut b = 0i32;
        // SAFETY: NULL component; every other pointer valid.
        let s = unsafe {
            match k as usize % NULL_COMPONENT_CALLS.len() {
                0 => {
                    (api.free_instance)(n);
                    return Ok(());
                }
                1 => (api.setup)(n, 0, 0.0, 0.0, 0, 0.0),
                2 => (api.enter)(n),
                3 => (api.do_step)(n, 0.0, 1e-4, 1),
                4 => (api.get_real)(n, vr.as_ptr(), 1, x.as_mut_ptr()),
                5 => (api.set_real)(n, vr.as_ptr(), 1, y.as_ptr()),
                6 => (api.get_state)(n, &mut st),
                7 => (api.reset)(n),
                8 => (api.debug_logging)(n, 1, 0, std::ptr::null()),
                _ => (api.boolean_status)(n, fmi2Terminated, &mut b),
            }
        };
        if s != fmi2Error {
            return fail(
                Rule::NullComponent,
                format!(
                    "{}(NULL, ...) answered {s}, not fmi2Error",
                    NULL_COMPONENT_CALLS[k as usize % NULL_COMPONENT_CALLS.len()]
                ),
            );
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Serialized-state surgery (fmi2_common::serialized knows the layout).
// ---------------------------------------------------------------------------------------------

/// `bytes` altered by `m`; value replacements keep the header's length and checksum right.
fn mutate(bytes: &[u8], m: Mutation) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let put = |b: &mut Vec<u8>, at: usize, bits: u64| {
        if at + 8 <= b.len() {
            b[at..at + 8].copy_from_slice(&bits.to_le_bytes());
        }
    };
    match m {
        Mutation::None => return b,
        Mutation::Truncate(k) => {
            b.truncate(b.len().saturating_sub(k as usize));
            return b;
        }
        Mutation::Extend(k) => {
            b.extend(std::iter::repeat_n(0xA5, k as usize));
            return b;
        }
        Mutation::Flip(pos) => {
            if !b.is_empty() {
                let i = pos as usize % b.len();
                b[i] ^= 1 << (pos % 8);
            }
            return b;
        }
        Mutation::Dynamic { idx, bits } => {
            if let Some((_, d)) = serialized::layout(&b) {
                if !d.is_empty() {
                    put(&mut b, d[idx as usize % d.len()], bits);
                }
            }
        }
        Mutation::Param { idx, bits } => {
            if let Some((p, _)) = serialized::layout(&b) {
                if !p.is_empty() {
                    put(&mut b, p[idx as usize % p.len()], bits);
                }
            }
        }
        Mutation::Time(bits) => put(&mut b, serialized::HEADER + 1, bits),
        Mutation::MachineState(s) => {
            if b.len() > serialized::HEADER {
                b[serialized::HEADER] = s;
            }
        }
    }
    serialized::seal(&mut b);
    b
}

// ---------------------------------------------------------------------------------------------
// The generator: a stateful random walk (runs in the child, adapting to the answers).
// ---------------------------------------------------------------------------------------------

struct Rng(NormalRng);

impl Rng {
    fn u(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        self.u() < p
    }
    fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.below(xs.len())]
    }
}

/// Reals no model should be troubled by being offered.
const HOSTILE: [f64; 16] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e308,
    -1e308,
    f64::MAX,
    f64::MIN,
    4.9e-324,
    -4.9e-324,
    2.2250738585072014e-308,
    1e-300,
    1e30,
    -1e30,
    1e10,
    0.0,
    -0.0,
];

/// Communication step sizes (s): the usual ones and the ones a careless host passes.
const STEPS: [f64; 22] = [
    1e-4,
    1e-4,
    1e-4,
    1e-4,
    1e-3,
    5e-5,
    2e-4,
    1e-5,
    4.9e-324,
    1e-300,
    1e-12,
    1e-2,
    0.1,
    1.0,
    5.0,
    100.0,
    2499.9,
    1e308,
    f64::INFINITY,
    f64::NAN,
    0.0,
    -1e-4,
];

impl Exec<'_> {
    fn hostile_real(&self, g: &mut Rng) -> f64 {
        if g.chance(0.7) {
            g.pick(&HOSTILE)
        } else {
            (g.u() - 0.5) * 10f64.powi(g.below(40) as i32 - 10)
        }
    }

    fn input_value(&self, g: &mut Rng, vr: u32) -> f64 {
        if g.chance(0.03) {
            return self.hostile_real(g);
        }
        let unit = match self.t.vars[&vr].ty {
            VarType::Real { unit, .. } => unit,
            _ => "",
        };
        let scale = match unit {
            "Pa" => 5e6,
            "V" => 12.0,
            "m/s2" => 20.0,
            "m/s" => 0.2,
            _ => 0.03,
        };
        scale * (2.0 * g.u() - 1.0)
    }

    fn param_value(&self, g: &mut Rng, vr: u32) -> f64 {
        let (lo, hi) = match self.t.vars[&vr].ty {
            VarType::Real { min, max, .. } => (min.unwrap_or(-1e6), max.unwrap_or(1e6)),
            _ => (-1.0, 1.0),
        };
        match g.below(10) {
            0 => lo,
            1 => hi,
            2 => lo - (hi - lo).abs() * 1e-3 - 1e-300,
            3 => self.hostile_real(g),
            _ if lo > 0.0 => lo * (hi / lo).powf(g.u()),
            _ => lo + (hi - lo) * g.u(),
        }
    }

    fn enum_value(&self, g: &mut Rng, vr: u32) -> i32 {
        let items = self.t.enum_items(vr);
        if items.is_empty() || g.chance(0.1) {
            g.pick(&[0, -1, 3, 5, 99, i32::MIN, i32::MAX])
        } else {
            g.pick(&items)
        }
    }

    fn set_inputs(&self, g: &mut Rng) -> Call {
        let mut vrs = [0u32; MAXV];
        let mut values = [0u64; MAXV];
        let n = self.t.inputs.len().min(MAXV);
        for i in 0..n {
            vrs[i] = self.t.inputs[i];
            values[i] = self.input_value(g, vrs[i]).to_bits();
        }
        Call::Set {
            base: Base::Real,
            n: n as u8,
            vrs,
            values,
            null_vr: false,
            null_value: false,
        }
    }

    fn set_params(&self, g: &mut Rng) -> Call {
        let mut vrs = [0u32; MAXV];
        let mut values = [0u64; MAXV];
        let integer = g.chance(0.35);
        let n = 1 + g.below(3);
        for i in 0..n {
            if integer {
                vrs[i] = g.pick(&self.t.integer_params);
                values[i] = self.enum_value(g, vrs[i]) as u32 as u64;
            } else {
                vrs[i] = g.pick(&self.t.real_params);
                values[i] = self.param_value(g, vrs[i]).to_bits();
            }
        }
        let base = if integer { Base::Integer } else { Base::Real };
        Call::Set {
            base,
            n: n as u8,
            vrs,
            values,
            null_vr: false,
            null_value: false,
        }
    }

    fn get_outputs(&self) -> Call {
        let mut vrs = [0u32; MAXV];
        let n = self.t.outputs.len().min(MAXV);
        vrs[..n].copy_from_slice(&self.t.outputs[..n]);
        Call::Get {
            base: Base::Real,
            n: n as u8,
            vrs,
            null_vr: false,
            null_value: false,
        }
    }

    fn step(&self, g: &mut Rng) -> Call {
        let h = if g.chance(0.9) {
            g.pick(&STEPS[..4])
        } else {
            g.pick(&STEPS)
        };
        let t = if g.chance(0.95) {
            Time::Current
        } else if g.chance(0.5) {
            Time::Offset(g.pick(&[1e-12, -1e-12, 1e-4, -1e-4, 1.0]))
        } else {
            Time::At(g.pick(&[0.0, -1.0, 1e308, f64::NAN, f64::INFINITY]))
        };
        Call::Step {
            t,
            h,
            no_prior: g.chance(0.5),
        }
    }

    fn live_state(&self, g: &mut Rng, slot: usize) -> StateRef {
        let mine: Vec<u16> = self
            .states
            .iter()
            .filter(|s| s.slot as usize == slot)
            .map(|s| s.id)
            .collect();
        if mine.is_empty() || g.chance(0.05) {
            // Another instance's state, NULL or a bogus pointer.
            match g.below(3) {
                0 if !self.states.is_empty() => {
                    StateRef::Live(self.states[g.below(self.states.len())].id)
                }
                1 => StateRef::Null,
                _ => StateRef::Bogus,
            }
        } else {
            StateRef::Live(g.pick(&mine))
        }
    }

    fn mutation(&self, g: &mut Rng) -> Mutation {
        let bits = |g: &mut Rng| -> u64 {
            if g.chance(0.6) {
                g.pick(&[
                    f64::MAX,
                    1e308,
                    -1e300,
                    1e10,
                    -1e10,
                    1e3,
                    5e7,
                    4.9e-324,
                    f64::NAN,
                    f64::INFINITY,
                ])
                .to_bits()
            } else {
                g.0.next_u64()
            }
        };
        match g.below(12) {
            0..=3 => Mutation::None,
            4 => Mutation::Truncate(1 + g.below(64) as u16),
            5 => Mutation::Extend(1 + g.below(16) as u8),
            6 => Mutation::Flip(g.0.next_u64() as u32),
            7..=9 => Mutation::Dynamic {
                idx: g.below(1 << 12) as u16,
                bits: bits(g),
            },
            10 => Mutation::Param {
                idx: g.below(1 << 12) as u16,
                bits: bits(g),
            },
            _ if g.chance(0.5) => Mutation::Time(bits(g)),
            _ => Mutation::MachineState(g.below(10) as u8),
        }
    }

    /// Any call at all, with hostile arguments.
    fn hostile(&self, g: &mut Rng, slot: usize) -> Call {
        let beyond = self.t.all.iter().max().map_or(0, |m| m + 1);
        let mut vrs = [0u32; MAXV];
        let n = g.below(MAXV + 1);
        for v in vrs.iter_mut().take(n) {
            *v = match g.below(8) {
                0 => beyond + g.below(5) as u32,
                1 => u32::MAX,
                2 => g.below(beyond as usize) as u32,
                _ => g.pick(&self.t.all),
            };
        }
        if n > 1 && g.chance(0.3) {
            vrs[1] = vrs[0];
        }
        let base = g.pick(&[
            Base::Real,
            Base::Real,
            Base::Integer,
            Base::Boolean,
            Base::String,
        ]);
        let (null_vr, null_value) = (g.chance(0.15), g.chance(0.15));
        match g.below(16) {
            0 => Call::Get {
                base,
                n: n as u8,
                vrs,
                null_vr,
                null_value,
            },
            1 | 2 => {
                let mut values = [0u64; MAXV];
                for (i, v) in values.iter_mut().enumerate().take(n) {
                    *v = match base {
                        Base::Real => self.hostile_real(g).to_bits(),
                        Base::Integer => self.enum_value(g, vrs[i]) as u32 as u64,
                        _ => g.pick(&[0i32, 1, 2, -1]) as u32 as u64,
                    };
                }
                Call::Set {
                    base,
                    n: n as u8,
                    vrs,
                    values,
                    null_vr,
                    null_value,
                }
            }
            3 => Call::Step {
                t: Time::Current,
                h: g.pick(&STEPS[8..]),
                no_prior: g.chance(0.5),
            },
            4 => Call::DebugLogging {
                on: g.chance(0.7),
                cats: g.below(256) as u8,
                null_array: g.chance(0.1),
            },
            5 => Call::Setup {
                tolerance: g.chance(0.5).then(|| g.pick(&[1e-6, 0.0, -1.0, f64::NAN])),
                start: g.pick(&[0.0, 1.0, -5.0, f64::NAN, 1e308]),
                stop: g
                    .chance(0.5)
                    .then(|| g.pick(&[10.0, 0.0, -1.0, f64::INFINITY])),
            },
            6 => g.pick(&[Call::Enter, Call::Exit, Call::Terminate, Call::Reset]),
            7 => Call::GetState {
                into: self.live_state(g, slot),
                null_pointer: g.chance(0.2),
            },
            8 => Call::SetState(self.live_state(g, slot)),
            9 => Call::FreeState(self.live_state(g, slot)),
            10 => Call::Serialize {
                state: self.live_state(g, slot),
                short: g.pick(&[0, 0, 1, 8, 200]),
            },
            11 => Call::Status {
                function: g.below(5) as u8,
                kind: g.pick(&[0, 1, 2, 3, 4, 99]),
                null_value: g.chance(0.2),
            },
            12 => Call::Unsupported(g.below(4) as u8),
            13 => Call::NullComponent(g.below(NULL_COMPONENT_CALLS.len()) as u8),
            14 => Call::Platform,
            _ => Call::Instantiate {
                name: g.pick(&[
                    Name::Plain,
                    Name::Empty,
                    Name::Blank,
                    Name::Null,
                    Name::Hash,
                    Name::Percent,
                    Name::Long,
                ]),
                guid: g.pick(&[Guid::Right, Guid::Right, Guid::Wrong, Guid::Null]),
                ty: g.pick(&[fmi2CoSimulation, fmi2CoSimulation, fmi2ModelExchange, 7]),
                logging: g.chance(0.5),
                null_callbacks: g.chance(0.1),
            },
        }
    }

    /// The next call: mostly what a master does in the instance's phase, one in six hostile.
    fn generate(&self, g: &mut Rng) -> (usize, Call) {
        let slot = if g.chance(0.1) { 1 } else { 0 };
        let Some(inst) = self.slots[slot].as_ref() else {
            let name = if g.chance(0.8) {
                Name::Plain
            } else {
                g.pick(&[Name::Hash, Name::Percent, Name::Long, Name::Blank])
            };
            return (
                slot,
                Call::Instantiate {
                    name,
                    guid: Guid::Right,
                    ty: fmi2CoSimulation,
                    logging: g.chance(0.5),
                    null_callbacks: false,
                },
            );
        };
        if g.chance(1.0 / 6.0) {
            return (slot, self.hostile(g, slot));
        }
        let state_op = |g: &mut Rng| -> Call {
            match g.below(6) {
                0 | 1 => Call::GetState {
                    into: StateRef::Null,
                    null_pointer: false,
                },
                2 => Call::SetState(self.live_state(g, slot)),
                3 => match self.states.iter().find(|s| s.slot as usize == slot) {
                    Some(s) => Call::Serialize {
                        state: StateRef::Live(s.id),
                        short: 0,
                    },
                    None => Call::GetState {
                        into: StateRef::Null,
                        null_pointer: false,
                    },
                },
                4 if !self.buffers.is_empty() => Call::DeSerialize {
                    buffer: self.buffers[g.below(self.buffers.len())].id,
                    mutation: self.mutation(g),
                    into: if g.chance(0.8) {
                        StateRef::Null
                    } else {
                        self.live_state(g, slot)
                    },
                },
                _ => match self.states.iter().find(|s| s.slot as usize == slot) {
                    Some(s) if self.states.len() > 3 => Call::FreeState(StateRef::Live(s.id)),
                    _ => Call::SetState(self.live_state(g, slot)),
                },
            }
        };
        let r = g.u();
        let call = match inst.phase {
            Phase::Instantiated => match r {
                r if r < 0.45 => self.set_params(g),
                r if r < 0.55 => state_op(g),
                r if r < 0.7 => Call::Setup {
                    tolerance: None,
                    start: g.pick(&[0.0, 0.0, 1.5]),
                    stop: None,
                },
                _ => Call::Enter,
            },
            Phase::Initialization => match r {
                r if r < 0.25 => self.set_params(g),
                r if r < 0.35 => self.set_inputs(g),
                r if r < 0.45 => self.get_outputs(),
                r if r < 0.5 => state_op(g),
                _ => Call::Exit,
            },
            Phase::StepComplete => match r {
                r if r < 0.3 => self.set_inputs(g),
                r if r < 0.68 => self.step(g),
                r if r < 0.8 => self.get_outputs(),
                r if r < 0.95 => state_op(g),
                r if r < 0.97 => Call::Terminate,
                _ => Call::Reset,
            },
            Phase::StepFailed => match r {
                r if r < 0.3 => self.get_outputs(),
                r if r < 0.45 => Call::Status {
                    function: g.pick(&[1, 3]),
                    kind: g.pick(&[2, 3]),
                    null_value: false,
                },
                r if r < 0.75 => state_op(g),
                r if r < 0.9 => Call::Reset,
                _ => Call::Terminate,
            },
            Phase::Terminated | Phase::Error => match r {
                r if r < 0.4 => Call::Reset,
                r if r < 0.65 => state_op(g),
                r if r < 0.85 => self.get_outputs(),
                _ => Call::Free,
            },
            Phase::Fatal => Call::Free,
        };
        (slot, call)
    }
}

// ---------------------------------------------------------------------------------------------
// Children: shared memory for the record, fork, time limit.
// ---------------------------------------------------------------------------------------------

/// What a child leaves for its parent (an anonymous shared mapping, so it survives a crash).
#[repr(C)]
struct Shared {
    count: AtomicUsize,
    rule: AtomicU32,
    msg_len: AtomicUsize,
    msg: [u8; 4096],
    recs: [Rec; MAX_CALLS],
}

struct SharedMap(*mut Shared);

impl SharedMap {
    fn new() -> SharedMap {
        // SAFETY: an anonymous shared mapping of the struct's size; zeroed by the kernel, which is
        // a valid (empty) Shared.
        let p = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                std::mem::size_of::<Shared>(),
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED | libc::MAP_ANONYMOUS,
                -1,
                0,
            )
        };
        assert_ne!(p, libc::MAP_FAILED);
        SharedMap(p as *mut Shared)
    }
    fn get(&self) -> &Shared {
        // SAFETY: mapped for the life of self; atomics for the fields written concurrently.
        unsafe { &*self.0 }
    }
    fn recs(&self) -> Vec<Rec> {
        let n = self.get().count.load(Ordering::Acquire).min(MAX_CALLS);
        // SAFETY: the child wrote recs[..n] completely before publishing n (same binary, Copy data).
        (0..n)
            .map(|i| unsafe { std::ptr::read(std::ptr::addr_of!((*self.0).recs[i])) })
            .collect()
    }
    fn push(&self, rec: Rec) {
        let n = self.get().count.load(Ordering::Relaxed);
        if n < MAX_CALLS {
            // SAFETY: only the child writes, one record at a time, before publishing it.
            unsafe { std::ptr::write(std::ptr::addr_of_mut!((*self.0).recs[n]), rec) };
            self.get().count.store(n + 1, Ordering::Release);
        }
    }
    fn set_failure(&self, f: &Fail) {
        let bytes = f.msg.as_bytes();
        let n = bytes.len().min(4096);
        // SAFETY: only the child writes, before it exits.
        unsafe {
            std::ptr::copy_nonoverlapping(
                bytes.as_ptr(),
                std::ptr::addr_of_mut!((*self.0).msg) as *mut u8,
                n,
            )
        };
        self.get().msg_len.store(n, Ordering::Release);
        self.get().rule.store(f.rule as u32, Ordering::Release);
    }
    fn failure(&self) -> String {
        let n = self.get().msg_len.load(Ordering::Acquire).min(4096);
        String::from_utf8_lossy(&self.get().msg[..n]).into_owned()
    }
    fn clear(&self) {
        self.get().count.store(0, Ordering::Release);
        self.get().rule.store(0, Ordering::Release);
        self.get().msg_len.store(0, Ordering::Release);
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Outcome {
    Pass,
    Broke(Rule, String),
    Crashed(i32),
    Hung,
    ChildError(i32),
}

impl Outcome {
    fn same_kind(&self, other: &Outcome) -> bool {
        match (self, other) {
            (Outcome::Broke(a, _), Outcome::Broke(b, _)) => a == b,
            (Outcome::Crashed(_), Outcome::Crashed(_)) => true,
            _ => std::mem::discriminant(self) == std::mem::discriminant(other),
        }
    }
    fn describe(&self) -> String {
        match self {
            Outcome::Pass => "passed".into(),
            Outcome::Broke(rule, msg) => format!("{rule:?}: {msg}"),
            Outcome::Crashed(sig) => format!("crashed with signal {sig}"),
            Outcome::Hung => "hung: killed after the time limit".into(),
            Outcome::ChildError(code) => format!("child exited with code {code}"),
        }
    }
}

enum Plan<'a> {
    /// Generate a sequence from this seed.
    Generate(u64),
    /// Replay these calls.
    Replay(&'a [Rec]),
}

/// The child's work: generate or replay, check, record.
fn child(t: &Target, plan: &Plan, shared: &SharedMap) -> Result<(), Fail> {
    let mut ex = Exec::new(t);
    {
        match plan {
            Plan::Generate(seed) => {
                let mut g = Rng(NormalRng::new(*seed));
                let len = 10 + g.below(MAX_CALLS - 40);
                for id in 0..len {
                    let (slot, call) = ex.generate(&mut g);
                    let rec = Rec {
                        id: id as u16,
                        slot: slot as u8,
                        call,
                    };
                    shared.push(rec);
                    ex.run(&rec)?;
                }
                for slot in 0..2 {
                    let rec = Rec {
                        id: (len + slot) as u16,
                        slot: slot as u8,
                        call: Call::Free,
                    };
                    shared.push(rec);
                    ex.run(&rec)?;
                }
            }
            Plan::Replay(recs) => {
                for rec in recs.iter() {
                    shared.push(*rec);
                    ex.run(rec)?;
                }
                ex.free_slot(0);
                ex.free_slot(1);
            }
        }
    }
    Ok(())
}

/// Runs one plan in a forked child with a time limit.
fn run_in_child(t: &Target, plan: &Plan, shared: &SharedMap, timeout: Duration) -> Outcome {
    shared.clear();
    // SAFETY: plain syscalls; the child only runs the fuzzer's code and the FMU, then _exits
    // (no destructors, no stdio of the test harness).
    unsafe {
        let pid = libc::fork();
        assert!(pid >= 0, "fork failed");
        if pid == 0 {
            let code = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                child(t, plan, shared)
            })) {
                Ok(Ok(())) => 0,
                Ok(Err(f)) => {
                    shared.set_failure(&f);
                    1
                }
                Err(_) => 2,
            };
            libc::_exit(code);
        }
        // Wait for the exit or the time limit: a pidfd becomes readable when the child exits
        // (Linux 5.3); without one, poll waitpid.
        let pidfd = libc::syscall(libc::SYS_pidfd_open, pid, 0) as i32;
        let deadline = Instant::now() + timeout;
        let mut status = 0i32;
        let hung = loop {
            if libc::waitpid(pid, &mut status, libc::WNOHANG) == pid {
                break false;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                libc::kill(pid, libc::SIGKILL);
                libc::waitpid(pid, &mut status, 0);
                break true;
            }
            if pidfd >= 0 {
                let mut pfd = libc::pollfd {
                    fd: pidfd,
                    events: libc::POLLIN,
                    revents: 0,
                };
                libc::poll(&mut pfd, 1, left.as_millis().clamp(1, 1000) as i32);
            } else {
                std::thread::sleep(Duration::from_micros(500));
            }
        };
        if pidfd >= 0 {
            libc::close(pidfd);
        }
        if hung {
            return Outcome::Hung;
        }
        if libc::WIFSIGNALED(status) {
            return Outcome::Crashed(libc::WTERMSIG(status));
        }
        match libc::WEXITSTATUS(status) {
            0 => Outcome::Pass,
            1 => {
                let rule = Rule::from_u32(shared.get().rule.load(Ordering::Acquire));
                rule.map_or(Outcome::ChildError(1), |r| {
                    Outcome::Broke(r, shared.failure())
                })
            }
            code => Outcome::ChildError(code),
        }
    }
}

/// Delta debugging (complements only) over the call list: the smallest list found that still
/// fails the same way.
fn minimise(
    t: &Target,
    recs: Vec<Rec>,
    like: &Outcome,
    shared: &SharedMap,
    timeout: Duration,
) -> (Vec<Rec>, Outcome) {
    let mut best = (recs, like.clone());
    let mut n = 2usize;
    let started = Instant::now();
    let mut replays = 0;
    while best.0.len() >= 2 && replays < 600 && started.elapsed() < Duration::from_secs(120) {
        let len = best.0.len();
        let chunk = len.div_ceil(n);
        let mut reduced = false;
        let chunks = n;
        for i in 0..chunks {
            let (a, b) = (i * chunk, ((i + 1) * chunk).min(len));
            if a >= b {
                continue;
            }
            let candidate: Vec<Rec> = best.0[..a].iter().chain(&best.0[b..]).copied().collect();
            replays += 1;
            let o = run_in_child(t, &Plan::Replay(&candidate), shared, timeout);
            if o.same_kind(like) {
                best = (candidate, o);
                n = (n - 1).max(2);
                reduced = true;
                break;
            }
        }
        if !reduced {
            if n >= len {
                break;
            }
            n = (2 * n).min(len);
        }
    }
    best
}

fn env_u64(name: &str) -> Option<u64> {
    let v = std::env::var(name).ok()?;
    let v = v.trim();
    if v == "random" {
        let t = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap();
        return Some(t.as_nanos() as u64 ^ (std::process::id() as u64) << 32);
    }
    let parsed = match v.strip_prefix("0x") {
        Some(h) => u64::from_str_radix(h, 16),
        None => v.parse(),
    };
    Some(parsed.unwrap_or_else(|_| panic!("{name}={v} is not a number")))
}

/// Seed of sequence `k` of a run with `seed` (splitmix64 of both).
fn sequence_seed(seed: u64, k: u64) -> u64 {
    let mut z = seed ^ k.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn fuzz(t: &Target) {
    let seed = env_u64("EHA_FUZZ_SEED").unwrap_or(DEFAULT_SEED);
    let count = env_u64("EHA_FUZZ_SEQUENCES").unwrap_or(DEFAULT_SEQUENCES as u64);
    let first = env_u64("EHA_FUZZ_FIRST").unwrap_or(0);
    let timeout =
        Duration::from_millis(env_u64("EHA_FUZZ_TIMEOUT_MS").unwrap_or(DEFAULT_TIMEOUT_MS));
    let shared = SharedMap::new();
    let started = Instant::now();
    let (mut calls, mut longest) = (0usize, Duration::ZERO);
    for k in first..first + count {
        let t0 = Instant::now();
        let outcome = run_in_child(t, &Plan::Generate(sequence_seed(seed, k)), &shared, timeout);
        longest = longest.max(t0.elapsed());
        let recs = shared.recs();
        calls += recs.len();
        if outcome == Outcome::Pass {
            continue;
        }
        let (min, min_outcome) = minimise(t, recs.clone(), &outcome, &shared, timeout);
        let mut report = String::new();
        let _ = writeln!(
            report,
            "{} fuzz sequence {k} (EHA_FUZZ_SEED={seed:#x}) {}",
            t.id,
            outcome.describe()
        );
        let _ = writeln!(
            report,
            "minimised to {} of {} calls ({}):",
            min.len(),
            recs.len(),
            min_outcome.describe()
        );
        for r in &min {
            let _ = writeln!(report, "    {}", r.show(t));
        }
        let _ = writeln!(
            report,
            "replay: EHA_FUZZ_SEED={seed:#x} EHA_FUZZ_FIRST={k} EHA_FUZZ_SEQUENCES=1 cargo test --test fmi2_fuzz {}",
            t.id.to_lowercase()
        );
        panic!("{report}");
    }
    eprintln!(
        "{}: {count} sequences from seed {seed:#x} (first {first}), {calls} calls, no failure, {:.1} s (longest sequence {:.0} ms)",
        t.id,
        started.elapsed().as_secs_f64(),
        longest.as_secs_f64() * 1e3
    );
}

#[test]
fn fuzz_ehacontroller() {
    let t = Target::open::<eha::fmu::EhaController>();
    fuzz(&t);
}

#[test]
fn fuzz_ehaarmplant() {
    let t = Target::open::<eha::fmu::EhaArmPlant>();
    fuzz(&t);
}

#[test]
fn fuzz_ehademand() {
    let t = Target::open::<eha::fmu::EhaDemand>();
    fuzz(&t);
}

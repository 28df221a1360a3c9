//! One FMU instance: the model, the layer's own state, the logger, and the FMU states it owns.

use super::baked::BakedSet;
use super::log::{Category, LogMask, Logger};
use super::model::{BaseType, Causality, Initial, Model, VarType, Variability, Variable};
use super::state::State;
use super::types::*;
use std::ffi::CString;
use std::fmt;

/// The layer's part of an instance that an FMU state saves and restores.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Core {
    /// State-machine state.
    pub state: State,
    /// Current communication point (s).
    pub time: f64,
    /// Start time from fmi2SetupExperiment (s).
    pub start_time: f64,
    /// Stop time from fmi2SetupExperiment, if defined (s).
    pub stop_time: Option<f64>,
    /// End of the last successful step (s).
    pub last_successful_time: f64,
    /// The slave asks to terminate (after a discarded step it cannot redo).
    pub terminate_requested: bool,
    /// Values were set since the initial unknowns were last computed.
    pub dirty: bool,
    /// fmi2ExitInitializationMode succeeded since instantiation or reset.
    pub initialized: bool,
    /// A step was discarded: the model may hold the failed step's values (even non-finite
    /// ones), GetReal answers the Real outputs from [`Instance::held`] (the last successful
    /// step's), and the instance cannot step again until fmi2Reset or fmi2SetFMUstate.
    pub outputs_held: bool,
}

impl Core {
    /// The state right after fmi2Instantiate / fmi2Reset.
    pub fn fresh() -> Self {
        Self {
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            last_successful_time: 0.0,
            terminate_requested: false,
            dirty: true,
            initialized: false,
            outputs_held: false,
        }
    }
}

/// A saved FMU state: a clone of the model and of the layer state.
#[derive(Clone)]
pub struct Snapshot<M> {
    /// The model.
    pub model: M,
    /// The layer state.
    pub core: Core,
    /// [`Instance::held`] at the time.
    pub held: Vec<f64>,
}

/// An instance behind an `fmi2Component`.
pub struct Instance<M: Model> {
    /// Tag identifying live instances of this model type (cleared on free).
    pub magic: u64,
    /// The model.
    pub model: M,
    /// The FMU's resources folder, decoded from fmi2Instantiate's fmuResourceLocation (None if
    /// the importer gave none or no local `file:` URI); handed to every fresh model.
    pub resources: Option<std::path::PathBuf>,
    /// The parameter set baked into the FMU (`resources/baked_parameters.txt`), applied to every
    /// fresh model; `None` for an FMU without one.
    pub baked: Option<BakedSet<M>>,
    /// The GUID the instance was created with: the model's, or the baked set's. FMU states
    /// carry it, so a state of a baked FMU is refused by the unbaked one and vice versa.
    pub guid: String,
    /// The layer state.
    pub core: Core,
    /// instanceName.
    pub name: CString,
    /// The environment's logger and the debug-logging filter.
    pub logger: Logger,
    /// Filter given at instantiation (restored by fmi2Reset).
    pub initial_mask: LogMask,
    /// FMU states handed out by this instance and not yet freed (freed with the instance).
    pub snapshots: Vec<*mut Snapshot<M>>,
    /// Value references of the Real outputs, checked for finiteness after every step (taken
    /// from the table once, so a step does not scan the parameters).
    pub real_outputs: Vec<fmi2ValueReference>,
    /// The Real outputs (in `real_outputs` order) after the last successful step or
    /// initialization: what GetReal answers while [`Core::outputs_held`].
    pub held: Vec<f64>,
    /// Where a step's outputs are checked before they become `held` (swapped, no allocation).
    pub scratch: Vec<f64>,
}

/// [`Model::new`], given the resources folder, with the baked set applied.
pub fn fresh_model<M: Model>(
    resources: Option<&std::path::PathBuf>,
    baked: Option<&BakedSet<M>>,
) -> Result<M, String> {
    let mut m = M::new();
    m.set_resources(resources.cloned());
    if let Some(b) = baked {
        b.apply(&mut m)
            .map_err(|e| format!("the baked parameter set cannot be applied: {e}"))?;
    }
    Ok(m)
}

/// Tag of live instances of `M`.
pub fn magic_of<M: Model>() -> u64 {
    super::hash::fnv1a_64(M::info().model_identifier.as_bytes()) | 1
}

impl<M: Model> Instance<M> {
    /// A model at its start values (the baked set's, if any) that knows the instance's resources
    /// folder (fmi2Instantiate, fmi2Reset, fmi2DeSerializeFMUstate).
    pub fn fresh_model(&self) -> Result<M, String> {
        fresh_model(self.resources.as_ref(), self.baked.as_ref())
    }

    /// Logs a message through the filter (no allocation).
    pub fn log(&self, status: fmi2Status, category: Category, args: fmt::Arguments<'_>) {
        self.logger.log(&self.name, status, category, args);
    }

    /// Logs an error, moves to `Error` (unless `Fatal`) and answers fmi2Error.
    pub fn fail(&mut self, args: fmt::Arguments<'_>) -> fmi2Status {
        self.log(fmi2Error, Category::Error, args);
        if self.core.state != State::Fatal {
            self.core.state = State::Error;
        }
        fmi2Error
    }

    /// Traces a call in category logCalls (formatting only happens when enabled).
    pub fn trace(&self, args: fmt::Arguments<'_>) {
        self.log(fmi2OK, Category::Calls, args);
    }

    /// Whether `p` is an FMU state owned by this instance.
    pub fn owns(&self, p: fmi2FMUstate) -> bool {
        !p.is_null() && self.snapshots.iter().any(|&s| s as fmi2FMUstate == p)
    }
}

/// Looks up `vr` and checks it travels as `base`; the error names the variable.
// The checks of this module run for every value of every fmi2Set/Get call: each is an inlined
// test with the message formatting out of line (cold), which keeps the per-value cost of a
// legal call to a few instructions.
#[inline]
pub fn lookup<M: Model>(vr: u32, base: BaseType) -> Result<&'static Variable<M>, String> {
    match M::variables().by_vr(vr) {
        Some(v) if v.ty.base() == base => Ok(v),
        found => Err(lookup_error(vr, found, base)),
    }
}

#[cold]
#[inline(never)]
fn lookup_error<M>(vr: u32, found: Option<&Variable<M>>, base: BaseType) -> String {
    match found {
        None => format!("unknown value reference {vr}"),
        Some(v) => format!(
            "value reference {vr} ('{}') is of type {}, not {}",
            v.name,
            v.ty.base().as_str(),
            base.as_str()
        ),
    }
}

/// Checks that `v` may be set in `state` (FMI 2.0 §4.2.4 table, footnotes on fmi2SetXXX).
#[inline]
pub fn check_settable<M>(v: &Variable<M>, state: State) -> Result<(), String> {
    // Fast path, the communication-step traffic: a (non-constant) input in a state that admits
    // inputs. Everything else takes the full table below, with identical answers.
    if v.causality == Causality::Input
        && v.variability != Variability::Constant
        && matches!(
            state,
            State::Instantiated | State::InitializationMode | State::StepComplete
        )
    {
        return Ok(());
    }
    check_settable_table(v, state)
}

/// [`check_settable`] as a predicate (no message).
#[inline]
pub fn settable<M>(v: &Variable<M>, state: State) -> bool {
    if v.causality == Causality::Input
        && v.variability != Variability::Constant
        && matches!(
            state,
            State::Instantiated | State::InitializationMode | State::StepComplete
        )
    {
        return true;
    }
    check_settable_table(v, state).is_ok()
}

#[inline(never)]
fn check_settable_table<M>(v: &Variable<M>, state: State) -> Result<(), String> {
    let what = match (v.causality, v.variability) {
        (_, Variability::Constant) => Some("a constant"),
        (Causality::Output, _) => Some("an output"),
        (Causality::CalculatedParameter, _) => Some("a calculated parameter"),
        (Causality::Local, _) => Some("a local variable"),
        _ => None,
    };
    if let Some(what) = what {
        return Err(format!(
            "'{}' (value reference {}) is {what} and cannot be set",
            v.name, v.vr
        ));
    }
    let input = v.causality == Causality::Input;
    let ok = match state {
        State::Instantiated => input || matches!(v.initial, Some(Initial::Exact | Initial::Approx)),
        State::InitializationMode => input || v.initial == Some(Initial::Exact),
        State::StepComplete => input || v.variability == Variability::Tunable,
        _ => false,
    };
    if ok {
        Ok(())
    } else {
        Err(format!(
            "'{}' (value reference {}) is a fixed parameter: it can only be set before fmi2ExitInitializationMode (state is {})",
            v.name,
            v.vr,
            state.name()
        ))
    }
}

/// Checks a Real value against the table: finite, within [min, max].
#[inline]
pub fn check_real<M>(v: &Variable<M>, x: f64) -> Result<(), String> {
    if real_in_range(v, x) {
        return Ok(());
    }
    real_error(v, x)
}

/// [`check_real`] as a predicate (no message): `v` is a Real and `x` finite within its bounds.
#[inline]
pub fn real_in_range<M>(v: &Variable<M>, x: f64) -> bool {
    match v.ty {
        VarType::Real { min, max, .. } => {
            x.is_finite() && !min.is_some_and(|lo| x < lo) && !max.is_some_and(|hi| x > hi)
        }
        _ => false,
    }
}

#[cold]
#[inline(never)]
fn real_error<M>(v: &Variable<M>, x: f64) -> Result<(), String> {
    let VarType::Real { unit, min, max, .. } = v.ty else {
        return Err(format!("'{}' is not Real", v.name));
    };
    if !x.is_finite() {
        return Err(format!(
            "non-finite value {x} for '{}' (value reference {}) rejected",
            v.name, v.vr
        ));
    }
    if min.is_some_and(|lo| x < lo) || max.is_some_and(|hi| x > hi) {
        return Err(format!(
            "value {x} {unit} for '{}' (value reference {}) is outside its range [{}, {}] {unit}",
            v.name,
            v.vr,
            min.map_or("-inf".to_string(), |m| m.to_string()),
            max.map_or("inf".to_string(), |m| m.to_string()),
        ));
    }
    Ok(())
}

/// Checks an Integer/Enumeration value against the table.
pub fn check_integer<M: Model>(v: &Variable<M>, x: i32) -> Result<(), String> {
    match v.ty {
        VarType::Integer { min, max } => {
            if min.is_some_and(|lo| x < lo) || max.is_some_and(|hi| x > hi) {
                return Err(format!(
                    "value {x} for '{}' (value reference {}) is outside its range [{}, {}]",
                    v.name,
                    v.vr,
                    min.map_or("-inf".to_string(), |m| m.to_string()),
                    max.map_or("inf".to_string(), |m| m.to_string()),
                ));
            }
            Ok(())
        }
        VarType::Enumeration(t) => {
            let items = v.enumeration_items();
            if items.iter().any(|it| it.value == x) {
                Ok(())
            } else {
                let legal: Vec<String> = items
                    .iter()
                    .map(|it| format!("{} {}", it.value, it.name))
                    .collect();
                Err(format!(
                    "value {x} for '{}' (value reference {}) is not an item of enumeration {t} ({})",
                    v.name,
                    v.vr,
                    legal.join(", ")
                ))
            }
        }
        _ => Err(format!("'{}' is not Integer", v.name)),
    }
}

/// Checks an fmi2Boolean value: exactly fmi2True or fmi2False.
pub fn check_boolean<M>(v: &Variable<M>, x: fmi2Boolean) -> Result<bool, String> {
    match x {
        fmi2True => Ok(true),
        fmi2False => Ok(false),
        _ => Err(format!(
            "invalid fmi2Boolean {x} for '{}' (value reference {}): expected fmi2True (1) or fmi2False (0)",
            v.name, v.vr
        )),
    }
}

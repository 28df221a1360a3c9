//! The FMI 2.0 C types (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`), declared in the crate so
//! that building an FMU needs nothing but cargo. The `tests/importer` crate proves every exported
//! function against the `fmi-sys` bindings generated from the standard's headers.
//!
//! C enums are carried as their underlying `unsigned int` (what the headers' enums are on every
//! supported ABI, and what bindgen emits) and matched against named constants, never transmuted
//! into Rust enums: an out-of-range value from C must be an error, not undefined behaviour.
#![allow(non_camel_case_types, non_upper_case_globals)]

use libc::{c_char, c_uint, c_void};

/// Pointer to an FMU instance (opaque to the environment).
pub type fmi2Component = *mut c_void;
/// Pointer to the environment's data, handed back to every callback.
pub type fmi2ComponentEnvironment = *mut c_void;
/// Pointer to a saved FMU state (opaque to the environment).
pub type fmi2FMUstate = *mut c_void;
/// A value reference: the handle of a variable.
pub type fmi2ValueReference = c_uint;
/// Real values.
pub type fmi2Real = f64;
/// Integer (and Enumeration) values.
pub type fmi2Integer = i32;
/// Boolean values: [`fmi2True`] or [`fmi2False`].
pub type fmi2Boolean = i32;
/// Character type of strings.
pub type fmi2Char = c_char;
/// NUL-terminated string.
pub type fmi2String = *const fmi2Char;
/// Byte type of serialized FMU states.
pub type fmi2Byte = c_char;

/// `fmi2True`.
pub const fmi2True: fmi2Boolean = 1;
/// `fmi2False`.
pub const fmi2False: fmi2Boolean = 0;

/// Returned status of every function (C enum `fmi2Status`).
pub type fmi2Status = c_uint;
/// All well.
pub const fmi2OK: fmi2Status = 0;
/// Things are not quite right; the computation can continue (a message was logged).
pub const fmi2Warning: fmi2Status = 1;
/// A step could not be completed (Co-Simulation: only DoStep and the status queries).
pub const fmi2Discard: fmi2Status = 2;
/// The instance cannot continue (only reset, restore of a saved state, or free).
pub const fmi2Error: fmi2Status = 3;
/// The model computations are irreparably corrupted.
pub const fmi2Fatal: fmi2Status = 4;
/// An asynchronous step is running (never returned: no asynchronous steps).
pub const fmi2Pending: fmi2Status = 5;

/// Interface type requested at instantiation (C enum `fmi2Type`).
pub type fmi2Type = c_uint;
/// Model Exchange (not provided by these FMUs).
pub const fmi2ModelExchange: fmi2Type = 0;
/// Co-Simulation.
pub const fmi2CoSimulation: fmi2Type = 1;

/// Kind of status queried by `fmi2GetXXXStatus` (C enum `fmi2StatusKind`).
pub type fmi2StatusKind = c_uint;
/// Status of an asynchronous DoStep.
pub const fmi2DoStepStatus: fmi2StatusKind = 0;
/// Description of a pending asynchronous step.
pub const fmi2PendingStatus: fmi2StatusKind = 1;
/// Time up to which the last (discarded) step was computed.
pub const fmi2LastSuccessfulTime: fmi2StatusKind = 2;
/// Whether the slave wants the simulation terminated.
pub const fmi2Terminated: fmi2StatusKind = 3;

/// The environment's printf-like logger. The FMU always passes a fully formatted message with
/// every '%' doubled and no variadic arguments.
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        componentEnvironment: fmi2ComponentEnvironment,
        instanceName: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    ),
>;
/// `calloc`-like allocator of the environment (never used: `canNotUseMemoryManagementFunctions`).
pub type fmi2CallbackAllocateMemory =
    Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
/// `free`-like deallocator of the environment (never used).
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
/// Completion callback of asynchronous steps (never used).
pub type fmi2StepFinished = Option<
    unsafe extern "C" fn(componentEnvironment: fmi2ComponentEnvironment, status: fmi2Status),
>;

/// The callbacks handed to `fmi2Instantiate` (layout of `fmi2FunctionTypes.h`, packed to 8 as
/// the header's `#pragma pack(push,8)`; every field is pointer-sized, so no padding exists).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct fmi2CallbackFunctions {
    /// Logger (required by this FMU).
    pub logger: fmi2CallbackLogger,
    /// Allocator (ignored).
    pub allocateMemory: fmi2CallbackAllocateMemory,
    /// Deallocator (ignored).
    pub freeMemory: fmi2CallbackFreeMemory,
    /// Asynchronous step callback (ignored).
    pub stepFinished: fmi2StepFinished,
    /// Passed back as the first argument of the logger.
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// `fmi2TypesPlatform` string.
pub const fmi2TypesPlatform: &std::ffi::CStr = c"default";
/// `fmi2Version` string.
pub const fmi2Version: &std::ffi::CStr = c"2.0";

//! fmi2DoStep (with the SetReal/GetReal traffic of a master around it) performs no heap
//! allocation in steady state, call tracing formats on the stack, and instantiate/free cycles
//! return every byte: on the toy model. The product's `tests/fmi2_alloc.rs` checks the real
//! models with the same counting allocator.

mod common;
#[path = "common/counting.rs"]
mod counting;

use common::*;
use counting::{counted, steady_state};
use eha_fmi2::types::*;

#[test]
fn toy_do_step_does_not_allocate() {
    let f = Fmu::<Toy>::new("toy", false);
    assert_eq!(f.init(), fmi2OK);
    let (allocs, _) = steady_state(&f, &[U], &[X, Y], 1e-3, 10_000);
    assert_eq!(allocs, 0, "heap allocations in 10000 steady-state steps");
}

extern "C" fn count_message(
    env: fmi2ComponentEnvironment,
    _: fmi2String,
    _: fmi2Status,
    _: fmi2String,
    msg: fmi2String,
) {
    // Reads the message (so a dangling pointer would show) without allocating.
    let n = unsafe { std::ffi::CStr::from_ptr(msg) }.to_bytes().len() as u64;
    let c = unsafe { &*(env as *const std::sync::atomic::AtomicU64) };
    c.fetch_add(1 + (n << 32), std::sync::atomic::Ordering::Relaxed);
}

#[test]
fn call_tracing_formats_on_the_stack() {
    use std::sync::atomic::{AtomicU64, Ordering};
    type Fixed =
        extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String);
    let f: Fixed = count_message;
    let counter = Box::new(AtomicU64::new(0));
    let cb = fmi2CallbackFunctions {
        // Same ABI argument passing as the variadic type when no variadic argument is passed
        // (see common::recording_logger).
        logger: Some(unsafe { std::mem::transmute::<Fixed, eha_fmi2::log::LoggerFn>(f) }),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: &*counter as *const AtomicU64 as *mut std::ffi::c_void,
    };
    let guid = guid_c::<Toy>();
    let c = unsafe {
        eha_fmi2::abi::instantiate::<Toy>(
            c"traced".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            1,
        )
    };
    assert!(!c.is_null());
    unsafe {
        assert_eq!(
            eha_fmi2::abi::setup_experiment::<Toy>(c, 0, 0.0, 0.0, 0, 0.0),
            fmi2OK
        );
        assert_eq!(eha_fmi2::abi::enter_initialization_mode::<Toy>(c), fmi2OK);
        assert_eq!(eha_fmi2::abi::exit_initialization_mode::<Toy>(c), fmi2OK);
        // loggingOn = fmi2True enables the status categories only: the trace is asked for.
        let calls = [c"logCalls".as_ptr()];
        assert_eq!(
            eha_fmi2::abi::set_debug_logging::<Toy>(c, 1, 1, calls.as_ptr()),
            fmi2OK
        );
    }
    counter.store(0, Ordering::Relaxed);
    let (allocs, _) = counted(|| {
        for i in 0..1000 {
            assert_eq!(
                unsafe { eha_fmi2::abi::do_step::<Toy>(c, i as f64 * 1e-3, 1e-3, 1) },
                fmi2OK
            );
        }
    });
    let v = counter.load(Ordering::Relaxed);
    assert_eq!(v & 0xffff_ffff, 1000, "one logCalls message per step");
    assert!(v >> 32 > 1000 * 40, "messages carry the arguments");
    assert_eq!(allocs, 0, "heap allocations while tracing 1000 steps");
    unsafe { eha_fmi2::abi::free_instance::<Toy>(c) };
}

#[test]
fn instantiate_free_cycles_return_every_byte() {
    // Warm up lazily initialised runtime structures once.
    drop(Fmu::<Toy>::new("warm", false));
    let (_, live) = counted(|| {
        for i in 0..1000 {
            let f = Fmu::<Toy>::new("cycle", i % 2 == 0);
            assert_eq!(f.init(), fmi2OK);
            assert_eq!(f.step(0.0, 0.01), fmi2OK);
            let _left_for_free_instance = f.get_state();
            let mut s = f.get_state();
            assert_eq!(f.free_state(&mut s), fmi2OK);
        }
    });
    assert_eq!(
        live, 0,
        "bytes still allocated after 1000 instantiate/free cycles"
    );
}

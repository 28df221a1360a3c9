//! A counting global allocator that records the allocations of the test's own thread while
//! armed, and the steady-state master loop measured with it. Included by path (it sets the
//! binary's `#[global_allocator]`) by the layer's `tests/alloc.rs` and the product's
//! `tests/fmi2_alloc.rs`; the including crate root brings the harness's `Fmu` into scope.

use super::Fmu;
use eha_fmi2::types::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
    static LIVE: Cell<i64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ARMED.try_with(|a| {
            if a.get() {
                ALLOCS.with(|c| c.set(c.get() + 1));
                LIVE.with(|c| c.set(c.get() + l.size() as i64));
            }
        });
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        let _ = ARMED.try_with(|a| {
            if a.get() {
                LIVE.with(|c| c.set(c.get() - l.size() as i64));
            }
        });
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let _ = ARMED.try_with(|a| {
            if a.get() {
                ALLOCS.with(|c| c.set(c.get() + 1));
                LIVE.with(|c| c.set(c.get() + new as i64 - l.size() as i64));
            }
        });
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` with counting armed; returns (allocations, net live bytes).
pub fn counted(f: impl FnOnce()) -> (u64, i64) {
    ALLOCS.with(|c| c.set(0));
    LIVE.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    (ALLOCS.with(|c| c.get()), LIVE.with(|c| c.get()))
}

/// Steady-state master loop: set inputs, step, read outputs.
pub fn steady_state<M: eha_fmi2::Model>(
    f: &Fmu<M>,
    inputs: &[u32],
    outputs: &[u32],
    h: f64,
    n: usize,
) -> (u64, i64) {
    let mut vals = vec![0.0; inputs.len()];
    let mut out = vec![0.0; outputs.len()];
    // Warm-up step outside the count.
    assert_eq!(f.step(0.0, h), fmi2OK);
    counted(|| {
        for i in 1..=n {
            let t = i as f64 * h;
            for (j, v) in vals.iter_mut().enumerate() {
                *v = 1e-3 * (t + j as f64).sin();
            }
            let s = unsafe {
                eha_fmi2::abi::set_real::<M>(f.c, inputs.as_ptr(), inputs.len(), vals.as_ptr())
            };
            assert_eq!(s, fmi2OK);
            assert_eq!(f.step(t, h), fmi2OK);
            let s = unsafe {
                eha_fmi2::abi::get_real::<M>(f.c, outputs.as_ptr(), outputs.len(), out.as_mut_ptr())
            };
            assert_eq!(s, fmi2OK);
        }
    })
}

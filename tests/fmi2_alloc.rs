//! fmi2DoStep (with the SetReal/GetReal traffic of a master around it) performs no heap
//! allocation in steady state, and instantiate/free cycles return every byte: on the two real
//! models (the layer's own `src/fmi2/tests/alloc.rs` checks the toy model).
//! A counting global allocator records the allocations of the test's own thread while armed.

#[path = "../src/fmi2/tests/common/counting.rs"]
mod counting;
#[path = "../src/fmi2/tests/common/mod.rs"]
mod fmi2_common;

use counting::{counted, steady_state};
use eha::fmi2::types::*;
use fmi2_common::*;

#[test]
fn plant_do_step_does_not_allocate() {
    let f = Fmu::<eha::fmu::EhaArmPlant>::new("plant", false);
    assert_eq!(f.init(), fmi2OK);
    let outputs: Vec<u32> = (8..24).collect();
    let (allocs, _) = steady_state(&f, &[0, 1], &outputs, 1e-4, 2_000);
    assert_eq!(
        allocs, 0,
        "heap allocations in 2000 steady-state plant steps"
    );
}

#[test]
fn controller_do_step_does_not_allocate() {
    for kind in 1..=4 {
        let f = Fmu::<eha::fmu::EhaController>::new("controller", false);
        assert_eq!(f.set_integer(20, kind), fmi2OK);
        let s = f.init();
        assert!(s == fmi2OK || s == fmi2Warning, "{:?}", f.messages());
        let inputs: Vec<u32> = (0..14).collect();
        let outputs: Vec<u32> = (14..20).collect();
        let (allocs, _) = steady_state(&f, &inputs, &outputs, 1e-4, 2_000);
        assert_eq!(
            allocs, 0,
            "heap allocations in 2000 steady-state steps of controller {kind}"
        );
    }
}

#[test]
fn real_model_instantiate_free_cycles_return_every_byte() {
    fn cycles<M: eha::fmi2::Model>(n: usize) -> i64 {
        drop(Fmu::<M>::new("warm", false));
        let (_, live) = counted(|| {
            for _ in 0..n {
                let f = Fmu::<M>::new("cycle", false);
                let s = f.init();
                assert!(s == fmi2OK || s == fmi2Warning);
                let _left_for_free_instance = f.get_state();
            }
        });
        live
    }
    assert_eq!(cycles::<eha::fmu::EhaArmPlant>(200), 0, "plant");
    assert_eq!(cycles::<eha::fmu::EhaController>(200), 0, "controller");
}

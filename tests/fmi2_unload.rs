//! Issue 9, defect 6: a host that loads and unloads an FMU library again and again must not lose
//! heap to it. Each library used to keep ~16 KB of process-global heap (its variable tables, built
//! at first use) that nothing freed when the host unloaded it (valgrind after dlclose: definitely
//! lost), so every load/unload cycle leaked it again. The tables are static now; this test keeps
//! it so: the packaged libraries go through dlopen → instantiate, initialize, step, save and
//! serialize a state → free → dlclose cycles, the library must really be unmapped by dlclose, and
//! the process's heap in use (glibc's mallinfo2) must not grow with the number of cycles.

#[path = "../src/fmi2/tests/common/mod.rs"]
mod fmi2_common;
mod fmi2_packaged;

use eha::fmi2::types::*;
use eha::fmi2::Model;
use fmi2_common::{recording_callbacks, Sink};
use fmi2_packaged::{packaged_library, Api};
use std::ffi::CString;
use std::path::Path;

fn heap_in_use() -> i64 {
    // SAFETY: plain query of the allocator's statistics.
    let m = unsafe { libc::mallinfo2() };
    (m.uordblks + m.hblkhd) as i64
}

/// One host session: load, use every kind of allocation the FMU makes, unload. Returns whether
/// the library was unmapped by dlclose.
fn cycle<M: Model>(lib_path: &Path) -> bool {
    let c_path = CString::new(lib_path.to_str().unwrap()).unwrap();
    // SAFETY: loading the packaged FMU library; every call below follows the FMI 2.0 contract.
    unsafe {
        let lib = libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
        assert!(!lib.is_null(), "dlopen {}", lib_path.display());
        let api = Api::load(lib);
        let sink = Box::new(Sink::default());
        let callbacks = recording_callbacks(&sink);
        let guid = CString::new(eha::fmi2::guid::<M>().unwrap()).unwrap();
        let c = (api.instantiate)(
            c"unload".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            fmi2False,
            fmi2True,
        );
        assert!(!c.is_null());
        assert_eq!((api.setup)(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
        assert_eq!((api.enter)(c), fmi2OK);
        assert!((api.exit)(c) <= fmi2Warning);
        assert_eq!((api.do_step)(c, 0.0, 1e-4, fmi2True), fmi2OK);
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!((api.get_state)(c, &mut state), fmi2OK);
        let mut n = 0usize;
        assert_eq!((api.state_size)(c, state, &mut n), fmi2OK);
        let mut buf = vec![0u8; n];
        assert_eq!(
            (api.serialize)(c, state, buf.as_mut_ptr() as *mut fmi2Byte, n),
            fmi2OK
        );
        // A state left for fmi2FreeInstance to free, and an error message formatted.
        assert_eq!((api.do_step)(c, 5.0, 1e-4, fmi2True), fmi2Error);
        (api.free_instance)(c);
        assert!(!sink.0.borrow().is_empty(), "the FMU logged nothing");
        assert_eq!(libc::dlclose(lib), 0);
        let still = libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_NOLOAD);
        if still.is_null() {
            true
        } else {
            libc::dlclose(still);
            false
        }
    }
}

fn no_heap_outlives_the_library<M: Model>() {
    let dir = std::env::temp_dir().join(format!("eha-unload-{}", std::process::id()));
    let lib = packaged_library::<M>(&dir);
    // The first cycles grow the loader's and the allocator's own bookkeeping (about 13 KB over
    // the first twenty dlopen/dlclose pairs of any library, then less and less: measured), not
    // by a fixed amount per cycle.
    for _ in 0..60 {
        assert!(
            cycle::<M>(&lib),
            "dlclose did not unload the library: nothing would show a leak"
        );
    }
    let cycles = 25;
    let before = heap_in_use();
    for _ in 0..cycles {
        assert!(cycle::<M>(&lib));
    }
    let grown = heap_in_use() - before;
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "{}: heap in use grew by {grown} bytes over {cycles} load/unload cycles",
        M::info().model_identifier
    );
    // The variable tables built at first use lost ~16 KB per load; what remains after the
    // warm-up is allocator bookkeeping of a few hundred bytes over all the cycles (measured).
    assert!(
        grown < 512 * cycles as i64,
        "{}: {grown} bytes of heap lost over {cycles} load/unload cycles",
        M::info().model_identifier
    );
}

// One test, so that no other thread of the harness allocates while the heap is measured.
#[test]
fn load_unload_cycles_leave_no_heap_behind() {
    no_heap_outlives_the_library::<eha::fmu::EhaController>();
    no_heap_outlives_the_library::<eha::fmu::EhaArmPlant>();
}

//! The packaged FMI 3.0 archives' binaries as a tool loads them (the `x86_64-linux` library out
//! of `target/fmu/fmi3/<id>.fmu`, `dlopen`, `dlsym`): every fmi3 function the FMU does not
//! provide — the shims `export_fmi3!` writes, which the layer's own tests do not reach — answers
//! fmi3Error with a logged reason naming the function on a live instance, and fmi3Error without
//! a crash on a NULL instance; the instance recovers with fmi3Reset.

#[path = "support/packaged_fmus.rs"]
mod packaged_fmus;

use eha::fmi2::types3::*;
use eha::fmi2::Model;
use std::cell::RefCell;
use std::ffi::{c_void, CStr, CString};

type P = *mut c_void;

struct Lib(*mut c_void);

impl Lib {
    fn open<M: Model>(dir: &std::path::Path) -> Lib {
        use std::io::Read;
        let id = M::info().model_identifier;
        let fmu = packaged_fmus::fmu_path(id)
            .parent()
            .unwrap()
            .join("fmi3")
            .join(format!("{id}.fmu"));
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
        let mut md = String::new();
        zip.by_name("modelDescription.xml")
            .unwrap()
            .read_to_string(&mut md)
            .unwrap();
        let token = eha::fmi2::guid::<M>().unwrap();
        assert!(
            md.contains(&format!("instantiationToken=\"{token}\"")),
            "{} is not a build of this source tree: re-package",
            fmu.display()
        );
        let mut so = Vec::new();
        zip.by_name(&format!("binaries/x86_64-linux/{id}.so"))
            .unwrap()
            .read_to_end(&mut so)
            .unwrap();
        std::fs::create_dir_all(dir).unwrap();
        let path = dir.join(format!("{id}.so"));
        std::fs::write(&path, so).unwrap();
        let c = CString::new(path.to_str().unwrap()).unwrap();
        let h = unsafe { libc::dlopen(c.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        assert!(!h.is_null(), "dlopen {}", path.display());
        Lib(h)
    }

    /// The symbol `name` as a function of type `F` (a function-pointer type).
    unsafe fn sym<F: Copy>(&self, name: &str) -> F {
        let c = CString::new(name).unwrap();
        let p = unsafe { libc::dlsym(self.0, c.as_ptr()) };
        assert!(!p.is_null(), "{name} is not exported");
        assert_eq!(std::mem::size_of::<F>(), std::mem::size_of::<*mut c_void>());
        unsafe { std::mem::transmute_copy::<*mut c_void, F>(&p) }
    }
}

impl Drop for Lib {
    fn drop(&mut self) {
        unsafe { libc::dlclose(self.0) };
    }
}

thread_local! {
    static LOG: RefCell<Vec<(fmi3Status, String)>> = const { RefCell::new(Vec::new()) };
}

unsafe extern "C" fn record(_env: P, status: fmi3Status, _cat: fmi3String, msg: fmi3String) {
    let m = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned();
    LOG.with(|l| l.borrow_mut().push((status, m)));
}

fn logged_since(n: usize, fragments: &[&str]) -> bool {
    LOG.with(|l| {
        l.borrow()[n..]
            .iter()
            .any(|(s, m)| *s == fmi3Error && fragments.iter().all(|f| m.contains(f)))
    })
}

fn log_len() -> usize {
    LOG.with(|l| l.borrow().len())
}

fn check<M: Model>() {
    let dir = std::env::temp_dir().join(format!(
        "eha-fmi3-packaged-{}-{}",
        M::info().model_identifier,
        std::process::id()
    ));
    let lib = Lib::open::<M>(&dir);
    type Inst = unsafe extern "C" fn(
        fmi3String,
        fmi3String,
        fmi3String,
        bool,
        bool,
        bool,
        bool,
        *const u32,
        usize,
        P,
        fmi3LogMessageCallback,
        fmi3IntermediateUpdateCallback,
    ) -> P;
    type Comp = unsafe extern "C" fn(P) -> fmi3Status;
    let token = CString::new(eha::fmi2::guid::<M>().unwrap()).unwrap();
    let vr = M::variables().iter().next().unwrap().vr;
    let vrs = [vr];
    let (n0, mut buf, mut sz) = (0usize, [0u64; 8], 0usize);
    let b = buf.as_mut_ptr() as P;
    let s = &mut sz as *mut usize as P;
    let vp = vrs.as_ptr() as P;
    unsafe {
        let instantiate: Inst = lib.sym("fmi3InstantiateCoSimulation");
        let reset: Comp = lib.sym("fmi3Reset");
        let free: unsafe extern "C" fn(P) = lib.sym("fmi3FreeInstance");
        let c = instantiate(
            c"packaged".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(record),
            None,
        );
        assert!(!c.is_null());
        // Each call: (name, what the message names, the call on instance `i`).
        type Call = (&'static str, &'static str, Box<dyn Fn(P) -> fmi3Status>);
        macro_rules! f {
            ($name:literal, $why:literal, ($($t:ty),*), |$f:ident, $i:ident| $call:expr) => {{
                let $f: unsafe extern "C" fn(P $(, $t)*) -> fmi3Status = lib.sym($name);
                let call: Box<dyn Fn(P) -> fmi3Status> = Box::new(move |$i: P| $call);
                ($name, $why, call)
            }};
        }
        let calls: Vec<Call> = vec![
            f!("fmi3EnterEventMode", "hasEventMode", (), |f, i| f(i)),
            f!("fmi3EnterStepMode", "hasEventMode", (), |f, i| f(i)),
            f!(
                "fmi3EnterConfigurationMode",
                "Configuration Mode",
                (),
                |f, i| f(i)
            ),
            f!(
                "fmi3ExitConfigurationMode",
                "Configuration Mode",
                (),
                |f, i| f(i)
            ),
            f!(
                "fmi3EvaluateDiscreteStates",
                "providesEvaluateDiscreteStates",
                (),
                |f, i| f(i)
            ),
            f!(
                "fmi3UpdateDiscreteStates",
                "providesEvaluateDiscreteStates",
                (P, P, P, P, P, P),
                |f, i| f(i, b, b, b, b, b, b)
            ),
            f!(
                "fmi3EnterContinuousTimeMode",
                "Model Exchange",
                (),
                |f, i| f(i)
            ),
            f!(
                "fmi3CompletedIntegratorStep",
                "Model Exchange",
                (bool, P, P),
                |f, i| f(i, true, b, b)
            ),
            f!("fmi3SetTime", "Model Exchange", (f64), |f, i| f(i, 0.5)),
            f!(
                "fmi3SetContinuousStates",
                "Model Exchange",
                (P, usize),
                |f, i| f(i, b, 1)
            ),
            f!(
                "fmi3GetContinuousStateDerivatives",
                "Model Exchange",
                (P, usize),
                |f, i| f(i, b, 1)
            ),
            f!(
                "fmi3GetEventIndicators",
                "Model Exchange",
                (P, usize),
                |f, i| f(i, b, 1)
            ),
            f!(
                "fmi3GetContinuousStates",
                "Model Exchange",
                (P, usize),
                |f, i| f(i, b, 1)
            ),
            f!(
                "fmi3GetNominalsOfContinuousStates",
                "Model Exchange",
                (P, usize),
                |f, i| f(i, b, 1)
            ),
            f!(
                "fmi3GetNumberOfEventIndicators",
                "Model Exchange",
                (P),
                |f, i| f(i, s)
            ),
            f!(
                "fmi3GetNumberOfContinuousStates",
                "Model Exchange",
                (P),
                |f, i| f(i, s)
            ),
            f!(
                "fmi3GetIntervalDecimal",
                "no clocks",
                (P, usize, P, P),
                |f, i| f(i, vp, 1, b, b)
            ),
            f!(
                "fmi3GetIntervalFraction",
                "no clocks",
                (P, usize, P, P, P),
                |f, i| f(i, vp, 1, b, b, b)
            ),
            f!("fmi3GetShiftDecimal", "no clocks", (P, usize, P), |f, i| f(
                i, vp, 1, b
            )),
            f!(
                "fmi3GetShiftFraction",
                "no clocks",
                (P, usize, P, P),
                |f, i| f(i, vp, 1, b, b)
            ),
            f!(
                "fmi3SetIntervalDecimal",
                "no clocks",
                (P, usize, P),
                |f, i| f(i, vp, 1, b)
            ),
            f!(
                "fmi3SetIntervalFraction",
                "no clocks",
                (P, usize, P, P),
                |f, i| f(i, vp, 1, b, b)
            ),
            f!("fmi3SetShiftDecimal", "no clocks", (P, usize, P), |f, i| f(
                i, vp, 1, b
            )),
            f!(
                "fmi3SetShiftFraction",
                "no clocks",
                (P, usize, P, P),
                |f, i| f(i, vp, 1, b, b)
            ),
            f!(
                "fmi3GetDirectionalDerivative",
                "providesDirectionalDerivatives",
                (P, usize, P, usize, P, usize, P, usize),
                |f, i| f(i, vp, 1, vp, 1, b, 1, b, 1)
            ),
            f!(
                "fmi3GetAdjointDerivative",
                "providesAdjointDerivatives",
                (P, usize, P, usize, P, usize, P, usize),
                |f, i| f(i, vp, 1, vp, 1, b, 1, b, 1)
            ),
            f!(
                "fmi3GetOutputDerivatives",
                "maxOutputDerivativeOrder",
                (P, usize, P, P, usize),
                |f, i| f(i, vp, 1, b, b, 1)
            ),
            f!(
                "fmi3ActivateModelPartition",
                "Scheduled Execution",
                (u32, f64),
                |f, i| f(i, vr, 0.0)
            ),
            f!(
                "fmi3GetFloat32",
                "no Float32 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3GetInt8",
                "no Int8 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3GetUInt8",
                "no UInt8 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3GetInt16",
                "no Int16 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3GetUInt16",
                "no UInt16 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3GetUInt32",
                "no UInt32 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3GetUInt64",
                "no UInt64 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3GetString",
                "no String variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3GetBinary",
                "no Binary variables",
                (P, usize, P, P, usize),
                |f, i| f(i, vp, 1, b, b, 1)
            ),
            f!(
                "fmi3GetClock",
                "no Clock variables",
                (P, usize, P),
                |f, i| f(i, vp, 1, b)
            ),
            f!(
                "fmi3SetFloat32",
                "no Float32 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3SetInt8",
                "no Int8 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3SetUInt8",
                "no UInt8 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3SetInt16",
                "no Int16 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3SetUInt16",
                "no UInt16 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3SetUInt32",
                "no UInt32 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3SetUInt64",
                "no UInt64 variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3SetString",
                "no String variables",
                (P, usize, P, usize),
                |f, i| f(i, vp, 1, b, 1)
            ),
            f!(
                "fmi3SetBinary",
                "no Binary variables",
                (P, usize, P, P, usize),
                |f, i| f(i, vp, 1, b, b, 1)
            ),
            f!(
                "fmi3SetClock",
                "no Clock variables",
                (P, usize, P),
                |f, i| f(i, vp, 1, b)
            ),
        ];
        let enter: unsafe extern "C" fn(P, bool, f64, f64, bool, f64) -> fmi3Status =
            lib.sym("fmi3EnterInitializationMode");
        let exit: Comp = lib.sym("fmi3ExitInitializationMode");
        for (name, why, call) in &calls {
            assert_eq!(call(std::ptr::null_mut()), fmi3Error, "{name}(NULL)");
            // On a live instance in Step Mode (setters also work there, getters too).
            assert_eq!(enter(c, false, 0.0, 0.0, false, 0.0), fmi3OK);
            let st = exit(c);
            assert!(st == fmi3OK || st == fmi3Warning);
            let n = log_len();
            assert_eq!(call(c), fmi3Error, "{name}");
            assert!(
                logged_since(n, &[name, why]),
                "{name}: no logged reason naming '{why}'"
            );
            assert_eq!(reset(c), fmi3OK, "{name}: fmi3Reset after the refusal");
        }
        // The getters and setters of absent types accept an empty list.
        let get8: unsafe extern "C" fn(P, P, usize, P, usize) -> fmi3Status =
            lib.sym("fmi3GetInt8");
        assert_eq!(enter(c, false, 0.0, 0.0, false, 0.0), fmi3OK);
        assert_eq!(get8(c, vp, n0, b, n0), fmi3OK);
        free(c);
    }
    drop(lib);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_fmi3_function_not_provided_answers_error_with_a_reason_in_the_packaged_libraries() {
    check::<eha::fmu::EhaController>();
    check::<eha::fmu::EhaArmPlant>();
    check::<eha::fmu::EhaDemand>();
}

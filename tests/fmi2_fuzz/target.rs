//! The FMU under test: its library, loaded from the packaged `.fmu` and reached through its
//! exported symbols only, and what its variable table says.

use crate::fmi2_packaged::{packaged_library, Api};
use eha::fmi2::{BaseType, Causality, Model, TypeDefinition, VarType, Variable};
use std::ffi::CString;

/// What the fuzzer needs to know of one variable (from the model's table).
pub(crate) struct VarInfo {
    pub(crate) name: &'static str,
    pub(crate) ty: VarType,
}

/// One FMU under test: its library and what its variable table says.
pub(crate) struct Target {
    pub(crate) id: &'static str,
    /// By value reference.
    pub(crate) vars: std::collections::BTreeMap<u32, VarInfo>,
    /// Every value reference, in table order.
    pub(crate) all: Vec<u32>,
    pub(crate) types: &'static [TypeDefinition],
    pub(crate) guid: CString,
    pub(crate) api: Api,
    pub(crate) reals: Vec<u32>,
    pub(crate) integers: Vec<u32>,
    pub(crate) inputs: Vec<u32>,
    pub(crate) outputs: Vec<u32>,
    pub(crate) real_params: Vec<u32>,
    pub(crate) integer_params: Vec<u32>,
}

impl Target {
    /// Unpacks `<id>.fmu`'s linux64 binary, checks it is the build of this source tree (same
    /// GUID as the library's variable table) and loads it.
    pub(crate) fn open<M: Model>() -> Target {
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

    pub(crate) fn name(&self, vr: u32) -> &str {
        self.vars.get(&vr).map_or("?", |v| v.name)
    }

    pub(crate) fn enum_items(&self, vr: u32) -> Vec<i32> {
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
    pub(crate) fn integer_legal(&self, vr: u32, x: i32) -> bool {
        match self.vars.get(&vr).map(|v| v.ty) {
            Some(VarType::Enumeration(_)) => self.enum_items(vr).contains(&x),
            Some(VarType::Integer { min, max }) => {
                min.is_none_or(|m| x >= m) && max.is_none_or(|m| x <= m)
            }
            _ => true,
        }
    }
}

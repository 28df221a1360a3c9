//! The pieces both FMU tables are built from: the shared Real signal types, constructors for
//! the usual kinds of variable, and the rule that turns a library `ParamSpec` catalogue into
//! fixed Real parameters. Everything is `const`, so each table is a `static` (no heap, nothing
//! built at first use).

use crate::fmi2::{
    Access, Dependencies, ModelInfo, TypeDefinition, VarType, Variability, Variable,
};
use crate::types::ParamSpec;

/// Value reference of a catalogue's first parameter; entry `i` of the catalogue has
/// `PARAMETER_VR_BASE + i`. An FMU's own variables (inputs, outputs, enumerations) take explicit
/// value references below it, so neither kind can renumber the other.
pub const PARAMETER_VR_BASE: u32 = 100;

/// The identity block of one of this project's FMUs: `model_identifier` (also the model name),
/// its one-line `description`, and the authorship, version and licence they all share.
pub const fn model_info(model_identifier: &'static str, description: &'static str) -> ModelInfo {
    ModelInfo {
        model_identifier,
        model_name: model_identifier,
        description,
        author: "eha contributors",
        version: env!("CARGO_PKG_VERSION"),
        copyright: "eha contributors",
        license: "MIT OR Apache-2.0",
    }
}

/// Real SimpleTypes shared by both FMUs (the signals that connect them carry the same types).
pub static REAL_TYPES: [TypeDefinition; 7] = [
    TypeDefinition::Real {
        name: "Position",
        quantity: "Length",
        unit: "m",
    },
    TypeDefinition::Real {
        name: "Velocity",
        quantity: "Velocity",
        unit: "m/s",
    },
    TypeDefinition::Real {
        name: "Acceleration",
        quantity: "Acceleration",
        unit: "m/s2",
    },
    TypeDefinition::Real {
        name: "Pressure",
        quantity: "Pressure",
        unit: "Pa",
    },
    TypeDefinition::Real {
        name: "Voltage",
        quantity: "ElectricPotential",
        unit: "V",
    },
    TypeDefinition::Real {
        name: "Force",
        quantity: "Force",
        unit: "N",
    },
    TypeDefinition::Real {
        name: "Angle",
        quantity: "Angle",
        unit: "rad",
    },
];

/// [`REAL_TYPES`] followed by a model's own type definitions (`N` = 7 + `K`).
pub const fn with_real_types<const K: usize, const N: usize>(
    own: [TypeDefinition; K],
) -> [TypeDefinition; N] {
    assert!(N == REAL_TYPES.len() + K, "N must be REAL_TYPES.len() + K");
    let mut out = [REAL_TYPES[0]; N];
    let mut i = 0;
    while i < N {
        out[i] = if i < REAL_TYPES.len() {
            REAL_TYPES[i]
        } else {
            own[i - REAL_TYPES.len()]
        };
        i += 1;
    }
    out
}

const fn same(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// A Real signal of `unit`, declared as the [`REAL_TYPES`] entry with that unit if there is one.
pub const fn signal(unit: &'static str) -> VarType {
    let mut declared_type = None;
    let mut i = 0;
    while i < REAL_TYPES.len() {
        if let TypeDefinition::Real { name, unit: u, .. } = REAL_TYPES[i] {
            if same(u, unit) {
                declared_type = Some(name);
            }
        }
        i += 1;
    }
    VarType::Real {
        unit,
        declared_type,
        min: None,
        max: None,
    }
}

/// A continuous Real input signal (start value from the model).
pub const fn input<M>(
    vr: u32,
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    get: fn(&M) -> f64,
    set: fn(&mut M, f64),
) -> Variable<M> {
    Variable::input(vr, name, signal(unit), description, get, set)
}

/// A calculated Real output signal.
pub const fn output<M>(
    vr: u32,
    name: &'static str,
    unit: &'static str,
    variability: Variability,
    description: &'static str,
    dependencies: Dependencies,
    get: fn(&M) -> f64,
) -> Variable<M> {
    Variable::output(
        vr,
        name,
        signal(unit),
        variability,
        description,
        dependencies,
        get,
    )
}

/// A fixed Enumeration parameter of the type named `type_name`.
pub const fn enumeration<M>(
    vr: u32,
    name: &'static str,
    type_name: &'static str,
    description: &'static str,
    get: fn(&M) -> i32,
    set: fn(&mut M, i32) -> Result<(), String>,
) -> Variable<M> {
    Variable::parameter(
        vr,
        name,
        VarType::Enumeration(type_name),
        description,
        Access::Integer {
            get,
            set: Some(set),
        },
    )
}

/// The whole table: the FMU's `own` variables, then one fixed Real parameter per entry of
/// `catalogue` (name, unit, range and description from the catalogue, value reference
/// [`PARAMETER_VR_BASE`] + position), read and written through `get`/`set` with the position.
/// `N` must be `K + catalogue.len()`; an own value reference at or above the base is a
/// compile-time error.
pub const fn with_catalogue<M, C, const K: usize, const N: usize>(
    own: [Variable<M>; K],
    catalogue: &'static [ParamSpec<C>],
    get: fn(&M, usize) -> f64,
    set: fn(&mut M, usize, f64),
) -> [Variable<M>; N] {
    assert!(N == K + catalogue.len(), "N must be K + catalogue.len()");
    let mut out = [own[0]; N];
    let mut i = 0;
    while i < K {
        assert!(
            own[i].vr < PARAMETER_VR_BASE,
            "an FMU's own variables take value references below PARAMETER_VR_BASE"
        );
        out[i] = own[i];
        i += 1;
    }
    let mut j = 0;
    while j < catalogue.len() {
        let p = &catalogue[j];
        out[K + j] = Variable::parameter(
            PARAMETER_VR_BASE + j as u32,
            p.name,
            VarType::real_in(p.unit, p.min, p.max),
            p.description,
            Access::RealAt {
                index: j,
                get,
                set: Some(set),
            },
        );
        j += 1;
    }
    out
}

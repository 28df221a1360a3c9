//! The pieces both FMU tables are built from: the shared Real signal types, constructors for
//! the usual kinds of variable, and the rule that turns a library `ParamSpec` catalogue into
//! fixed Real parameters. Everything is `const`, so each table is a `static` (no heap, nothing
//! built at first use).

use crate::fmi2::{
    Access, Dependencies, ModelInfo, TypeDefinition, VarType, Variability, Variable,
};
use std::borrow::Cow;

use crate::types::ParamSpec;

/// Lowest value reference of a catalogue parameter. An FMU's own variables (inputs, outputs,
/// enumerations) take explicit value references below it; a catalogue parameter takes the one
/// its registry records under its name (see [`with_catalogue`]).
pub const PARAMETER_VR_BASE: u32 = 100;

/// A model's value-reference registry, `modelDescription/<modelIdentifier>.vrs` (`<vr> <name>`
/// a line, `#` comments), parsed at compile time by [`parse_registry`]: `(vr, name)` per entry.
pub type Registry = [(u32, &'static str)];

const fn is_space(b: u8) -> bool {
    b == b' ' || b == b'\t' || b == b'\r'
}

/// Number of entries of the registry `text` (the length [`parse_registry`] needs).
pub const fn registry_len(text: &str) -> usize {
    let b = text.as_bytes();
    let (mut n, mut i) = (0, 0);
    while i < b.len() {
        while i < b.len() && is_space(b[i]) {
            i += 1;
        }
        if i < b.len() && b[i] != b'#' && b[i] != b'\n' {
            n += 1;
        }
        while i < b.len() && b[i] != b'\n' {
            i += 1;
        }
        i += 1;
    }
    n
}

/// The entries of the registry `text` (`N` must be [`registry_len`]); a malformed line is a
/// compile-time error (the model_description test reports which line).
pub const fn parse_registry<const N: usize>(text: &'static str) -> [(u32, &'static str); N] {
    assert!(N == registry_len(text), "N must be registry_len(text)");
    let b = text.as_bytes();
    let mut out = [(0, ""); N];
    let (mut n, mut i) = (0, 0);
    while i < b.len() {
        while i < b.len() && is_space(b[i]) {
            i += 1;
        }
        if i < b.len() && b[i] != b'#' && b[i] != b'\n' {
            let mut vr: u32 = 0;
            let start = i;
            while i < b.len() && b[i].is_ascii_digit() {
                vr = vr * 10 + (b[i] - b'0') as u32;
                i += 1;
            }
            assert!(
                i > start && i < b.len() && is_space(b[i]),
                "malformed registry line"
            );
            while i < b.len() && is_space(b[i]) {
                i += 1;
            }
            let name_start = i;
            while i < b.len() && !is_space(b[i]) && b[i] != b'\n' {
                i += 1;
            }
            assert!(i > name_start, "registry line without a name");
            let (_, rest) = b.split_at(name_start);
            let (name, _) = rest.split_at(i - name_start);
            let Ok(name) = std::str::from_utf8(name) else {
                panic!("registry name is not UTF-8");
            };
            out[n] = (vr, name);
            n += 1;
        }
        while i < b.len() && b[i] != b'\n' {
            i += 1;
        }
        i += 1;
    }
    out
}

/// The value reference `registry` records for `name`.
pub const fn recorded_vr(registry: &Registry, name: &str) -> Option<u32> {
    let mut i = 0;
    while i < registry.len() {
        if same(registry[i].1, name) {
            return Some(registry[i].0);
        }
        i += 1;
    }
    None
}

/// The catalogue parameters that `registry` does not record (a model's unit test asserts none:
/// a new parameter is appended by `EHA_REGENERATE=1 cargo test --test model_description`).
#[cfg(test)]
pub(crate) fn unrecorded<C>(registry: &Registry, parameters: &[ParamSpec<C>]) -> Vec<&'static str> {
    parameters
        .iter()
        .filter(|p| recorded_vr(registry, p.name).is_none())
        .map(|p| p.name)
        .collect()
}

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
/// `catalogue` (name, unit, range and description from the catalogue), read and written through
/// `get`/`set` with the catalogue position. A parameter's value reference is the one `registry`
/// records under its name, so a catalogue is ordered by meaning and a row can move; one not
/// recorded yet takes the next free number above every recorded one, in catalogue order (the
/// model_description test then asks to append it to the registry). The parameters follow the
/// own variables in value-reference order, so the modelDescription lists them as the registry
/// does, new ones last. `N` must be `K + catalogue.len()`; an own value reference at or above
/// [`PARAMETER_VR_BASE`], or a catalogue name recorded below it, is a compile-time error.
pub const fn with_catalogue<M, C, const K: usize, const N: usize>(
    own: [Variable<M>; K],
    catalogue: &'static [ParamSpec<C>],
    registry: &Registry,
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
    let mut next = PARAMETER_VR_BASE;
    i = 0;
    while i < registry.len() {
        if registry[i].0 >= next {
            next = registry[i].0 + 1;
        }
        i += 1;
    }
    // Value references by catalogue position (the first `catalogue.len()` entries).
    let mut vrs = [0u32; N];
    let mut j = 0;
    while j < catalogue.len() {
        vrs[j] = match recorded_vr(registry, catalogue[j].name) {
            Some(vr) => {
                assert!(
                    vr >= PARAMETER_VR_BASE,
                    "a catalogue parameter is recorded below PARAMETER_VR_BASE"
                );
                vr
            }
            None => {
                next += 1;
                next - 1
            }
        };
        j += 1;
    }
    j = 0;
    while j < catalogue.len() {
        let mut rank = 0;
        let mut k = 0;
        while k < catalogue.len() {
            assert!(
                k == j || vrs[k] != vrs[j],
                "two catalogue parameters share a value reference"
            );
            if vrs[k] < vrs[j] {
                rank += 1;
            }
            k += 1;
        }
        let p = &catalogue[j];
        out[K + rank] = Variable::parameter(
            vrs[j],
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

/// The description of `v` for the modelDescription: a catalogue parameter's rendered by
/// `render` (its doc comment's first paragraph, with any preset placeholders filled), any other
/// variable's as declared.
pub(crate) fn catalogue_description<M, C>(
    v: &Variable<M>,
    catalogue: &'static [ParamSpec<C>],
    render: fn(&ParamSpec<C>) -> String,
) -> Cow<'static, str> {
    match v.access {
        Access::RealAt { index, .. } => Cow::Owned(render(&catalogue[index])),
        _ => Cow::Borrowed(v.description),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Model;

    const TEXT: &str = "# header\n0 u\n101 a\n\n  100\tb \n105 retired\n";
    const REGISTRY: &Registry = &parse_registry::<{ registry_len(TEXT) }>(TEXT);

    const fn spec(name: &'static str) -> ParamSpec<f64> {
        ParamSpec {
            name,
            unit: "",
            description: "",
            min: 0.0,
            max: 1.0,
            get: |c| *c,
            set: |c, v| *c = v,
        }
    }
    static CATALOGUE: [ParamSpec<f64>; 4] = [spec("b"), spec("new"), spec("a"), spec("newer")];
    static VARIABLES: [Variable<Model>; 5] = with_catalogue(
        [input(0, "u", "m", "", |_| 0.0, |_, _| {})],
        &CATALOGUE,
        REGISTRY,
        |_, _| 0.0,
        |_, _, _| {},
    );

    #[test]
    fn the_registry_is_parsed_at_compile_time() {
        assert_eq!(
            REGISTRY,
            [(0, "u"), (101, "a"), (100, "b"), (105, "retired")]
        );
        assert_eq!(recorded_vr(REGISTRY, "b"), Some(100));
        assert_eq!(recorded_vr(REGISTRY, "c"), None);
    }

    /// Recorded names keep their numbers wherever their rows are, new ones take the next free
    /// numbers in catalogue order (never a retired one), and the table lists them by number.
    #[test]
    fn catalogue_parameters_take_their_recorded_value_references() {
        let listed: Vec<_> = VARIABLES.iter().map(|v| (v.vr, v.name)).collect();
        assert_eq!(
            listed,
            [
                (0, "u"),
                (100, "b"),
                (101, "a"),
                (106, "new"),
                (107, "newer")
            ]
        );
        let index = |v: &Variable<Model>| match v.access {
            Access::RealAt { index, .. } => Some(index),
            _ => None,
        };
        let indices: Vec<_> = VARIABLES.iter().map(index).collect();
        assert_eq!(indices, [None, Some(0), Some(2), Some(1), Some(3)]);
    }
}

//! [`tunables!`]: a setting is declared once, as a field of its settings struct.
//!
//! The field's doc comment, an `#[fmu(...)]` attribute and a `#[preset(...)]` (or `#[default(...)]`)
//! attribute say everything the rest of the project needs: the FMU parameter (name, unit, range,
//! description: the doc comment's first paragraph), and the field's value in each preset. The
//! macro writes the struct, its table of FMU parameters ([`Tunable::PARAMETERS`], rows of
//! [`ParamSpec`] that read and write the struct itself) and its preset constructor (or
//! `Default`). A struct that holds another as a `#[group]` field lifts that one's rows into its
//! own table ([`PartOf`], [`Lift`]), so a settings struct knows nothing of the configuration it
//! sits in: the law's file declares its gains, the configuration gathers them. The FMU's
//! variables, the modelDescription.xml and its documentation are generated from the top-level
//! table, and each parameter's value reference is taken from (and recorded in) the FMU's `.vrs`
//! registry by name. A new parameter is a new field and its use in the law: nothing else is
//! written by hand.
//!
//! ```text
//! tunables! {
//!     /// Docs of the struct.
//!     #[derive(Clone, Copy, Debug, PartialEq)]
//!     pub struct Gains, presets(preset: Preset, kind: ControllerKind) {
//!         /// The FMU description, one paragraph (placeholders: see below).
//!         ///
//!         /// Further paragraphs are rustdoc only: why the value is what it is.
//!         #[fmu("fmu_name", "1/s", 0.0, 1e6)]
//!         #[preset(Paper => 10.0, CoupledArm => 20.0, Bench if kind == RobustHinf => 5.0, Bench => 30.0)]
//!         pub gain: f64,
//!         /// An array of parameters: one row per element, each with its name, its place in
//!         /// the field and its description.
//!         #[fmu("1/s", 0.0, 1e6, [("g1", [0], "Gain of actuator 1"), ("g2", [1], "Gain of actuator 2")])]
//!         #[preset(_ => [1.0, 2.0])]
//!         pub gains: [f64; 2],
//!         /// Rows of shared catalogues (the plant's and the controller's hydraulics, arm, mounts),
//!         /// each a slice of rows of this struct.
//!         #[fmu(rows [&hydraulic_parameters!(Gains, "1", "; note", nominal)])]
//!         #[preset(_ => HydraulicParams::default())]
//!         pub nominal: HydraulicParams,
//!         /// A nested settings struct declared with `tunables!`: its rows and its presets.
//!         #[group]
//!         pub inner: InnerGains,
//!         /// A setting that is not an FMU Real parameter has a preset only.
//!         #[preset(_ => Order::Ascending)]
//!         pub order: Order,
//!     }
//! }
//! ```
//!
//! * `presets(preset: Preset, kind: ControllerKind)` names the preset and law types and the
//!   names the `#[preset]` arms see. An arm is a match arm on the preset (the variants of both
//!   types are in scope), so a guard can depend on the law. The struct gains
//!   `fn preset(preset, kind) -> Self`. A struct with one set of values says `default` instead
//!   and gives each field a `#[default(value)]`; it gains `Default`.
//! * A description may quote a preset's value with a placeholder the FMU renders from the code
//!   (the controller's `ControllerConfig::describe`): `{bench}` is this parameter's value in the
//!   `bench` preset.
//! * Rows are listed in field order; a group's rows where the group's field is. The order is
//!   free (the modelDescription lists parameters by value reference).

use crate::types::ParamSpec;

/// A settings struct declared with [`tunables!`]: its FMU parameters, reading and writing it.
pub trait Tunable: Sized + 'static {
    /// Every FMU parameter of the struct (its own fields' and its groups'), in field order.
    const PARAMETERS: &'static [ParamSpec<Self>];
}

/// Where a settings struct sits in the struct `C` that holds it as a `#[group]` field (written
/// by [`tunables!`] for each group).
pub trait PartOf<C>: Tunable {
    /// The part of `c`.
    fn of(c: &C) -> &Self;
    /// The part of `c`, to write.
    fn of_mut(c: &mut C) -> &mut Self;
}

/// The most rows a group lifts (a compile-time error beyond; raise it with the lists below).
pub const MAX_GROUP_ROWS: usize = 32;

fn lift_get<C, T: PartOf<C>, const K: usize>(c: &C) -> f64 {
    (T::PARAMETERS[K].get)(T::of(c))
}

fn lift_set<C, T: PartOf<C>, const K: usize>(c: &mut C, v: f64) {
    (T::PARAMETERS[K].set)(T::of_mut(c), v)
}

/// The rows of a group `T` as rows of the struct `C` that holds it: each reads and writes
/// `T::of(c)` through `T`'s own row (one function per row index, so that the table stays a
/// table of plain function pointers, built at compile time).
pub struct Lift<C, T>(core::marker::PhantomData<fn(&C) -> T>);

impl<C: 'static, T: PartOf<C>> Lift<C, T> {
    const GETS: [fn(&C) -> f64; MAX_GROUP_ROWS] = [
        lift_get::<C, T, 0>,
        lift_get::<C, T, 1>,
        lift_get::<C, T, 2>,
        lift_get::<C, T, 3>,
        lift_get::<C, T, 4>,
        lift_get::<C, T, 5>,
        lift_get::<C, T, 6>,
        lift_get::<C, T, 7>,
        lift_get::<C, T, 8>,
        lift_get::<C, T, 9>,
        lift_get::<C, T, 10>,
        lift_get::<C, T, 11>,
        lift_get::<C, T, 12>,
        lift_get::<C, T, 13>,
        lift_get::<C, T, 14>,
        lift_get::<C, T, 15>,
        lift_get::<C, T, 16>,
        lift_get::<C, T, 17>,
        lift_get::<C, T, 18>,
        lift_get::<C, T, 19>,
        lift_get::<C, T, 20>,
        lift_get::<C, T, 21>,
        lift_get::<C, T, 22>,
        lift_get::<C, T, 23>,
        lift_get::<C, T, 24>,
        lift_get::<C, T, 25>,
        lift_get::<C, T, 26>,
        lift_get::<C, T, 27>,
        lift_get::<C, T, 28>,
        lift_get::<C, T, 29>,
        lift_get::<C, T, 30>,
        lift_get::<C, T, 31>,
    ];
    const SETS: [fn(&mut C, f64); MAX_GROUP_ROWS] = [
        lift_set::<C, T, 0>,
        lift_set::<C, T, 1>,
        lift_set::<C, T, 2>,
        lift_set::<C, T, 3>,
        lift_set::<C, T, 4>,
        lift_set::<C, T, 5>,
        lift_set::<C, T, 6>,
        lift_set::<C, T, 7>,
        lift_set::<C, T, 8>,
        lift_set::<C, T, 9>,
        lift_set::<C, T, 10>,
        lift_set::<C, T, 11>,
        lift_set::<C, T, 12>,
        lift_set::<C, T, 13>,
        lift_set::<C, T, 14>,
        lift_set::<C, T, 15>,
        lift_set::<C, T, 16>,
        lift_set::<C, T, 17>,
        lift_set::<C, T, 18>,
        lift_set::<C, T, 19>,
        lift_set::<C, T, 20>,
        lift_set::<C, T, 21>,
        lift_set::<C, T, 22>,
        lift_set::<C, T, 23>,
        lift_set::<C, T, 24>,
        lift_set::<C, T, 25>,
        lift_set::<C, T, 26>,
        lift_set::<C, T, 27>,
        lift_set::<C, T, 28>,
        lift_set::<C, T, 29>,
        lift_set::<C, T, 30>,
        lift_set::<C, T, 31>,
    ];
    const TABLE: [ParamSpec<C>; MAX_GROUP_ROWS] = {
        let rows = T::PARAMETERS;
        assert!(
            rows.len() <= MAX_GROUP_ROWS,
            "a group has more rows than MAX_GROUP_ROWS"
        );
        let mut out = [ParamSpec {
            name: "",
            unit: "",
            description: "",
            min: 0.0,
            max: 0.0,
            get: Self::GETS[0],
            set: Self::SETS[0],
        }; MAX_GROUP_ROWS];
        let mut k = 0;
        while k < rows.len() {
            out[k] = ParamSpec {
                name: rows[k].name,
                unit: rows[k].unit,
                description: rows[k].description,
                min: rows[k].min,
                max: rows[k].max,
                get: Self::GETS[k],
                set: Self::SETS[k],
            };
            k += 1;
        }
        out
    };
    const TABLE_REF: &'static [ParamSpec<C>; MAX_GROUP_ROWS] = &Self::TABLE;
    /// `T`'s rows, reading and writing `C`.
    pub const ROWS: &'static [ParamSpec<C>] = Self::TABLE_REF.split_at(T::PARAMETERS.len()).0;
}

/// See the [module docs](self).
macro_rules! tunables {
    // Entry: the struct, then its fields one by one (`@field`), then everything at once (`@emit`).
    (
        $(#[$sattr:meta])*
        $vis:vis struct $name:ident, presets($p:ident: $pty:ident, $k:ident: $kty:ident) {
            $($fields:tt)*
        }
    ) => {
        $crate::tunables::tunables!(
            @field { [$(#[$sattr])*] [$vis] $name presets $p $pty $k $kty } [] $($fields)*
        );
    };
    // A struct with one default instead of presets: `#[default(value)]` on each field.
    (
        $(#[$sattr:meta])*
        $vis:vis struct $name:ident, default {
            $($fields:tt)*
        }
    ) => {
        $crate::tunables::tunables!(@field { [$(#[$sattr])*] [$vis] $name default } [] $($fields)*);
    };

    // One parameter per element of an array-like field, with its presets (or default).
    (@field $head:tt [$($done:tt)*]
        $(#[doc = $doc:literal])* #[fmu($unit:literal, $min:expr, $max:expr, [$($elems:tt)*] $(,)?)]
        #[$slot:ident $arms:tt] $fvis:vis $field:ident : $ty:ty $(, $($rest:tt)*)?) => {
        $crate::tunables::tunables!(
            @field $head [$($done)* {[$fvis] $field ($ty) [$($doc)*] fmu
                ($unit, $min, $max, [$($elems)*]) $arms}] $($($rest)*)?
        );
    };
    // Shared catalogue rows, with their presets (or default).
    (@field $head:tt [$($done:tt)*]
        $(#[doc = $doc:literal])* #[fmu(rows $rows:tt)]
        #[$slot:ident $arms:tt] $fvis:vis $field:ident : $ty:ty $(, $($rest:tt)*)?) => {
        $crate::tunables::tunables!(
            @field $head [$($done)* {[$fvis] $field ($ty) [$($doc)*] fmu (rows $rows) $arms}] $($($rest)*)?
        );
    };
    // A scalar parameter: its description is the doc comment, added to the spec here.
    (@field $head:tt [$($done:tt)*]
        $(#[doc = $doc:literal])* #[fmu($fmu_name:literal, $unit:literal, $min:expr, $max:expr $(,)?)]
        #[$slot:ident $arms:tt] $fvis:vis $field:ident : $ty:ty $(, $($rest:tt)*)?) => {
        $crate::tunables::tunables!(
            @field $head [$($done)* {[$fvis] $field ($ty) [$($doc)*] fmu
                ($fmu_name, $unit, $min, $max, concat!($($doc, "\n"),*)) $arms}] $($($rest)*)?
        );
    };
    // A nested struct declared with `tunables!`: its rows and its presets (or its default).
    (@field $head:tt [$($done:tt)*]
        $(#[doc = $doc:literal])* #[group]
        $fvis:vis $field:ident : $ty:ty $(, $($rest:tt)*)?) => {
        $crate::tunables::tunables!(
            @field $head [$($done)* {[$fvis] $field ($ty) [$($doc)*] group () ()}] $($($rest)*)?
        );
    };
    // A setting that is not a Real parameter: presets (or a default) only.
    (@field $head:tt [$($done:tt)*]
        $(#[doc = $doc:literal])* #[preset $arms:tt]
        $fvis:vis $field:ident : $ty:ty $(, $($rest:tt)*)?) => {
        $crate::tunables::tunables!(
            @field $head [$($done)* {[$fvis] $field ($ty) [$($doc)*] none () $arms}] $($($rest)*)?
        );
    };
    (@field $head:tt [$($done:tt)*]
        $(#[doc = $doc:literal])* #[default $arms:tt]
        $fvis:vis $field:ident : $ty:ty $(, $($rest:tt)*)?) => {
        $crate::tunables::tunables!(
            @field $head [$($done)* {[$fvis] $field ($ty) [$($doc)*] none () $arms}] $($($rest)*)?
        );
    };
    (@field $head:tt [$($done:tt)*]) => {
        $crate::tunables::tunables!(@emit $head $($done)*);
    };

    (@emit { [$(#[$sattr:meta])*] [$vis:vis] $name:ident $($mode:tt)+ }
        $({[$fvis:vis] $field:ident ($ty:ty) [$($doc:literal)*] $what:ident $spec:tt $arms:tt})*) => {
        $(#[$sattr])*
        $vis struct $name {
            $(
                $(#[doc = $doc])*
                #[doc = $crate::tunables::tunables!(@doc $what $spec)]
                $fvis $field: $ty,
            )*
        }

        impl $name {
            /// The groups of rows of each field.
            const FIELD_GROUPS: &'static [&'static [&'static [$crate::types::ParamSpec<$name>]]] = &[
                $( $crate::tunables::tunables!(@rows $name $field ($ty) $what $spec), )*
            ];
            const PARAMETER_GROUPS: &'static [&'static [$crate::types::ParamSpec<$name>]] =
                &$crate::types::flatten::<_, { $crate::types::flat_len($name::FIELD_GROUPS) }>(
                    $name::FIELD_GROUPS,
                    &[],
                );
        }

        impl $crate::tunables::Tunable for $name {
            const PARAMETERS: &'static [$crate::types::ParamSpec<$name>] =
                &$crate::types::flatten::<_, { $crate::types::flat_len($name::PARAMETER_GROUPS) }>(
                    $name::PARAMETER_GROUPS,
                    $crate::types::first_of($name::PARAMETER_GROUPS),
                );
        }

        $( $crate::tunables::tunables!(@part $name $field ($ty) $what); )*

        $crate::tunables::tunables!(@constructor $name ($($mode)+) $({$field ($ty) $what $arms})*);
    };

    // Where a group sits.
    (@part $name:ident $field:ident ($ty:ty) group) => {
        impl $crate::tunables::PartOf<$name> for $ty {
            fn of(c: &$name) -> &Self {
                &c.$field
            }
            fn of_mut(c: &mut $name) -> &mut Self {
                &mut c.$field
            }
        }
    };
    (@part $name:ident $field:ident ($ty:ty) $what:ident) => {};

    // One parameter per element of an array-like field.
    (@rows $name:ident $field:ident ($ty:ty)
        fmu ($unit:literal, $min:expr, $max:expr,
            [$(($fmu_name:literal, [$($at:tt)+], $desc:literal)),+ $(,)?] $(,)?)) => {
        &[&[$($crate::types::ParamSpec::<$name> {
            name: $fmu_name,
            unit: $unit,
            description: $desc,
            min: $min,
            max: $max,
            get: |c: &$name| c.$field $($at)+,
            set: |c: &mut $name, v: f64| c.$field $($at)+ = v,
        }),+]]
    };
    // One scalar parameter: the description is the doc comment (see `@emit`'s caller).
    (@rows $name:ident $field:ident ($ty:ty) fmu ($fmu_name:literal, $unit:literal, $min:expr, $max:expr, $desc:expr)) => {
        &[&[$crate::types::ParamSpec::<$name> {
            name: $fmu_name,
            unit: $unit,
            description: $desc,
            min: $min,
            max: $max,
            get: |c: &$name| c.$field,
            set: |c: &mut $name, v: f64| c.$field = v,
        }]]
    };
    // Groups of rows from shared catalogues (each a `&[ParamSpec]` of this struct).
    (@rows $name:ident $field:ident ($ty:ty) fmu (rows [$($group:expr),+ $(,)?])) => {
        &[$($group),+]
    };
    (@rows $name:ident $field:ident ($ty:ty) group ()) => {
        &[$crate::tunables::Lift::<$name, $ty>::ROWS]
    };
    (@rows $name:ident $field:ident ($ty:ty) none ()) => {
        &[]
    };

    // What rustdoc says of a field beyond its doc comment: the FMU parameters it declares.
    (@doc fmu ($unit:literal, $min:expr, $max:expr,
            [$(($fmu_name:literal, [$($at:tt)+], $desc:literal)),+ $(,)?] $(,)?)) => {
        concat!("\n\nFMU parameters (", $unit, "), in [", stringify!($min), ", ",
            stringify!($max), "]:", $(" `", $fmu_name, "`"),+, ".")
    };
    (@doc fmu ($fmu_name:literal, $unit:literal, $min:expr, $max:expr, $desc:expr)) => {
        concat!("\n\nFMU parameter `", $fmu_name, "` (", $unit, "), in [",
            stringify!($min), ", ", stringify!($max), "].")
    };
    (@doc fmu (rows $rows:tt)) => {
        "\n\nFMU parameters: the rows of the shared catalogues above."
    };
    (@doc group ()) => {
        "\n\nIts FMU parameters are declared on its own fields."
    };
    (@doc none ()) => {
        ""
    };

    (@constructor $name:ident (presets $p:ident $pty:ident $k:ident $kty:ident)
        $({$field:ident ($ty:ty) $what:ident $arms:tt})*) => {
        impl $name {
            /// The values of preset `preset` for the law `kind` (each field's `#[preset]`).
            #[allow(unused_variables, clippy::match_single_binding)]
            pub fn preset($p: $pty, $k: $kty) -> Self {
                #[allow(unused_imports)]
                use $kty::*;
                #[allow(unused_imports)]
                use $pty::*;
                Self {
                    $( $field: $crate::tunables::tunables!(@preset $p $k ($ty) $what $arms), )*
                }
            }
        }
    };
    (@constructor $name:ident (default) $({$field:ident ($ty:ty) $what:ident $arms:tt})*) => {
        impl Default for $name {
            /// Each field's `#[default]`.
            fn default() -> Self {
                Self {
                    $( $field: $crate::tunables::tunables!(@default ($ty) $what $arms), )*
                }
            }
        }
    };
    (@preset $p:ident $k:ident ($ty:ty) group ()) => {
        <$ty>::preset($p, $k)
    };
    (@preset $p:ident $k:ident ($ty:ty) $what:ident ($($arm:tt)*)) => {
        match $p { $($arm)* }
    };
    (@default ($ty:ty) group ()) => {
        <$ty as Default>::default()
    };
    (@default ($ty:ty) $what:ident ($value:expr)) => {
        $value
    };
}
pub(crate) use tunables;

/// The FMU description of a parameter from its raw text: the first paragraph, its lines joined
/// by single spaces (a doc comment arrives as one line per `///` line).
pub fn first_paragraph(raw: &str) -> String {
    let mut out = String::with_capacity(raw.len());
    for line in raw.lines().map(str::trim) {
        if line.is_empty() {
            if out.is_empty() {
                continue;
            }
            break;
        }
        if !out.is_empty() {
            out.push(' ');
        }
        out.push_str(line);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::first_paragraph;

    #[test]
    fn the_description_is_the_first_paragraph_on_one_line() {
        assert_eq!(first_paragraph("One line"), "One line");
        assert_eq!(first_paragraph(" Two\n lines\n"), "Two lines");
        assert_eq!(first_paragraph(" Head\n\n Rationale\n"), "Head");
    }
}

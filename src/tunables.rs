//! [`tunables!`]: a controller setting is declared once, as a field of its settings struct.
//!
//! The field's doc comment, an `#[fmu(...)]` attribute and a `#[preset(...)]` attribute say
//! everything the rest of the project needs: the controller FMU's parameter (name, unit,
//! range, description: the doc comment's first paragraph), and the field's value in each
//! preset. The macro writes the struct, its table of FMU parameters ([`ParamSpec`] rows of the
//! [`ControllerConfig`](super::ControllerConfig) they live in) and its preset constructor; the
//! controller FMU's variables, the modelDescription.xml and its documentation are generated
//! from the table, and the parameter's value reference is taken from (and recorded in) the
//! FMU's `.vrs` registry by name. A new parameter is a new field and its use in the law:
//! nothing else is written by hand.
//!
//! ```text
//! tunables! {
//!     /// Docs of the struct.
//!     #[derive(Clone, Copy, Debug, PartialEq)]
//!     pub struct Gains in ControllerConfig.gains, presets(preset, kind) {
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
//!         /// each a slice of rows.
//!         #[fmu(rows [&hydraulic_parameters!(ControllerConfig, "1", "; note", gains.nominal)])]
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
//! * `in ControllerConfig.gains` is where the struct sits in the configuration (`in
//!   ControllerConfig` for the configuration itself): the table's accessors read `c.gains.gain`.
//! * `presets(preset, kind)` names the [`Preset`](super::Preset) and the
//!   [`ControllerKind`](super::ControllerKind) the `#[preset]` arms see. An arm is a match arm on
//!   the preset (its variants and the kinds are in scope), so a guard can depend on the law.
//!   The struct gains `fn preset(preset, kind) -> Self`.
//! * A description may quote a preset's value with a placeholder rendered from the code
//!   ([`ControllerConfig::describe`](super::ControllerConfig::describe)): `{bench}` is this
//!   parameter's value in the `bench` preset.
//! * Rows are listed in field order; a group's rows where the group's field is. The order is
//!   free (the modelDescription lists parameters by value reference).

/// See the [module docs](self).
macro_rules! tunables {
    // Entry: the struct, then its fields one by one (`@field`), then everything at once (`@emit`).
    (
        $(#[$sattr:meta])*
        $vis:vis struct $name:ident in $config:ident $(. $seg:ident)*, presets($p:ident, $k:ident) {
            $($fields:tt)*
        }
    ) => {
        $crate::tunables::tunables!(
            @field { [$(#[$sattr])*] [$vis] $name $config [$($seg)*] presets $p $k } [] $($fields)*
        );
    };

    // A struct with one default instead of presets: `#[default(value)]` on each field.
    (
        $(#[$sattr:meta])*
        $vis:vis struct $name:ident in $config:ident $(. $seg:ident)*, default {
            $($fields:tt)*
        }
    ) => {
        $crate::tunables::tunables!(
            @field { [$(#[$sattr])*] [$vis] $name $config [$($seg)*] default } [] $($fields)*
        );
    };

    // A parameter (scalar, elements or shared rows) with its presets (or its default).
    (@field $head:tt [$($done:tt)*]
        $(#[doc = $doc:literal])* #[fmu $spec:tt] #[preset $arms:tt]
        $fvis:vis $field:ident : $ty:ty $(, $($rest:tt)*)?) => {
        $crate::tunables::tunables!(
            @field $head [$($done)* {[$fvis] $field ($ty) [$($doc)*] fmu $spec $arms}] $($($rest)*)?
        );
    };
    (@field $head:tt [$($done:tt)*]
        $(#[doc = $doc:literal])* #[fmu $spec:tt] #[default $arms:tt]
        $fvis:vis $field:ident : $ty:ty $(, $($rest:tt)*)?) => {
        $crate::tunables::tunables!(
            @field $head [$($done)* {[$fvis] $field ($ty) [$($doc)*] fmu $spec $arms}] $($($rest)*)?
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

    (@emit { [$(#[$sattr:meta])*] [$vis:vis] $name:ident $config:ident $path:tt $($mode:tt)+ }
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
            /// This struct's rows of its FMU's parameter table: the groups of each field.
            const FIELD_GROUPS: &'static [&'static [&'static [$crate::types::ParamSpec<$config>]]] = &[
                $( $crate::tunables::tunables!(
                    @rows $config $path $field ($ty) [$($doc)*] $what $spec
                ), )*
            ];
            const PARAMETER_GROUPS: &'static [&'static [$crate::types::ParamSpec<$config>]] =
                &$crate::types::flatten::<_, { $crate::types::flat_len($name::FIELD_GROUPS) }>(
                    $name::FIELD_GROUPS,
                    &[],
                );

            /// This struct's FMU parameters (rows of its configuration's table), in field order.
            pub const PARAMETERS: &'static [$crate::types::ParamSpec<$config>] =
                &$crate::types::flatten::<_, { $crate::types::flat_len($name::PARAMETER_GROUPS) }>(
                    $name::PARAMETER_GROUPS,
                    $crate::types::first_of($name::PARAMETER_GROUPS),
                );
        }

        $crate::tunables::tunables!(
            @constructor $name ($($mode)+) $({$field ($ty) $what $arms})*
        );
    };

    (@constructor $name:ident (presets $p:ident $k:ident) $({$field:ident ($ty:ty) $what:ident $arms:tt})*) => {
        impl $name {
            /// The values of preset `preset` for the law `kind` (each field's `#[preset]`).
            #[allow(unused_variables, clippy::match_single_binding)]
            pub fn preset(
                $p: $crate::control::Preset,
                $k: $crate::control::ControllerKind,
            ) -> Self {
                #[allow(unused_imports)]
                use $crate::control::ControllerKind::*;
                #[allow(unused_imports)]
                use $crate::control::Preset::*;
                Self {
                    $( $field: $crate::tunables::tunables!(
                        @preset $p $k ($ty) $what $arms
                    ), )*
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
    (@default ($ty:ty) group ()) => {
        <$ty as Default>::default()
    };
    (@default ($ty:ty) $what:ident ($value:expr)) => {
        $value
    };

    // One parameter per element of an array-like field.
    (@rows $config:ident $path:tt $field:ident ($ty:ty) [$($doc:literal)*]
        fmu ($unit:literal, $min:expr, $max:expr,
            [$(($fmu_name:literal, [$($at:tt)+], $desc:literal)),+ $(,)?] $(,)?)) => {
        &[&[$($crate::types::ParamSpec::<$config> {
            name: $fmu_name,
            unit: $unit,
            description: $desc,
            min: $min,
            max: $max,
            get: $crate::tunables::tunables!(@get $config $path $field [$($at)+]),
            set: $crate::tunables::tunables!(@set $config $path $field [$($at)+]),
        }),+]]
    };
    (@get $config:ident [$($seg:ident)*] $field:ident [$($at:tt)*]) => {
        |c: &$config| c $(.$seg)* .$field $($at)*
    };
    (@set $config:ident [$($seg:ident)*] $field:ident [$($at:tt)*]) => {
        |c: &mut $config, v: f64| c $(.$seg)* .$field $($at)* = v
    };
    // One scalar parameter: the description is the doc comment.
    (@rows $config:ident [$($seg:ident)*] $field:ident ($ty:ty) [$($doc:literal)*]
        fmu ($fmu_name:literal, $unit:literal, $min:expr, $max:expr $(,)?)) => {
        &[&[$crate::types::ParamSpec::<$config> {
            name: $fmu_name,
            unit: $unit,
            description: concat!($($doc, "\n"),*),
            min: $min,
            max: $max,
            get: |c: &$config| c $(.$seg)* .$field,
            set: |c: &mut $config, v: f64| c $(.$seg)* .$field = v,
        }]]
    };
    // Groups of rows from shared catalogues (each a `&[ParamSpec]`).
    (@rows $config:ident [$($seg:ident)*] $field:ident ($ty:ty) [$($doc:literal)*]
        fmu (rows [$($group:expr),+ $(,)?])) => {
        &[$($group),+]
    };
    (@rows $config:ident [$($seg:ident)*] $field:ident ($ty:ty) [$($doc:literal)*] group ()) => {
        &[<$ty>::PARAMETERS]
    };
    (@rows $config:ident [$($seg:ident)*] $field:ident ($ty:ty) [$($doc:literal)*] none ()) => {
        &[]
    };

    // What rustdoc says of a field beyond its doc comment: the FMU parameters it declares.
    (@doc fmu ($unit:literal, $min:expr, $max:expr,
            [$(($fmu_name:literal, [$($at:tt)+], $desc:literal)),+ $(,)?] $(,)?)) => {
        concat!("\n\nFMU parameters (", $unit, "), in [", stringify!($min), ", ",
            stringify!($max), "]:", $(" `", $fmu_name, "`"),+, ".")
    };
    (@doc fmu ($fmu_name:literal, $unit:literal, $min:expr, $max:expr $(,)?)) => {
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

    (@preset $p:ident $k:ident ($ty:ty) group ()) => {
        <$ty>::preset($p, $k)
    };
    (@preset $p:ident $k:ident ($ty:ty) $what:ident ($($arm:tt)*)) => {
        match $p { $($arm)* }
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

//! [`fmi_enumeration!`]: one declaration per FMU Enumeration. Each item's FMU name, integer code
//! and description are written once, next to its Rust variant; the FMU's `EnumerationType`
//! (`TYPE`, `ITEMS`), the parsing of integers from C (`from_i32`) and of names from a command
//! line or a file (`from_name`, [`std::str::FromStr`]), and the names every table, CSV and report
//! prints (`name`, [`std::fmt::Display`]) all come from it, so there is one vocabulary: the FMU's
//! item names.

/// Declares a `Copy` enum with `#[repr(i32)]` whose variants are the items of an FMU
/// Enumeration, and generates its `ALL`, `ITEMS`, `TYPE`, `code`, `name`, `description`,
/// `from_i32`, `from_name`, `names`, `Display` and `FromStr`. The type's name is the
/// Enumeration's name in the modelDescription.
///
/// ```text
/// fmi_enumeration! {
///     /// Docs of the type.
///     pub enum Name("the EnumerationType's description") {
///         /// Docs of the variant.
///         Variant = 1, "item_name": "the item's description",
///     }
/// }
/// ```
macro_rules! fmi_enumeration {
    (
        $(#[$meta:meta])*
        pub enum $name:ident ($type_description:literal) {
            $(
                $(#[$vmeta:meta])*
                $variant:ident = $code:literal, $item:literal : $description:literal
            ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(i32)]
        pub enum $name {
            $( $(#[$vmeta])* $variant = $code, )+
        }

        impl $name {
            /// Every item, in declaration (code) order.
            pub const ALL: &'static [Self] = &[$(Self::$variant),+];

            /// The items of the FMU's `EnumerationType` (name, code, description).
            pub const ITEMS: &'static [$crate::fmi2::EnumItem] = &[$(
                $crate::fmi2::EnumItem { name: $item, value: $code, description: $description }
            ),+];

            /// The FMU's `EnumerationType` declaration.
            pub const TYPE: $crate::fmi2::TypeDefinition = $crate::fmi2::TypeDefinition::Enumeration {
                name: stringify!($name),
                description: $type_description,
                items: Self::ITEMS,
            };

            /// The item's integer code (its FMI Enumeration value).
            pub const fn code(self) -> i32 {
                self as i32
            }

            /// The item's name in the FMU (and in every table, CSV, report and command line).
            pub const fn name(self) -> &'static str {
                match self {
                    $(Self::$variant => $item,)+
                }
            }

            /// The item's description in the FMU's modelDescription.
            pub const fn description(self) -> &'static str {
                match self {
                    $(Self::$variant => $description,)+
                }
            }

            /// The item with this integer code (FMI Enumeration value), if any. Integers from
            /// C are matched, never transmuted.
            pub fn from_i32(x: i32) -> Option<Self> {
                match x {
                    $($code => Some(Self::$variant),)+
                    _ => None,
                }
            }

            /// The item with this FMU item name, if any.
            pub fn from_name(name: &str) -> Option<Self> {
                match name {
                    $($item => Some(Self::$variant),)+
                    _ => None,
                }
            }

            /// Every item's name, comma-separated (for messages and usage texts).
            pub fn names() -> String {
                [$($item),+].join(", ")
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = String;

            /// Parses an FMU item name; the error names the valid ones.
            fn from_str(s: &str) -> Result<Self, String> {
                Self::from_name(s).ok_or_else(|| {
                    format!(
                        "unknown {} {s:?} (one of {})",
                        stringify!($name),
                        Self::names()
                    )
                })
            }
        }
    };
}
pub(crate) use fmi_enumeration;

#[cfg(test)]
mod tests {
    use crate::control::{
        ControllerKind, DerivativeMethod, Preset, ReferenceSource, VelocitySource,
    };
    use crate::fmi2::TypeDefinition;
    use crate::fmu::demand::DemandSource;
    use crate::plant::LoadModel;

    fmi_enumeration! {
        /// A toy enumeration.
        pub enum Toy("a toy") {
            /// First.
            A = 1, "a": "the first",
            /// Third (codes need not be contiguous).
            C = 3, "c": "the third",
        }
    }

    #[test]
    fn names_codes_and_descriptions_round_trip() {
        assert_eq!(Toy::ALL, &[Toy::A, Toy::C]);
        assert_eq!(Toy::from_i32(3), Some(Toy::C));
        assert_eq!(Toy::from_i32(2), None);
        assert_eq!(Toy::from_name("c"), Some(Toy::C));
        assert_eq!(Toy::from_name("C"), None);
        assert_eq!(Toy::C.code(), 3);
        assert_eq!(Toy::C.description(), "the third");
        assert_eq!(Toy::A.to_string(), "a");
        assert_eq!("a".parse::<Toy>(), Ok(Toy::A));
        let err = "b".parse::<Toy>().unwrap_err();
        assert!(err.contains("\"b\"") && err.contains("a, c"), "{err}");
        let TypeDefinition::Enumeration {
            name,
            description,
            items,
        } = Toy::TYPE
        else {
            panic!("not an Enumeration");
        };
        assert_eq!((name, description, items.len()), ("Toy", "a toy", 2));
        assert_eq!((items[1].name, items[1].value), ("c", 3));
    }

    /// Every product enumeration: each item's name and code lead back to it, and `ITEMS` lists
    /// them in `ALL`'s order.
    #[test]
    fn every_enumeration_round_trips() {
        fn check<T: Copy + PartialEq + std::fmt::Debug>(
            all: &[T],
            items: &[crate::fmi2::EnumItem],
            name: fn(T) -> &'static str,
            code: fn(T) -> i32,
            from_name: fn(&str) -> Option<T>,
            from_i32: fn(i32) -> Option<T>,
        ) {
            assert_eq!(all.len(), items.len());
            for (&v, item) in all.iter().zip(items) {
                assert_eq!((name(v), code(v)), (item.name, item.value));
                assert_eq!(from_name(item.name), Some(v));
                assert_eq!(from_i32(item.value), Some(v));
            }
        }
        macro_rules! check {
            ($($t:ty),+) => {$(
                check::<$t>(<$t>::ALL, <$t>::ITEMS, <$t>::name, <$t>::code, <$t>::from_name, <$t>::from_i32);
            )+};
        }
        check!(
            ControllerKind,
            Preset,
            ReferenceSource,
            DerivativeMethod,
            VelocitySource,
            LoadModel,
            DemandSource
        );
    }

    /// An Enumeration parameter's description lists its items as "code name" (e.g. "1
    /// cdob_backstepping"): written by hand, so checked against the enum here.
    #[test]
    fn enumeration_parameters_list_their_items() {
        use crate::fmi2::{Model, VarType};
        fn check<M: Model>() {
            let types = M::type_definitions();
            for v in M::variables().iter() {
                let VarType::Enumeration(t) = v.ty else {
                    continue;
                };
                let items = types
                    .iter()
                    .find_map(|d| match d {
                        TypeDefinition::Enumeration { name, items, .. } if *name == t => {
                            Some(*items)
                        }
                        _ => None,
                    })
                    .unwrap();
                for item in items {
                    let listed = format!("{} {}", item.value, item.name);
                    assert!(
                        v.description.contains(&listed),
                        "{}: {:?} does not list {listed:?}",
                        v.name,
                        v.description
                    );
                }
            }
        }
        check::<crate::fmu::EhaController>();
        check::<crate::fmu::EhaArmPlant>();
        check::<crate::fmu::EhaDemand>();
    }
}

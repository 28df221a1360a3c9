//! modelDescription.xml generation and the GUID derived from it.
//!
//! One source of truth: the model's variable table. The XML is generated from it with an empty
//! `guid` attribute, hashed (FNV-1a 128), and the hash formatted as a UUID becomes the GUID.
//! `fmi2Instantiate` recomputes the same function, so the XML and the binary cannot disagree.
//! The output is deterministic (no dates, fixed order), byte-identical across runs.

use super::hash::fnv1a_128;
use super::model::{
    Causality, Dependencies, Initial, Model, TypeDefinition, VarType, Variability, Variable,
};
use super::units::{self, BaseUnit};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Name of the tool written into `generationTool`.
pub const GENERATION_TOOL: &str =
    concat!("eha ", env!("CARGO_PKG_VERSION"), " (Rust FMI 2.0 layer)");

/// Shortest text that round-trips to the same f64, in xs:double syntax.
pub fn fmt_real(x: f64) -> String {
    let plain = format!("{x}");
    let sci = format!("{x:e}");
    if plain.len() <= sci.len() {
        plain
    } else {
        sci
    }
}

/// The `<BaseUnit .../>` element of a unit.
pub fn base_unit_xml(b: &BaseUnit) -> String {
    let mut s = String::from("<BaseUnit");
    for (name, e) in units::BASE_UNIT_NAMES.iter().zip(b.exp) {
        if e != 0 {
            let _ = write!(s, " {name}=\"{e}\"");
        }
    }
    if b.factor != 1.0 {
        let _ = write!(s, " factor=\"{}\"", fmt_real(b.factor));
    }
    s.push_str("/>");
    s
}

/// Escapes text for an XML attribute value.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

/// Log categories declared in every modelDescription, with their meaning.
pub const LOG_CATEGORIES: [(&str, &str); 6] = [
    (
        "logStatusWarning",
        "Warnings: the call returned fmi2Warning (e.g. a design condition not met)",
    ),
    (
        "logStatusDiscard",
        "A communication step was discarded (fmi2Discard)",
    ),
    (
        "logStatusError",
        "Errors: the call returned fmi2Error (always reported)",
    ),
    (
        "logStatusFatal",
        "Fatal errors: the call returned fmi2Fatal (always reported)",
    ),
    (
        "logCalls",
        "Trace of every FMI function call with its arguments",
    ),
    ("logAll", "All of the above"),
];

fn start_text<M: Model>(m: &M, v: &Variable<M>) -> String {
    match v.ty {
        VarType::Real { .. } => fmt_real(v.get_real(m)),
        VarType::Integer { .. } | VarType::Enumeration(_) => v.get_integer(m).to_string(),
        VarType::Boolean => (if v.get_boolean(m) { "true" } else { "false" }).to_string(),
    }
}

/// Every unit the table and the type definitions use, with its base units.
pub fn units_used<M: Model>() -> Result<BTreeMap<&'static str, units::BaseUnit>, String> {
    let mut map = BTreeMap::new();
    let mut add = |u: &'static str| -> Result<(), String> {
        if !u.is_empty() && !map.contains_key(u) {
            map.insert(u, units::parse(u)?);
        }
        Ok(())
    };
    for t in M::type_definitions() {
        if let TypeDefinition::Real { unit, .. } = t {
            add(unit)?;
        }
    }
    for v in M::variables() {
        if let VarType::Real { unit, .. } = v.ty {
            add(unit)?;
        }
    }
    Ok(map)
}

fn is_structured_name(name: &str) -> bool {
    // identifier := bname [arrayindices] ('.' bname [arrayindices])*
    name.split('.').all(|part| {
        let (base, idx) = match part.find('[') {
            Some(p) => (&part[..p], Some(&part[p..])),
            None => (part, None),
        };
        let mut chars = base.chars();
        let first_ok = matches!(chars.next(), Some(c) if c == '_' || c.is_ascii_alphabetic());
        let rest_ok = chars.all(|c| c == '_' || c.is_ascii_alphanumeric());
        let idx_ok = idx.is_none_or(|s| {
            s.len() > 2
                && s.ends_with(']')
                && s[1..s.len() - 1]
                    .split(',')
                    .all(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
        });
        first_ok && rest_ok && idx_ok
    })
}

/// Checks the variable table against the FMI 2.0 rules the XML must satisfy: unique legal names,
/// legal causality/variability/initial combinations, accessors of the variable's type that can
/// set exactly the inputs and parameters, declared types and units, start values finite and
/// within bounds, dependencies naming inputs. (Unique value references are checked when the
/// table is built.)
pub fn validate_table<M: Model>() -> Result<(), String> {
    let vars = M::variables();
    let types = M::type_definitions();
    units_used::<M>()?;
    let mut names = std::collections::BTreeSet::new();
    for (i, v) in vars.iter().enumerate() {
        let n = v.name;
        if vars.position(v.vr) != Some(i) {
            return Err(format!(
                "variable '{n}': value reference {} does not lead back to position {i}",
                v.vr
            ));
        }
        if v.access.base() != v.ty.base() {
            return Err(format!(
                "'{n}': a {} accessor for a {} variable",
                v.access.base().as_str(),
                v.ty.base().as_str()
            ));
        }
        let settable = matches!(v.causality, Causality::Parameter | Causality::Input);
        if v.access.settable() != settable {
            return Err(format!(
                "'{n}': a {} has {} setter",
                v.causality.as_str(),
                if settable { "no" } else { "a" }
            ));
        }
        if !names.insert(n) {
            return Err(format!("duplicate variable name '{n}'"));
        }
        if !is_structured_name(n) {
            return Err(format!("'{n}' is not a legal structured variable name"));
        }
        use Causality as C;
        use Variability as V;
        let legal = matches!(
            (v.causality, v.variability),
            (C::Parameter | C::CalculatedParameter, V::Fixed | V::Tunable)
                | (C::Input, V::Discrete | V::Continuous)
                | (C::Output, V::Constant | V::Discrete | V::Continuous)
                | (C::Local, _)
        );
        if !legal {
            return Err(format!(
                "'{n}': causality {} with variability {} is not allowed",
                v.causality.as_str(),
                v.variability.as_str()
            ));
        }
        if v.variability == V::Continuous && !matches!(v.ty, VarType::Real { .. }) {
            return Err(format!("'{n}': only Real variables can be continuous"));
        }
        let initial_ok = match v.causality {
            C::Input => v.initial.is_none(),
            C::Parameter => v.initial == Some(Initial::Exact),
            C::CalculatedParameter => {
                matches!(v.initial, Some(Initial::Calculated | Initial::Approx))
            }
            C::Output if v.variability == V::Constant => v.initial == Some(Initial::Exact),
            C::Output | C::Local => v.initial.is_some(),
        };
        if !initial_ok {
            return Err(format!(
                "'{n}': initial {:?} is not allowed for causality {}",
                v.initial,
                v.causality.as_str()
            ));
        }
        match v.ty {
            VarType::Real {
                declared_type,
                min,
                max,
                ..
            } => {
                if let Some(t) = declared_type {
                    if !types
                        .iter()
                        .any(|d| matches!(d, TypeDefinition::Real { name, .. } if *name == t))
                    {
                        return Err(format!("'{n}': undeclared Real type '{t}'"));
                    }
                }
                if let (Some(lo), Some(hi)) = (min, max) {
                    if lo.is_nan() || hi.is_nan() || lo > hi {
                        return Err(format!("'{n}': min {lo} > max {hi}"));
                    }
                }
            }
            VarType::Integer { .. } => {}
            VarType::Enumeration(t) => {
                let items = types.iter().find_map(|d| match d {
                    TypeDefinition::Enumeration { name, items, .. } if *name == t => Some(*items),
                    _ => None,
                });
                if items.is_none() {
                    return Err(format!("'{n}': undeclared Enumeration type '{t}'"));
                }
            }
            VarType::Boolean => {}
        }
        if let Dependencies::Only(deps) = v.dependencies {
            for &d in deps {
                if vars.by_name(d).is_none_or(|x| x.causality != C::Input) {
                    return Err(format!("'{n}': dependency '{d}' is not an input"));
                }
            }
        }
    }
    let mut tnames = std::collections::BTreeSet::new();
    for t in types {
        if !tnames.insert(t.name()) {
            return Err(format!("duplicate type name '{}'", t.name()));
        }
    }
    check_start_values(&M::new())
}

/// Checks the start values the XML would declare for the model `m`: each finite and within
/// its variable's bounds, an Enumeration's one of its items.
pub fn check_start_values<M: Model>(m: &M) -> Result<(), String> {
    for v in M::variables().iter().filter(|v| v.has_start()) {
        let n = v.name;
        match v.ty {
            VarType::Real { min, max, .. } => {
                let s = v.get_real(m);
                if !s.is_finite() || min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi) {
                    return Err(format!(
                        "'{n}': start value {s} is not finite or outside its bounds"
                    ));
                }
            }
            VarType::Integer { min, max } => {
                let s = v.get_integer(m);
                if min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi) {
                    return Err(format!("'{n}': start value {s} outside its bounds"));
                }
            }
            VarType::Enumeration(t) => {
                if !v
                    .enumeration_items()
                    .iter()
                    .any(|it| it.value == v.get_integer(m))
                {
                    return Err(format!("'{n}': start value is not an item of '{t}'"));
                }
            }
            VarType::Boolean => {}
        }
    }
    Ok(())
}

/// The modelDescription.xml with the given `guid` attribute.
pub fn model_description_with_guid<M: Model>(guid: &str) -> Result<String, String> {
    let info = M::info();
    model_description_for::<M>(&M::new(), info.model_name, info.model_identifier, guid)
}

/// The modelDescription.xml of model `M` with the start values of `starts` (every parameter's
/// and input's current value there), under `model_name` and `model_identifier`, with the given
/// `guid` attribute: one generator for the FMU ([`model_description_with_guid`]) and for an FMU
/// with a baked parameter set ([`super::baked`]). The start values must be finite and within
/// the table's bounds, as [`validate_table`] checks them for [`Model::new`].
pub fn model_description_for<M: Model>(
    fresh: &M,
    model_name: &str,
    model_identifier: &str,
    guid: &str,
) -> Result<String, String> {
    validate_table::<M>()?;
    check_start_values(fresh)?;
    let info = M::info();
    let vars = M::variables();
    let mut x = String::with_capacity(64 * 1024);
    let e = escape;
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<fmiModelDescription\n  fmiVersion=\"2.0\"\n  modelName=\"{}\"\n  guid=\"{}\"\n  description=\"{}\"\n  author=\"{}\"\n  version=\"{}\"\n  copyright=\"{}\"\n  license=\"{}\"\n  generationTool=\"{}\"\n  variableNamingConvention=\"structured\"\n  numberOfEventIndicators=\"0\">",
        e(model_name),
        e(guid),
        e(info.description),
        e(info.author),
        e(info.version),
        e(info.copyright),
        e(info.license),
        e(GENERATION_TOOL)
    );
    let _ = writeln!(
        x,
        "  <CoSimulation\n    modelIdentifier=\"{}\"\n    needsExecutionTool=\"false\"\n    canHandleVariableCommunicationStepSize=\"true\"\n    canInterpolateInputs=\"false\"\n    maxOutputDerivativeOrder=\"0\"\n    canRunAsynchronuously=\"false\"\n    canBeInstantiatedOnlyOncePerProcess=\"false\"\n    canNotUseMemoryManagementFunctions=\"true\"\n    canGetAndSetFMUstate=\"true\"\n    canSerializeFMUstate=\"true\"\n    providesDirectionalDerivative=\"false\"/>",
        e(model_identifier)
    );
    let units = units_used::<M>()?;
    if !units.is_empty() {
        x.push_str("  <UnitDefinitions>\n");
        for (name, base) in &units {
            let _ = writeln!(
                x,
                "    <Unit name=\"{}\">{}</Unit>",
                e(name),
                base_unit_xml(base)
            );
        }
        x.push_str("  </UnitDefinitions>\n");
    }
    let types = M::type_definitions();
    if !types.is_empty() {
        x.push_str("  <TypeDefinitions>\n");
        for t in types {
            match t {
                TypeDefinition::Real {
                    name,
                    quantity,
                    unit,
                } => {
                    let _ = writeln!(
                        x,
                        "    <SimpleType name=\"{}\">\n      <Real quantity=\"{}\" unit=\"{}\"/>\n    </SimpleType>",
                        e(name),
                        e(quantity),
                        e(unit)
                    );
                }
                TypeDefinition::Enumeration {
                    name,
                    description,
                    items,
                } => {
                    let _ = writeln!(
                        x,
                        "    <SimpleType name=\"{}\" description=\"{}\">\n      <Enumeration>",
                        e(name),
                        e(description)
                    );
                    for it in *items {
                        let _ = writeln!(
                            x,
                            "        <Item name=\"{}\" value=\"{}\" description=\"{}\"/>",
                            e(it.name),
                            it.value,
                            e(it.description)
                        );
                    }
                    x.push_str("      </Enumeration>\n    </SimpleType>\n");
                }
            }
        }
        x.push_str("  </TypeDefinitions>\n");
    }
    x.push_str("  <LogCategories>\n");
    for (name, desc) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            "    <Category name=\"{}\" description=\"{}\"/>",
            name,
            e(desc)
        );
    }
    x.push_str("  </LogCategories>\n");
    let de = M::default_experiment();
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
        fmt_real(de.start_time),
        fmt_real(de.stop_time),
        fmt_real(de.step_size)
    );
    x.push_str("  <ModelVariables>\n");
    for (i, v) in vars.iter().enumerate() {
        let _ = write!(
            x,
            "    <!-- index=\"{}\" -->\n    <ScalarVariable\n      name=\"{}\"\n      valueReference=\"{}\"\n      description=\"{}\"\n      causality=\"{}\"\n      variability=\"{}\"",
            i + 1,
            e(v.name),
            v.vr,
            e(&M::variable_description(v)),
            v.causality.as_str(),
            v.variability.as_str()
        );
        if let Some(init) = v.initial {
            let _ = write!(x, "\n      initial=\"{}\"", init.as_str());
        }
        x.push_str(">\n      ");
        let start = if v.has_start() {
            format!(" start=\"{}\"", start_text(fresh, v))
        } else {
            String::new()
        };
        match v.ty {
            VarType::Real {
                unit,
                declared_type,
                min,
                max,
            } => {
                x.push_str("<Real");
                if let Some(t) = declared_type {
                    let _ = write!(x, " declaredType=\"{}\"", e(t));
                }
                if !unit.is_empty() {
                    let _ = write!(x, " unit=\"{}\"", e(unit));
                }
                if let Some(lo) = min {
                    let _ = write!(x, " min=\"{}\"", fmt_real(lo));
                }
                if let Some(hi) = max {
                    let _ = write!(x, " max=\"{}\"", fmt_real(hi));
                }
                let _ = writeln!(x, "{start}/>");
            }
            VarType::Integer { min, max } => {
                x.push_str("<Integer");
                if let Some(lo) = min {
                    let _ = write!(x, " min=\"{lo}\"");
                }
                if let Some(hi) = max {
                    let _ = write!(x, " max=\"{hi}\"");
                }
                let _ = writeln!(x, "{start}/>");
            }
            VarType::Enumeration(t) => {
                let _ = writeln!(x, "<Enumeration declaredType=\"{}\"{start}/>", e(t));
            }
            VarType::Boolean => {
                let _ = writeln!(x, "<Boolean{start}/>");
            }
        }
        x.push_str("    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    // ModelStructure refers to variables by index: position in ModelVariables + 1.
    let index = |name: &str| {
        vars.by_name(name)
            .and_then(|v| vars.position(v.vr))
            .map(|p| p + 1)
    };
    let outputs: Vec<(usize, &Variable<M>)> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| (i + 1, v))
        .collect();
    if !outputs.is_empty() {
        x.push_str("    <Outputs>\n");
        for (i, v) in &outputs {
            match v.dependencies {
                Dependencies::AllInputs => {
                    let _ = writeln!(x, "      <Unknown index=\"{i}\"/>");
                }
                Dependencies::Only(deps) => {
                    let mut idx: Vec<usize> = deps.iter().filter_map(|d| index(d)).collect();
                    idx.sort_unstable();
                    let list: Vec<String> = idx.iter().map(|i| i.to_string()).collect();
                    let _ = writeln!(
                        x,
                        "      <Unknown index=\"{i}\" dependencies=\"{}\"/>",
                        list.join(" ")
                    );
                }
            }
        }
        x.push_str("    </Outputs>\n");
    }
    // FMI 2.0 §2.2.8: InitialUnknowns are exactly the outputs with initial="approx" or
    // "calculated" and all calculated parameters (no continuous states in Co-Simulation),
    // ordered by index. Their dependencies are not stated, which means "on all knowns".
    let initial_unknowns: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            (v.causality == Causality::Output
                && matches!(v.initial, Some(Initial::Approx | Initial::Calculated)))
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(i, _)| i + 1)
        .collect();
    if !initial_unknowns.is_empty() {
        x.push_str("    <InitialUnknowns>\n");
        for i in initial_unknowns {
            let _ = writeln!(x, "      <Unknown index=\"{i}\"/>");
        }
        x.push_str("    </InitialUnknowns>\n");
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(x)
}

/// The GUID of model `M`: FNV-1a 128 of its modelDescription generated with an empty guid,
/// formatted as a UUID in braces.
pub fn guid<M: Model>() -> Result<String, String> {
    Ok(uuid_of(fnv1a_128(
        model_description_with_guid::<M>("")?.as_bytes(),
    )))
}

/// A 128-bit hash formatted as a UUID in braces, the GUIDs' form.
pub fn uuid_of(h: u128) -> String {
    let b = h.to_be_bytes();
    let hex =
        |r: std::ops::Range<usize>| b[r].iter().map(|x| format!("{x:02x}")).collect::<String>();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        hex(0..4),
        hex(4..6),
        hex(6..8),
        hex(8..10),
        hex(10..16)
    )
}

/// The complete modelDescription.xml of model `M`.
pub fn model_description_xml<M: Model>() -> Result<String, String> {
    model_description_with_guid::<M>(&guid::<M>()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_quotes() {
        assert_eq!(
            escape("a<b & \"c\">'d'"),
            "a&lt;b &amp; &quot;c&quot;&gt;&apos;d&apos;"
        );
    }

    #[test]
    fn reals_round_trip_in_the_shortest_form() {
        for x in [0.0, 1.0, -2.5, 1e-7, 4.91e-4, 7e8, f64::MIN_POSITIVE] {
            assert_eq!(fmt_real(x).parse::<f64>().unwrap(), x);
        }
        assert_eq!(fmt_real(1e-7), "1e-7");
        assert_eq!(fmt_real(2200.0), "2200");
    }
}

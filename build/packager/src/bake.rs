//! `--bake FILE`: a customer's controller FMU, pre-tuned. The packager reads a parameter-set
//! file (a preset plus overrides, TOML) and writes `EhaController` under a new model name,
//! modelIdentifier and GUID whose start values are the set's, with the set in
//! `resources/baked_parameters.txt` (applied by the binary at instantiation and reset, see
//! `eha::fmi2::baked`) and recorded in `documentation/index.html`.
//!
//! The file:
//!
//! ```toml
//! model_name = "Acme arm controller, rig 2"   # modelName of the baked FMU
//! model_identifier = "AcmeArmController"      # optional: default model_name, if a C identifier
//! preset = "coupled_arm"                      # an item of the Preset enumeration
//!
//! [parameters]                                # optional: overrides by variable name, SI values
//! controller = "hdob_backstepping"            # Enumerations by item name
//! u_max = 9.5
//! ```
//!
//! Every name, type and value is checked against the controller's variable table (the one the
//! modelDescription is generated from) before anything is built or written; every mistake of
//! the file is reported at once, one line each naming the file and the key (with the nearest
//! name for a misspelt one). The preset is applied first, then the overrides in modelDescription order,
//! each like an `fmi2Set*` call before initialisation (an override stays explicit, so the preset
//! never overwrites it).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use eha::fmi2::baked::{self, Assignment, BakedSet, Value};
use eha::fmi2::xml::{escape as esc, fmt_real};
use eha::fmi2::{Causality, Model, VarType, Variable};

/// The model every set is baked into.
pub type Baked = eha::fmu::EhaController;

/// The Enumeration parameter a set starts from: the controller's preset, also the parameter
/// the SSP system has one `.ssv` set per item of.
pub const PRESET: &str = "preset";

/// The example set the default packaging bakes (relative to the workspace).
pub const EXAMPLE: &str = "build/fmus/customer-example.toml";

/// A parsed, checked set file.
pub struct BakeFile {
    /// The file as named on the command line.
    pub path: PathBuf,
    /// SHA-256 of its bytes (hex).
    pub sha256: String,
    /// The set with its identity.
    pub set: BakedSet<Baked>,
}

/// SHA-256 of `bytes` in hex, as `sha256sum` prints it.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest as _;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Reads and checks a set file.
pub fn load(path: &Path) -> Result<BakeFile, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let text =
        std::str::from_utf8(&bytes).map_err(|_| format!("{}: not UTF-8 text", path.display()))?;
    let set = parse::<Baked>(text, PRESET).map_err(|errors| {
        errors
            .iter()
            .map(|e| format!("{}: {e}", path.display()))
            .collect::<Vec<_>>()
            .join("\n")
    })?;
    Ok(BakeFile {
        path: path.to_path_buf(),
        sha256: sha256_hex(&bytes),
        set,
    })
}

/// The value of TOML `x` for variable `v`: Reals from floats or integers (in the variable's SI
/// unit), Integers, Booleans, Enumerations by item name.
fn value<M: Model>(v: &Variable<M>, x: &toml::Value) -> Result<Value, String> {
    use toml::Value as T;
    match (v.ty, x) {
        (VarType::Real { .. }, T::Float(f)) => Ok(Value::Real(*f)),
        (VarType::Real { .. }, T::Integer(i)) if i.unsigned_abs() <= 1 << 53 => {
            Ok(Value::Real(*i as f64))
        }
        (VarType::Integer { .. }, T::Integer(i)) => i32::try_from(*i)
            .map(Value::Integer)
            .map_err(|_| format!("{i} does not fit an fmi2Integer")),
        (VarType::Enumeration(_), T::String(s)) => baked::item_code(v, s).map(Value::Integer),
        (VarType::Boolean, T::Boolean(b)) => Ok(Value::Boolean(*b)),
        (ty, x) => {
            let hint = match (ty, x) {
                (VarType::Enumeration(_), T::Integer(_)) => {
                    let items: Vec<&str> = v.enumeration_items().iter().map(|i| i.name).collect();
                    format!(" (give the item name: one of {})", items.join(", "))
                }
                (VarType::Real { .. }, T::String(_)) => {
                    " (a number in SI units, without quotes)".to_owned()
                }
                _ => String::new(),
            };
            Err(format!(
                "'{}' is {}; got {}{hint}",
                v.name,
                baked::type_name(&ty),
                a_type(x)
            ))
        }
    }
}

/// "a string", "an integer", … for messages.
fn a_type(x: &toml::Value) -> String {
    let t = x.type_str();
    let article = if t.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {t}")
}

/// Levenshtein distance of `a` and `b` (characters).
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (diagonal + usize::from(ca != cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// The candidate nearest `name`, when it is near (at most a third of the name's characters
/// differ).
fn nearest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (distance(name, c), c))
        .filter(|&(d, _)| d > 0 && d <= name.chars().count().div_ceil(3))
        .min()
        .map(|(_, c)| c)
}

/// " (did you mean 'x'?)" for the [`nearest`] candidate, or nothing.
fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    nearest(name, candidates)
        .map(|c| format!(" (did you mean '{c}'?)"))
        .unwrap_or_default()
}

/// The assignment `key = x`, checked against `M`'s table.
fn assignment<M: Model>(key: &str, x: &toml::Value) -> Result<Assignment<M>, String> {
    let v = M::variables().by_name(key).ok_or_else(|| {
        let parameters = M::variables()
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .map(|v| v.name);
        format!(
            "'{key}' is not a variable of {}{} (names as in its modelDescription.xml)",
            M::info().model_identifier,
            did_you_mean(key, parameters)
        )
    })?;
    Assignment::new(key, value(v, x)?)
}

fn string<'a>(t: &'a toml::Table, key: &str) -> Result<Option<&'a str>, String> {
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s)),
        Some(x) => Err(format!("{key}: a string is expected, got {}", a_type(x))),
    }
}

/// Parses a set file's text for model `M` whose Enumeration parameter `selector` is the
/// top-level key the set starts from. The errors are every mistake found, each `key: what is
/// wrong` (a key whose value is wrong is not checked further, nor what depends on it).
pub fn parse<M: Model>(text: &str, selector: &str) -> Result<BakedSet<M>, Vec<String>> {
    let t: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| vec![e.to_string()])?;
    let mut errors = Vec::new();
    let allowed = ["model_name", "model_identifier", selector, "parameters"];
    // A misspelt key's message names the key it was meant to be: that one is not also "missing".
    let mut meant = Vec::new();
    for k in t.keys().filter(|k| !allowed.contains(&k.as_str())) {
        meant.extend(nearest(k, allowed));
        errors.push(format!(
            "{k}: unknown key{} (the file holds {}; parameters go under [parameters])",
            did_you_mean(k, allowed),
            allowed.join(", ")
        ));
    }
    let model_name = match string(&t, "model_name") {
        Ok(Some(name)) => match BakedSet::<M>::check_model_name(name) {
            Ok(()) => Some(name),
            Err(e) => {
                errors.push(format!("model_name: {e}"));
                None
            }
        },
        Ok(None) => {
            if !meant.contains(&"model_name") {
                errors.push("model_name: missing (the modelName of the baked FMU)".to_owned());
            }
            None
        }
        Err(e) => {
            errors.push(e);
            None
        }
    };
    let model_identifier = match (string(&t, "model_identifier"), model_name) {
        (Ok(Some(id)), _) => match BakedSet::<M>::check_model_identifier(id) {
            Ok(()) => Some(id),
            Err(e) => {
                errors.push(format!("model_identifier: {e}"));
                None
            }
        },
        (Ok(None), Some(name)) if BakedSet::<M>::check_model_identifier(name).is_ok() => Some(name),
        (Ok(None), Some(name)) => {
            errors.push(format!(
                "model_identifier: missing, and model_name '{name}' cannot be the modelIdentifier (a C identifier other than {})",
                M::info().model_identifier
            ));
            None
        }
        (Ok(None), None) => None, // the model name's mistake is reported
        (Err(e), _) => {
            errors.push(e);
            None
        }
    };
    let mut assignments = Vec::new();
    match t.get(selector) {
        Some(preset) => match assignment::<M>(selector, preset) {
            Ok(a) => assignments.push(a),
            Err(e) => errors.push(format!("{selector}: {e}")),
        },
        None if meant.contains(&selector) => {}
        None => {
            let items: Vec<&str> = M::variables()
                .by_name(selector)
                .map(|v| v.enumeration_items().iter().map(|i| i.name).collect())
                .unwrap_or_default();
            errors.push(format!(
                "{selector}: missing (the {selector} the set starts from: one of {})",
                items.join(", ")
            ));
        }
    }
    let overrides = match t.get("parameters") {
        None => None,
        Some(toml::Value::Table(p)) => Some(p),
        Some(x) => {
            errors.push(format!(
                "parameters: a table ([parameters]) is expected, got {}",
                a_type(x)
            ));
            None
        }
    };
    let mut overridden = Vec::new();
    for (k, x) in overrides.into_iter().flatten() {
        if k == selector {
            errors.push(format!(
                "parameters.{k}: give {selector} at the top of the file, not as an override"
            ));
            continue;
        }
        match assignment::<M>(k, x) {
            Ok(a) => overridden.push(a),
            Err(e) => errors.push(format!("parameters.{k}: {e}")),
        }
    }
    let (Some(model_name), Some(model_identifier), true) =
        (model_name, model_identifier, errors.is_empty())
    else {
        return Err(errors);
    };
    overridden.sort_by_key(|a| M::variables().position(a.variable.vr));
    assignments.extend(overridden);
    let set = BakedSet::new(model_name, model_identifier, assignments).map_err(|e| vec![e])?;
    // The start values the modelDescription will declare must be legal as well (a preset value
    // outside a bound would be a model bug, but the XML must never carry one).
    eha::fmi2::xml::check_start_values(&set.model().map_err(|e| vec![e])?).map_err(|e| vec![e])?;
    Ok(set)
}

/// The commit the packager's workspace is at (`git rev-parse`), marked when the tree has
/// uncommitted changes; "unknown" without git.
pub fn source_commit(workspace: &Path) -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(workspace)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
    };
    match git(&["rev-parse", "HEAD"]) {
        Some(c) if !c.is_empty() => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{c} with uncommitted changes")
            } else {
                c
            }
        }
        _ => "unknown (not a git checkout)".to_owned(),
    }
}

/// The documentation section recording the set (`id="baked"`).
pub fn documentation_section(b: &BakeFile, commit: &str) -> String {
    let set = &b.set;
    let own = Baked::info().model_identifier;
    let unbaked = Baked::new();
    let mut s = String::with_capacity(4096);
    let file_name = b
        .path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let _ = writeln!(
        s,
        "<h2 id=\"baked\">The baked parameter set</h2>\n\
         <p>This FMU is <code>{own}</code> with a parameter set baked into its start values: an \
         importer that only instantiates and steps it runs with these values, and \
         <code>fmi2Reset</code> returns to them. The binaries are <code>{own}</code>'s, under this \
         FMU's modelIdentifier; they read the set from <code>resources/{file}</code> at \
         <code>fmi2Instantiate</code>. A parameter can still be set as usual.</p>\n<table>\n\
         <tr><th>model name</th><td>{name}</td></tr>\n\
         <tr><th>modelIdentifier</th><td><code>{id}</code></td></tr>\n\
         <tr><th>baked from</th><td><code>{own}</code> {ver}, GUID <code>{base}</code></td></tr>\n\
         <tr><th>parameter set file</th><td><code>{src}</code>, SHA-256 <code>{sha}</code></td></tr>\n\
         <tr><th>packaged by</th><td>eha-packager {ver}, source commit <code>{commit}</code></td></tr>\n\
         <tr><th>GUID</th><td><code>{guid}</code>: FNV-1a 128 of <code>resources/{file}</code>, \
         which holds the base GUID, the identity and every assignment; \
         <code>fmi2Instantiate</code> derives it again from the file and refuses the FMU if the \
         two differ (a changed value, a modelDescription of another FMU, a binary of another \
         build)</td></tr>\n</table>\n\
         <p>The set, applied in this order (the preset first: it sets every gain and model value \
         not overridden below, the start values in the <a href=\"#variables\">variables</a> \
         table):</p>\n<table>\n<tr><th>parameter</th><th>baked value</th><th>unit</th>\
         <th>{own}'s start</th><th>meaning</th></tr>",
        file = baked::FILE,
        name = esc(&set.model_name),
        id = esc(&set.model_identifier),
        ver = esc(env!("CARGO_PKG_VERSION")),
        base = esc(&set.base_guid),
        src = esc(&file_name),
        sha = esc(&b.sha256),
        commit = esc(commit),
        guid = esc(&set.guid()),
    );
    for a in &set.assignments {
        let v = a.variable;
        let (unit, own_start) = match v.ty {
            VarType::Real { unit, .. } => (unit, fmt_real(v.get_real(&unbaked))),
            VarType::Enumeration(_) => {
                let code = v.get_integer(&unbaked);
                let item = v.enumeration_items().iter().find(|i| i.value == code);
                ("", item.map_or(code.to_string(), |i| i.name.to_owned()))
            }
            VarType::Integer { .. } => ("", v.get_integer(&unbaked).to_string()),
            VarType::Boolean => ("", v.get_boolean(&unbaked).to_string()),
        };
        let _ = writeln!(
            s,
            "<tr><td><a href=\"#var-{n}\"><code>{n}</code></a></td><td>{val}</td><td>{u}</td>\
             <td>{own_start}</td><td>{d}</td></tr>",
            n = esc(v.name),
            val = esc(&a.text()),
            u = esc(unit),
            own_start = esc(&own_start),
            d = esc(&Baked::variable_description(v)),
        );
    }
    s.push_str("</table>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        match parse::<Baked>(text, PRESET) {
            Ok(_) => panic!("accepted:\n{text}"),
            Err(e) => e.join("\n"),
        }
    }

    const GOOD: &str = "model_name = \"Acme arm, rig 2\"\nmodel_identifier = \"AcmeArm\"\n\
                        preset = \"paper\"\n[parameters]\nu_max = 9\nk11 = 75.5\n\
                        controller = \"hdob_backstepping\"\n";

    #[test]
    fn a_set_starts_from_the_preset_then_overrides_in_model_description_order() {
        let set = parse::<Baked>(GOOD, PRESET).unwrap();
        let names: Vec<&str> = set.assignments.iter().map(|a| a.variable.name).collect();
        assert_eq!(names, ["preset", "controller", "u_max", "k11"]);
        assert_eq!(set.model_identifier, "AcmeArm");
        assert_eq!(set.model_name, "Acme arm, rig 2");
        let m = set.model().unwrap();
        let vars = Baked::variables();
        assert_eq!(vars.by_name("u_max").unwrap().get_real(&m), 9.0);
        assert_eq!(vars.by_name("k11").unwrap().get_real(&m), 75.5);
        assert_eq!(vars.by_name("controller").unwrap().get_integer(&m), 2);
        // Every other value is the preset's: as an importer would get by setting the preset.
        let mut explicit = Baked::new();
        let preset = vars.by_name("preset").unwrap();
        preset.set_integer(&mut explicit, 2).unwrap();
        let k21 = vars.by_name("k21").unwrap();
        assert_eq!(k21.get_real(&m), k21.get_real(&explicit));
        assert_ne!(k21.get_real(&m), k21.get_real(&Baked::new()));
    }

    #[test]
    fn the_guid_is_a_function_of_the_base_guid_and_the_canonical_set() {
        let a = parse::<Baked>(GOOD, PRESET).unwrap();
        // The same set written otherwise (order, integer vs float, comments) is the same set.
        let b = parse::<Baked>(
            "# comment\npreset = \"paper\"\nmodel_identifier = \"AcmeArm\"\n\
             model_name = \"Acme arm, rig 2\"\n[parameters]\ncontroller = \"hdob_backstepping\"\n\
             k11 = 75.5\nu_max = 9.0\n",
            PRESET,
        )
        .unwrap();
        assert_eq!(a.to_text(), b.to_text());
        assert_eq!(a.guid(), b.guid());
        let c = parse::<Baked>(&GOOD.replace("75.5", "75.25"), PRESET).unwrap();
        assert_ne!(a.guid(), c.guid());
        assert_ne!(a.guid(), eha::fmi2::guid::<Baked>().unwrap());
        assert!(a.to_text().contains(&eha::fmi2::guid::<Baked>().unwrap()));
    }

    #[test]
    fn bad_set_files_are_refused_naming_the_key() {
        for (text, expected) in [
            ("model_name = \"X\"\n", "preset: missing (the preset the set starts from: one of coupled_arm, paper, bench)"),
            ("preset = \"paper\"\n", "model_name: missing"),
            ("model_name = \"A B\"\npreset = \"paper\"\n", "model_identifier: missing, and model_name 'A B' cannot be the modelIdentifier (a C identifier other than EhaController)"),
            ("model_name = \" A\"\npreset = \"paper\"\n", "model_name: model name \" A\" must be a non-empty line"),
            ("model_name = \"X\"\npreset = \"fast\"\n", "preset: 'preset': 'fast' is not an item of its enumeration (coupled_arm, paper, bench)"),
            ("model_name = \"X\"\npreset = 2\n", "preset: 'preset' is an Enumeration (Preset), given by item name; got an integer (give the item name: one of coupled_arm, paper, bench)"),
            ("model_name = \"X\"\npreset = \"paper\"\ngain = 3\n", "gain: unknown key"),
            ("model_name = 3\npreset = \"paper\"\n", "model_name: a string is expected, got an integer"),
            ("model_name = \"X\"\npreset = \"paper\"\n[parameters]\nk99 = 1.0\n", "parameters.k99: 'k99' is not a variable of EhaController"),
            ("model_name = \"X\"\npreset = \"paper\"\n[parameters]\nu1 = 1.0\n", "parameters.u1: 'u1' is not a parameter (causality output"),
            ("model_name = \"X\"\npreset = \"paper\"\n[parameters]\ny1 = 1.0\n", "parameters.y1: 'y1' is not a parameter (causality input"),
            ("model_name = \"X\"\npreset = \"paper\"\n[parameters]\nu_max = \"9 V\"\n", "parameters.u_max: 'u_max' is a Real (in V); got a string (a number in SI units, without quotes)"),
            ("model_name = \"X\"\npreset = \"paper\"\n[parameters]\nu_max = 1e6\n", "parameters.u_max: value 1000000 V for 'u_max' (value reference 100) is outside its range [0.001, 1000] V"),
            ("model_name = \"X\"\npreset = \"paper\"\n[parameters]\nu_max = nan\n", "parameters.u_max: non-finite value NaN"),
            ("model_name = \"X\"\npreset = \"paper\"\n[parameters]\ncontroller = \"pid\"\n", "parameters.controller: 'controller': 'pid' is not an item"),
            ("model_name = \"X\"\npreset = \"paper\"\n[parameters]\npreset = \"bench\"\n", "parameters.preset: give preset at the top of the file"),
            ("model_name = \"X\"\npreset = \"paper\"\nparameters = 3\n", "parameters: a table ([parameters]) is expected, got an integer"),
            ("model_name = \"EhaController\"\nmodel_identifier = \"EhaController\"\npreset = \"paper\"\n", "model_identifier: modelIdentifier 'EhaController' is the unbaked FMU's own"),
            ("model_name = \"EhaController\"\npreset = \"paper\"\n", "model_identifier: missing, and model_name 'EhaController' cannot be the modelIdentifier"),
            ("model_name = \"X\"\nmodel_identifier = \"9lives\"\npreset = \"paper\"\n", "model_identifier: modelIdentifier \"9lives\" is not a C identifier"),
            ("model_name = \"X\"\npreset = \"paper\"\n[parameters]\nk11 = \n", "TOML parse error at line 4"),
        ] {
            let e = err(text);
            assert!(e.contains(expected), "for\n{text}\nexpected '{expected}' in\n{e}");
        }
    }

    #[test]
    fn every_mistake_of_a_set_file_is_reported_at_once() {
        let text = "model_name = \"X\"\npreset = \"paper\"\nmodel_identifer = \"Y\"\n\
                    [parameters]\nk_11 = 75.5\nu_max = 1e6\n";
        let errors = match parse::<Baked>(text, PRESET) {
            Ok(_) => panic!("accepted:\n{text}"),
            Err(e) => e,
        };
        assert_eq!(errors.len(), 3, "{errors:#?}");
        assert!(
            errors[0]
                .starts_with("model_identifer: unknown key (did you mean 'model_identifier'?)"),
            "{}",
            errors[0]
        );
        assert!(
            errors[1].starts_with(
                "parameters.k_11: 'k_11' is not a variable of EhaController (did you mean 'k11'?)"
            ),
            "{}",
            errors[1]
        );
        assert!(
            errors[2].starts_with("parameters.u_max: value 1000000 V"),
            "{}",
            errors[2]
        );
        // A key whose value is wrong is not checked further: no second message for the model
        // identifier a wrong model name would have stood in for; a misspelt key is not also
        // missing.
        assert_eq!(err("model_name = \" A\"\npreset = 3\n").lines().count(), 2);
        let e = err("model_nme = \"X\"\npresett = \"paper\"\n");
        assert_eq!(e.lines().count(), 2, "{e}");
        assert!(
            e.contains("model_nme: unknown key (did you mean 'model_name'?)")
                && e.contains("presett: unknown key (did you mean 'preset'?)"),
            "{e}"
        );
        // Through `load`, each line names the file.
        let dir = std::env::temp_dir().join(format!("eha-bake-all-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("three.toml");
        std::fs::write(&path, text).unwrap();
        let e = load(&path).err().unwrap();
        let prefix = format!("{}: ", path.display());
        assert_eq!(e.lines().count(), 3, "{e}");
        assert!(e.lines().all(|l| l.starts_with(&prefix)), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_nearest_name_is_suggested_only_when_it_is_near() {
        assert_eq!(distance("kitten", "sitting"), 3);
        assert_eq!(distance("", "ab"), 2);
        assert_eq!(
            did_you_mean("presett", ["preset", "parameters"]),
            " (did you mean 'preset'?)"
        );
        assert_eq!(did_you_mean("gain", ["preset", "parameters"]), "");
        assert_eq!(did_you_mean("preset", ["preset"]), "");
    }

    #[test]
    fn load_names_the_file_and_hashes_it() {
        let dir = std::env::temp_dir().join(format!("eha-bake-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.toml");
        std::fs::write(&good, GOOD).unwrap();
        let b = load(&good).unwrap();
        assert_eq!(b.sha256, sha256_hex(GOOD.as_bytes()));
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, GOOD.replace("k11", "k_11")).unwrap();
        let e = load(&bad).err().unwrap();
        assert!(
            e.starts_with(&format!("{}: parameters.k_11: ", bad.display())),
            "{e}"
        );
        let e = load(&dir.join("missing.toml")).err().unwrap();
        assert!(e.starts_with("cannot read"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_example_set_parses_and_documents_every_assignment() {
        let path = crate::workspace_root().join(EXAMPLE);
        let b = load(&path).unwrap();
        assert_ne!(b.set.model_identifier, Baked::info().model_identifier);
        let html = documentation_section(&b, "abc");
        for a in &b.set.assignments {
            assert!(html.contains(&format!("<code>{}</code></a>", a.variable.name)));
        }
        assert!(html.contains(&b.sha256) && html.contains(&b.set.guid()));
    }
}

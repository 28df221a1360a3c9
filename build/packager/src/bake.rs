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
//! modelDescription is generated from) before anything is built or written; an error names the
//! file and the key. The preset is applied first, then the overrides in modelDescription order,
//! each like an `fmi2Set*` call before initialisation (an override stays explicit, so the preset
//! never overwrites it).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use eha::fmi2::baked::{self, Assignment, BakedSet, Value};
use eha::fmi2::xml::{escape as esc, fmt_real};
use eha::fmi2::{Model, VarType, Variable};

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
    let set = parse::<Baked>(text, PRESET).map_err(|e| format!("{}: {e}", path.display()))?;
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

/// The assignment `key = x`, checked against `M`'s table.
fn assignment<M: Model>(key: &str, x: &toml::Value) -> Result<Assignment<M>, String> {
    let v = M::variables().by_name(key).ok_or_else(|| {
        format!(
            "'{key}' is not a variable of {} (names as in its modelDescription.xml)",
            M::info().model_identifier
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
/// top-level key the set starts from. Errors are `key: what is wrong`.
pub fn parse<M: Model>(text: &str, selector: &str) -> Result<BakedSet<M>, String> {
    let t: toml::Table = text.parse().map_err(|e: toml::de::Error| e.to_string())?;
    let allowed = ["model_name", "model_identifier", selector, "parameters"];
    if let Some(k) = t.keys().find(|k| !allowed.contains(&k.as_str())) {
        return Err(format!(
            "{k}: unknown key (the file holds {}; parameters go under [parameters])",
            allowed.join(", ")
        ));
    }
    let model_name =
        string(&t, "model_name")?.ok_or("model_name: missing (the modelName of the baked FMU)")?;
    BakedSet::<M>::check_model_name(model_name).map_err(|e| format!("model_name: {e}"))?;
    let model_identifier = match string(&t, "model_identifier")? {
        Some(id) => id,
        None if BakedSet::<M>::check_model_identifier(model_name).is_ok() => model_name,
        None => {
            return Err(format!(
                "model_identifier: missing, and model_name '{model_name}' cannot be the modelIdentifier (a C identifier other than {})",
                M::info().model_identifier
            ))
        }
    };
    BakedSet::<M>::check_model_identifier(model_identifier)
        .map_err(|e| format!("model_identifier: {e}"))?;
    let preset = t.get(selector).ok_or_else(|| {
        let items: Vec<&str> = M::variables()
            .by_name(selector)
            .map(|v| v.enumeration_items().iter().map(|i| i.name).collect())
            .unwrap_or_default();
        format!(
            "{selector}: missing (the {selector} the set starts from: one of {})",
            items.join(", ")
        )
    })?;
    let mut assignments =
        vec![assignment::<M>(selector, preset).map_err(|e| format!("{selector}: {e}"))?];
    let overrides = match t.get("parameters") {
        None => None,
        Some(toml::Value::Table(p)) => Some(p),
        Some(x) => {
            return Err(format!(
                "parameters: a table ([parameters]) is expected, got {}",
                a_type(x)
            ))
        }
    };
    let mut overrides: Vec<Assignment<M>> = overrides
        .into_iter()
        .flatten()
        .map(|(k, x)| {
            if k == selector {
                return Err(format!(
                    "parameters.{k}: give {selector} at the top of the file, not as an override"
                ));
            }
            assignment::<M>(k, x).map_err(|e| format!("parameters.{k}: {e}"))
        })
        .collect::<Result<_, _>>()?;
    overrides.sort_by_key(|a| M::variables().position(a.variable.vr));
    assignments.extend(overrides);
    let set = BakedSet::new(model_name, model_identifier, assignments)?;
    // The start values the modelDescription will declare must be legal as well (a preset value
    // outside a bound would be a model bug, but the XML must never carry one).
    eha::fmi2::xml::check_start_values(&set.model()?)?;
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
            Err(e) => e,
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

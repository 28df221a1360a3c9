//! Issue 18, item 4: the robustness envelope is defined once, in the study file the Dask study
//! tool reads (`tests/python/studies/default.toml`), and the native lab reads the same file
//! (`eha_lab::robustness::Envelope`, `eha-robustness --study`).

use eha_lab::robustness::{self as rb, Change, Distribution, Envelope, EnvelopeEntry};
use std::process::Command;

/// The envelope of issue 8 as the native lab defined it before it read the study file.
fn issue8_envelope() -> Vec<EnvelopeEntry> {
    let pairs: [(&str, Change, f64, f64); 10] = [
        ("bulk_modulus", Change::Factor, 0.7, 1.3),
        ("viscous_damping", Change::Factor, 0.7, 1.3),
        ("leakage_coefficient", Change::Factor, 0.7, 1.3),
        ("valve_gain", Change::Factor, 0.8, 1.2),
        ("rated_flow", Change::Factor, 0.8, 1.2),
        ("valve_time_constant", Change::Factor, 0.5, 2.0),
        ("supply_pressure", Change::Factor, 0.9, 1.1),
        ("rod_pin_radius", Change::Offset, -5e-3, 5e-3),
        ("barrel_pin_radius", Change::Offset, -5e-3, 5e-3),
        ("cylinder_mid_length", Change::Offset, -5e-3, 5e-3),
    ];
    let entry = |variable: String, group: &str, change, low, high| EnvelopeEntry {
        variable,
        group: group.into(),
        change,
        distribution: Distribution::Uniform,
        low,
        high,
    };
    let mut out: Vec<EnvelopeEntry> = pairs
        .iter()
        .flat_map(|&(g, change, low, high)| {
            ["1", "2"].map(|i| entry(format!("{g}{i}"), g, change, low, high))
        })
        .collect();
    out.push(entry(
        "payload".into(),
        "payload",
        Change::Payload,
        0.0,
        2.0,
    ));
    out
}

#[test]
fn the_native_envelope_is_the_default_studys() {
    let env = Envelope::from_file(rb::DEFAULT_STUDY).unwrap();
    assert_eq!(env.entries, issue8_envelope());
    // The library's built-in envelope (the users that name no study) is the file's.
    assert_eq!(rb::envelope().entries, env.entries);
    assert_eq!(rb::corners().len(), 2 * 11);

    // Read the file directly: every plant table is an envelope entry with its bounds.
    let text = std::fs::read_to_string(rb::DEFAULT_STUDY).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let plant = doc["plant"].as_table().unwrap();
    let bounds = |t: &toml::Table, k: &str| -> (f64, f64) {
        let a = t[k].as_array().unwrap();
        (a[0].as_float().unwrap(), a[1].as_float().unwrap())
    };
    let mut declared = 0;
    for (name, def) in plant {
        let def = def.as_table().unwrap();
        assert_eq!(def["distribution"].as_str(), Some("uniform"), "{name}");
        if name == "forearm_with_load_inertia" {
            assert_eq!(def["draw_with"].as_str(), Some("disc_mass"));
            let (lo, hi) = bounds(def, "range");
            assert!((lo - 0.03).abs() < 1e-15 && (hi - 0.06).abs() < 1e-15);
            continue;
        }
        let (variable, key, change) = match name.as_str() {
            "disc_mass" => ("payload", "relative", Change::Payload),
            _ if def.contains_key("offset") => (name.as_str(), "offset", Change::Offset),
            _ => (name.as_str(), "relative", Change::Factor),
        };
        let e = &env.entries[declared];
        assert_eq!((e.variable.as_str(), e.change), (variable, change));
        assert_eq!(bounds(def, key), (e.low, e.high), "{name}");
        declared += 1;
    }
    assert_eq!(declared, env.entries.len());
}

#[test]
fn a_log_uniform_entry_draws_on_the_logarithms() {
    let env = Envelope::from_toml(
        "[plant.valve_time_constant1]\ndistribution = \"log-uniform\"\nrelative = [0.5, 2.0]\n",
        "t.toml",
    )
    .unwrap();
    let e = &env.entries[0];
    assert_eq!(e.distribution, Distribution::LogUniform);
    assert_eq!(e.group, "valve_time_constant");
    assert!((e.draw(0.5) - 1.0).abs() < 1e-15);
    assert!((e.draw(0.0) - 0.5).abs() < 1e-15);
}

/// Each mistake: (file text, what the message says besides the file).
const MISTAKES: [(&str, &str); 9] = [
    ("x = [", "t.toml: not valid TOML"),
    ("[study]\nn = 3\n", "t.toml: [plant]: missing"),
    (
        "[plant.bulk_modulus1]\ndistribution = \"normal\"\nmean = 1.0\n",
        "t.toml: plant.bulk_modulus1.distribution: the native lab draws uniform or log-uniform",
    ),
    (
        "[plant.bulk_modulus1]\ndistribution = \"uniform\"\nrelativ = [0.7, 1.3]\n",
        "t.toml: plant.bulk_modulus1.relativ: unknown key",
    ),
    (
        "[plant.bulk_modulus1]\ndistribution = \"uniform\"\nrelative = [1.3, 0.7]\n",
        "t.toml: plant.bulk_modulus1.relative: expected [lo, hi]",
    ),
    (
        "[plant.bulk_modulus3]\ndistribution = \"uniform\"\nrelative = [0.7, 1.3]\n",
        "t.toml: plant.bulk_modulus3: the plant has no parameter bulk_modulus3",
    ),
    (
        "[plant.bulk_modulus1]\ndistribution = \"uniform\"\nrange = [5e8, 9e8]\n",
        "t.toml: plant.bulk_modulus1.range: the native envelope takes relative or offset",
    ),
    (
        "[plant.forearm_with_load_inertia]\ndistribution = \"uniform\"\nrange = [0.03, 0.06]\n\
         draw_with = \"disc_mass\"\n",
        "t.toml: plant.forearm_with_load_inertia.draw_with: ",
    ),
    (
        "[plant.disc_mass]\ndistribution = \"uniform\"\nrelative = [0.0, 2.0]\n\
         [plant.forearm_with_load_inertia]\ndistribution = \"uniform\"\nrange = [0.03, 0.07]\n\
         draw_with = \"disc_mass\"\n",
        "t.toml: plant.forearm_with_load_inertia.range: drawn with disc_mass",
    ),
];

#[test]
fn a_study_file_the_native_lab_cannot_use_names_the_file_and_the_key() {
    for (text, message) in MISTAKES {
        let e = Envelope::from_toml(text, "t.toml").unwrap_err().to_string();
        assert!(e.starts_with(message), "{text:?}: {e}");
    }
    let e = Envelope::from_file("no/such/study.toml")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("no/such/study.toml: cannot read"), "{e}");
}

#[test]
fn eha_robustness_refuses_a_bad_study_file_with_exit_code_2() {
    let dir = std::env::temp_dir().join(format!("eha-study-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "[plant.bulk_modulus1]\ndistribution = \"normal\"\nmean = 1.0\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_eha-robustness"))
        .args(["--study", bad.to_str().unwrap(), "--samples", "0"])
        .args(["--only", "none", "--out", dir.join("out").to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "{}: plant.bulk_modulus1.distribution",
            bad.display()
        )),
        "{stderr}"
    );
    assert!(!dir.join("out").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

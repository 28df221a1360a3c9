//! `eha-robustness` writes data only (the CSVs and `run.json`); the report is rendered from them
//! by `python -m eha_validation.robustness_report`, whose test
//! (tests/python/test_robustness_report.py) renders the committed fixture
//! tests/python/data/robustness: this checks the binary still writes what that fixture holds.

use std::process::Command;

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../python/data/robustness");

fn header(path: impl AsRef<std::path::Path>) -> String {
    let text = std::fs::read_to_string(path.as_ref())
        .unwrap_or_else(|e| panic!("{}: {e}", path.as_ref().display()));
    text.lines().next().unwrap_or_default().to_string()
}

#[test]
fn eha_robustness_writes_the_data_and_run_json_not_the_report() {
    let dir = std::env::temp_dir().join(format!("eha-robustness-data-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_eha-robustness"))
        .args(["--only", "nominal,mc0", "--cases", "2", "--rates", "1000"])
        .args(["--controllers", "cdob_backstepping", "--samples", "1"])
        .args(["--duration", "1.2", "--threads", "1"])
        .args(["--set", "saturation_recovery_max_period=1e-3"])
        .args(["--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("python -m eha_validation.robustness_report --dir"),
        "{stdout}"
    );
    assert!(!dir.join("report.md").exists());
    for name in ["corners.csv", "montecarlo.csv"] {
        assert_eq!(
            header(dir.join(name)),
            header(format!("{FIXTURE}/{name}")),
            "{name}: the columns changed; regenerate {FIXTURE} (see its test)"
        );
    }
    let corners = std::fs::read_to_string(dir.join("corners.csv")).unwrap();
    assert_eq!(corners.lines().count(), 2, "{corners}");
    let mc = std::fs::read_to_string(dir.join("montecarlo.csv")).unwrap();
    assert_eq!(mc.lines().count(), 2, "{mc}");
    let json = std::fs::read_to_string(dir.join("run.json")).unwrap();
    for key in [
        "\"samples\": 1,",
        "\"duration_s\": 1.2,",
        "\"sensing\": \"realistic\",",
        "\"noise_channels\": \"all\",",
        "\"settings\": [[\"saturation_recovery_max_period\", 0.001]],",
        "\"rates_Hz\": [1000],",
        "\"cases\": [\"case2\"],",
        "\"mc_cases\": [\"case2\"],",
        "\"runs\": 2,",
        "\"corners\": [\"bulk_modulus_low\", ",
        "\"variable\": \"payload\", \"group\": \"payload\", \"change\": \"payload\"",
        "\"mc_p95_mm\": 0.2",
    ] {
        assert!(json.contains(key), "{key} not in {json}");
    }
    // The keys the renderer reads, as in the fixture's run.json.
    let keys = |text: &str| -> Vec<String> {
        text.lines()
            .filter_map(|l| l.trim().strip_prefix('"')?.split_once("\":"))
            .map(|(k, _)| k.to_string())
            .collect()
    };
    let fixture = std::fs::read_to_string(format!("{FIXTURE}/run.json")).unwrap();
    assert_eq!(keys(&json), keys(&fixture));
    std::fs::remove_dir_all(&dir).unwrap();
}

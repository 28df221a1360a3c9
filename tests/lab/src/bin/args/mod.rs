//! Command-line values shared by the native binaries (`eha-closed-loop`, `eha-robustness`,
//! `eha-observer`, `eha-linearise`): one parser per kind of value, with one wording of its error.
// Each binary includes this module and uses the parsers of its own options only.
#![allow(dead_code)]

use eha::types::DemandCase;

/// `1,2` → the paper's demand cases 1 and 2.
pub fn cases(s: &str) -> Result<Vec<DemandCase>, String> {
    s.split(',')
        .map(|c| match c.trim() {
            "1" => Ok(DemandCase::Case1),
            "2" => Ok(DemandCase::Case2),
            other => Err(format!("unknown case {other:?} (1 or 2)")),
        })
        .collect()
}

/// A run length in s (`--duration`): the metrics window starts at 1 s, so it must be longer.
pub fn duration(s: &str) -> Result<f64, String> {
    let d: f64 = s.parse().map_err(|e| format!("--duration: {e}"))?;
    if !(d.is_finite() && d > 1.0) {
        return Err("--duration must exceed the 1 s metrics start".into());
    }
    Ok(d)
}

/// Worker threads (`--threads`), at least one.
pub fn threads(s: &str) -> Result<usize, String> {
    Ok(s.parse::<usize>()
        .map_err(|e| format!("--threads: {e}"))?
        .max(1))
}

/// A comma-separated list of positive finite numbers (control rates in Hz, gains in 1/s).
pub fn positive_list(name: &str, s: &str) -> Result<Vec<f64>, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{name}: {e}")))
        .collect::<Result<_, _>>()?;
    if v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
        return Err(format!("{name} must be positive"));
    }
    Ok(v)
}

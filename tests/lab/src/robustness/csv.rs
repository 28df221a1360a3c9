//! The study's runs as CSV, at full precision (the report is rendered from it).

use super::envelope::*;
use super::feasibility::*;
use super::run::*;
use std::fmt::Write as _;

fn status(r: &Run) -> String {
    match &r.result {
        Ok(_) if r.stable() => "ok".into(),
        Ok(_) => "unstable".into(),
        Err(e) => format!("failed: {e}").replace(',', ";"),
    }
}

const METRIC_COLUMNS: &str =
    "max_e1_mm,max_e2_mm,rms_e1_mm,rms_e2_mm,max_u1_V,max_u2_V,sat1_pct,sat2_pct,\
max_abs_y1_mm,max_abs_y2_mm,stop_samples,rms_obs1_m_s2,rms_obs2_m_s2,stable,end_stop,status,\
u_req1_V,u_req2_V,u_req_over1_pct,u_req_over2_pct,feasible,feasible_with_margin,\
settled_pct,settled_max_e_mm,settled_sat_pct,chatters,\
bound_max_e1_mm,bound_max_e2_mm,excess_max_e1_mm,excess_max_e2_mm,\
hf_rms1_V,hf_rms2_V,hf_pp1_V,hf_pp2_V,noise_rail1_pct,noise_rail2_pct";

/// The valve-activity columns of a run ([`crate::valve`]; empty where unknown or not
/// applicable).
fn valve_cells(r: &Run) -> String {
    let cell = |x: f64| {
        if x.is_nan() {
            String::new()
        } else {
            format!("{x}")
        }
    };
    match &r.result {
        Ok(res) => {
            let [a, b] = &res.metrics;
            [
                a.hf_rms_voltage,
                b.hf_rms_voltage,
                a.hf_pp_voltage,
                b.hf_pp_voltage,
                a.noise_rail_pct,
                b.noise_rail_pct,
            ]
            .map(cell)
            .join(",")
        }
        Err(_) => ",,,,,".into(),
    }
}

/// The feasibility columns of a run: required peak voltages, shares above the limit, verdicts.
fn feasibility_cells(r: &Run) -> String {
    match &r.feasibility {
        Some(f) => format!(
            "{},{},{},{},{},{}",
            f.peak_voltage[0],
            f.peak_voltage[1],
            f.over_limit_pct[0],
            f.over_limit_pct[1],
            r.feasible(eha::params::table1::U_MAX),
            r.feasible(FEASIBLE_MARGIN_V)
        ),
        None => ",,,,false,false".into(),
    }
}

/// The capacity-bound columns of a run: the bound per actuator and the run's excess over it
/// (mm; empty where unknown).
fn bound_cells(r: &Run) -> String {
    let cell = |x: f64| {
        if x.is_nan() {
            String::new()
        } else {
            format!("{x}")
        }
    };
    let e = r.excess_mm();
    match &r.bound {
        Some(b) => format!(
            "{},{},{},{}",
            cell(b.max_error[0] * 1e3),
            cell(b.max_error[1] * 1e3),
            cell(e[0]),
            cell(e[1])
        ),
        None => ",,,".into(),
    }
}

/// The recovery columns of a run (see [`Recovery`]).
fn recovery_cells(r: &Run) -> String {
    match &r.recovery {
        Some(c) => format!(
            "{},{},{},{}",
            c.settled_pct,
            c.max_error_mm,
            c.saturated_pct,
            r.chatters()
        ),
        None => ",,,true".into(),
    }
}

fn metric_cells(r: &Run) -> String {
    match &r.result {
        Ok(res) => {
            let [a, b] = &res.metrics;
            format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                a.max_error_mm,
                b.max_error_mm,
                a.rms_error_mm,
                b.rms_error_mm,
                a.max_voltage,
                b.max_voltage,
                a.saturated_pct,
                b.saturated_pct,
                a.max_abs_position_mm,
                b.max_abs_position_mm,
                a.stop_contact_samples + b.stop_contact_samples,
                a.rms_observer_error,
                b.rms_observer_error,
                r.stable(),
                r.end_stop(),
                status(r)
            )
        }
        Err(_) => format!(",,,,,,,,,,,,,false,true,{}", status(r)),
    }
}

/// CSV of `runs`: controller, case, rate, label, one column per envelope variable (factor, or
/// offset in m: the column says which), then the metrics, every number at full precision
/// (shortest round trip), so that the report rendered from it
/// (`python -m eha_validation.robustness_report`) prints what the runs gave.
pub fn to_csv(runs: &[Run]) -> String {
    let mut s = String::from("controller,case,rate_Hz,label,");
    for e in &envelope().entries {
        let _ = write!(
            s,
            "{}_{},",
            e.variable,
            if e.change == Change::Offset {
                "offset_m"
            } else {
                "factor"
            }
        );
    }
    s.push_str(METRIC_COLUMNS);
    s.push('\n');
    for r in runs {
        let _ = write!(
            s,
            "{},{},{},{},",
            r.kind.name(),
            r.case.name(),
            r.rate_hz,
            r.label
        );
        for x in &r.perturbation {
            let _ = write!(s, "{x},");
        }
        s.push_str(&metric_cells(r));
        s.push(',');
        s.push_str(&feasibility_cells(r));
        s.push(',');
        s.push_str(&recovery_cells(r));
        s.push(',');
        s.push_str(&bound_cells(r));
        s.push(',');
        s.push_str(&valve_cells(r));
        s.push('\n');
    }
    s
}

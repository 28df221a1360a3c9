//! What a plant can follow at all, and the verdicts that judge a run where it can (see the
//! [module docs](super)).

use super::envelope::*;
use crate::sim;
use eha::plant::inverse::{CapacityBound, Feasibility, InversePlant};
use eha::plant::PlantConfig;
use eha::types::DemandCase;

/// max|e| (mm) above which a run counts as unstable (see the module docs).
pub const STABLE_LIMIT_MM: f64 = 2.0;

/// Time (s) after the true plant last needed more than the voltage limit from which a run must
/// track again (see the module docs): 0.1 s, about eight time constants of the bench preset's
/// position loop (k_i1 = 80 1/s).
pub const RECOVERY_TIME: f64 = 0.25;

/// Share (%) of the settled samples above which a saturating run *chatters* (module docs): the
/// issue's 2 % saturation target for the envelope's corners.
pub const CHATTER_PCT: f64 = 2.0;

/// How a run behaves where the valve can follow the demand (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Recovery {
    /// Share of the metrics window's samples that are settled (%).
    pub settled_pct: f64,
    /// max|e| over the settled samples, both actuators (mm).
    pub max_error_mm: f64,
    /// Share of the settled samples at which either valve command saturated (%).
    pub saturated_pct: f64,
}

impl Recovery {
    /// From a run's time series recorded at every sample of rate `rate_hz` (Hz) from t = 0, and
    /// per sample of the metrics window (from t = `metrics_start`) whether the true plant needed
    /// more than the limit there; `u_max` (V) is the controller's saturation.
    pub fn from_series(
        series: &sim::TimeSeries,
        infeasible: &[bool],
        rate_hz: f64,
        metrics_start: f64,
        u_max: f64,
    ) -> Self {
        let first = (metrics_start * rate_hz).round() as usize;
        let hold = (RECOVERY_TIME * rate_hz).round() as usize;
        // Samples since the plant last needed more than the limit (the start-up ramp before
        // the window counts as feasible).
        let mut since = hold;
        let (mut settled, mut saturated, mut max_e) = (0usize, 0usize, 0.0f64);
        let mut window = 0usize;
        for (j, &over) in infeasible.iter().enumerate() {
            let k = first + j;
            if k >= series.time.len() {
                break;
            }
            window += 1;
            since = if over { 0 } else { since + 1 };
            if since >= hold {
                settled += 1;
                max_e = max_e.max((series.demand[k] - series.position[k]).amax());
                saturated += usize::from(series.voltage[k].amax() >= u_max);
            }
        }
        let pct = |n: usize, of: usize| 100.0 * n as f64 / of.max(1) as f64;
        Self {
            settled_pct: pct(settled, window),
            max_error_mm: max_e * 1e3,
            saturated_pct: pct(saturated, settled),
        }
    }
}

/// Per sample of the metrics window [`metrics_start`, `end`) at `rate_hz`, whether the true
/// plant `plant` needs more than its voltage limit to follow `demand` there.
pub fn infeasible_samples(
    plant: &PlantConfig,
    demand: &sim::DemandSource,
    metrics_start: f64,
    end: f64,
    rate_hz: f64,
) -> Result<Vec<bool>, String> {
    let limit = plant.voltage_limit;
    let mut out = Vec::new();
    InversePlant::new(plant)?.sweep(
        |t| demand.at(t),
        metrics_start,
        end,
        1.0 / rate_hz,
        |_, r| out.push(r.voltage.amax() > limit),
    );
    Ok(out)
}

/// Peak required voltage (V) up to which a plant counts as feasible *with margin* (see the
/// module docs): 0.5 V of the 10 V left for the controller's own corrections.
pub const FEASIBLE_MARGIN_V: f64 = 9.5;

/// Grid step (s) of the feasibility sweep: the 10 kHz sampling period.
pub const FEASIBILITY_STEP: f64 = 1e-4;

/// What the plant perturbed by `p` needs to follow `case` exactly over [`metrics_start`,
/// `end`] (s): the inverse dynamics of [`eha::plant::inverse`] on the coupled plant the study
/// runs ([`config`]). Err if the perturbed plant is not a valid one.
pub fn feasibility(
    case: DemandCase,
    p: &Perturbation,
    metrics_start: f64,
    end: f64,
) -> Result<Feasibility, String> {
    let plant = study_plant(p)?;
    let demand = sim::DemandSource::Case(case);
    Ok(InversePlant::new(&plant)?.feasibility(
        |t| demand.at(t),
        metrics_start,
        end,
        FEASIBILITY_STEP,
    ))
}

/// How long before each stretch of infeasibility the capacity bound's full-effort plant starts
/// from the demand (s): the bound holds for every controller that is on the demand at some
/// instant of the last 20 ms before the stretch ([`InversePlant::capacity_bound`]). With 0 (on
/// the demand exactly at the onset) CDOB with exact sensing beat the bound on 2 of the 36
/// infeasible Monte Carlo plants (mc107 by 0.185 mm, mc186 by 0.003 mm): a loop with a small
/// lag saturates ~10 ms before the plant formally needs the rail and reaches the onset with its
/// spool and pressure ahead of the demand's; from 20 ms none of the 200 plants' CDOB runs, exact
/// or realistic sensing, is below it (10 ms: one, mc107 by 0.099 mm).
pub const BOUND_HEAD_START: f64 = 0.02;

/// The least max|e| that the valve's voltage limit forces on the plant perturbed by `p` in
/// `case` over [`metrics_start`, `end`] (s), whatever the controller (without preview, on the
/// demand within [`BOUND_HEAD_START`] before each stretch of infeasibility begins):
/// [`InversePlant::capacity_bound`] on the coupled plant the study runs. 0 on a plant that can
/// follow the demand. Err if the perturbed plant is not a valid one.
pub fn capacity_bound(
    case: DemandCase,
    p: &Perturbation,
    metrics_start: f64,
    end: f64,
) -> Result<CapacityBound, String> {
    let plant = study_plant(p)?;
    let demand = sim::DemandSource::Case(case);
    InversePlant::new(&plant)?.capacity_bound(
        |t| demand.at(t),
        metrics_start,
        end,
        FEASIBILITY_STEP,
        BOUND_HEAD_START,
    )
}

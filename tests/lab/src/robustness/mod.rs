//! The robustness envelope (issue 8): plants perturbed from the nominal one while the controller
//! keeps its nominal parameters, run in the native closed loop of [`crate::sim`] with realistic
//! sensing ([`SensorNoise::default`]: 1 µm RMS on positions, 0.05 bar RMS on load pressures,
//! positions quantised to 1 µm, velocity not measured).
//!
//! # The envelope
//!
//! The envelope is the study file's ([`Envelope::from_toml`]; the main job's is
//! [`DEFAULT_STUDY`], the Dask study tool's default study, so that the native lab and the study
//! share one definition). Each entry of [`envelope`] names the plant FMU variable it changes (`EhaArmPlant`'s
//! modelDescription) and how: a factor on its nominal value or an offset (m) added to it. The
//! pseudo-variable `payload` is one factor p on the disc load: `disc_mass = p·1.068 kg` and
//! `forearm_with_load_inertia = forearm_inertia + p·(0.045 − 0.030) kg·m²` (Table 2; the disc
//! stays where it is, at sqrt((I2f − I2)/m_f) from the elbow). A *corner* sets every variable of
//! one group (e.g. `bulk_modulus` = `bulk_modulus1` and `bulk_modulus2`) to its low or its high
//! end, the others nominal; a *Monte Carlo* plant draws every entry independently and uniformly
//! over its range from a fixed seed.
//!
//! # Feasibility
//!
//! Whether a plant *can* follow a demand at all is a property of the plant, not of a
//! controller: [`feasibility`] runs the true (perturbed) plant's equations backwards
//! ([`eha::plant::inverse`]) and gives the valve voltage it needs to follow the demand
//! exactly, its peak and the share of the metrics window above the 10 V limit. A plant whose
//! required voltage exceeds the limit cannot be tracked by any controller; one within
//! [`FEASIBLE_MARGIN_V`] leaves a controller a margin for its own corrections (noise, model
//! error). The report gives the targets over all plants and over the feasible ones.
//!
//! How much error the valve's limit forces where it cannot follow is [`capacity_bound`]
//! ([`InversePlant::capacity_bound`]: the true plant from the demand's state
//! [`BOUND_HEAD_START`] before each infeasible stretch, the actuator that needs it on the rail);
//! each run reports it per actuator with its excess max|e_i| − bound_i, the controller's share.
//!
//! # Verdicts
//!
//! Where the demand is infeasible (the true plant needs more than the 10 V limit) no controller
//! tracks it, so a run is judged where the valve *can* follow: the *settled* samples of the
//! metrics window, those at least [`RECOVERY_TIME`] after the last instant at which the true plant
//! needed more than the limit ([`Recovery`]; on a feasible plant, every sample). A run is
//! *stable* if it completes (the plant accepts every step) and max|e| over its settled samples
//! stays below [`STABLE_LIMIT_MM`]: the loop stays bounded through the infeasible stretches and
//! is back on the demand within [`RECOVERY_TIME`] of each; a loop that diverges, winds up or
//! limit-cycles with amplitude is far above it, a working one far below. The run also reports
//! max|e| over the whole window (`max_error_mm`, infeasible stretches included) and whether it
//! *chatters*: saturated on more than [`CHATTER_PCT`] of its settled samples, i.e. on the valve
//! rail where the plant does not need the rail (a limit cycle of the loop, the controller's
//! fault, not the valve's). *End stop*: any sample in end-stop contact over the whole run,
//! start-up included.
//!
//! The parts: `envelope` (the study file's distributions, corners, Monte Carlo plants),
//! `feasibility` (what a plant can follow; the verdicts), `run` (a study run and running
//! many), `csv` (the runs as data).

mod csv;
mod envelope;
mod feasibility;
mod run;

pub use csv::*;
pub use envelope::*;
pub use feasibility::*;
pub use run::*;

/// The targets of issue 8 (item 3) for CDOB with the `bench` preset; metrics on t ∈ [1, 10] s.
pub mod targets {
    /// Nominal plant, realistic sensing: max|e| (mm) for [case 1, case 2] at 10 kHz.
    pub const NOMINAL_10KHZ_MM: [f64; 2] = [0.03, 0.05];
    /// The same at 1 kHz.
    pub const NOMINAL_1KHZ_MM: [f64; 2] = [0.1, 0.2];
    /// Nominal plant: saturated under this share of the time (%).
    pub const NOMINAL_SAT_PCT: f64 = 1.0;
    /// Every single-parameter corner, 10 kHz: saturated under this share (%).
    pub const CORNER_SAT_PCT: f64 = 2.0;
    /// Every single-parameter corner, 10 kHz, case 2: max|e| (mm).
    pub const CORNER_CASE2_MM: f64 = 0.3;
    /// Monte Carlo, 10 kHz, case 2: 95th percentile of max|e| (mm).
    pub const MC_P95_MM: f64 = 0.2;
    /// Monte Carlo, 10 kHz, case 2: worst max|e| (mm).
    pub const MC_WORST_MM: f64 = 0.5;
    /// Start-up from rest, either case: |y| never beyond this (mm).
    pub const STARTUP_MAX_Y_MM: f64 = 30.0;

    /// The nominal max|e| target (mm) for `case` (1 or 2) at `rate_hz`, if there is one.
    pub fn nominal_mm(case: usize, rate_hz: f64) -> Option<f64> {
        let i = case.checked_sub(1).filter(|&i| i < 2)?;
        if rate_hz == 10_000.0 {
            Some(NOMINAL_10KHZ_MM[i])
        } else if rate_hz == 1_000.0 {
            Some(NOMINAL_1KHZ_MM[i])
        } else {
            None
        }
    }
}

/// The `q`-quantile (0…1, nearest rank) of `xs` (sorted here).
pub fn quantile(xs: &[f64], q: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim;
    use eha::plant::PlantConfig;

    #[test]
    fn envelope_names_plant_variables_and_corners_cover_each_group() {
        let base = PlantConfig::default();
        for e in envelope()
            .entries
            .iter()
            .filter(|e| e.change != Change::Payload)
        {
            assert!(
                PlantConfig::parameter(&e.variable).is_some(),
                "{}",
                e.variable
            );
        }
        assert_eq!(perturbed(&base, &nominal()).unwrap(), base);
        assert_eq!(corners().len(), 2 * 11);
        let low = perturbed(&base, &corner("payload", false)).unwrap();
        assert_eq!(low.arm.disc_mass, 0.0);
        assert_eq!(low.arm.forearm_with_load_inertia, base.arm.forearm_inertia);
        let hi = perturbed(&base, &corner("rod_pin_radius", true)).unwrap();
        for i in 0..2 {
            let d = hi.geometry.mounts[i].rod_pin_radius - base.geometry.mounts[i].rod_pin_radius;
            assert!((d - 5e-3).abs() < 1e-15);
        }
        let bulk = perturbed(&base, &corner("bulk_modulus", false)).unwrap();
        assert_eq!(
            bulk.hydraulics[1].bulk_modulus,
            0.7 * base.hydraulics[1].bulk_modulus
        );
        // Every corner and draw is a plant the model accepts.
        for (name, p) in corners() {
            perturbed(&base, &p)
                .unwrap()
                .validate()
                .map_err(|e| format!("{name}: {e}"))
                .unwrap();
        }
        let (mc, rejected) = monte_carlo(200, 7);
        assert_eq!((mc.clone(), rejected), monte_carlo(200, 7));
        assert!(rejected < 200, "{rejected} rejected");
        for p in &mc {
            for (x, e) in p.iter().zip(&envelope().entries) {
                assert!(*x >= e.low && *x <= e.high);
            }
            perturbed(&base, p).unwrap().validate().unwrap();
        }
    }

    /// Settled samples start RECOVERY_TIME after the last infeasible one; errors and
    /// saturation are counted there only.
    #[test]
    fn recovery_counts_only_the_settled_samples() {
        use eha::types::Vec2;
        let rate = 100.0; // 10 ms samples: RECOVERY_TIME = 25 samples
        let n = 300;
        let mut s = sim::TimeSeries::default();
        for k in 0..n {
            s.time.push(k as f64 / rate);
            s.demand.push(Vec2::zeros());
            // 5 mm behind and on the rail while infeasible (samples 100..110) and just after.
            let behind = (100..130).contains(&k);
            s.position
                .push(Vec2::new(if behind { 5e-3 } else { 1e-5 }, 0.0));
            s.voltage
                .push(Vec2::new(if behind { 10.0 } else { 3.0 }, 0.0));
            s.disturbance.push(Vec2::zeros());
            s.estimate.push(Vec2::zeros());
            s.pressure.push(Vec2::zeros());
        }
        // The metrics window starts at sample 100 (t = 1 s); infeasible for its first 10.
        let infeasible: Vec<bool> = (0..200).map(|j| j < 10).collect();
        let r = Recovery::from_series(&s, &infeasible, rate, 1.0, 10.0);
        let hold = (RECOVERY_TIME * rate).round() as usize;
        let settled = 200 - 10 - (hold - 1);
        assert!(
            (r.settled_pct - 100.0 * settled as f64 / 200.0).abs() < 1e-9,
            "{r:?}"
        );
        assert!((r.max_error_mm - 0.01).abs() < 1e-9, "{r:?}");
        assert_eq!(r.saturated_pct, 0.0);
        // A loop still 5 mm behind after the hold is not settled: it counts.
        let late: Vec<bool> = (0..200).map(|j| j < 2).collect();
        let r = Recovery::from_series(&s, &late, rate, 1.0, 10.0);
        assert!((r.max_error_mm - 5.0).abs() < 1e-9, "{r:?}");
        assert!(r.saturated_pct > 0.0);
    }

    #[test]
    fn quantiles_by_nearest_rank() {
        let x: Vec<f64> = (1..=200).map(f64::from).collect();
        assert_eq!(quantile(&x, 0.95), 190.0);
        assert_eq!(quantile(&x, 1.0), 200.0);
        assert_eq!(quantile(&x, 0.0), 1.0);
    }
}

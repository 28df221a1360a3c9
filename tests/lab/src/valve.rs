//! Valve activity: how much of each valve command is above the loop's bandwidth, and how much of
//! the time on the rail is not the plant's doing (issue 19, item 1).
//!
//! # The one definition (the Python validation, `eha_validation.metrics`, computes the same)
//!
//! **High-pass.** A 2nd-order Butterworth high-pass with corner f_c = [`HIGH_PASS_HZ`] (50 Hz:
//! above the demand's and the arm's bandwidth, below the servo valve's), discretised by the
//! bilinear transform with the corner prewarped, at the control rate f_s (the sample period
//! T_c = 1/f_s of the run):
//!
//! ```text
//! K  = tan(π·f_c/f_s)
//! n  = 1/(1 + √2·K + K²)
//! b0 = n,  b1 = −2·n,  b2 = n
//! a1 = 2·(K² − 1)·n,   a2 = (1 − √2·K + K²)·n
//! h_k = b0·u_k + b1·u_{k−1} + b2·u_{k−2} − a1·h_{k−1} − a2·h_{k−2}   (left to right)
//! ```
//!
//! run over the valve command u_k at every control sample from t = 0 (k = 0) with zero initial
//! state (u_{−1} = u_{−2} = h_{−1} = h_{−2} = 0). Its −3 dB point is f_c exactly; at 1 kHz the
//! corner is 1/20 of the sample rate, at 10 kHz 1/200.
//!
//! **Metrics**, over the samples of the metrics window (t ∈ [1, 10) s, the window of max|e|):
//! `hf_rms` = √(mean h_k²) (V) and `hf_pp` = max h_k − min h_k (V).
//!
//! **Rail time caused by noise** ([`noise_rail_pct`]): the share of the window's samples on the
//! rail (|u| ≥ u_max, the `sat_%` column) counts as caused by noise on actuator i only if the
//! voltage the true plant needs to follow the demand exactly (the inverse of
//! [`eha::plant::inverse`] over the same window on the 0.1 ms grid, [`crate::robustness::FEASIBILITY_STEP`])
//! stays strictly below u_max on that actuator over the whole window; otherwise the run reports
//! its rail time (`sat_%`) but no noise rail time (NaN, printed empty or "—"). Strictly this is
//! the rail time the plant does not force: on a stable loop (the same run with exact sensing is
//! off the rail, as the bench preset is on the nominal plant) it is what the noise causes; a loop
//! that is unstable on its own shows up in it too.

use std::f64::consts::{PI, SQRT_2};

/// Corner frequency of the valve-activity high-pass (Hz).
pub const HIGH_PASS_HZ: f64 = 50.0;

/// The high-pass of the module docs, one channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HighPass {
    b: [f64; 3],
    a: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
}

impl HighPass {
    /// The filter for sample rate `rate_hz` with corner [`HIGH_PASS_HZ`], zero state.
    pub fn new(rate_hz: f64) -> Self {
        let (b, a) = coefficients(HIGH_PASS_HZ, rate_hz);
        Self {
            b,
            a,
            x: [0.0; 2],
            y: [0.0; 2],
        }
    }

    /// Filters the next sample.
    pub fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.b[1] * self.x[0] + self.b[2] * self.x[1]
            - self.a[0] * self.y[0]
            - self.a[1] * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

/// ([b0, b1, b2], [a1, a2]) of the module docs for corner `fc` and sample rate `fs` (Hz).
pub fn coefficients(fc: f64, fs: f64) -> ([f64; 3], [f64; 2]) {
    let k = (PI * fc / fs).tan();
    let n = 1.0 / (1.0 + SQRT_2 * k + k * k);
    (
        [n, -2.0 * n, n],
        [2.0 * (k * k - 1.0) * n, (1.0 - SQRT_2 * k + k * k) * n],
    )
}

/// The high-passed signal's RMS and peak-to-peak over the window, accumulated sample by sample.
#[derive(Clone, Copy, Debug)]
pub struct Activity {
    filter: HighPass,
    sum2: f64,
    min: f64,
    max: f64,
    n: usize,
}

impl Activity {
    /// For sample rate `rate_hz`.
    pub fn new(rate_hz: f64) -> Self {
        Self {
            filter: HighPass::new(rate_hz),
            sum2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            n: 0,
        }
    }

    /// The next sample `u`; counted in the metrics if `in_window`.
    pub fn push(&mut self, u: f64, in_window: bool) {
        let h = self.filter.step(u);
        if in_window {
            self.sum2 += h * h;
            self.min = self.min.min(h);
            self.max = self.max.max(h);
            self.n += 1;
        }
    }

    /// RMS of the high-passed signal over the window (NaN without samples).
    pub fn rms(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            (self.sum2 / self.n as f64).sqrt()
        }
    }

    /// Peak-to-peak of the high-passed signal over the window (NaN without samples).
    pub fn peak_to_peak(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.max - self.min
        }
    }
}

/// The rule of the module docs: `rail_pct` (%) if the required peak voltage `required` (V)
/// stays below `u_max` (V), NaN otherwise (the rail time is then not attributable to noise).
pub fn noise_rail_pct(rail_pct: f64, required: f64, u_max: f64) -> f64 {
    if required < u_max {
        rail_pct
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn high_pass_has_its_corner_at_50_hz_and_blocks_dc() {
        for fs in [1000.0, 10_000.0] {
            let (b, a) = coefficients(HIGH_PASS_HZ, fs);
            let gain = |f: f64| {
                let w = 2.0 * PI * f / fs;
                let z = |k: f64| (f64::cos(k * w), -f64::sin(k * w));
                let num = (
                    b[0] + b[1] * z(1.0).0 + b[2] * z(2.0).0,
                    b[1] * z(1.0).1 + b[2] * z(2.0).1,
                );
                let den = (
                    1.0 + a[0] * z(1.0).0 + a[1] * z(2.0).0,
                    a[0] * z(1.0).1 + a[1] * z(2.0).1,
                );
                (num.0.hypot(num.1)) / (den.0.hypot(den.1))
            };
            assert!((gain(HIGH_PASS_HZ) - 0.5f64.sqrt()).abs() < 1e-12);
            assert!(gain(1e-6) < 1e-12);
            assert!((gain(0.45 * fs) - 1.0).abs() < 1e-2);
            let mut hp = HighPass::new(fs);
            let last = (0..(fs as usize)).map(|_| hp.step(3.0)).last().unwrap();
            assert!(last.abs() < 1e-9, "{last}");
        }
    }

    #[test]
    fn activity_of_a_sine_above_the_corner() {
        let fs = 10_000.0;
        let mut a = Activity::new(fs);
        for k in 0..100_000 {
            let t = k as f64 / fs;
            a.push(
                2.0 * (2.0 * PI * 500.0 * t).sin() + 5.0 * (2.0 * PI * 0.5 * t).sin(),
                t >= 1.0,
            );
        }
        // 500 Hz passes (gain 0.99998), 0.5 Hz is attenuated by (0.5/50)² = 1e-4.
        assert!((a.rms() - 2.0 / SQRT_2).abs() < 2e-3, "{}", a.rms());
        // 20 samples a period: the sampled peaks of the phase-shifted output fall short by ≤ 1.3 %.
        assert!(
            (a.peak_to_peak() - 4.0).abs() < 0.06,
            "{}",
            a.peak_to_peak()
        );
    }

    /// The golden values both languages reproduce (Python: `tests/python/test_pieces.py`).
    #[test]
    fn golden_values_shared_with_the_python_validation() {
        let text = include_str!("../../python/data/valve_activity_golden.toml");
        let golden: toml::Table = text.parse().unwrap();
        let cases = golden["case"].as_array().unwrap();
        assert_eq!(cases.len(), 2);
        let close = |x: f64, want: f64| (x - want).abs() <= 1e-12 * want.abs().max(1e-300);
        for c in cases {
            let num = |k: &str| c[k].as_float().unwrap();
            let list = |k: &str| -> Vec<f64> {
                c[k].as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_float().unwrap())
                    .collect()
            };
            let fs = num("rate_hz");
            let (b, a) = coefficients(HIGH_PASS_HZ, fs);
            for (x, want) in b.iter().chain(&a).zip(list("b").iter().chain(&list("a"))) {
                assert!(close(*x, *want), "{fs} Hz: coefficient {x} against {want}");
            }
            let mut act = Activity::new(fs);
            let n = (10.0 * fs) as usize;
            for k in 0..n {
                let t = k as f64 / fs;
                let u = 4.0 * (PI * t).sin()
                    + 0.3 * (2.0 * PI * 180.0 * t).sin()
                    + 0.1 * (2.0 * PI * 2345.0 * t).cos();
                act.push(u, k >= fs as usize);
            }
            assert!(
                close(act.rms(), num("hf_rms_V")),
                "{fs} Hz: RMS {}",
                act.rms()
            );
            assert!(
                close(act.peak_to_peak(), num("hf_pp_V")),
                "{fs} Hz: p-p {}",
                act.peak_to_peak()
            );
        }
    }

    #[test]
    fn noise_rail_only_below_the_limit() {
        assert_eq!(noise_rail_pct(0.7, 9.9, 10.0), 0.7);
        assert!(noise_rail_pct(0.7, 10.0, 10.0).is_nan());
    }
}

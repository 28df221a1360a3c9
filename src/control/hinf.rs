//! Robust H∞ output-feedback controller (eq. 50), Tustin-discretised.
//!
//! The paper reduces an LMI-based H∞ design (eq. 49) to a fourth-order transfer function per
//! actuator, `u_i(s) = N(s)/D(s)·(y_id − y_i)` (eq. 50), and prints its coefficients as
//! `n4…n0`, `d4…d0`.
//!
//! # Reading adopted ([reading 10](crate::readings))
//!
//! Taken as printed (`n4`, `d4` multiplying s⁴ … `n0`, `d0` multiplying s⁰), the loop with the
//! linearised actuator (valve lag, orifice flow gain at p_L = 0 and 14 bar, oil compliance,
//! m_i = 3.35 kg or 1.5 kg, b = 2200 N·s/m) is unstable with the error in millimetres (a
//! closed-loop pole at +0.5…+0.9 rad/s) and, with the error in metres or centimetres, stable
//! but with a crossover of 0–3 rad/s, i.e. it would not track the demands at all (|S|·14.5 mm ≈
//! 7–24 mm of error at the demand frequencies). Read with the coefficient lists in *ascending*
//! powers (`n4`, `d4` multiply s⁰ … `n0`, `d0` multiply s⁴) and the error in millimetres, the
//! loop is stable (slowest closed-loop pole −5e-4 rad/s: the low DC gain barely corrects a
//! constant load) with a ~30 rad/s crossover and 47–54° phase margin (17–26° with a few
//! hundred kilograms of reflected mass, as on the coupled arm), and its sensitivity
//! predicts ~0.6 mm (0.25 Hz) and ~1.2 mm (0.5 Hz) of tracking error before load, the paper's
//! "~1 mm" in case 1, and ~2–2.5 mm before load in case 2 (paper: up to ~5 mm with load). This
//! module adopts that reading by default ([`HinfCoefficientOrder::Ascending`], `error_unit`
//! = 1e-3 m); the printed one stays selectable for comparison.
//!
//! In closed loop with the crate's plant at 10 kHz over t ∈ [1, 10] s (max|e| shoulder / elbow):
//! paper load model, case 1: 5.05 / 2.65 mm (the shoulder carries a 2.5 mm mean sag: the DC
//! gain of 0.032 V/mm cannot hold the ~0.7 V that leakage under the gravity load needs, and
//! the controller's slowest poles, ~0.04 rad/s, are far slower than the run); case 2:
//! 10.3 / 5.9 mm, max|u| 8.5 V. On the coupled arm: case 1 5.02 / 2.67 mm, case 2 11.7 / 6.2 mm
//! with 1.9 % saturation. The same at 1 kHz to within 1 %. The printed reading gives 14–18 mm
//! in case 1 (a slowly growing oscillation bounded by the valve nonlinearity).
//!
//! The `coupled_arm` and `bench` presets use [`HinfGains::synthesised`] instead, a
//! mixed-sensitivity design of the same structure (`build/hinf/synthesise.py`): 1.41 / 1.56 mm
//! in case 1 and 3.79 / 3.23 mm in case 2 on the coupled arm, no saturation, no end stop.
//!
//! # Discretisation
//!
//! Bilinear (Tustin) at the caller's sampling period, re-done whenever the period changes. A
//! fourth-order transfer function whose poles all sit near z = 1 (at 10 kHz the slowest poles,
//! ~0.04 rad/s, map to z ≈ 1 − 4e-6) is hopeless as a direct-form polynomial in z: the
//! coefficient rounding alone moves a fourfold cluster by ~ε^{1/4} ≈ 1e-4. Instead the continuous
//! transfer function is factored once (poles and zeros) into first/second-order real sections,
//! cascaded into a block-triangular state space (A, B, C, D), and the trapezoidal rule — which is
//! exactly Tustin's map — is applied in *incremental* form
//! `x⁺ = x + P·x + Q·(e⁻ + e)`, `P = h·(I − hA/2)⁻¹A`, `Q = (h/2)·(I − hA/2)⁻¹B`,
//! so the identity part of the transition matrix is never rounded into the small increment.
//! `tests/hinf.rs` checks the discrete frequency response and step response against the
//! continuous ones at 1 kHz and 10 kHz; `tests/lab/tests/hinf_closed_loop.rs` its closed loops.

use nalgebra::{Complex, DMatrix, SMatrix, SVector};

use super::{saturate, ControlOutput, Controller, ControllerKind, Preset};
use crate::tunables::tunables;
use crate::types::{Demand, Measurement, StateVisitor, Vec2, VisitState};

type M4 = SMatrix<f64, 4, 4>;
type V4 = SVector<f64, 4>;

/// How the printed coefficient lists of eq. (50) are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(i32)]
pub enum HinfCoefficientOrder {
    /// `n4`, `d4` multiply s⁰ … `n0`, `d0` multiply s⁴ (adopted; [reading 10](crate::readings)).
    Ascending = 1,
    /// As printed: `n4`, `d4` multiply s⁴ … `n0`, `d0` multiply s⁰ (unstable loop in mm).
    AsPrinted = 2,
}

tunables! {
    /// Coefficients of the H∞ controller of eq. (50), one set shared by both actuators.
    ///
    /// `n_k`, `d_k` are the paper's symbols; which power of s each multiplies is set by
    /// [`Self::coefficient_order`]. The numerator acts on the error expressed in units of
    /// [`Self::error_unit`] and yields volts (n_k: V per error unit · s^k, d_k: s^k). Presets:
    /// `paper` the paper's coefficients with the adopted reading (ascending powers, error in mm);
    /// `coupled_arm` and `bench` [`Self::synthesised`].
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct HinfGains, presets(preset: Preset, kind: ControllerKind) {
        /// H-infinity numerator coefficient n0 of eq. (50) (paper: {paper}; multiplies s^4 in the adopted ascending reading)
        ///
        /// The paper's value 3.5. Multiplies s⁴ in the adopted reading.
        #[fmu("hinf_n0", "", -1e9, 1e9)]
        #[preset(Paper => 3.5, CoupledArm | Bench => Self::synthesised().n0)]
        pub n0: f64,
        /// H-infinity numerator coefficient n1 of eq. (50) (paper: {paper})
        ///
        /// The paper's value 3145.2. Multiplies s³ in the adopted reading.
        #[fmu("hinf_n1", "", -1e9, 1e9)]
        #[preset(Paper => 3145.2, CoupledArm | Bench => Self::synthesised().n1)]
        pub n1: f64,
        /// H-infinity numerator coefficient n2 of eq. (50) (paper: {paper})
        ///
        /// The paper's value 112.4. Multiplies s² in either reading.
        #[fmu("hinf_n2", "", -1e9, 1e9)]
        #[preset(Paper => 112.4, CoupledArm | Bench => Self::synthesised().n2)]
        pub n2: f64,
        /// H-infinity numerator coefficient n3 of eq. (50) (paper: {paper})
        ///
        /// The paper's value 1.0. Multiplies s¹ in the adopted reading.
        #[fmu("hinf_n3", "", -1e9, 1e9)]
        #[preset(Paper => 1.0, CoupledArm | Bench => Self::synthesised().n3)]
        pub n3: f64,
        /// H-infinity numerator coefficient n4 of eq. (50) (paper: {paper}; multiplies s^0 in the adopted reading)
        ///
        /// The paper's value 0.032. Multiplies s⁰ in the adopted reading (DC gain n4/d4 V/mm).
        #[fmu("hinf_n4", "", -1e9, 1e9)]
        #[preset(Paper => 0.032, CoupledArm | Bench => Self::synthesised().n4)]
        pub n4: f64,
        /// H-infinity denominator coefficient d0 of eq. (50) (paper: {paper}; multiplies s^4 in the adopted reading)
        ///
        /// The paper's value 37.8. Multiplies s⁴ in the adopted reading.
        #[fmu("hinf_d0", "", -1e9, 1e9)]
        #[preset(Paper => 37.8, CoupledArm | Bench => Self::synthesised().d0)]
        pub d0: f64,
        /// H-infinity denominator coefficient d1 of eq. (50) (paper: {paper})
        ///
        /// The paper's value 2427.5. Multiplies s³ in the adopted reading.
        #[fmu("hinf_d1", "", -1e9, 1e9)]
        #[preset(Paper => 2427.5, CoupledArm | Bench => Self::synthesised().d1)]
        pub d1: f64,
        /// H-infinity denominator coefficient d2 of eq. (50) (paper: {paper})
        ///
        /// The paper's value 823.6. Multiplies s² in either reading.
        #[fmu("hinf_d2", "", -1e9, 1e9)]
        #[preset(Paper => 823.6, CoupledArm | Bench => Self::synthesised().d2)]
        pub d2: f64,
        /// H-infinity denominator coefficient d3 of eq. (50) (paper: {paper})
        ///
        /// The paper's value 53.7. Multiplies s¹ in the adopted reading.
        #[fmu("hinf_d3", "", -1e9, 1e9)]
        #[preset(Paper => 53.7, CoupledArm | Bench => Self::synthesised().d3)]
        pub d3: f64,
        /// H-infinity denominator coefficient d4 of eq. (50) (paper: {paper}; multiplies s^0 in the adopted reading)
        ///
        /// The paper's value 1. Multiplies s⁰ in the adopted reading.
        #[fmu("hinf_d4", "", -1e9, 1e9)]
        #[preset(Paper => 1.0, CoupledArm | Bench => Self::synthesised().d4)]
        pub d4: f64,
        /// Which power of s each coefficient multiplies ([reading 10](crate::readings)).
        #[preset(_ => HinfCoefficientOrder::Ascending)]
        pub coefficient_order: HinfCoefficientOrder,
        /// Unit of the tracking error fed to the H-infinity transfer function of eq. (50) (1e-3:
        /// millimetres)
        #[fmu("hinf_error_unit", "m", 1e-9, 1e3)]
        #[preset(_ => 1e-3)]
        pub error_unit: f64,
    }
}

impl Default for HinfGains {
    /// The paper's coefficients with the adopted reading (ascending powers, error in mm).
    fn default() -> Self {
        Self::preset(Preset::Paper, ControllerKind::RobustHinf)
    }
}

impl HinfGains {
    /// The gains of the `coupled_arm` and `bench` presets: [`Self::synthesised`].
    pub fn coupled_arm() -> Self {
        Self::synthesised()
    }

    /// A mixed-sensitivity H∞ design of the same structure as eq. (50) (see [reading 10](crate::readings)):
    /// `build/hinf/synthesise.py` (python-control 0.10.2 with slycot 0.7.1) on
    /// Table 1's actuator linearised at p_L = 0 with a 30 kg moving mass, weights
    /// W1 = (s/2 + 40)/(s + 0.004) on S, W2 = 0.05 mm/V on K·S, W3 = (s + 200)/(0.5·s + 400) on T,
    /// optimal γ = 0.79; the sixth-order controller without its mode above 1e5 rad/s, fourth
    /// order, its gain matched to the full controller's at 1 rad/s, in the adopted ascending
    /// reading with the error in mm. These digits are one machine's: across BLAS kernels the
    /// script's response agrees to 6e-5 over 0.1–1e4 rad/s, while n4 and d4 (the DC gain, set by
    /// a zero near 1e-3 rad/s that cancels the synthesis model's shifted integrator) move by
    /// ±5 %; `tests/python/test_hinf_synthesis.py` compares responses, not digits.
    /// Crossover 65 rad/s and phase margin 75–84° for 1.5–30 kg, 44 rad/s / 36° at 300 kg and
    /// 27 rad/s / 21° at 960 kg (the coupled arm's reflected mass); DC gain 0.56 V/mm against
    /// the paper's 0.032 V/mm, whose slowest pole also lies at ~0.004 rad/s.
    pub fn synthesised() -> Self {
        Self {
            n0: 1.2223947810e1,
            n1: 1.1916417298e4,
            n2: 4.9241554080e6,
            n3: 3.8545891884e8,
            n4: 3.8266117412e5,
            d0: 1.0,
            d1: 1.2434287857e3,
            d2: 6.9826293616e5,
            d3: 1.7100438509e8,
            d4: 6.8400636623e5,
            coefficient_order: HinfCoefficientOrder::Ascending,
            error_unit: 1e-3,
        }
    }

    /// The paper's coefficients read literally as printed (for comparison only: unstable).
    pub fn as_printed() -> Self {
        Self {
            coefficient_order: HinfCoefficientOrder::AsPrinted,
            ..Self::default()
        }
    }

    /// Numerator and denominator in ascending powers of s (index k multiplies s^k), in V/m.
    pub fn continuous_polynomials(&self) -> ([f64; 5], [f64; 5]) {
        let n = [self.n0, self.n1, self.n2, self.n3, self.n4];
        let d = [self.d0, self.d1, self.d2, self.d3, self.d4];
        let scale = 1.0 / self.error_unit;
        let mut num = [0.0; 5];
        let mut den = [0.0; 5];
        for k in 0..5 {
            let j = match self.coefficient_order {
                HinfCoefficientOrder::Ascending => 4 - k,
                HinfCoefficientOrder::AsPrinted => k,
            };
            num[k] = n[j] * scale;
            den[k] = d[j];
        }
        (num, den)
    }

    /// Checks that the coefficients define a proper, finite transfer function.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.error_unit.is_finite() && self.error_unit > 0.0) {
            return Err(format!(
                "H-infinity error_unit must be > 0, got {}",
                self.error_unit
            ));
        }
        let (num, den) = self.continuous_polynomials();
        HinfFilter::from_transfer_function(num, den).map(|_| ())
    }
}

/// Evaluates an ascending-power real polynomial at a complex point (Horner).
fn polyval(c: &[f64], s: Complex<f64>) -> Complex<f64> {
    c.iter()
        .rev()
        .fold(Complex::new(0.0, 0.0), |acc, &ck| acc * s + ck)
}

/// Degree of an ascending-power polynomial (None if identically zero).
fn degree(c: &[f64]) -> Option<usize> {
    c.iter().rposition(|&x| x != 0.0)
}

/// Roots of an ascending-power polynomial of the given degree (companion-matrix eigenvalues,
/// polished by Newton on the original polynomial). Allocates: configuration time only.
fn roots(c: &[f64], deg: usize) -> Vec<Complex<f64>> {
    if deg == 0 {
        return Vec::new();
    }
    let lead = c[deg];
    let mut comp = DMatrix::<f64>::zeros(deg, deg);
    for i in 1..deg {
        comp[(i, i - 1)] = 1.0;
    }
    for i in 0..deg {
        comp[(i, deg - 1)] = -c[i] / lead;
    }
    let mut r: Vec<Complex<f64>> = comp.complex_eigenvalues().iter().copied().collect();
    let deriv: Vec<f64> = (1..=deg).map(|k| k as f64 * c[k]).collect();
    for z in r.iter_mut() {
        for _ in 0..4 {
            let f = polyval(&c[..=deg], *z);
            let df = polyval(&deriv, *z);
            if df.norm() == 0.0 {
                break;
            }
            let step = f / df;
            if !step.re.is_finite() || !step.im.is_finite() {
                break;
            }
            *z -= step;
        }
    }
    r
}

/// Groups roots into real monic polynomials of degree 1 or 2 (ascending coefficients, leading
/// 1 implied), sorted by size, largest groups first.
fn real_groups(mut r: Vec<Complex<f64>>) -> Vec<Vec<f64>> {
    let tol = |z: Complex<f64>| 1e-9 * z.norm().max(1e-12);
    r.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    let mut reals = Vec::new();
    let mut groups: Vec<Vec<f64>> = Vec::new();
    let mut used = vec![false; r.len()];
    for i in 0..r.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let z = r[i];
        if z.im.abs() <= tol(z) {
            reals.push(z.re);
            continue;
        }
        // Its conjugate: the nearest unused root to conj(z).
        let j = (0..r.len()).filter(|&j| !used[j]).min_by(|&a, &b| {
            (r[a] - z.conj())
                .norm()
                .total_cmp(&(r[b] - z.conj()).norm())
        });
        if let Some(j) = j {
            used[j] = true;
        }
        groups.push(vec![z.norm_sqr(), -2.0 * z.re]);
    }
    for pair in reals.chunks(2) {
        match *pair {
            [a, b] => groups.push(vec![a * b, -(a + b)]),
            [a] => groups.push(vec![-a]),
            _ => {}
        }
    }
    groups.sort_by_key(|g| std::cmp::Reverse(g.len()));
    groups
}

/// One SISO Tustin-discretised linear filter of order ≤ 4 (the H∞ controller of one actuator).
#[derive(Clone, Debug)]
pub struct HinfFilter {
    num: [f64; 5],
    den: [f64; 5],
    a: M4,
    b: V4,
    c: V4,
    d: f64,
    // Discretisation for `dt_design`.
    p: M4,
    q: V4,
    dt_design: f64,
    // Dynamic state.
    x: V4,
    e_prev: f64,
    started: bool,
}

impl HinfFilter {
    /// Builds the filter N(s)/D(s) from ascending-power coefficients (index k multiplies s^k).
    /// Err if D is zero, N has a higher degree than D (improper), or a coefficient is not finite.
    pub fn from_transfer_function(num: [f64; 5], den: [f64; 5]) -> Result<Self, String> {
        if num.iter().chain(den.iter()).any(|x| !x.is_finite()) {
            return Err("H-infinity coefficients must be finite".into());
        }
        let nd = degree(&den).ok_or("H-infinity denominator is identically zero")?;
        let nn = degree(&num);
        if let Some(nn) = nn {
            if nn > nd {
                return Err(format!(
                    "H-infinity controller is improper (numerator degree {nn} > denominator degree {nd})"
                ));
            }
        }
        let mut a = M4::zeros();
        let mut b = V4::zeros();
        let mut c = V4::zeros();
        let mut d;
        match nn {
            None => d = 0.0,
            Some(nn) => {
                d = num[nn] / den[nd];
                let pg = real_groups(roots(&den, nd));
                let zg = real_groups(roots(&num, nn));
                // Cascade section by section; `n` states so far.
                let mut n = 0usize;
                for (j, pgj) in pg.iter().enumerate() {
                    let zn: &[f64] = zg.get(j).map(|v| v.as_slice()).unwrap_or(&[]);
                    let ord = pgj.len();
                    // Section numerator (monic of degree zn.len()), padded to ord + 1 terms.
                    let mut bs = [0.0; 3];
                    bs[..zn.len()].copy_from_slice(zn);
                    bs[zn.len()] = 1.0;
                    // Section state space (controllable form of the strictly proper part).
                    let (asec, bsec, csec, dsec): (
                        SMatrix<f64, 2, 2>,
                        SVector<f64, 2>,
                        SVector<f64, 2>,
                        f64,
                    ) = if ord == 2 {
                        let (a0, a1) = (pgj[0], pgj[1]);
                        let b2 = bs[2];
                        (
                            SMatrix::<f64, 2, 2>::new(0.0, 1.0, -a0, -a1),
                            SVector::<f64, 2>::new(0.0, 1.0),
                            SVector::<f64, 2>::new(bs[0] - b2 * a0, bs[1] - b2 * a1),
                            b2,
                        )
                    } else {
                        let a0 = pgj[0];
                        let b1 = bs[1];
                        (
                            SMatrix::<f64, 2, 2>::new(-a0, 0.0, 0.0, 0.0),
                            SVector::<f64, 2>::new(1.0, 0.0),
                            SVector::<f64, 2>::new(bs[0] - b1 * a0, 0.0),
                            b1,
                        )
                    };
                    // Cascade: new input = old output = c·x + d·e.
                    for r in 0..ord {
                        for k in 0..ord {
                            a[(n + r, n + k)] = asec[(r, k)];
                        }
                        for k in 0..n {
                            a[(n + r, k)] = bsec[r] * c[k];
                        }
                        b[n + r] = bsec[r] * d;
                    }
                    for k in 0..n {
                        c[k] *= dsec;
                    }
                    for r in 0..ord {
                        c[n + r] = csec[r];
                    }
                    d *= dsec;
                    n += ord;
                }
                // The overall gain num[nn]/den[nd] was folded into the first section's input via `d`
                // (initially the gain); every later coupling carries it through `c`.
            }
        }
        Ok(Self {
            num,
            den,
            a,
            b,
            c,
            d,
            p: M4::zeros(),
            q: V4::zeros(),
            dt_design: f64::NAN,
            x: V4::zeros(),
            e_prev: 0.0,
            started: false,
        })
    }

    /// The continuous frequency response N(jω)/D(jω) from the stored coefficients (ω in rad/s).
    pub fn continuous_response(&self, omega: f64) -> Complex<f64> {
        let s = Complex::new(0.0, omega);
        polyval(&self.num, s) / polyval(&self.den, s)
    }

    /// The continuous response of the realised state space, C(jωI − A)⁻¹B + D (equals
    /// [`Self::continuous_response`] if the factorisation is right).
    pub fn realised_response(&self, omega: f64) -> Option<Complex<f64>> {
        let s = Complex::new(0.0, omega);
        let m =
            SMatrix::<Complex<f64>, 4, 4>::identity() * s - self.a.map(|x| Complex::new(x, 0.0));
        let xb = m.lu().solve(&self.b.map(|x| Complex::new(x, 0.0)))?;
        Some(self.c.map(|x| Complex::new(x, 0.0)).dot(&xb) + self.d)
    }

    /// The frequency response of the filter discretised at `dt` (s), evaluated at z = e^{jωdt}.
    pub fn discrete_response(&self, omega: f64, dt: f64) -> Option<Complex<f64>> {
        let (p, q) = Self::discretise(&self.a, &self.b, dt)?;
        let z = Complex::new(0.0, omega * dt).exp();
        let cplx = |m: &M4| m.map(|x| Complex::new(x, 0.0));
        let m = SMatrix::<Complex<f64>, 4, 4>::identity() * (z - 1.0) - cplx(&p);
        let xq = m
            .lu()
            .solve(&(q.map(|x| Complex::new(x, 0.0)) * (z + 1.0)))?;
        Some(self.c.map(|x| Complex::new(x, 0.0)).dot(&xq) + self.d)
    }

    fn discretise(a: &M4, b: &V4, dt: f64) -> Option<(M4, V4)> {
        if !(dt.is_finite() && dt > 0.0) {
            return None;
        }
        let m = (M4::identity() - a * (0.5 * dt)).try_inverse()?;
        Some((m * a * dt, m * b * (0.5 * dt)))
    }

    /// One sample: the error `e` (V-scaled input units, here m) at this instant; returns the
    /// output. A non-positive or non-finite `dt`, or a `dt` at which Tustin's map is singular
    /// (a controller pole at s = 2/dt), leaves the state untouched.
    pub fn step(&mut self, dt: f64, e: f64) -> f64 {
        if !self.started {
            self.started = true;
            self.e_prev = e;
            return self.c.dot(&self.x) + self.d * e;
        }
        if dt != self.dt_design {
            if let Some((p, q)) = Self::discretise(&self.a, &self.b, dt) {
                self.p = p;
                self.q = q;
                self.dt_design = dt;
            }
        }
        if dt == self.dt_design {
            let dx = self.p * self.x + self.q * (self.e_prev + e);
            self.x += dx;
            self.e_prev = e;
        }
        self.c.dot(&self.x) + self.d * e
    }

    /// Returns the state to zero (the first sample after a reset outputs D·e).
    pub fn reset(&mut self) {
        self.x = V4::zeros();
        self.e_prev = 0.0;
        self.started = false;
    }
}

impl VisitState for HinfFilter {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        for k in 0..4 {
            v.real(&mut self.x[k]);
        }
        v.real(&mut self.e_prev);
        self.started.visit_state(v);
    }
}

/// The robust H∞ controller of eq. (50): one [`HinfFilter`] per actuator acting on the tracking
/// error, output saturated at ±u_max. No disturbance observer: d̂ = 0.
#[derive(Clone, Debug)]
pub struct RobustHinf {
    gains: HinfGains,
    filters: [HinfFilter; 2],
    u_max: f64,
}

impl RobustHinf {
    /// Builds the controller; `u_max` (V) is the saturation limit. Err on unusable coefficients.
    pub fn new(gains: HinfGains, u_max: f64) -> Result<Self, String> {
        if !(u_max.is_finite() && u_max > 0.0) {
            return Err(format!("u_max must be > 0, got {u_max}"));
        }
        gains.validate()?;
        let (num, den) = gains.continuous_polynomials();
        let f = HinfFilter::from_transfer_function(num, den)?;
        Ok(Self {
            gains,
            filters: [f.clone(), f],
            u_max,
        })
    }

    /// The coefficients in use.
    pub fn gains(&self) -> &HinfGains {
        &self.gains
    }

    /// The per-actuator filter (identical for both; for inspection and tests).
    pub fn filter(&self) -> &HinfFilter {
        &self.filters[0]
    }
}

impl Controller for RobustHinf {
    fn step(&mut self, dt: f64, meas: &Measurement, demand: &Demand) -> ControlOutput {
        let mut out = ControlOutput::default();
        for i in 0..2 {
            let e = demand.position[i] - meas.position[i];
            let u = self.filters[i].step(dt, e);
            let (u, sat) = saturate(u, self.u_max);
            out.voltage[i] = u;
            out.saturated[i] = sat;
        }
        out.disturbance_estimate = Vec2::zeros();
        out
    }

    fn reset(&mut self) {
        for f in self.filters.iter_mut() {
            f.reset();
        }
    }
}

impl VisitState for RobustHinf {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        for f in self.filters.iter_mut() {
            f.visit_state(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::{restore_state, save_state};

    #[test]
    fn realisation_matches_transfer_function() {
        for g in [HinfGains::default(), HinfGains::as_printed()] {
            let (n, d) = g.continuous_polynomials();
            let f = HinfFilter::from_transfer_function(n, d).unwrap();
            for &w in &[1e-3, 0.03, 0.3, 3.0, 30.0, 300.0, 3000.0] {
                let h0 = f.continuous_response(w);
                let h1 = f.realised_response(w).unwrap();
                assert!((h0 - h1).norm() <= 1e-9 * h0.norm(), "w={w}: {h0} vs {h1}");
            }
        }
    }

    #[test]
    fn lower_orders_and_improper_rejected() {
        // First order 2/(s+3).
        let f = HinfFilter::from_transfer_function(
            [2.0, 0.0, 0.0, 0.0, 0.0],
            [3.0, 1.0, 0.0, 0.0, 0.0],
        )
        .unwrap();
        let h = f.realised_response(1.0).unwrap();
        let want = Complex::new(2.0, 0.0) / Complex::new(3.0, 1.0);
        assert!((h - want).norm() < 1e-12);
        // Third order with a real zero.
        let num = [1.0, 2.0, 0.0, 0.0, 0.0];
        let den = [6.0, 11.0, 6.0, 1.0, 0.0];
        let f = HinfFilter::from_transfer_function(num, den).unwrap();
        for &w in &[0.1, 1.0, 10.0] {
            assert!((f.realised_response(w).unwrap() - f.continuous_response(w)).norm() < 1e-12);
        }
        assert!(HinfFilter::from_transfer_function(
            [0.0, 0.0, 1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0, 0.0, 0.0]
        )
        .is_err());
        assert!(HinfFilter::from_transfer_function([1.0; 5], [0.0; 5]).is_err());
        let g = HinfGains {
            error_unit: 0.0,
            ..Default::default()
        };
        assert!(RobustHinf::new(g, 10.0).is_err());
    }

    #[test]
    fn state_round_trip_and_reset() {
        let mut c = RobustHinf::new(HinfGains::default(), 10.0).unwrap();
        let mut m = Measurement::default();
        let d = Demand {
            position: Vec2::new(1e-3, -2e-3),
            ..Default::default()
        };
        for _ in 0..100 {
            c.step(1e-4, &m, &d);
        }
        let s = save_state(&mut c);
        assert_eq!(s.len(), 12);
        let mut c2 = RobustHinf::new(HinfGains::default(), 10.0).unwrap();
        restore_state(&mut c2, &s).unwrap();
        m.position = Vec2::new(1e-4, 0.0);
        let a = c.step(1e-4, &m, &d);
        let b = c2.step(1e-4, &m, &d);
        assert_eq!(a, b);
        c.reset();
        assert!(save_state(&mut c).iter().all(|&x| x == 0.0));
    }
}

//! Signal types shared by the plant, the controllers and the FMU wrappers. All SI.
//!
//! Positions are cylinder rod positions measured from mid-stroke (m); the paper's demands span
//! ±Lmax/2 = ±29 mm.

use nalgebra::SVector;

/// A pair of values, one per actuator (index 0: shoulder cylinder, index 1: elbow cylinder).
pub type Vec2 = SVector<f64, 2>;

/// What a controller may see of the plant at a sample instant (SI units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement {
    /// Cylinder position y_i from mid-stroke (m) — state x_i1 of eq. (1).
    pub position: Vec2,
    /// Cylinder velocity v_i (m/s) — state x_i2.
    pub velocity: Vec2,
    /// Load pressure p_L,i (Pa) — state x_i3.
    pub load_pressure: Vec2,
    /// Servo-valve spool position x_v,i (m) — state x_i4.
    pub spool_position: Vec2,
}

/// A position demand with its first two time derivatives (SI units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Demand {
    /// y_i,d (m).
    pub position: Vec2,
    /// ẏ_i,d (m/s).
    pub velocity: Vec2,
    /// ÿ_i,d (m/s²).
    pub acceleration: Vec2,
}

/// The paper's two sinusoidal demand cases (Section 4.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DemandCase {
    /// Case 1: y1d = 0.5·Lmax·sin(0.5πt), y2d = 0.5·Lmax·sin(πt).
    Case1,
    /// Case 2: y1d = 0.5·Lmax·sin(1.6πt), y2d = 0.5·Lmax·sin(2πt).
    Case2,
}

impl DemandCase {
    /// Angular frequencies (rad/s) of the two demands.
    pub fn omega(self) -> Vec2 {
        use std::f64::consts::PI;
        match self {
            DemandCase::Case1 => Vec2::new(0.5 * PI, PI),
            DemandCase::Case2 => Vec2::new(1.6 * PI, 2.0 * PI),
        }
    }

    /// The demand and its analytic derivatives at time `t` (s) for a stroke `l_max` (m).
    pub fn demand(self, t: f64, l_max: f64) -> Demand {
        let w = self.omega();
        let a = 0.5 * l_max;
        let mut d = Demand::default();
        for i in 0..2 {
            let (s, c) = (w[i] * t).sin_cos();
            d.position[i] = a * s;
            d.velocity[i] = a * w[i] * c;
            d.acceleration[i] = -a * w[i] * w[i] * s;
        }
        d
    }

    /// Short name used in tables and file names ("case1", "case2").
    pub fn name(self) -> &'static str {
        match self {
            DemandCase::Case1 => "case1",
            DemandCase::Case2 => "case2",
        }
    }
}

/// The visitor over a component's dynamic state, defined by the FMI layer (which saves and
/// restores FMU states through it); the library's components implement [`VisitState`] with it.
pub use eha_fmi2::StateVisitor;

/// Components whose dynamic state can be saved and restored through a [`StateVisitor`].
pub trait VisitState {
    /// Visit every dynamic state, in a fixed order.
    fn visit_state(&mut self, v: &mut dyn StateVisitor);
}

impl VisitState for Vec2 {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        v.real(&mut self[0]);
        v.real(&mut self[1]);
    }
}

/// A flag of the dynamic state (such as "the first sample has been taken") is visited as one Real,
/// 0 or 1; restoring reads anything above 0.5 as set. The one way every component stores and
/// visits such a flag.
impl VisitState for bool {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        let mut x = if *self { 1.0 } else { 0.0 };
        v.real(&mut x);
        *self = x > 0.5;
    }
}

/// Whether every dynamic state of `component` is finite (a read-only visit, allocation-free).
pub fn state_is_finite<T: VisitState + ?Sized>(component: &mut T) -> bool {
    struct Finite(bool);
    impl StateVisitor for Finite {
        fn real(&mut self, x: &mut f64) {
            self.0 &= x.is_finite();
        }
    }
    let mut check = Finite(true);
    component.visit_state(&mut check);
    check.0
}

/// The dynamic state of `component` as a flat list, in visit order (tests, debugging, tools).
pub fn save_state<T: VisitState + ?Sized>(component: &mut T) -> Vec<f64> {
    struct Save(Vec<f64>);
    impl StateVisitor for Save {
        fn real(&mut self, x: &mut f64) {
            self.0.push(*x);
        }
    }
    let mut save = Save(Vec::new());
    component.visit_state(&mut save);
    save.0
}

/// Restores a state saved by [`save_state`]. Err if `values` does not have exactly the number of
/// states `component` visits (the component is then partly overwritten; restore a valid state).
pub fn restore_state<T: VisitState + ?Sized>(
    component: &mut T,
    values: &[f64],
) -> Result<(), String> {
    struct Load<'a>(&'a [f64], usize);
    impl StateVisitor for Load<'_> {
        fn real(&mut self, x: &mut f64) {
            if let Some(v) = self.0.get(self.1) {
                *x = *v;
            }
            self.1 += 1;
        }
    }
    let mut load = Load(values, 0);
    component.visit_state(&mut load);
    if load.1 == values.len() {
        Ok(())
    } else {
        Err(format!(
            "state has {} values, the component visits {}",
            values.len(),
            load.1
        ))
    }
}

/// One scalar tunable of a configuration struct, described once so that an FMU's variable table
/// (and from it the modelDescription.xml) is generated rather than written by hand.
///
/// `get`/`set` are plain function pointers: no allocation, no dynamic dispatch beyond a call.
pub struct ParamSpec<C> {
    /// Variable name at the FMU interface (a public contract: scripts bind to it).
    pub name: &'static str,
    /// SI unit string as declared in the modelDescription's UnitDefinitions ("" for none).
    pub unit: &'static str,
    /// One-line meaning, with the paper's symbol and equation number.
    pub description: &'static str,
    /// Inclusive lower bound of legal values.
    pub min: f64,
    /// Inclusive upper bound of legal values.
    pub max: f64,
    /// Reads the value from the configuration.
    pub get: fn(&C) -> f64,
    /// Writes the value into the configuration (bounds are checked by the caller).
    pub set: fn(&mut C, f64),
}

/// One [`ParamSpec`] of configuration type `$config` for the field at `c.$path`, with the range
/// `(min, max)`. The shared catalogues (`params::hydraulic_parameters!`, `params::arm_parameter!`,
/// `params::rod_mass_parameter!`, `arm_model::geometry::mount_parameter!`) are written with it, so
/// that the plant's and the controller's tables name, describe and bound a quantity the same way.
macro_rules! param_spec {
    ($config:ty, [$($path:tt)+], $name:expr, $unit:expr, $desc:expr, $range:expr) => {
        $crate::types::ParamSpec::<$config> {
            name: $name,
            unit: $unit,
            description: $desc,
            min: $range.0,
            max: $range.1,
            get: |c: &$config| c.$($path)+,
            set: |c: &mut $config, v: f64| c.$($path)+ = v,
        }
    };
}
pub(crate) use param_spec;

impl<C> Clone for ParamSpec<C> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<C> Copy for ParamSpec<C> {}

/// Number of elements in `lists`, the length of [`flatten`]'s array: a table is written as
/// lists (a `tunables!` struct's fields, the rows of shared catalogues such as
/// `params::hydraulic_parameters!`) and no count is kept by hand.
pub const fn flat_len<T>(lists: &[&[T]]) -> usize {
    let mut n = 0;
    let mut l = 0;
    while l < lists.len() {
        n += lists[l].len();
        l += 1;
    }
    n
}

/// The elements of `lists` in order, as one array (`N` must be [`flat_len`]`(lists)`; `fill`
/// is overwritten).
pub const fn flatten<T: Copy, const N: usize>(lists: &[&[T]], fill: T) -> [T; N] {
    assert!(N == flat_len(lists), "N must be flat_len(lists)");
    let mut out = [fill; N];
    let (mut i, mut l) = (0, 0);
    while l < lists.len() {
        let mut j = 0;
        while j < lists[l].len() {
            out[i] = lists[l][j];
            i += 1;
            j += 1;
        }
        l += 1;
    }
    out
}

/// The first element of `lists` (a compile-time error if there is none): the `fill` of
/// [`flatten`] for a table of parameters.
pub const fn first_of<T: Copy>(lists: &[&[T]]) -> T {
    let mut l = 0;
    while lists[l].is_empty() {
        l += 1;
    }
    lists[l][0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn case_derivatives_match_finite_differences() {
        let h = 1e-6;
        for case in [DemandCase::Case1, DemandCase::Case2] {
            for &t in &[0.1, 0.77, 3.3] {
                let d0 = case.demand(t - h, crate::params::table1::STROKE);
                let d1 = case.demand(t, crate::params::table1::STROKE);
                let d2 = case.demand(t + h, crate::params::table1::STROKE);
                let v = (d2.position - d0.position) / (2.0 * h);
                let a = (d2.velocity - d0.velocity) / (2.0 * h);
                assert!((v - d1.velocity).norm() < 1e-6);
                assert!((a - d1.acceleration).norm() < 1e-4);
            }
        }
    }

    #[test]
    fn restore_state_checks_the_length() {
        let mut v = Vec2::new(1.0, 2.0);
        let saved = save_state(&mut v);
        assert_eq!(saved, vec![1.0, 2.0]);
        let mut w = Vec2::zeros();
        restore_state(&mut w, &saved).unwrap();
        assert_eq!(w, v);
        assert!(restore_state(&mut w, &[1.0]).is_err());
        assert!(restore_state(&mut w, &[1.0, 2.0, 3.0]).is_err());
    }

    #[test]
    fn a_flag_is_one_real_zero_or_one() {
        for flag in [false, true] {
            let mut f = flag;
            let saved = save_state(&mut f);
            assert_eq!(saved, vec![if flag { 1.0 } else { 0.0 }]);
            let mut g = !flag;
            restore_state(&mut g, &saved).unwrap();
            assert_eq!(g, flag);
        }
    }
}

//! The oracle: the rules every answer of the FMU is checked against (legal statuses, finite
//! and in-range values, the logger's messages, FMU states that restore bit for bit), and the
//! failure a broken rule produces.

use crate::calls::{Guid, Name};
use crate::executor::{st_ok, Exec, Instance};
use crate::PROBE_H;
use eha::fmi2::types::*;
use eha::fmi2::xml::LOG_CATEGORIES;
use eha::fmi2::VarType;

/// Which rule a sequence broke (a minimised sequence must break the same one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub(crate) enum Rule {
    IllegalStatus = 1,
    NonFiniteOk = 2,
    ValueOutOfRange = 3,
    DiscardedOutputs = 4,
    StateRestore = 5,
    Logger = 6,
    Instantiate = 7,
    NullComponent = 8,
    Platform = 9,
}

impl Rule {
    pub(crate) fn from_u32(x: u32) -> Option<Rule> {
        use Rule::*;
        [
            IllegalStatus,
            NonFiniteOk,
            ValueOutOfRange,
            DiscardedOutputs,
            StateRestore,
            Logger,
            Instantiate,
            NullComponent,
            Platform,
        ]
        .into_iter()
        .find(|r| *r as u32 == x)
    }
}

pub(crate) struct Fail {
    pub(crate) rule: Rule,
    pub(crate) msg: String,
}

pub(crate) fn fail<T>(rule: Rule, msg: String) -> Result<T, Fail> {
    Err(Fail { rule, msg })
}

impl<'t> Exec<'t> {
    pub(crate) fn status(&self, what: &str, s: fmi2Status) -> Result<fmi2Status, Fail> {
        if s > fmi2Pending {
            return fail(
                Rule::IllegalStatus,
                format!("{what} answered {s}, not one of the six fmi2Status values"),
            );
        }
        Ok(s)
    }

    /// Checks the messages an instance logged since the last check.
    pub(crate) fn check_log(inst: &mut Instance) -> Result<(), Fail> {
        let entries = inst.sink.0.borrow();
        for e in &entries[inst.seen..] {
            if e.status > fmi2Pending {
                return fail(
                    Rule::Logger,
                    format!("logger called with status {}: {:?}", e.status, e.message),
                );
            }
            if !LOG_CATEGORIES.iter().any(|c| c.0 == e.category) {
                return fail(
                    Rule::Logger,
                    format!(
                        "logger called with undeclared category {:?}: {:?}",
                        e.category, e.message
                    ),
                );
            }
            for (ch, rule) in [
                ("%", "printf-like logger: a literal '%' is written \"%%\""),
                ("#", "FMI 2.0 §2.1.5: a literal '#' is written \"##\""),
            ] {
                if e.message.replace(&ch.repeat(2), "").contains(ch) {
                    return fail(
                        Rule::Logger,
                        format!(
                            "unescaped '{ch}' in a logged message ({rule}): {:?}",
                            e.message
                        ),
                    );
                }
            }
        }
        drop(entries);
        inst.seen = inst.sink.0.borrow().len();
        Ok(())
    }

    pub(crate) fn recent_messages(inst: &Instance) -> String {
        let e = inst.sink.0.borrow();
        let from = e.len().saturating_sub(4);
        e[from..]
            .iter()
            .map(|e| format!("\n      [{}] {}", e.status, e.message))
            .collect()
    }

    /// fmi2GetReal with the checks; `None` when the call did not answer fmi2OK.
    pub(crate) fn get_real(
        &self,
        c: fmi2Component,
        vrs: &[u32],
    ) -> Result<(fmi2Status, Vec<f64>), Fail> {
        let mut out = vec![f64::from_bits(0x7ff4_dead_beef_0000); vrs.len()];
        // SAFETY: arrays of vrs.len() elements.
        let s = unsafe { (self.t.api.get_real)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        let s = self.status("fmi2GetReal", s)?;
        if st_ok(s) {
            for (&vr, &x) in vrs.iter().zip(&out) {
                if !x.is_finite() {
                    return fail(
                        Rule::NonFiniteOk,
                        format!("fmi2GetReal answered fmi2OK with {} = {x}", self.t.name(vr)),
                    );
                }
            }
        }
        Ok((s, out))
    }

    pub(crate) fn get_integer(
        &self,
        c: fmi2Component,
        vrs: &[u32],
    ) -> Result<(fmi2Status, Vec<i32>), Fail> {
        let mut out = vec![i32::MIN; vrs.len()];
        // SAFETY: arrays of vrs.len() elements.
        let s = unsafe { (self.t.api.get_integer)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        let s = self.status("fmi2GetInteger", s)?;
        if st_ok(s) {
            for (&vr, &x) in vrs.iter().zip(&out) {
                if !self.t.integer_legal(vr, x) {
                    return fail(Rule::ValueOutOfRange, format!("fmi2GetInteger answered fmi2OK with {} = {x}, outside its declared range", self.t.name(vr)));
                }
            }
        }
        Ok((s, out))
    }

    pub(crate) fn real_status(&self, c: fmi2Component) -> Result<(fmi2Status, f64), Fail> {
        let mut x = f64::NAN;
        // SAFETY: valid out pointer.
        let s = self.status("fmi2GetRealStatus", unsafe {
            (self.t.api.real_status)(c, fmi2LastSuccessfulTime, &mut x)
        })?;
        if st_ok(s) && !x.is_finite() {
            return fail(
                Rule::NonFiniteOk,
                format!("fmi2GetRealStatus(fmi2LastSuccessfulTime) answered fmi2OK with {x}"),
            );
        }
        Ok((s, x))
    }

    /// Deterministic probe inputs for the k-th verification step.
    pub(crate) fn probe_inputs(&self, k: usize) -> Vec<f64> {
        self.t
            .inputs
            .iter()
            .enumerate()
            .map(|(i, &vr)| {
                let unit = match self.t.vars[&vr].ty {
                    VarType::Real { unit, .. } => unit,
                    _ => "",
                };
                let scale = match unit {
                    "Pa" => 1e5,
                    "V" => 1.0,
                    "m/s2" => 0.1,
                    "m/s" => 1e-3,
                    _ => 1e-3,
                };
                scale * (0.3 * (i as f64) + k as f64).sin()
            })
            .collect()
    }

    /// Everything observable: every variable's value and the next three steps (statuses and
    /// output bits). May move the instance anywhere (the caller restores it).
    pub(crate) fn observe(&self, c: fmi2Component, t0: f64) -> Result<Vec<u64>, Fail> {
        let mut o = Vec::new();
        let (s, x) = self.get_real(c, &self.t.reals)?;
        o.push(s as u64);
        if st_ok(s) {
            o.extend(x.iter().map(|v| v.to_bits()));
        }
        let (s, x) = self.get_integer(c, &self.t.integers)?;
        o.push(s as u64);
        if st_ok(s) {
            o.extend(x.iter().map(|&v| v as u64));
        }
        for k in 0..3 {
            let u = self.probe_inputs(k);
            // SAFETY: arrays of matching length.
            let s =
                unsafe { (self.t.api.set_real)(c, self.t.inputs.as_ptr(), u.len(), u.as_ptr()) };
            o.push(self.status("fmi2SetReal", s)? as u64);
            // SAFETY: valid component.
            let s = unsafe { (self.t.api.do_step)(c, t0 + k as f64 * PROBE_H, PROBE_H, fmi2False) };
            o.push(self.status("fmi2DoStep", s)? as u64);
            let (s, x) = self.get_real(c, &self.t.outputs)?;
            o.push(s as u64);
            if st_ok(s) {
                o.extend(x.iter().map(|v| v.to_bits()));
            }
        }
        let (s, x) = self.real_status(c)?;
        o.push(s as u64);
        if st_ok(s) {
            o.push(x.to_bits());
        }
        Ok(o)
    }

    pub(crate) fn serialize(
        &self,
        c: fmi2Component,
        h: fmi2FMUstate,
    ) -> Result<(fmi2Status, Vec<u8>), Fail> {
        let mut n = 0usize;
        // SAFETY: valid pointers.
        let s = self.status("fmi2SerializedFMUstateSize", unsafe {
            (self.t.api.state_size)(c, h, &mut n)
        })?;
        if !st_ok(s) {
            return Ok((s, Vec::new()));
        }
        let mut buf = vec![0u8; n];
        // SAFETY: buffer of n bytes.
        let s = self.status("fmi2SerializeFMUstate", unsafe {
            (self.t.api.serialize)(c, h, buf.as_mut_ptr() as *mut fmi2Byte, n)
        })?;
        Ok((s, buf))
    }

    pub(crate) fn deserialize(
        &self,
        c: fmi2Component,
        bytes: &[u8],
        into: fmi2FMUstate,
    ) -> Result<(fmi2Status, fmi2FMUstate), Fail> {
        let mut h = into;
        // SAFETY: buffer of bytes.len() bytes, valid out pointer.
        let s = self.status("fmi2DeSerializeFMUstate", unsafe {
            (self.t.api.deserialize)(c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut h)
        })?;
        Ok((s, h))
    }

    /// The round trips every FMU state must survive (see the module docs). The reference is the
    /// instance as it is (`live`: the state was just taken from it) or as the state first sets
    /// it. Leaves the instance in `slot` restored to the state.
    pub(crate) fn verify_state(
        &self,
        slot: usize,
        handle: fmi2FMUstate,
        t0: f64,
        live: bool,
    ) -> Result<(), Fail> {
        let c = self.slots[slot].as_ref().map(|i| i.c).unwrap();
        let api = &self.t.api;
        let restore = |what: &str, inst: fmi2Component, h: fmi2FMUstate| -> Result<(), Fail> {
            // SAFETY: a live state of `inst`.
            let s = self.status("fmi2SetFMUstate", unsafe { (api.set_state)(inst, h) })?;
            if !st_ok(s) {
                return fail(
                    Rule::StateRestore,
                    format!("fmi2SetFMUstate of {what} answered {s}"),
                );
            }
            Ok(())
        };
        let compare = |what: &str, a: &[u64], b: &[u64]| -> Result<(), Fail> {
            if a != b {
                let i = a
                    .iter()
                    .zip(b)
                    .position(|(x, y)| x != y)
                    .unwrap_or(a.len().min(b.len()));
                return fail(Rule::StateRestore, format!("{what} does not reproduce the state: observations differ at entry {i} of {}/{}", a.len(), b.len()));
            }
            Ok(())
        };
        if !live {
            restore("a state this instance deserialized", c, handle)?;
        }
        let reference = self.observe(c, t0)?;
        restore("a state this instance handed out", c, handle)?;
        compare("fmi2SetFMUstate", &reference, &self.observe(c, t0)?)?;
        let (s, bytes) = self.serialize(c, handle)?;
        if !st_ok(s) {
            return fail(
                Rule::StateRestore,
                format!(
                    "fmi2SerializeFMUstate of a live state answered {s}{}",
                    Self::recent_messages(self.slots[slot].as_ref().unwrap())
                ),
            );
        }
        let (s, h2) = self.deserialize(c, &bytes, std::ptr::null_mut())?;
        if !st_ok(s) {
            return fail(Rule::StateRestore, format!("the instance refuses its own serialized state: fmi2DeSerializeFMUstate answered {s}{}", Self::recent_messages(self.slots[slot].as_ref().unwrap())));
        }
        restore("a deserialized state", c, h2)?;
        compare(
            "serialize + deserialize in the same instance",
            &reference,
            &self.observe(c, t0)?,
        )?;
        let mut h2m = h2;
        // SAFETY: a live state of c.
        self.status("fmi2FreeFMUstate", unsafe { (api.free_state)(c, &mut h2m) })?;
        let mut fresh = self
            .instantiate(Name::Plain, Guid::Right, fmi2CoSimulation, false, false)
            .ok_or_else(|| Fail {
                rule: Rule::Instantiate,
                msg: "fmi2Instantiate with legal arguments answered NULL".into(),
            })?;
        let result = (|| {
            let (s, h3) = self.deserialize(fresh.c, &bytes, std::ptr::null_mut())?;
            if !st_ok(s) {
                return fail(Rule::StateRestore, format!("a fresh instance refuses the serialized state: fmi2DeSerializeFMUstate answered {s}{}", Self::recent_messages(&fresh)));
            }
            restore("a deserialized state in a fresh instance", fresh.c, h3)?;
            compare(
                "deserialize in a fresh instance",
                &reference,
                &self.observe(fresh.c, t0)?,
            )
        })();
        Self::check_log(&mut fresh)?;
        // SAFETY: a live instance, freed once.
        unsafe { (api.free_instance)(fresh.c) };
        result?;
        restore("the verified state", c, handle)
    }
}

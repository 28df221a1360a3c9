//! `EhaDemand`: the position demand of the two cylinders as an FMI 2.0 Co-Simulation model, so
//! that a system of FMUs (the SSP `EhaArmClosedLoop`) runs on its own in any tool.
//!
//! `source` selects the paper's case 1 or case 2 (Section 4.2, analytic derivatives, stroke
//! `stroke`) or the table `resources/demand.csv` shipped in the FMU (`time, y1_ref, y2_ref` in
//! s and m, linearly interpolated: velocity = slope, acceleration = 0; see
//! [`crate::demand_table`]). The outputs at a communication point t describe the demand at t:
//! before the first `fmi2DoStep` at the start time, after `fmi2DoStep(t, h)` at t + h. They
//! depend on no input (the FMU has none), so a master may read them before stepping anything.

use std::path::PathBuf;

use super::table::{model_info, output, with_real_types};
use crate::demand_table::DemandTable;
use crate::enumeration::fmi_enumeration;
use crate::fmi2::{
    positions, positions_len, Access, Dependencies, Model, ModelInfo, TypeDefinition, VarType,
    Variability, Variable, VariableTable,
};
use crate::types::{Demand, DemandCase, StateVisitor};

fmi_enumeration! {
    /// Where the demand comes from (FMU parameter `source`).
    pub enum DemandSource("where the demand comes from") {
        /// The paper's case 1 ([`DemandCase::Case1`]).
        Case1 = 1, "case1": "the paper's case 1: y1 = L/2 sin(0.5 pi t), y2 = L/2 sin(pi t)",
        /// The paper's case 2 ([`DemandCase::Case2`]).
        Case2 = 2, "case2": "the paper's case 2: y1 = L/2 sin(1.6 pi t), y2 = L/2 sin(2 pi t)",
        /// The table [`TABLE_FILE`] of the FMU's resources, linearly interpolated.
        Table = 3, "table": "the table resources/demand.csv (time, y1_ref, y2_ref), linearly interpolated",
    }
}

/// The `source` codes.
const CASE1: i32 = DemandSource::Case1 as i32;
const CASE2: i32 = DemandSource::Case2 as i32;
const TABLE: i32 = DemandSource::Table as i32;

/// The table file inside the FMU's resources folder.
pub const TABLE_FILE: &str = "demand.csv";

static TYPES: [TypeDefinition; 8] = with_real_types([DemandSource::TYPE]);

const C: Variability = Variability::Continuous;
const NO_INPUTS: Dependencies = Dependencies::Only(&[]);

#[rustfmt::skip]
static VARIABLES: [Variable<EhaDemand>; 8] = [
    output(0, "y1_ref", "m", C, "Demanded position of cylinder 1 from mid-stroke (m)", NO_INPUTS, |m| m.out.position[0]),
    output(1, "y2_ref", "m", C, "Demanded position of cylinder 2 from mid-stroke (m)", NO_INPUTS, |m| m.out.position[1]),
    output(2, "y1_ref_der", "m/s", C, "Demanded velocity of cylinder 1 (m/s)", NO_INPUTS, |m| m.out.velocity[0]),
    output(3, "y2_ref_der", "m/s", C, "Demanded velocity of cylinder 2 (m/s)", NO_INPUTS, |m| m.out.velocity[1]),
    output(4, "y1_ref_der2", "m/s2", C, "Demanded acceleration of cylinder 1 (m/s2)", NO_INPUTS, |m| m.out.acceleration[0]),
    output(5, "y2_ref_der2", "m/s2", C, "Demanded acceleration of cylinder 2 (m/s2)", NO_INPUTS, |m| m.out.acceleration[1]),
    Variable::parameter(6, "source", VarType::Enumeration("DemandSource"),
        "Demand: 1 case1, 2 case2 (the paper's sinusoids, Section 4.2), 3 table (resources/demand.csv)",
        Access::Integer { get: |m| m.source, set: Some(EhaDemand::set_source) }),
    Variable::parameter(7, "stroke", VarType::real_in("m", 1e-3, 1.0),
        "Stroke L_max of the paper's cases: the sinusoids' peak-to-peak amplitude (m; Table 1: 0.058)",
        Access::Real { get: |m| m.stroke, set: Some(EhaDemand::set_stroke) }),
];
static POSITIONS: [u16; positions_len(&VARIABLES)] = positions(&VARIABLES);
static VARIABLE_TABLE: VariableTable<EhaDemand> = VariableTable::new(&VARIABLES, &POSITIONS);

/// The demand FMU model. See the module docs.
#[derive(Clone, Debug)]
pub struct EhaDemand {
    source: i32,
    stroke: f64,
    /// The resources folder given to fmi2Instantiate, if any.
    resources: Option<PathBuf>,
    /// Loaded at initialisation when `source = table`.
    table: Option<DemandTable>,
    /// Time of the outputs (s).
    time: f64,
    out: Demand,
}

impl EhaDemand {
    fn demand_at(&self, t: f64) -> Demand {
        match (self.source, &self.table) {
            (CASE2, _) => DemandCase::Case2.demand(t, self.stroke),
            (TABLE, Some(table)) => table.at(t),
            _ => DemandCase::Case1.demand(t, self.stroke),
        }
    }

    /// The outputs always describe the demand of the current parameters: a state saved right
    /// after a parameter change restores to the same outputs (the state holds only the time).
    fn set_source(&mut self, source: i32) -> Result<(), String> {
        let previous = self.source;
        self.source = source;
        if let Err(e) = self.load_table() {
            self.source = previous;
            return Err(e);
        }
        self.out = self.demand_at(self.time);
        Ok(())
    }

    fn set_stroke(&mut self, stroke: f64) {
        self.stroke = stroke;
        self.out = self.demand_at(self.time);
    }

    fn load_table(&mut self) -> Result<(), String> {
        if self.source != TABLE {
            self.table = None;
            return Ok(());
        }
        if self.table.is_some() {
            return Ok(());
        }
        let dir = self.resources.as_ref().ok_or(
            "source = table needs the FMU's resources folder, but fmi2Instantiate got no usable fmuResourceLocation",
        )?;
        let path = dir.join(TABLE_FILE);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        self.table =
            Some(DemandTable::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?);
        Ok(())
    }
}

impl Model for EhaDemand {
    fn info() -> ModelInfo {
        model_info(
            "EhaDemand",
            "Position demand of the two cylinders: the paper's case 1 or 2 (Guo et al., ISA Transactions 2017, Section 4.2) or a table from the FMU's resources",
        )
    }

    fn variables() -> &'static VariableTable<Self> {
        &VARIABLE_TABLE
    }

    fn type_definitions() -> &'static [TypeDefinition] {
        &TYPES
    }

    fn new() -> Self {
        let mut m = EhaDemand {
            source: CASE1,
            stroke: crate::params::table1::STROKE,
            resources: None,
            table: None,
            time: 0.0,
            out: Demand::default(),
        };
        m.out = m.demand_at(0.0);
        m
    }

    fn set_resources(&mut self, resources: Option<PathBuf>) {
        self.resources = resources;
    }

    fn update_initial_outputs(&mut self) -> Result<(), String> {
        self.load_table()?;
        self.out = self.demand_at(self.time);
        Ok(())
    }

    fn exit_initialization(&mut self, start_time: f64) -> Result<Vec<String>, String> {
        self.load_table()?;
        self.time = start_time;
        self.out = self.demand_at(start_time);
        Ok(Vec::new())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        self.time = t + h;
        self.out = self.demand_at(self.time);
        Ok(())
    }

    fn rebuild(&mut self, _initialized: bool) -> Result<(), String> {
        self.load_table()
    }

    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        v.real(&mut self.time);
        self.out = self.demand_at(self.time);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_valid() {
        crate::fmi2::xml::validate_table::<EhaDemand>().unwrap();
    }

    #[test]
    fn outputs_are_the_demand_at_the_end_of_the_step() {
        let mut m = EhaDemand::new();
        m.exit_initialization(0.0).unwrap();
        m.do_step(0.0, 0.25).unwrap();
        assert_eq!(m.out, DemandCase::Case1.demand(0.25, 0.058));
        m.source = CASE2;
        m.do_step(0.25, 0.25).unwrap();
        assert_eq!(m.out, DemandCase::Case2.demand(0.5, 0.058));
    }

    #[test]
    fn a_parameter_change_shows_in_the_outputs_at_once() {
        let mut m = EhaDemand::new();
        m.time = 0.25;
        m.set_stroke(0.04);
        assert_eq!(m.out, DemandCase::Case1.demand(0.25, 0.04));
        m.set_source(CASE2).unwrap();
        assert_eq!(m.out, DemandCase::Case2.demand(0.25, 0.04));
        let err = m.set_source(TABLE).unwrap_err();
        assert!(err.contains("fmuResourceLocation"), "{err}");
        assert_eq!(m.source, CASE2, "a refused source leaves the previous one");
    }

    #[test]
    fn the_table_comes_from_the_resources_folder() {
        let dir = std::env::temp_dir().join(format!("eha-demand-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join(TABLE_FILE),
            "time,y1_ref,y2_ref\n0,0,0\n1,0.01,-0.01\n",
        )
        .unwrap();
        let mut m = EhaDemand::new();
        m.source = TABLE;
        assert!(m
            .clone()
            .exit_initialization(0.0)
            .unwrap_err()
            .contains("fmuResourceLocation"));
        m.set_resources(Some(dir.clone()));
        m.exit_initialization(0.0).unwrap();
        m.do_step(0.0, 0.5).unwrap();
        assert!((m.out.position[0] - 0.005).abs() < 1e-15);
        assert_eq!(m.out.velocity[1], -0.01);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

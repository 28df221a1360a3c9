//! `EhaArmClosedLoop.ssp` (SSP 1.0): the closed loop as a system, so that an SSP-capable tool
//! (OMSimulator, libcosim, …) runs it without a hand-written master.
//!
//! The archive holds `SystemStructure.ssd` with three components — `demand` (`EhaDemand`),
//! `controller` (`EhaController`), `plant` (`EhaArmPlant`), the FMUs under `resources/` — whose
//! connectors are every input and output of their modelDescriptions (generated from the same
//! variable tables) plus the one Enumeration parameter that selects a configuration; the
//! connections join each output to the inputs of the same name on the other components
//! (plant measurements → controller, controller `u1 u2` → plant, the demand → both). Each of
//! those Enumerations gets one parameter set per item, `resources/<component>_<parameter>_<item>.ssv`
//! (controller presets, plant load models, demand sources: generated from the enumerations, so a
//! new preset gets its set without an edit here); each component binds the set of its start value,
//! and a user rebinds another in the tool.
//!
//! The system carries OMSimulator's annotation with its fixed-step master (OMSimulator refuses a
//! root system without one) and the DefaultExperiment carries OSP's fixed-step algorithm for
//! libcosim; other tools ignore both.

use std::fmt::Write as _;

use eha::fmi2::units;
use eha::fmi2::xml::{base_unit_xml, escape, fmt_real};
use eha::fmi2::{Causality, Model, VarType, Variable};

use crate::archive::Archive;

/// Name of the system and of the archive (`<name>.ssp`).
pub const SYSTEM_NAME: &str = "EhaArmClosedLoop";

/// Communication step of the system's masters (s): the 10 kHz of the validation.
pub const STEP_SIZE: f64 = 1e-4;
/// Stop time of the DefaultExperiment (s): the paper's 10 s runs.
pub const STOP_TIME: f64 = 10.0;

/// One component of the system.
pub struct Component {
    /// Component name in the system.
    pub name: &'static str,
    /// modelIdentifier: the FMU is `resources/<id>.fmu`.
    pub model_identifier: &'static str,
    /// The packaged FMU's bytes.
    pub fmu: Vec<u8>,
    /// Inputs and outputs: (name, causality "input"/"output", unit).
    connectors: Vec<(&'static str, &'static str, &'static str)>,
    /// The Enumeration parameter with one parameter set per item.
    selector: &'static str,
    /// Its items (name, code) and the code of its start value.
    items: Vec<(&'static str, i32)>,
    start: i32,
}

impl Component {
    /// The component `name` of model `M` with its packaged FMU; `selector` must be an
    /// Enumeration parameter of `M`.
    pub fn new<M: Model>(
        name: &'static str,
        fmu: Vec<u8>,
        selector: &'static str,
    ) -> Result<Self, String> {
        let id = M::info().model_identifier;
        let vars = M::variables();
        let connectors = vars
            .iter()
            .filter_map(|v: &Variable<M>| {
                let kind = match v.causality {
                    Causality::Input => "input",
                    Causality::Output => "output",
                    _ => return None,
                };
                match v.ty {
                    VarType::Real { unit, .. } => Some((v.name, kind, unit)),
                    _ => None,
                }
            })
            .collect();
        let sel = vars
            .by_name(selector)
            .ok_or_else(|| format!("{id} has no parameter '{selector}'"))?;
        let VarType::Enumeration(type_name) = sel.ty else {
            return Err(format!("{id}.{selector} is not an Enumeration"));
        };
        let items: Vec<(&'static str, i32)> = sel
            .enumeration_items()
            .iter()
            .map(|i| (i.name, i.value))
            .collect();
        if items.is_empty() {
            return Err(format!("{id}: no Enumeration type {type_name}"));
        }
        let start = sel.get_integer(&M::new());
        if !items.iter().any(|(_, v)| *v == start) {
            return Err(format!("{id}.{selector}: start value {start} is no item"));
        }
        Ok(Component {
            name,
            model_identifier: id,
            fmu,
            connectors,
            selector,
            items,
            start,
        })
    }

    fn set_file(&self, item: &str) -> String {
        format!("resources/{}_{}_{item}.ssv", self.name, self.selector)
    }
}

/// The `.ssv` file of one parameter set: `selector = code`.
fn parameter_set(c: &Component, item: &str, code: i32) -> String {
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <ssv:ParameterSet xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         version=\"1.0\" name=\"{sel}_{item}\">\n  <ssv:Parameters>\n    \
         <ssv:Parameter name=\"{sel}\">\n      <ssv:Integer value=\"{code}\"/>\n    \
         </ssv:Parameter>\n  </ssv:Parameters>\n</ssv:ParameterSet>\n",
        sel = escape(c.selector),
        item = escape(item),
    )
}

/// `SystemStructure.ssd`.
pub fn system_structure(components: &[Component]) -> Result<String, String> {
    let mut s = String::with_capacity(16 * 1024);
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <ssd:SystemStructureDescription \
         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         xmlns:oms=\"https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd\" \
         xmlns:osp=\"https://opensimulationplatform.com/xsd/OspModelDescription\" \
         version=\"1.0\" name=\"{SYSTEM_NAME}\">\n  \
         <ssd:System name=\"{SYSTEM_NAME}\" description=\"Two-actuator electro-hydraulic arm in closed loop: \
         demand, controller (CDOB backstepping and baselines, Guo et al. 2017) and plant\">\n    \
         <ssd:Elements>"
    );
    let mut units_used: Vec<&str> = Vec::new();
    for c in components {
        let _ = writeln!(
            s,
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" \
             source=\"resources/{}.fmu\" implementation=\"CoSimulation\">\n        <ssd:Connectors>",
            escape(c.name),
            escape(c.model_identifier)
        );
        for (name, kind, unit) in &c.connectors {
            let unit_attr = if unit.is_empty() {
                String::new()
            } else {
                if !units_used.contains(unit) {
                    units_used.push(unit);
                }
                format!(" unit=\"{}\"", escape(unit))
            };
            let _ = writeln!(
                s,
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:Real{unit_attr}/></ssd:Connector>",
                escape(name)
            );
        }
        let start_item = c
            .items
            .iter()
            .find(|(_, v)| *v == c.start)
            .map(|(n, _)| *n)
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "          <ssd:Connector name=\"{}\" kind=\"parameter\"><ssc:Integer/></ssd:Connector>\n        \
             </ssd:Connectors>\n        <ssd:ParameterBindings>\n          \
             <ssd:ParameterBinding source=\"{}\"/>\n        </ssd:ParameterBindings>\n      </ssd:Component>",
            escape(c.selector),
            escape(&c.set_file(start_item))
        );
    }
    s.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    let mut fed: Vec<(&str, &str)> = Vec::new();
    for from in components {
        for (out, kind, _) in &from.connectors {
            if *kind != "output" {
                continue;
            }
            for to in components.iter().filter(|t| t.name != from.name) {
                if to
                    .connectors
                    .iter()
                    .any(|(n, k, _)| n == out && *k == "input")
                {
                    if fed.contains(&(to.name, out)) {
                        return Err(format!("{}.{out} would be fed twice", to.name));
                    }
                    fed.push((to.name, out));
                    let _ = writeln!(
                        s,
                        "      <ssd:Connection startElement=\"{}\" startConnector=\"{o}\" \
                         endElement=\"{}\" endConnector=\"{o}\"/>",
                        escape(from.name),
                        escape(to.name),
                        o = escape(out)
                    );
                }
            }
        }
    }
    for c in components {
        for (name, kind, _) in &c.connectors {
            if *kind == "input" && !fed.contains(&(c.name, name)) {
                return Err(format!("{}.{name} is connected to nothing", c.name));
            }
        }
    }
    let step = fmt_real(STEP_SIZE);
    let _ = writeln!(
        s,
        "    </ssd:Connections>\n    <ssd:Annotations>\n      \
         <ssc:Annotation type=\"org.openmodelica\">\n        <oms:Annotations>\n          \
         <oms:SimulationInformation>\n            \
         <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{step}\" absoluteTolerance=\"1e-4\" relativeTolerance=\"1e-4\"/>\n          \
         </oms:SimulationInformation>\n        </oms:Annotations>\n      </ssc:Annotation>\n    \
         </ssd:Annotations>\n  </ssd:System>\n  <ssd:Units>"
    );
    for u in units_used {
        let base = base_unit_xml(&units::parse(u)?).replacen("<BaseUnit", "<ssc:BaseUnit", 1);
        let _ = writeln!(s, "    <ssc:Unit name=\"{}\">{base}</ssc:Unit>", escape(u));
    }
    let _ = writeln!(
        s,
        "  </ssd:Units>\n  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"{}\">\n    \
         <ssd:Annotations>\n      <ssc:Annotation type=\"com.opensimulationplatform\">\n        \
         <osp:Algorithm>\n          <osp:FixedStepAlgorithm baseStepSize=\"{step}\"/>\n        \
         </osp:Algorithm>\n      </ssc:Annotation>\n    </ssd:Annotations>\n  \
         </ssd:DefaultExperiment>\n</ssd:SystemStructureDescription>",
        fmt_real(STOP_TIME)
    );
    Ok(s)
}

/// The whole `.ssp` archive.
pub fn archive(components: &[Component]) -> Result<Archive, String> {
    let mut a = Archive::new();
    a.add_file(
        "SystemStructure.ssd",
        system_structure(components)?.into_bytes(),
    )?;
    for c in components {
        a.add_file(
            &format!("resources/{}.fmu", c.model_identifier),
            c.fmu.clone(),
        )?;
        for (item, code) in &c.items {
            a.add_file(
                &c.set_file(item),
                parameter_set(c, item, *code).into_bytes(),
            )?;
        }
    }
    Ok(a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use eha::fmi2::TypeDefinition;
    use eha::fmu::{EhaArmPlant, EhaController, EhaDemand};

    fn components() -> Vec<Component> {
        vec![
            Component::new::<EhaDemand>("demand", vec![1], "source").unwrap(),
            Component::new::<EhaController>("controller", vec![2], "preset").unwrap(),
            Component::new::<EhaArmPlant>("plant", vec![3], "load_model").unwrap(),
        ]
    }

    #[test]
    fn every_input_is_fed_once_and_the_loop_is_closed() {
        let ssd = system_structure(&components()).unwrap();
        for (from, to, name) in [
            ("plant", "controller", "y1"),
            ("plant", "controller", "xv2"),
            ("controller", "plant", "u1"),
            ("controller", "plant", "u2"),
            ("demand", "controller", "y1_ref_der2"),
            ("demand", "plant", "y2_ref"),
        ] {
            let c = format!(
                "startElement=\"{from}\" startConnector=\"{name}\" endElement=\"{to}\" endConnector=\"{name}\""
            );
            assert!(ssd.contains(&c), "missing {from}.{name} -> {to}.{name}");
        }
        assert!(ssd.contains("<oms:FixedStepMaster"));
    }

    #[test]
    fn one_parameter_set_per_preset_from_the_enumeration() {
        let a = archive(&components()).unwrap();
        let paths: Vec<&str> = a.paths().collect();
        let presets = EhaController::type_definitions()
            .iter()
            .find_map(|t| match t {
                TypeDefinition::Enumeration { name, items, .. } if *name == "Preset" => {
                    Some(*items)
                }
                _ => None,
            })
            .unwrap();
        assert!(presets.len() >= 2);
        for p in presets {
            let f = format!("resources/controller_preset_{}.ssv", p.name);
            assert!(paths.contains(&f.as_str()), "{f} missing: {paths:?}");
        }
        for f in [
            "resources/plant_load_model_coupled.ssv",
            "resources/plant_load_model_paper.ssv",
            "resources/demand_source_case1.ssv",
            "resources/EhaController.fmu",
            "SystemStructure.ssd",
        ] {
            assert!(paths.contains(&f), "{f} missing");
        }
    }
}

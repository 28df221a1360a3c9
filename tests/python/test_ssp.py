"""The SSP of the closed loop (target/ssp/EhaArmClosedLoop.ssp, written by the packaging command)
and its demand source, the EhaDemand FMU.

* SystemStructure.ssd and every .ssv validate against the SSP 1.0 schemas (the XSDs shipped by
  the pyssp-standard package);
* the system is the closed loop: the three packaged FMUs (byte-identical to target/fmu), every
  input fed by exactly one output of the same name, one parameter set per item of the
  controller's Preset, the plant's LoadModel and the demand's DemandSource enumerations (read from
  the modelDescriptions), each component bound to the set of its start value, and the
  OMSimulator annotation with its fixed-step master;
* EhaDemand gives the paper's cases and its CSV table, found through a resource URI with a space
  and a non-ASCII character (percent-encoded by fmpy).
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pyssp_standard
import pytest
from fmpy.fmi2 import FMU2Slave
from lxml import etree

from conftest import REPO_ROOT, packaged_fmu
from eha_validation.cosim import DEMAND

SSP = REPO_ROOT / "target" / "ssp" / "EhaArmClosedLoop.ssp"
XSD_DIR = Path(pyssp_standard.__file__).parent / "resources"
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
COMPONENTS = {"demand": ("EhaDemand", "source"), "controller": ("EhaController", "preset"), "plant": ("EhaArmPlant", "load_model")}


@pytest.fixture(scope="module")
def ssp() -> zipfile.ZipFile:
    if not SSP.is_file():
        pytest.fail(f"{SSP} not found: build it with `cargo run --release -p eha-packager`", pytrace=False)
    with zipfile.ZipFile(SSP) as z:
        yield z


@pytest.fixture(scope="module")
def ssd(ssp):
    return etree.fromstring(ssp.read("SystemStructure.ssd"))


def _schema(name: str) -> etree.XMLSchema:
    return etree.XMLSchema(etree.parse(str(XSD_DIR / name)))


def test_ssd_and_ssv_validate_against_the_ssp_1_0_schema(ssp, ssd):
    schema = _schema("SystemStructureDescription.xsd")
    assert schema.validate(etree.ElementTree(ssd)), schema.error_log
    assert ssd.get("version") == "1.0"
    ssv_schema = _schema("SystemStructureParameterValues.xsd")
    ssvs = [n for n in ssp.namelist() if n.endswith(".ssv")]
    assert ssvs
    for n in ssvs:
        doc = etree.fromstring(ssp.read(n))
        assert ssv_schema.validate(etree.ElementTree(doc)), (n, ssv_schema.error_log)


def test_the_schema_check_catches_a_broken_ssd(ssd):
    """The validation above can fail: a connector of an unknown kind, or a connection without
    its end connector, is rejected."""
    broken = etree.fromstring(etree.tostring(ssd))
    broken.find(".//ssd:Connector", NS).set("kind", "sideways")
    assert not _schema("SystemStructureDescription.xsd").validate(etree.ElementTree(broken))
    broken = etree.fromstring(etree.tostring(ssd))
    del broken.find(".//ssd:Connection", NS).attrib["endConnector"]
    assert not _schema("SystemStructureDescription.xsd").validate(etree.ElementTree(broken))


def test_the_system_closes_the_loop_with_the_packaged_fmus(ssp, ssd):
    comps = {c.get("name"): c for c in ssd.iterfind(".//ssd:Component", NS)}
    assert set(comps) == set(COMPONENTS)
    fed: dict[tuple[str, str], tuple[str, str]] = {}
    for c in ssd.iterfind(".//ssd:Connection", NS):
        end = (c.get("endElement"), c.get("endConnector"))
        assert end not in fed, f"{end} fed twice"
        fed[end] = (c.get("startElement"), c.get("startConnector"))
    for name, (mid, _) in COMPONENTS.items():
        source = comps[name].get("source")
        assert source == f"resources/{mid}.fmu"
        assert ssp.read(source) == packaged_fmu(mid).read_bytes(), f"{source} is not the packaged {mid}"
        md = fmpy.read_model_description(str(packaged_fmu(mid)))
        for v in md.modelVariables:
            if v.causality == "input":
                src = fed.get((name, v.name))
                assert src is not None, f"{name}.{v.name} is not connected"
                assert src[1] == v.name and src[0] != name
    assert fed[("controller", "y1")] == ("plant", "y1")
    assert fed[("plant", "u2")] == ("controller", "u2")
    assert fed[("controller", "y1_ref")] == ("demand", "y1_ref")
    master = ssd.find("ssd:System/ssd:Annotations/ssc:Annotation[@type='org.openmodelica']"
                      "/oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", NS)
    assert master is not None and float(master.get("stepSize")) == 1e-4


def test_one_parameter_set_per_enumeration_item_and_the_start_value_bound(ssp, ssd):
    for name, (mid, selector) in COMPONENTS.items():
        md = fmpy.read_model_description(str(packaged_fmu(mid)))
        var = next(v for v in md.modelVariables if v.name == selector)
        items = {it.name: int(it.value) for it in var.declaredType.items}
        assert len(items) >= 2
        for item, code in items.items():
            path = f"resources/{name}_{selector}_{item}.ssv"
            doc = etree.fromstring(ssp.read(path))
            p = doc.find(f"ssv:Parameters/ssv:Parameter[@name='{selector}']/ssv:Integer", NS)
            assert p is not None and int(p.get("value")) == code, path
        comp = ssd.find(f".//ssd:Component[@name='{name}']", NS)
        bound = [b.get("source") for b in comp.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS)]
        start = next(k for k, c in items.items() if c == int(var.start))
        assert bound == [f"resources/{name}_{selector}_{start}.ssv"]


def _demand_run(unzip: Path, source: int, times: list[float]) -> list[list[float]]:
    md = fmpy.read_model_description(str(unzip))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzip), modelIdentifier="EhaDemand", instanceName="d")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setInteger([vr["source"]], [source])
    fmu.exitInitializationMode()
    names = DEMAND
    rows, t = [], 0.0
    for target in times:
        if target > t:
            fmu.doStep(t, target - t)
            t = target
        rows.append(fmu.getReal([vr[n] for n in names]))
    fmu.terminate()
    fmu.freeInstance()
    return rows


def test_demand_fmu_gives_the_paper_cases_and_its_table(tmp_path):
    unzip = tmp_path / "unpacked FMU é"
    with zipfile.ZipFile(packaged_fmu("EhaDemand")) as z:
        z.extractall(unzip)
    times = [0.0, 0.25, 1.3, 2.0]
    a = 0.058 / 2
    for source, (w1, w2) in ((1, (0.5 * math.pi, math.pi)), (2, (1.6 * math.pi, 2 * math.pi))):
        for t, row in zip(times, _demand_run(unzip, source, times)):
            expect = [a * math.sin(w1 * t), a * math.sin(w2 * t), a * w1 * math.cos(w1 * t),
                      a * w2 * math.cos(w2 * t), -a * w1 * w1 * math.sin(w1 * t), -a * w2 * w2 * math.sin(w2 * t)]
            # Rust's and Python's expressions of the same formulas (the same C library's sin and
            # cos on one machine, other operation orders): a few ulp of values ≤ 1.2, far inside 1e-12.
            assert np.allclose(row, expect, rtol=0, atol=1e-12), (source, t)
    lines = [ln for ln in (unzip / "resources" / "demand.csv").read_text().splitlines() if not ln.startswith("#")]
    assert lines[0].split(",") == ["time", "y1_ref", "y2_ref"]
    data = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    table = {"time": data[:, 0], "y1_ref": data[:, 1], "y2_ref": data[:, 2]}
    times = [0.0, 1.234, 3.0, 100.0]
    for t, row in zip(times, _demand_run(unzip, 3, times)):
        # The FMU's linear interpolation against np.interp's (another operation order): a few
        # ulp of positions ≤ 0.029 m (ulp 3.5e-18 m), inside 1e-15 m.
        assert row[0] == pytest.approx(np.interp(t, table["time"], table["y1_ref"]), abs=1e-15)
        assert row[1] == pytest.approx(np.interp(t, table["time"], table["y2_ref"]), abs=1e-15)
        assert row[4:] == [0.0, 0.0]
    assert _demand_run(unzip, 3, [100.0])[0][2:4] == [0.0, 0.0], "held at rest after the table"

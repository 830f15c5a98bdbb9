"""The SSP archive: layout, schemas, and parameter sets equal to the thesis's values."""

from __future__ import annotations

import glob
import zipfile

import pytest
from lxml import etree

from conftest import MODELS, REPOSITORY, SSP


SLUG, LBF_PER_FT, LBF_PER_MA, INCH = 14.5939029, 14.5939029, 4448.22162, 0.0254


def _schema(name):
    import fmpy.ssp.ssd

    from pathlib import Path

    return etree.XMLSchema(file=str(Path(fmpy.ssp.ssd.__file__).parent / "schema" / name))


def test_archive_layout(built):
    names = zipfile.ZipFile(SSP).namelist()
    assert "SystemStructure.ssd" in names
    assert {f"resources/{m}.fmu" for m in MODELS} <= set(names)
    for configuration in ("passive", "thesis-ch4-initial", "thesis-ch4-optimised-hydraulic"):
        for instance in ("road", "plant", "actuator", "controller"):
            assert f"resources/parameters/{configuration}/{instance}.ssv" in names
    assert "thesis-ch4-optimised-hydraulic.ssd" in names  # the variant SSD, at the root


def test_ssd_and_ssv_validate_against_the_ssp_1_0_schemas():
    ssd_schema, ssv_schema = _schema("SystemStructureDescription.xsd"), _schema("SystemStructureParameterValues.xsd")
    ssds = glob.glob(str(REPOSITORY / "ssp" / "*.ssd"))
    assert len(ssds) == 2  # SystemStructure.ssd and the hydraulic variant
    for ssd in ssds:
        assert ssd_schema.validate(etree.parse(ssd)), (ssd, ssd_schema.error_log)
    files = glob.glob(str(REPOSITORY / "ssp" / "parameters" / "*" / "*.ssv"))
    assert len(files) == 4 * 19  # four instances, nineteen configurations
    for ssv in files:
        assert ssv_schema.validate(etree.parse(ssv)), (ssv, ssv_schema.error_log)


def test_ssd_keeps_to_the_portable_subset():
    root = etree.parse(str(REPOSITORY / "ssp" / "SystemStructure.ssd")).getroot()
    assert root.get("version") == "1.0" and root.prefix == "ssd"
    assert len(root.findall("{*}System")) == 1 and not root.findall(".//{*}System/{*}Elements/{*}System")
    for connector in root.iter("{*}Connector"):
        assert connector.find("{*}Real").get("unit"), connector.get("name")


THESIS = {
    "passive": {"actuator.damping": 0.0, "controller.gain.wheel_acceleration": 0.0,
                "controller.gain.wheel_velocity": 0.0, "controller.gain.body_velocity": 0.0,
                "controller.gain.deflection": 0.0},
    "thesis-ch4-initial": {"actuator.time_constant": 0.005, "actuator.damping": 50 * LBF_PER_FT,
                           "actuator.gain": 360 * LBF_PER_MA, "controller.actuator_gain": 360 * LBF_PER_MA,
                           "controller.gain.wheel_acceleration": -0.5 * LBF_PER_FT,
                           "controller.gain.wheel_velocity": -185 * LBF_PER_FT,
                           "controller.gain.body_acceleration": 0.0,
                           "controller.gain.body_velocity": -80 * LBF_PER_FT,
                           "controller.gain.deflection": 970 * LBF_PER_FT},
}
CAR = {"plant.body.mass": 20 * SLUG, "plant.wheel.mass": 2 * SLUG, "plant.spring.stiffness": 1370 * LBF_PER_FT,
       "plant.tire.stiffness": 10680 * LBF_PER_FT, "plant.damper.damping": 136 * LBF_PER_FT,
       "road.height": 4 * INCH, "road.time": 0.1}


@pytest.mark.parametrize("configuration", sorted(THESIS))
def test_parameter_sets_are_the_thesis_values_in_si(configuration_parameters, configuration):
    values = configuration_parameters[configuration]
    for name, expected in {**CAR, **THESIS[configuration]}.items():
        assert values[name] == pytest.approx(expected, rel=1e-12, abs=1e-12), name
    assert values["road.profile"] == "step"


def test_validate_reports_leaving_the_portable_subset(built, tmp_path):
    """Another prefix for the SSD namespace is valid SSP, but libcosim matches 'ssd:' as text."""
    from conftest import edited_ssp

    from cosim.export.validate import validate

    renamed = edited_ssp(tmp_path / "renamed.ssp", {"SystemStructure.ssd": lambda text: text.replace(
        "ssd:", "s:").replace("xmlns:ssd=", "xmlns:s=").replace("</ssd:", "</s:")})
    problems = validate(renamed)
    assert any("SystemStructure.ssd: portable SSP subset: element" in p and "uses prefix 's'" in p for p in problems)
    assert not [p for p in validate(SSP)]

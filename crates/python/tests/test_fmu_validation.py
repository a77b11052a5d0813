"""fmpy's validator on every exported FMU, and what the archive holds."""

import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

NAMES = ["rlc", "quarter_car", "vehicle", "vehicle_cs", "rlc_me"]


@pytest.mark.parametrize("name", NAMES)
def test_validate_fmu_finds_no_problem(fmus, name):
    problems = validate_fmu(str(fmus / f"{name}.fmu"))
    assert problems == [], problems


@pytest.mark.parametrize("name", NAMES)
def test_archive_layout(fmus, name):
    with zipfile.ZipFile(fmus / f"{name}.fmu") as z:
        files = set(z.namelist())
    assert {"modelDescription.xml", f"binaries/linux64/{name}.so",
            "resources/bondsim.toml", "resources/model.toml"} <= files


def test_vehicle_variables(fmus):
    md = read_model_description(str(fmus / "vehicle.fmu"))
    by_name = {v.name: v for v in md.modelVariables}
    assert md.modelExchange is not None and md.coSimulation is not None
    assert by_name["handwheel_rate"].causality == "input"
    assert by_name["handwheel_rate"].unit == "rad/s"
    assert by_name["yaw_rate"].causality == "output"
    assert by_name["yaw_rate"].unit == "rad/s"
    assert by_name["body.mass"].causality == "parameter"
    assert by_name["body.mass"].unit == "kg"
    assert float(by_name["body.mass"].start) == 1513.0
    assert float(by_name["initial.speed"].start) == 12.5
    states = [v for v in md.modelVariables if v.causality == "local" and not v.name.startswith("der(")]
    assert len(states) == 31 == len(md.derivatives)
    assert len([v for v in md.modelVariables if v.causality == "input"]) == 18


def test_kinds(fmus):
    cs = read_model_description(str(fmus / "vehicle_cs.fmu"))
    me = read_model_description(str(fmus / "rlc_me.fmu"))
    assert cs.coSimulation is not None and cs.modelExchange is None
    assert me.modelExchange is not None and me.coSimulation is None

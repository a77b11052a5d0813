"""A run's warnings (issue 11): what `bondsim run` prints (a value outside
its plausible range, what the validity monitor counted) reaches Python as
`bondsim.BondsimWarning`, a sweep's table as its `warnings` column, and an
FMU importer as `fmi2Warning` log messages."""

import warnings
from ctypes import byref

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy import calloc, free

import bondsim

SCENARIO = "[sim]\nduration = 0.02\n[initial]\nspeed = {speed}\n[output]\ninterval = 0.01\n"


def _scenario(tmp_path, name, speed):
    p = tmp_path / name
    p.write_text(SCENARIO.format(speed=speed))
    return p


def test_run_issues_the_warnings_bondsim_run_prints(tmp_path):
    fast = _scenario(tmp_path, "fast.toml", 100.0)
    with pytest.warns(bondsim.BondsimWarning) as record:
        trace = bondsim.run(fast)
    assert len(trace["t"]) == 3
    texts = [str(w.message) for w in record]
    assert any(
        "fast.toml:4: `initial.speed` = 100 m/s is outside the plausible range [0, 70] m/s" in t
        for t in texts
    ), texts
    # A plain run issues none; an "error" filter makes a warning raise.
    plain = _scenario(tmp_path, "plain.toml", 10.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", bondsim.BondsimWarning)
        bondsim.run(plain)
        with pytest.raises(bondsim.BondsimWarning, match="initial.speed"):
            bondsim.run(fast)
    assert issubclass(bondsim.BondsimWarning, UserWarning)


def test_run_batch_issues_each_runs_warnings(tmp_path):
    paths = [_scenario(tmp_path, f"s{k}.toml", v) for k, v in enumerate([10.0, 90.0, 100.0])]
    with pytest.warns(bondsim.BondsimWarning) as record:
        traces = bondsim.run_batch(paths, threads=2)
    assert len(traces) == 3
    texts = [str(w.message) for w in record]
    assert [t.split(":")[0].rsplit("/", 1)[-1] for t in texts] == ["s1.toml", "s2.toml"], texts


def test_sweep_has_a_warnings_column_as_results_csv(tmp_path):
    base = _scenario(tmp_path, "base.toml", 10.0)
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        f'[sweep]\nscenario = "{base.as_posix()}"\nmetrics = ["final_speed"]\n'
        '[[sweep.axis]]\nkey = "initial.speed"\nvalues = [10.0, 100.0]\n'
    )
    table = bondsim.sweep(sweep)
    assert list(table) == ["run", "initial.speed", "final_speed", "warnings", "status"]
    assert table["warnings"][0] == ""
    assert "`initial.speed` = 100 m/s" in table["warnings"][1], table["warnings"]
    assert table["status"] == ["ok", "ok"]


def test_fmu_logs_parameters_outside_their_plausible_range(fmus, tmp_path):
    path = str(fmus / "vehicle_cs.fmu")
    md = read_model_description(path)
    assert "logStatusWarning" in [c.name for c in md.logCategories]
    vr = {v.name: v.valueReference for v in md.modelVariables}
    logged = []

    def logger(env, name, status, category, message):
        logged.append((status, category.decode(), message.decode()))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    from fmpy.logging import addLoggerProxy

    addLoggerProxy(byref(callbacks))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path, unzipdir=str(tmp_path / "car")),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="car")
    fmu.instantiate(callbacks=callbacks)
    # Table 1 is plausible: nothing at instantiation.
    assert logged == []
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([vr["tyre.road_friction"]], [2.0])
    fmu.exitInitializationMode()
    warned = [m for s, c, m in logged if s == 1 and c == "logStatusWarning"]
    assert len(warned) == 1, logged
    assert "vehicle `tyre.road_friction` = 2" in warned[0], warned
    assert "outside the plausible range [0.05, 1.5]" in warned[0], warned
    fmu.doStep(0.0, 1e-3)
    assert len(logged) == 1, logged  # logged once, not at every call
    fmu.terminate()
    fmu.freeInstance()

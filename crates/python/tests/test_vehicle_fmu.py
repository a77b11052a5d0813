"""The vehicle FMU driven through fmpy with the demo's steer input
reproduces `bondsim run`'s yaw rate: co-simulation (RK4, 1 ms) to 1e-6,
model exchange under fmpy's CVODE to 1e-4; with a built-in yaw
controller (`control.yaw`) the co-simulation reproduces `bondsim run`
with the same controller to 1e-6."""

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave

from conftest import relative_error

# data/fmu_steer.toml: 45 deg at the hand wheel over 1 s from t = 0.5 s.
RATE = np.radians(45.0) / 1.0
START, END, H, T_END = 0.5, 1.5, 1e-3, 10.0


def handwheel_rate(t):
    return RATE if START <= t < END else 0.0


def test_cosimulation_reproduces_bondsim_run(fmus, steer_trace, tmp_path):
    path = str(fmus / "vehicle.fmu")
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path, unzipdir=str(tmp_path / "car")),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="car")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    every = int(round(0.01 / H))
    yaw = [fmu.getReal([vr["yaw_rate"]])[0]]
    n = int(round(T_END / H))
    for k in range(n):
        # The tick times as the runner computes them (k * step).
        t = k * H
        fmu.setReal([vr["handwheel_rate"]], [handwheel_rate(t)])
        fmu.doStep(t, H)
        if (k + 1) % every == 0:
            yaw.append(fmu.getReal([vr["yaw_rate"]])[0])
    fmu.terminate()
    fmu.freeInstance()
    ref = steer_trace["yaw_rate"]
    assert len(yaw) == len(ref)
    assert max(ref) > 0.1  # the manoeuvre turns the car
    assert relative_error(yaw, ref) < 1e-6


def test_model_exchange_under_cvode_matches_to_1e_4(fmus, steer_trace):
    t = np.array([0.0, START, START, END, END, T_END])
    u = np.array([0.0, 0.0, RATE, RATE, 0.0, 0.0])
    signal = np.array(list(zip(t, u)), dtype=[("time", np.float64), ("handwheel_rate", np.float64)])
    r = simulate_fmu(str(fmus / "vehicle.fmu"), fmi_type="ModelExchange", solver="CVode",
                     relative_tolerance=1e-8, stop_time=T_END, output_interval=0.01,
                     input=signal, output=["yaw_rate"])
    ref_t, ref = steer_trace["t"], steer_trace["yaw_rate"]
    yaw = np.interp(ref_t, r["time"], r["yaw_rate"])
    assert relative_error(yaw, ref) < 1e-4


@pytest.mark.parametrize("mode, value", [("steer", 2), ("brake", 3)])
def test_built_in_yaw_controller_reproduces_bondsim_run(fmus, steer_trace, controlled_trace, tmp_path, mode, value):
    """`control.yaw` switches on the paper's controller inside the FMU:
    the co-simulation then reproduces `bondsim run` of the same manoeuvre
    with `[control] yaw = mode` (data/fmu_steer_<mode>.toml): yaw rate and
    the controller's currents to 1e-6."""
    ref = controlled_trace(mode)
    path = str(fmus / "vehicle_cs.fmu")
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path, unzipdir=str(tmp_path / "car")),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="car")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setInteger([vr["control.yaw"]], [value])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    currents = ["steer_motor_current"] + [f"brake_current_{c}" for c in ("fl", "fr", "rl", "rr")]
    every = int(round(0.01 / H))
    yaw = [fmu.getReal([vr["yaw_rate"]])[0]]
    cmds = []
    n = int(round(T_END / H))
    for k in range(n):
        t = k * H
        # The claimed input is driven by the controller: what the
        # importer writes there is ignored.
        fmu.setReal([vr["handwheel_rate"], vr["steer_motor_current" if mode == "steer" else "brake_current_rl"]],
                    [handwheel_rate(t), 77.0])
        fmu.doStep(t, H)
        if k % every == 0:
            # After the step from t: the commands of the tick at t.
            cmds.append(fmu.getReal([vr[c] for c in currents]))
        if (k + 1) % every == 0:
            yaw.append(fmu.getReal([vr["yaw_rate"]])[0])
    assert fmu.getInteger([vr["control.yaw"]]) == [value]
    fmu.terminate()
    fmu.freeInstance()
    assert len(yaw) == len(ref["yaw_rate"])
    assert relative_error(yaw, ref["yaw_rate"]) < 1e-6
    cmds = np.array(cmds)
    expected = np.column_stack([ref[c][:-1] for c in currents])
    scale = np.max(np.abs(expected))
    assert scale > 1.0  # the controller commands current
    assert np.max(np.abs(cmds - expected)) < 1e-6 * scale
    # ... and it changes the car's yaw rate against the uncontrolled run.
    assert relative_error(yaw, steer_trace["yaw_rate"]) > 1e-2


def test_built_in_controller_is_refused_in_model_exchange(fmus, tmp_path):
    path = str(fmus / "vehicle.fmu")
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(path, unzipdir=str(tmp_path / "me")),
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setInteger([vr["control.yaw"]], [2])
    fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    fmu.freeInstance()

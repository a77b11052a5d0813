"""fmpy.simulate_fmu of the RLC and quarter-car FMUs against the closed
form and against bondsim's own equations; the FMI error paths."""

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy import extract, read_model_description

import bondsim
from conftest import relative_error

# examples/rlc.toml: 12 V step into R = 1 ohm, L = 0.5 H, C = 0.02 F.
V, R, L, C = 12.0, 1.0, 0.5, 0.02


def rlc_closed_form(t, supply=V):
    alpha = R / (2 * L)
    wd = np.sqrt(1 / (L * C) - alpha**2)
    i = supply / (L * wd) * np.exp(-alpha * t) * np.sin(wd * t)
    v_c = supply * (1 - np.exp(-alpha * t) * (np.cos(wd * t) + alpha / wd * np.sin(wd * t)))
    return i, v_c


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_rlc_matches_the_closed_form(fmus, fmi_type):
    kw = dict(start_values={"solver.step": 1e-4}) if fmi_type == "CoSimulation" else dict(relative_tolerance=1e-10)
    r = simulate_fmu(str(fmus / "rlc.fmu"), fmi_type=fmi_type, stop_time=2.0, output_interval=1e-3,
                     output=["i", "v_C"], **kw)
    i, v_c = rlc_closed_form(r["time"])
    assert relative_error(r["i"], i) < 1e-6
    assert relative_error(r["v_C"], v_c) < 1e-6


def test_rlc_parameter_changes_the_result(fmus):
    r = simulate_fmu(str(fmus / "rlc.fmu"), stop_time=1.0, output_interval=1e-3, output=["i", "v_C"],
                     start_values={"supply": 24.0, "solver.step": 1e-4})
    i, v_c = rlc_closed_form(r["time"], supply=24.0)
    assert relative_error(r["v_C"], v_c) < 1e-6


def rk4(model, x0, u_of_t, t_end, h):
    """Classical RK4 on bondsim's own equations (bondsim.Model.rhs)."""
    n = int(round(t_end / h))
    xs = [np.array(x0, dtype=float)]
    x = xs[0]
    for k in range(n):
        t = k * h
        u = u_of_t(t)
        k1 = model.rhs(x, u, t)
        k2 = model.rhs(x + h / 2 * k1, u, t + h / 2)
        k3 = model.rhs(x + h / 2 * k2, u, t + h / 2)
        k4 = model.rhs(x + h * k3, u, t + h)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xs.append(x)
    return np.array(xs)


def road(t):
    """A road bump: 0.1 m/s up for 0.1 s from t = 0.2 s, then down."""
    return np.array([0.1 if 0.2 <= t < 0.3 else (-0.1 if 0.3 <= t < 0.4 else 0.0)])


def test_quarter_car_matches_bondsims_own_trace(fmus, root, tmp_path):
    model = bondsim.Model.from_file(root / "examples" / "quarter_car.toml")
    h, t_end = 1e-3, 1.0
    xs = rk4(model, model.initial_state(), road, t_end, h)
    ref = np.array([model.outputs(x, road(k * h), k * h) for k, x in enumerate(xs)])
    names = model.output_names
    # The FMU driven step by step with the same held inputs.
    path = str(fmus / "quarter_car.fmu")
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path, unzipdir=str(tmp_path / "qc")),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="qc")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    out = [fmu.getReal([vr[n] for n in names])]
    for k in range(int(round(t_end / h))):
        fmu.setReal([vr["road_velocity"]], list(road(k * h)))
        fmu.doStep(k * h, h)
        fmu.setReal([vr["road_velocity"]], list(road((k + 1) * h)))
        out.append(fmu.getReal([vr[n] for n in names]))
    fmu.terminate()
    fmu.freeInstance()
    out = np.array(out)
    for j, name in enumerate(names):
        assert relative_error(out[:, j], ref[:, j]) < 1e-6, name


def test_quarter_car_simulate_fmu_runs_both_kinds(fmus):
    for fmi_type in ["CoSimulation", "ModelExchange"]:
        r = simulate_fmu(str(fmus / "quarter_car.fmu"), fmi_type=fmi_type, stop_time=1.0, output_interval=1e-3,
                         output=["body_velocity", "suspension_force"])
        # Gravity settles the car: static spring force is the body weight, 300 kg * 9.81.
        assert abs(r["suspension_force"][-1] - 300 * 9.81) < 0.05 * 300 * 9.81


def slave(fmus, tmp_path, name="rlc"):
    path = str(fmus / f"{name}.fmu")
    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path, unzipdir=str(tmp_path / name)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    fmu.instantiate()
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


def test_bad_calls_are_errors_not_crashes(fmus, tmp_path):
    fmu, vr = slave(fmus, tmp_path, "quarter_car")
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 1e-3)  # before initialization
    fmu.reset()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.setReal([99999], [1.0])  # unknown value reference
    fmu.reset()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.setReal([vr["road_velocity"]], [float("nan")])  # NaN input
    fmu.reset()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, -1e-3)  # negative step
    fmu.reset()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.doStep(0.5, 1e-3)  # not at the FMU's time
    fmu.reset()
    fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.setReal([vr["m_body"]], [-1.0])  # fails when compiled: a negative mass
        fmu.exitInitializationMode()
    fmu.reset()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 1e-3)  # after reset all is well again
    fmu.terminate()
    fmu.freeInstance()

"""The `bondsim` Python package: names, units, rhs/outputs against known
values, runs, a Python controller in the loop, batch runs, errors."""

import threading

import numpy as np
import pytest

import bondsim


def test_model_file_names_units_and_rhs(root):
    m = bondsim.Model.from_file(root / "examples" / "rlc.toml")
    assert m.state_names == ["L.p", "C.q"]
    assert m.state_units == ["Wb", "C"]
    assert m.output_names == ["i", "v_C"]
    assert m.input_names == []
    # At rest the whole 12 V supply drops across the inductor: dp/dt = 12.
    np.testing.assert_array_equal(m.rhs(m.initial_state(), []), [12.0, 0.0])
    # p = 0.5 Wb -> i = p / L = 1 A: R drops 1 V, C charges at 1 A.
    dx = m.rhs(np.array([0.5, 0.0]), np.array([]), t=0.0)
    np.testing.assert_allclose(dx, [11.0, 1.0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(m.outputs([0.5, 0.04], []), [1.0, 2.0], atol=1e-14)


def test_vehicle_equilibrium_and_names():
    car = bondsim.vehicle()
    assert car.is_vehicle
    assert len(car.state_names) == 31
    assert "handwheel_rate" in car.input_names
    assert "yaw_rate" in car.output_names
    x = car.initial_state(12.5)
    u = np.zeros(len(car.input_names))
    dx = car.rhs(x, u)
    # Static equilibrium driving straight: nothing changes but the
    # position along the path, at the speed.
    along = car.state_names.index("trajectory.x")
    assert dx[along] == pytest.approx(12.5, rel=1e-12)
    assert np.max(np.abs(np.delete(dx, along))) < 1e-6
    y = car.outputs(x, u)
    assert y[car.output_names.index("u")] == pytest.approx(12.5, rel=1e-12)


def test_vehicle_parameter_file(tmp_path):
    p = tmp_path / "heavy.toml"
    p.write_text("[body]\nmass = 2000.0\n")
    heavy, base = bondsim.vehicle(p), bondsim.vehicle()
    assert heavy.initial_state(10.0)[heavy.state_names.index("body.mass_x.p")] == pytest.approx(20000.0)
    assert base.initial_state(10.0)[base.state_names.index("body.mass_x.p")] == pytest.approx(15130.0)


def test_errors_are_python_exceptions_with_the_cli_message(tmp_path, root):
    with pytest.raises(bondsim.BondsimError, match="nope.toml"):
        bondsim.Model.from_file(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[body]\nmass = -3.0\n")
    with pytest.raises(bondsim.BondsimError, match=r"bad.toml:2.*body.mass"):
        bondsim.vehicle(bad)
    with pytest.raises(ValueError, match="the model has 2 states"):
        bondsim.Model.from_file(root / "examples" / "rlc.toml").rhs([0.0], [])
    with pytest.raises(bondsim.BondsimError, match="nope.toml"):
        bondsim.run(tmp_path / "nope.toml")
    assert issubclass(bondsim.BondsimError, ValueError)


def test_run_returns_columns_as_arrays(root):
    tr = bondsim.run(root / "scenarios" / "steer_control.toml")
    assert list(tr)[0] == "t"
    assert tr["t"].shape == tr["yaw_rate"].shape == (1001,)
    assert tr["t"][-1] == pytest.approx(10.0)
    # The controller tracks the neutral-steer reference at the end.
    assert tr["yaw_rate"][-1] == pytest.approx(tr["yaw_rate_ref"][-1], rel=0.02)
    # Determinism: the same scenario gives the same trace bit for bit.
    again = bondsim.run(root / "scenarios" / "steer_control.toml")
    assert all(np.array_equal(tr[k], again[k]) for k in tr)


def test_python_controller_in_the_loop(root):
    calls = []

    def yaw_p(t, m):
        calls.append(t)
        r_des = m["u"] * m["driver_delta"] / 2.85
        return {"steer_motor_current": 100.0 * (r_des - m["yaw_rate"])}

    c = bondsim.Controller(yaw_p, period=0.005, reads=["u", "driver_delta", "yaw_rate"],
                           writes=["steer_motor_current"])
    free = bondsim.run(root / "scenarios" / "uncontrolled.toml")
    ctl = bondsim.run(root / "scenarios" / "uncontrolled.toml", controllers=[c])
    assert len(calls) == 2001  # t = 0, 5 ms, ..., 10 s
    assert calls[1] == pytest.approx(0.005)
    ref = ctl["yaw_rate_ref"][-1]
    # Closing the loop (proportional only) brings the yaw rate closer to
    # the reference.
    assert abs(ctl["yaw_rate"][-1] - ref) < 0.9 * abs(free["yaw_rate"][-1] - ref)
    assert ctl["yaw_rate"][-1] > free["yaw_rate"][-1]


def test_controller_errors_propagate(root):
    def broken(t, m):
        raise RuntimeError("controller bug")

    c = bondsim.Controller(broken, 0.01, ["yaw_rate"], ["steer_motor_current"])
    with pytest.raises(RuntimeError, match="controller bug"):
        bondsim.run(root / "scenarios" / "uncontrolled.toml", controllers=[c])
    c = bondsim.Controller(lambda t, m: [1.0], 0.01, ["no_such_signal"], ["steer_motor_current"])
    with pytest.raises(bondsim.BondsimError, match="no_such_signal"):
        bondsim.run(root / "scenarios" / "uncontrolled.toml", controllers=[c])
    c = bondsim.Controller(lambda t, m: [float("nan")], 0.01, [], ["steer_motor_current"])
    with pytest.raises(ValueError, match="must be finite"):
        bondsim.run(root / "scenarios" / "uncontrolled.toml", controllers=[c])


def test_batch_runs_release_the_gil_and_match_single_runs(root):
    paths = [root / "scenarios" / n for n in ["uncontrolled.toml", "steer_control.toml", "brake_control.toml"]]
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    th = threading.Thread(target=ticker)
    th.start()
    batch = bondsim.run_batch(paths, threads=2)
    stop.set()
    th.join()
    assert len(ticks) > 5  # Python ran while the batch ran
    for p, tr in zip(paths, batch):
        single = bondsim.run(p)
        assert all(np.array_equal(tr[k], single[k]) for k in single)


def test_run_equals_the_cli_trace(root, steer_trace):
    tr = bondsim.run(root / "crates" / "python" / "tests" / "data" / "fmu_steer.toml")
    assert list(tr) == list(steer_trace)
    for k in tr:
        np.testing.assert_array_equal(tr[k], steer_trace[k], err_msg=k)

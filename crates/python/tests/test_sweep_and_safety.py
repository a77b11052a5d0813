"""`bondsim.sweep` and `bondsim.test`: the same numbers as the CLI's
results.csv and report.json (written by crates/cli/tests/interop.rs with
the `bondsim` binary), cross-checks against the runs' own traces,
determinism over thread counts, the GIL released, errors as exceptions."""

import math
import threading

import numpy as np
import pytest

import bondsim


def _grid(root):
    return root / "crates" / "python" / "tests" / "data" / "sweep_grid.toml"


def _while_ticking(fn):
    """Runs fn() while a Python thread ticks every millisecond; returns
    (fn's result, number of ticks). Ticks happen only if fn releases the GIL."""
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    th = threading.Thread(target=ticker)
    th.start()
    try:
        result = fn()
    finally:
        stop.set()
        th.join()
    return result, len(ticks)


def _same_cell(cell, value):
    """A results.csv cell against a value of bondsim.sweep's table."""
    if isinstance(value, str):
        return cell == value
    if cell == "":
        return isinstance(value, float) and math.isnan(value)
    if isinstance(value, (bool, np.bool_)):
        return cell == ("true" if value else "false")
    # Rust writes the shortest round-trip form: parsing it gives the bits.
    return float(cell) == float(value)


def test_sweep_equals_the_cli_results_csv(root, sweep_results):
    header, rows = sweep_results
    table = bondsim.sweep(_grid(root))
    assert list(table) == header
    assert len(rows) == 6
    np.testing.assert_array_equal(table["run"], np.arange(6))
    assert table["control.yaw"] == ["none", "none", "steer", "steer", "brake", "brake"]
    assert table["vehicle.tyre.road_friction"].dtype == np.float64
    assert table["status"] == ["ok"] * 6
    for i, row in enumerate(rows):
        for name, cell in zip(header, row):
            assert _same_cell(cell, table[name][i]), (i, name, cell, table[name][i])


def test_sweep_metrics_are_those_of_the_runs_traces(root):
    table = bondsim.sweep(_grid(root), traces=True)
    traces = table["traces"]
    assert len(traces) == 6
    for i, tr in enumerate(traces):
        # Metrics recomputed here from the trace, independently of the
        # metrics library: the last forward speed, the peak |yaw rate|.
        assert table["final_speed"][i] == tr["u"][-1]
        assert table["max_abs_yaw_rate"][i] == np.max(np.abs(tr["yaw_rate"]))
        assert tr["t"][-1] == pytest.approx(4.0)
    # The steering controller commands current, the uncontrolled car none.
    assert np.all(table["peak_steer_current"][:2] == 0.0)
    assert np.all(table["peak_steer_current"][2:4] > 1.0)
    assert np.all(table["peak_brake_current_rl"][4:] > 1.0)


def test_sweep_does_not_depend_on_threads_and_releases_the_gil(root):
    one = bondsim.sweep(_grid(root), jobs=1)
    two, ticks = _while_ticking(lambda: bondsim.sweep(_grid(root), jobs=2))
    assert ticks > 5  # Python ran while the sweep ran
    for k in one:
        if isinstance(one[k], list):
            assert one[k] == two[k], k
        else:
            np.testing.assert_array_equal(one[k], two[k], err_msg=k)


def test_sweep_errors_are_exceptions_with_the_cli_messages(root, tmp_path):
    with pytest.raises(bondsim.BondsimError, match="nope.toml"):
        bondsim.sweep(tmp_path / "nope.toml")
    scenario = (root / "scenarios" / "uncontrolled.toml").as_posix()
    bad_axis = tmp_path / "bad_axis.toml"
    bad_axis.write_text(
        f'[sweep]\nscenario = "{scenario}"\nmetrics = ["yaw_ratio"]\n\n'
        '[[sweep.axis]]\nkey = "vehicle.body.mass"\nvalues = [-5.0]\n'
    )
    with pytest.raises(bondsim.BondsimError, match=r"bad_axis\.toml.*vehicle\.body\.mass"):
        bondsim.sweep(bad_axis)
    bad_metric = tmp_path / "bad_metric.toml"
    bad_metric.write_text(
        f'[sweep]\nscenario = "{scenario}"\nmetrics = ["no_such_metric"]\n\n'
        '[[sweep.axis]]\nkey = "initial.speed"\nvalues = [10.0]\n'
    )
    with pytest.raises(bondsim.BondsimError, match=r"sweep\.metrics\[1\]"):
        bondsim.sweep(bad_metric)
    with pytest.raises(ValueError, match="jobs"):
        bondsim.sweep(_grid(root), jobs=0)


def test_test_report_equals_the_cli_report_json(test_report):
    report = bondsim.test("fmvss126", control="none")
    assert report == test_report
    assert report["procedure"] == "fmvss126"
    assert report["control"] == "none"
    assert len(report["variants"]) == 1
    for c in report["criteria"]:
        # Each criterion's margin and verdict follow from value and limit.
        margin = c["limit"] - c["value"] if c["compare"] == "<=" else c["value"] - c["limit"]
        assert c["margin"] == pytest.approx(margin, abs=1e-12)
        assert c["pass"] == (c["margin"] >= 0.0)


def test_test_controls_figures_and_gil(root):
    report, ticks = _while_ticking(
        lambda: bondsim.test("r140", control=["none", "steer"], figures=True, threads=2)
    )
    assert ticks > 5  # Python ran while the procedure ran
    assert report["procedure"] == "r140"
    assert len(report["variants"]) == 2
    assert report["controller_changes_verdict"] in (True, False)
    same = bondsim.test("r140", control="none, steer")
    assert {k: v for k, v in report.items() if k != "figures"} == same
    assert report["figures"], "the procedure has figures"
    for f in report["figures"]:
        assert f["title"] and f["x_label"] and f["y_label"]
        for s in f["series"]:
            assert isinstance(s["x"], np.ndarray) and s["x"].shape == s["y"].shape
    heavy = root / "vehicle" / "default.toml"
    with_file = bondsim.test("fmvss126", vehicle=heavy, control="none")
    assert with_file["vehicle"] == str(heavy)


def test_test_errors_are_exceptions_with_the_cli_messages(tmp_path):
    with pytest.raises(bondsim.BondsimError, match="unknown test procedure `nope`; known procedures: fmvss126"):
        bondsim.test("nope")
    with pytest.raises(bondsim.BondsimError, match="unknown control `sideways`"):
        bondsim.test("fmvss126", control="sideways")
    bad = tmp_path / "bad_car.toml"
    bad.write_text("[body]\nmass = -1.0\n")
    with pytest.raises(bondsim.BondsimError, match="bad_car.toml"):
        bondsim.test("fmvss126", vehicle=bad, control="none")
    with pytest.raises(TypeError, match="control"):
        bondsim.test("fmvss126", control=3)
    with pytest.raises(ValueError, match="threads"):
        bondsim.test("fmvss126", threads=0)


def test_test_takes_the_controllers_settings():
    # The steering PI's gains decide how far ISO 4138's circle stays steady
    # (docs/safety-tests.md: kp 50, ki 100 to 5.50 m/s^2; the defaults ring
    # from 1.5 m/s^2 and are not judged).
    slow = bondsim.test("iso4138", control="steer", steer={"kp": 50.0, "ki": 100})
    assert slow["could_not_run"] is None
    assert slow["highest_steady_ay_m_s2"] > 5.0
    note = "Steering control (settings given): kp = 50 A/(rad/s), ki = 100 A/rad"
    assert any(n.startswith(note) for n in slow["notes"]), slow["notes"]
    with pytest.raises(ValueError, match=r"`control\.steer\.kii`: unknown field `kii`"):
        bondsim.test("iso4138", control="steer", steer={"kii": 1.0})
    with pytest.raises(ValueError, match=r"`control\.brake\.ki`: expected a finite number >= 0, found NaN"):
        bondsim.test("iso4138", control="brake", brake={"ki": float("nan")})
    with pytest.raises(TypeError, match=r"steer: `ki`: expected a number or a str, found list"):
        bondsim.test("iso4138", steer={"ki": [1]})
    with pytest.warns(UserWarning, match=r"`control\.steer\.ki` = 200000 A/rad is outside the plausible range"):
        bondsim.test("iso4138", control="none", steer={"ki": 2e5})

"""Timings of the Python package, to set beside the Rust references of
crates/fmu/benches/fmu.rs (docs/performance.md):

    python crates/python/bench/bench.py

with the `bondsim` wheel installed (README). Each figure is the best of
several repeats (timeit), so load from other processes inflates it least.
"""

import pathlib
import timeit

import numpy as np

import bondsim

ROOT = pathlib.Path(__file__).resolve().parents[3]


def best(stmt, number, repeat=7):
    return min(timeit.repeat(stmt, number=number, repeat=repeat)) / number


def main():
    car = bondsim.vehicle()
    x = car.initial_state(12.5)
    u = np.zeros(len(car.input_names))
    rhs = best(lambda: car.rhs(x, u), 200_000)
    out = best(lambda: car.outputs(x, u), 200_000)
    # The cost of the Python call machinery alone, for scale.
    noop = best(lambda: None, 200_000)
    scenario = ROOT / "scenarios" / "uncontrolled.toml"
    run = best(lambda: bondsim.run(scenario), 5, repeat=5)
    calls = []

    def ctl(t, m):
        calls.append(t)
        return {"steer_motor_current": 0.0}

    c = bondsim.Controller(ctl, 0.001, ["yaw_rate", "u", "driver_delta"], ["steer_motor_current"])
    with_ctl = best(lambda: bondsim.run(scenario, controllers=[c]), 3, repeat=3)
    ticks = 10001
    per_call = (with_ctl - run) / ticks
    paths = [scenario] * 4
    batch1 = best(lambda: bondsim.run_batch(paths, threads=1), 1, repeat=3)
    batch2 = best(lambda: bondsim.run_batch(paths, threads=2), 1, repeat=3)
    print(f"vehicle rhs from Python:            {rhs * 1e6:8.3f} us per call")
    print(f"vehicle outputs from Python:        {out * 1e6:8.3f} us per call")
    print(f"empty Python lambda call:           {noop * 1e6:8.3f} us")
    print(f"bondsim.run(uncontrolled.toml):     {run * 1e3:8.2f} ms (10 s, RK4 1 ms)")
    print(f"  with a Python controller at 1 ms: {with_ctl * 1e3:8.2f} ms -> {per_call * 1e6:.2f} us per controller call")
    print(f"run_batch of 4, 1 thread:           {batch1 * 1e3:8.2f} ms")
    print(f"run_batch of 4, 2 threads:          {batch2 * 1e3:8.2f} ms")


if __name__ == "__main__":
    main()

"""Shared fixtures: where the harness (crates/cli/tests/interop.rs) put the
exported FMUs and the reference traces. Run by `cargo test --workspace`;
running pytest by hand needs the same environment variables."""

import csv
import os
import pathlib

import numpy as np
import pytest


def _env_path(name):
    value = os.environ.get(name)
    if not value:
        pytest.fail(f"{name} is not set: run these tests through `cargo test -p bondsim-cli --test interop`")
    return pathlib.Path(value)


@pytest.fixture(scope="session")
def fmus():
    """Folder with rlc.fmu, quarter_car.fmu, vehicle.fmu (all both kinds)."""
    return _env_path("BONDSIM_FMUS")


@pytest.fixture(scope="session")
def root():
    """The repository root."""
    return _env_path("BONDSIM_ROOT")


@pytest.fixture(scope="session")
def steer_trace():
    """`bondsim run crates/python/tests/data/fmu_steer.toml`'s trace as
    {column: array}."""
    path = _env_path("BONDSIM_STEER_TRACE")
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return {name: data[:, i] for i, name in enumerate(header)}


@pytest.fixture(scope="session")
def controlled_trace():
    """`bondsim run crates/python/tests/data/fmu_steer_<mode>.toml`'s trace
    as {column: array}, for mode "steer" or "brake"."""
    folder = _env_path("BONDSIM_CONTROLLED_TRACES")

    def load(mode):
        with open(folder / mode / "trace.csv", newline="") as f:
            rows = list(csv.reader(f))
        header, data = rows[0], np.array(rows[1:], dtype=float)
        return {name: data[:, i] for i, name in enumerate(header)}

    return load


@pytest.fixture(scope="session")
def sweep_results():
    """`bondsim sweep crates/python/tests/data/sweep_grid.toml`'s results.csv
    as (header, rows of str)."""
    path = _env_path("BONDSIM_SWEEP_RESULTS")
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


@pytest.fixture(scope="session")
def test_report():
    """`bondsim test fmvss126 --control none`'s report.json, parsed."""
    import json

    with open(_env_path("BONDSIM_TEST_REPORT")) as f:
        return json.load(f)


def relative_error(a, b):
    """max |a - b| / max |b|."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))

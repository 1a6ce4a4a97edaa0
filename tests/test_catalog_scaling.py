"""Arithmetic of tests/benchmarks/catalog_scaling.py (issue 32 point 5): the power-law exponent and the critical
path with each rule's jobs scaled, on constructed numbers with known answers."""

import importlib.util
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent / "benchmarks"


@pytest.fixture(scope="module")
def cs():
    sys.path.insert(0, str(HERE))
    spec = importlib.util.spec_from_file_location("catalog_scaling", HERE / "catalog_scaling.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_power_fit_recovers_the_exponent(cs):
    a, b = cs.power_fit([5015, 10030, 20060], [10.0 * x ** 1.5 for x in (5015, 10030, 20060)])
    assert b == pytest.approx(1.5, abs=1e-9) and a == pytest.approx(10.0, rel=1e-9)
    a, b = cs.power_fit([1, 2, 4], [7.0, 7.0, 7.0])   # a fixed cost
    assert b == pytest.approx(0.0, abs=1e-12)
    for n, y in (([4], [1.0]), ([4, 4], [1.0, 2.0]), ([1, 2], [0.0, 1.0])):
        with pytest.raises(ValueError):
            cs.power_fit(n, y)


def test_scaled_critical_path_follows_the_dependencies(cs):
    # a -> b -> d and a -> c -> d: 1 + max(2, 5) + 1 = 7 s; with rule "b" four times dearer, 1 + 8 + 1 = 10 s
    js = [{"rule": "a", "outputs": {"A"}, "inputs": set(), "wall_s": 1.0},
          {"rule": "b", "outputs": {"B"}, "inputs": {"A"}, "wall_s": 2.0},
          {"rule": "c", "outputs": {"C"}, "inputs": {"A"}, "wall_s": 5.0},
          {"rule": "d", "outputs": {"D"}, "inputs": {"B", "C"}, "wall_s": 1.0}]
    assert cs.scaled_critical_path(js, {}) == pytest.approx(7.0)
    assert cs.scaled_critical_path(js, {"b": 4.0}) == pytest.approx(10.0)
    assert js[1]["wall_s"] == 2.0                      # the run's records are left as they were

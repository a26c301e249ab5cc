"""Soak (slow, not in the default suite: pytest -m slow): 10^6 drum steps, then rest."""

import pytest

pytestmark = pytest.mark.slow


def test_soak_million_steps_no_loss_no_nan_no_gain_at_rest():
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("soak", Path(__file__).parents[1] / "benchmarks" / "soak.py")
    soak = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(soak)
    res = soak.soak(grains=1000, steps=1_000_000, rest_steps=100_000)
    assert res["grains_inside"] and res["all_finite"]
    assert res["worst_overlap"] < 0.3
    # at rest the energy decays: the end and every value of the second half stay far below the
    # start (isolated creep slips included)
    assert res["ke_rest_end_J"] < 1e-3 * res["ke_rest_start_J"]
    assert res["ke_rest_second_half_max_over_start"] < 1e-3

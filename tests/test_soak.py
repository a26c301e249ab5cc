"""Soak: a rotating drum for many steps, then the drum stopped and the bed left at rest.

The full soak (10^6 steps) is slow (pytest -m slow); a shortened one (2 x 10^5 steps, about a
minute) runs in the default suite, so that `make test` and CI soak the engine too.
"""

import importlib.util
from pathlib import Path

import pytest


def _soak():
    spec = importlib.util.spec_from_file_location("soak", Path(__file__).parents[1] / "benchmarks" / "soak.py")
    soak = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(soak)
    return soak


def _check(res):
    from bandsim.params import RunConfig

    assert res["grains_inside"] and res["all_finite"]
    # the engine stops a run beyond its bound (1.5 x the fastest-impact overlap); a healthy drum
    # stays below the fastest-impact overlap itself, which this check can see fail
    soak_drum = RunConfig(drum_radius=0.048, drum_length=0.08, fill_fraction=0.3)
    assert res["worst_overlap"] < soak_drum.impact_overlap < soak_drum.max_overlap
    # at rest the bed comes to rest: its kinetic energy falls a thousandfold. The paper's friction
    # law lets a resting contact creep (s = F/gamma_t), so a heap keeps compacting and now and then
    # a grain slips, turning potential energy into motion (a late burst of up to a few % of the
    # starting kinetic energy, seen in 20 soaks of 2e5 steps). What the numerics must not do is
    # inject energy (chatter): the mechanical energy, kinetic + gravitational + elastic, never
    # grows between two samples 1,000 steps apart (tolerance 1e-9 J, against the 1e-6 J it loses
    # per sample while a heap creeps, and the ~1e-7 J of kinetic energy chatter at mm/s carries).
    assert res["ke_rest_end_J"] < 1e-3 * res["ke_rest_start_J"]
    assert res["rest_energy_lost_J"] > 0
    assert res["rest_energy_max_increase_J"] < 1e-9


def test_short_soak_no_loss_no_nan_no_gain_at_rest():
    _check(_soak().soak(grains=1000, steps=200_000, rest_steps=100_000))


@pytest.mark.slow
def test_soak_million_steps_no_loss_no_nan_no_gain_at_rest():
    _check(_soak().soak(grains=1000, steps=1_000_000, rest_steps=100_000))

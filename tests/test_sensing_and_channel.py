"""Sensing noise and the predecessor channel (delay, rate, loss), docs/model.md §5.3, §5.4."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scenario_dict, world_from

from platoonlab.engine import embedded
from platoonlab.metrics import summarize


def _paper(duration: float = 3.0, reference: str = "predecessor_position", **changes) -> dict:
    return scenario_dict(
        "paper-short",
        timing__duration=duration,
        timing__steady_after=1.0,
        platoon__reference=reference,
        **changes,
    )


def _run(data: dict, controller: str = "proposed"):
    return embedded.run(world_from(data), controller)


@pytest.mark.parametrize("reference", ["predecessor_target", "predecessor_position"])
def test_ideal_channel_is_exactly_the_undelayed_run(reference: str) -> None:
    plain = _run(_paper(reference=reference))
    chan = _run(_paper(reference=reference) | {"communication": {"delay": 0, "period": 1, "loss": 0.0}})
    assert np.array_equal(plain.log, chan.log)
    assert np.array_equal(plain.acc, chan.acc)
    # and zero-std sensing is exactly noiseless
    quiet = _run(_paper(reference=reference) | {"sensing": {"position": 0.0, "seed": 3}})
    assert np.array_equal(plain.log, quiet.log)


def test_seeded_sensing_noise_is_reproducible_and_batch_invariant() -> None:
    def noisy(seed: int) -> dict:
        return _paper() | {
            "sensing": {"position": 0.01, "heading": 0.005, "speed": 0.02, "yaw_rate": 0.02, "seed": seed}
        }

    a, b, c = _run(noisy(1)), _run(noisy(1)), _run(noisy(2))
    assert np.array_equal(a.log, b.log)
    assert not np.array_equal(a.log, c.log)
    worlds = [world_from(noisy(2)), world_from(noisy(1))]
    batch = embedded.run_batch(worlds, [w.controller("proposed") for w in worlds], log=True)
    assert np.array_equal(batch[1].log, a.log)
    assert np.array_equal(batch[0].log, c.log)
    # the measured speed error the law saw differs from the true one by the noise
    ev_true = a.channel("v") - a.channel("v_c")
    diff = a.channel("e_v") - ev_true
    assert 0.01 < float(np.std(diff)) < 0.03  # speed noise std 0.02 m/s


def test_delayed_channel_enlarges_gap_errors_in_position_mode() -> None:
    """0.1 s of delay at 2 m/s: each follower aims 1 m behind where its predecessor was.

    Measured (proposed, 6 s, steady from 1 s): RMS gap errors 0.105 / 0.224 m without a
    channel, 0.246 / 0.375 m with a 10-period delay.
    """
    plain = summarize(_run(_paper(duration=6.0)))
    late = summarize(_run(_paper(duration=6.0) | {"communication": {"delay": 10}}))
    g0 = [p["rms_gap_steady"] for p in plain["pairs"]]
    g1 = [p["rms_gap_steady"] for p in late["pairs"]]
    assert g0 == pytest.approx([0.105, 0.224], abs=0.005)
    assert g1 == pytest.approx([0.246, 0.375], abs=0.005)
    assert all(b > a + 0.1 for a, b in zip(g0, g1, strict=True))


def test_lossy_and_decimated_channel() -> None:
    """Measured: 0.105 m (ideal), 0.106 m (50 % loss, seed 7), 0.146 m (every 10 periods)."""
    base = summarize(_run(_paper(duration=6.0)))["pairs"][0]["rms_gap_steady"]
    lossy = _paper(duration=6.0) | {"communication": {"loss": 0.5, "seed": 7}}
    a, b = _run(lossy), _run(lossy)
    assert np.array_equal(a.log, b.log)
    g_lossy = summarize(a)["pairs"][0]["rms_gap_steady"]
    slow = summarize(_run(_paper(duration=6.0) | {"communication": {"period": 10}}))
    g_slow = slow["pairs"][0]["rms_gap_steady"]
    assert base < g_lossy < g_slow
    assert g_slow > 1.3 * base  # the reference stalls for up to 0.1 s between broadcasts
    other = summarize(_run(_paper(duration=6.0) | {"communication": {"loss": 0.5, "seed": 8}}))
    assert other["pairs"][0]["rms_gap_steady"] != g_lossy

"""The built-in laws behind one compiled switch: one loop for all, batches that mix them."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scenario_dict, world_from
from numba import njit

from platoonlab.control.asmc import proposed_asmc_law, standard_asmc_law
from platoonlab.control.base import DynamicController
from platoonlab.control.baselines import constant_law, pid_law
from platoonlab.engine import embedded, kernel
from platoonlab.engine.builtin_laws import BUILTIN_LAWS, USER_LAW, law_id

CONTROLLERS = {
    "proposed": {"type": "proposed_asmc"},
    "standard": {"type": "standard_asmc"},
    "pid": {"type": "pid"},
    "open": {"type": "constant", "force": 1.0, "torque": 0.1},
}


@pytest.fixture(scope="module")
def world():  # noqa: ANN201
    data = scenario_dict(
        "paper-short", timing__duration=2.0, timing__steady_after=1.0, controllers=CONTROLLERS
    )
    return world_from(data)


def test_each_built_in_law_has_its_own_number() -> None:
    assert sorted(BUILTIN_LAWS.values()) == list(range(len(BUILTIN_LAWS)))
    assert law_id(proposed_asmc_law) != law_id(standard_asmc_law)
    assert law_id(njit(lambda p, z, inp, dt, out: None)) == USER_LAW


def test_every_built_in_law_runs_the_same_compiled_loop() -> None:
    laws = (proposed_asmc_law, standard_asmc_law, pid_law, constant_law)
    loops = {kernel.kernel_for(law, True, 1) for law in laws}
    assert len(loops) == 1


def test_a_batch_mixing_built_in_laws_is_bit_identical_to_each_law_alone(world) -> None:  # noqa: ANN001
    names = list(CONTROLLERS)
    alone = [embedded.run_batch([world], [world.controller(n)], log=True)[0] for n in names]
    # Nine worlds: a full block of eight and a block of one, each holding several laws.
    order = [names[i % len(names)] for i in range(9)]
    mixed = embedded.run_batch([world] * 9, [world.controller(n) for n in order], log=True)
    for n, res in zip(order, mixed, strict=True):
        want = alone[names.index(n)]
        assert res.controller == n
        np.testing.assert_array_equal(res.log, want.log, err_msg=n)
        np.testing.assert_array_equal(res.acc, want.acc, err_msg=n)
    # The laws differ, so a mix-up of numbers would show.
    assert not np.array_equal(alone[0].acc, alone[1].acc)


def test_a_user_law_is_not_batched_with_another_law(world) -> None:  # noqa: ANN001
    @njit
    def hold(p, z, inp, dt, out):  # noqa: ANN001, ANN202
        out[0] = p[0]
        out[1] = 0.0

    user = DynamicController("mine", "mine", hold, np.array([1.0]), np.zeros(0), ())
    with pytest.raises(ValueError, match="one user law"):
        embedded.run_batch([world, world], [user, world.controller("proposed")])

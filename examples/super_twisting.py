"""A user controller: super-twisting sliding mode control, as a platoonlab plugin.

Name it in a scenario with ``type = "super_twisting:SuperTwisting"`` (this file on
``PYTHONPATH`` or in the folder you run ``platoonlab`` from), e.g.::

    PYTHONPATH=examples platoonlab run examples/super_twisting.toml --out results/sta

Per channel, with the sliding variable of the built-in laws ``s = e + φ ∫e``
(``docs/model.md`` §7.1), the super-twisting algorithm

    u = −Λ s − k₁ |s|^½ sgn(s) + w,   ẇ = −k₂ sgn(s)

is continuous in ``s`` and drives s and ṡ to zero in finite time against a disturbance
with a bounded derivative. ``w`` is integrated exactly over the held period.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from pydantic import BaseModel, Field

from platoonlab.control.base import ControllerPlugin


class SuperTwistingConfig(BaseModel):
    """Gains of both channels (force: ``_v``, torque: ``_w``)."""

    phi_v: float = Field(0.5, gt=0)
    phi_w: float = Field(0.1, gt=0)
    lambda_v: float = Field(3.0, gt=0)
    lambda_w: float = Field(2.0, gt=0)
    k1_v: float = Field(1.5, gt=0)
    k2_v: float = Field(1.0, gt=0)
    k1_w: float = Field(0.3, gt=0)
    k2_w: float = Field(0.2, gt=0)


@njit(cache=True)
def super_twisting_law(p: np.ndarray, z: np.ndarray, inp: np.ndarray, dt: float, out: np.ndarray) -> None:
    """``law(p, z, inp, dt, out)``: p = (φ_v, φ_ω, Λ_v, Λ_ω, k1_v, k2_v, k1_ω, k2_ω),
    z = (∫e_v, ∫e_ω, w_v, w_ω)."""
    ev = inp[0]
    ew = inp[1]
    sv = ev + p[0] * z[0]
    sw = ew + p[1] * z[1]
    sgn_v = 1.0 if sv > 0.0 else (-1.0 if sv < 0.0 else 0.0)
    sgn_w = 1.0 if sw > 0.0 else (-1.0 if sw < 0.0 else 0.0)
    out[0] = -p[2] * sv - p[4] * math.sqrt(abs(sv)) * sgn_v + z[2]
    out[1] = -p[3] * sw - p[6] * math.sqrt(abs(sw)) * sgn_w + z[3]
    out[2] = sv
    out[3] = sw
    out[4] = z[2]
    out[5] = z[3]
    z[2] -= p[5] * sgn_v * dt
    z[3] -= p[7] * sgn_w * dt
    z[0] += ev * dt
    z[1] += ew * dt


def _pack(c: SuperTwistingConfig) -> tuple[list[float], list[float]]:
    return ([c.phi_v, c.phi_w, c.lambda_v, c.lambda_w, c.k1_v, c.k2_v, c.k1_w, c.k2_w],
            [0.0, 0.0, 0.0, 0.0])  # fmt: skip


SuperTwisting = ControllerPlugin(
    law=super_twisting_law,
    config=SuperTwistingConfig,
    pack=_pack,
    state_names=("int_ev", "int_ew", "w_v", "w_w"),
    description="super-twisting SMC (example plugin)",
)

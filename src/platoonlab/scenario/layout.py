"""Layouts of the optional-feature arrays the scenario compiler fills (one row per world).

:func:`platoonlab.scenario.compile.compile_scenario` writes them and the engines read them
(:mod:`platoonlab.engine.features` packs them into the kernel's bundles), so they live
here, below both:

- ``xp`` (NXP,) floats and ``xi`` (NXI,) ints: friction model (docs/model.md §3.4, §3.5),
  tyre wear (§3.7), sensing noise (§5.3) and the predecessor channel (§5.4);
- ``wet`` (P, WET_NP): wet patches ``(xmin, xmax, ymin, ymax, mu_scale, c_scale, t_start,
  t_end)`` (§3.6); ``WET_PAD`` is an empty rectangle;
- ``payload`` (E, PAYLOAD_NP): payload events ``(robot, mode, t, xmin, xmax, ymin, ymax,
  delta_mass, delta_inertia)`` (§5.2); ``PAYLOAD_PAD`` belongs to nobody (robot −2).
"""

from __future__ import annotations

import numpy as np

# Friction models (xi[XI_FMODEL]).
COULOMB_VISCOUS, STRIBECK, LUGRE = 0, 1, 2
FRICTION_MODELS = {"coulomb_viscous": COULOMB_VISCOUS, "stribeck": STRIBECK, "lugre": LUGRE}

# Float parameters per world.
XP_SRATIO, XP_VS, XP_SIGMA0, XP_SIGMA1 = 0, 1, 2, 3
XP_WEAR_MU, XP_WEAR_C, XP_WEAR_FLOOR = 4, 5, 6
XP_SN_POS, XP_SN_TH, XP_SN_V, XP_SN_W = 7, 8, 9, 10
XP_LOSS = 11
NXP = 12
XP_DEFAULT = np.array([1.0, 0.1, 1e4, 100.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0])

# Integer parameters per world.
XI_FMODEL, XI_WEAR, XI_SENSE, XI_SENSE_SEED, XI_COMM, XI_DELAY, XI_PERIOD, XI_COMM_SEED = range(8)
NXI = 8
XI_DEFAULT = np.array([COULOMB_VISCOUS, 0, 0, 0, 0, 0, 1, 0], dtype=np.int64)

WET_NP = 8
WET_PAD = np.array([1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0])  # empty rectangle
PAYLOAD_FIELDS = ("robot", "mode", "t", "x0", "x1", "y0", "y1", "delta_mass", "delta_inertia")
PAY_ROBOT, PAY_MODE, PAY_T, PAY_X0, PAY_X1, PAY_Y0, PAY_Y1, PAY_DM, PAY_DJ = range(9)
PAYLOAD_NP = len(PAYLOAD_FIELDS)
PAYLOAD_PAD = np.array([-2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # robot −2: nobody

"""Named layouts of what the engines record: log channels, metric sums, divergence status.

Metrics, results and reports import these names without importing the kernel. The
layouts of the engines' *inputs* live beside the code that packs them:
:mod:`platoonlab.engine.batch` (the batch arrays, worlds innermost),
:mod:`platoonlab.model.robot`, :mod:`platoonlab.model.terrain` and
:mod:`platoonlab.engine.features`.
"""

from __future__ import annotations

#: Channels logged per robot and control sample (the time series).
CHANNELS = (
    "x",
    "y",
    "theta",
    "v",
    "omega",
    "x_ref",
    "y_ref",
    "theta_ref",
    "v_c",
    "omega_c",
    "e_v",
    "e_omega",
    "F",
    "tau",
    "tau_r",
    "tau_l",
    "s_path",
    "s_ref",
    "zone",
    "s_v",
    "s_w",
    "rho_v",
    "rho_w",
    "z0",
    "z1",
    "z2",
    "z3",
    "z4",
    "z5",
    "z6",
    "z7",
)
NCH = len(CHANNELS)
#: Channel name -> column of the log.
CH = {name: i for i, name in enumerate(CHANNELS)}
#: Controller state slots logged (z0 … z7) and the first of them.
NZ = 8
Z0 = CH["z0"]
#: The law's diagnostics (s_v, s_ω, ρ_v, ρ_ω) start here in the log.
DIAG0 = CH["s_v"]

#: Running metric sums per robot: these scalars, then 4 per region (zones, the default
#: surface, then each bump's window): (n, Σex², Σey², Σgap²).
ACC_BASE = (
    "n",
    "ex2",
    "ey2",
    "n_steady",
    "ex2_steady",
    "ey2_steady",
    "max_pos",
    "effort2",
    "tv_torque",
    "prev_tau_r",
    "prev_tau_l",
    "gap2",
    "gap_euclid2",
    "max_gap",
    "gap2_steady",
    "gap_euclid2_steady",
    "max_gap_euclid",
)
NACC_BASE = len(ACC_BASE)
#: Metric name -> column of the accumulator row.
ACC = {name: i for i, name in enumerate(ACC_BASE)}
#: Per-region block: (n, Σex², Σey², Σgap²).
REGION_N, REGION_EX2, REGION_EY2, REGION_GAP2 = range(4)
REGION_NP = 4


def n_acc(n_zones: int, n_bumps: int) -> int:
    """Length of the accumulator row of one robot (zones + default surface + bumps).

    Parameters
    ----------
    n_zones, n_bumps : int
        Friction zones and bumps of the (padded) arena.
    """
    return NACC_BASE + REGION_NP * (n_zones + 1) + REGION_NP * n_bumps


def region_column(region: int) -> int:
    """First accumulator column of region ``region`` (zones, default, then bumps).

    Parameters
    ----------
    region : int
        The region: zone i is i, the default surface ``n_zones``, bump b
        ``n_zones + 1 + b``.
    """
    return NACC_BASE + REGION_NP * region


#: Divergence causes (``status[w, STATUS_CAUSE]``); OK when the run completed. The first
#: four are the robot's state (docs/model.md §9.10); the last three the dynamic law's
#: output at t_k: a NaN or an infinite force or torque, or non-finite diagnostics.
OK, NONFINITE, SPEED, YAW_RATE, TRACKING = 0, 1, 2, 3, 4
CONTROL_NAN, CONTROL_INF, CONTROL_DIAG = 5, 6, 7
#: Columns of a world's status row: (cause, robot, control sample).
STATUS_CAUSE, STATUS_ROBOT, STATUS_SAMPLE = 0, 1, 2
NSTATUS = 3

"""Tracking and gap metrics of a run (paper Tables I and II; docs/model.md §9).

All metrics are sampled at the control instants. The embedded kernel accumulates
the sums as it runs (so batches need no time series); :func:`acc_from_log` computes
the same sums from a time series, for engines that only log and as an independent
check of the kernel.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from platoonlab.engine.layout import ACC, CH, NACC_BASE, REGION_EX2, REGION_EY2, REGION_GAP2, n_acc
from platoonlab.engine.result import RunResult
from platoonlab.platoon.geometry import near_bump_mask, wrap_arc


def _rms(total: float, n: float) -> float:
    return float(np.sqrt(total / n)) if n > 0 else float("nan")


def acc_from_log(
    log: np.ndarray,
    *,
    gap: float,
    steady_from: int,
    zones: np.ndarray,
    bumps: np.ndarray,
    bump_window: float,
    path_length: float | None,
    headway: float = 0.0,
) -> np.ndarray:
    """Metric sums of the kernel's layout from a (R, K, NCH) time series.

    The sums of docs/model.md §9.1–§9.6 in :data:`platoonlab.engine.layout.ACC` order,
    then per region (zones, default surface, bumps).

    Parameters
    ----------
    log : ndarray, shape (R, K, NCH)
        Logged channels (:data:`platoonlab.engine.layout.CHANNELS`) per robot and sample.
    gap : float
        Desired gap d (m).
    steady_from : int
        First sample of the steady window.
    zones : ndarray, shape (Z, 6)
        Packed friction zones (the log's ``zone`` channel indexes them).
    bumps : ndarray, shape (B, 7)
        Packed bumps.
    bump_window : float
        Distance from a bump's axis segment within which a sample is near it (m).
    path_length : float or None
        The closed path's length, used to wrap arc-length differences; None for an
        open path.
    headway : float
        Headway h of the time-headway spacing policy (s): the desired gap of follower i
        is then d + h·v_i (docs/model.md §8.6); 0 for constant spacing.
    """
    R, K, _ = log.shape
    Z, B = zones.shape[0], bumps.shape[0]
    acc = np.zeros((R, n_acc(Z, B)))
    x, y = log[:, :, CH["x"]], log[:, :, CH["y"]]
    ex, ey = log[:, :, CH["x_ref"]] - x, log[:, :, CH["y_ref"]] - y
    tr, tl = log[:, :, CH["tau_r"]], log[:, :, CH["tau_l"]]
    sp = log[:, :, CH["s_path"]]
    zone = log[:, :, CH["zone"]].astype(int)
    gap2 = np.zeros((R, K))
    st = slice(steady_from, None)
    acc[:, ACC["n"]] = K
    acc[:, ACC["ex2"]] = (ex**2).sum(1)
    acc[:, ACC["ey2"]] = (ey**2).sum(1)
    acc[:, ACC["n_steady"]] = max(K - steady_from, 0)
    acc[:, ACC["ex2_steady"]] = (ex[:, st] ** 2).sum(1)
    acc[:, ACC["ey2_steady"]] = (ey[:, st] ** 2).sum(1)
    acc[:, ACC["max_pos"]] = np.hypot(ex, ey).max(1)
    acc[:, ACC["effort2"]] = (0.5 * (tr**2 + tl**2)).sum(1)
    acc[:, ACC["tv_torque"]] = (np.abs(np.diff(tr, axis=1)) + np.abs(np.diff(tl, axis=1))).sum(1)
    acc[:, ACC["prev_tau_r"]] = tr[:, -1]
    acc[:, ACC["prev_tau_l"]] = tl[:, -1]
    if R > 1:
        desired = gap + headway * log[1:, :, CH["v"]]
        g = desired - wrap_arc(sp[:-1] - sp[1:], path_length)
        e = desired - np.hypot(x[:-1] - x[1:], y[:-1] - y[1:])
        gap2[1:] = g**2
        acc[1:, ACC["gap2"]] = (g**2).sum(1)
        acc[1:, ACC["gap_euclid2"]] = (e**2).sum(1)
        acc[1:, ACC["max_gap"]] = np.abs(g).max(1)
        acc[1:, ACC["gap2_steady"]] = (g[:, st] ** 2).sum(1)
        acc[1:, ACC["gap_euclid2_steady"]] = (e[:, st] ** 2).sum(1)
        acc[1:, ACC["max_gap_euclid"]] = np.abs(e).max(1)
    region = np.where(zone >= 0, zone, Z)
    for reg in range(Z + 1):
        m = region == reg
        base = NACC_BASE + 4 * reg
        acc[:, base] = m.sum(1)
        acc[:, base + REGION_EX2] = np.where(m, ex**2, 0).sum(1)
        acc[:, base + REGION_EY2] = np.where(m, ey**2, 0).sum(1)
        acc[:, base + REGION_GAP2] = np.where(m, gap2, 0).sum(1)
    for b, bump in enumerate(bumps):
        m = near_bump_mask(x, y, bump, bump_window)
        base = NACC_BASE + 4 * (Z + 1) + 4 * b
        acc[:, base] = m.sum(1)
        acc[:, base + REGION_EX2] = np.where(m, ex**2, 0).sum(1)
        acc[:, base + REGION_EY2] = np.where(m, ey**2, 0).sum(1)
        acc[:, base + REGION_GAP2] = np.where(m, gap2, 0).sum(1)
    return acc


def summarize(result: RunResult) -> dict[str, Any]:
    """Metrics of one run: per robot, per pair, per zone and per bump (docs/model.md §9).

    Parameters
    ----------
    result : RunResult
        A finished run (its ``acc`` sums are read; no time series needed).

    Returns
    -------
    dict
        ``robots``: rms_x, rms_y (world frame, x_r − x, y_r − y), their steady versions
        (t ≥ steady_after), max_pos, effort (RMS wheel torque, N·m) and chattering (total
        variation of the wheel torques per second, N·m/s); ``pairs``: rms_gap (along
        the path), rms_gap_euclid (straight line), max_gap, their steady versions;
        ``zones`` and ``bumps``: rms_x, rms_y per robot and rms_gap per pair, with the
        number of samples in each region.
    """
    a = result.acc
    R = a.shape[0]
    robots = []
    for i, name in enumerate(result.robots):
        n, ns = a[i, ACC["n"]], a[i, ACC["n_steady"]]
        robots.append(
            {
                "name": name,
                "rms_x": _rms(a[i, ACC["ex2"]], n),
                "rms_y": _rms(a[i, ACC["ey2"]], n),
                "rms_x_steady": _rms(a[i, ACC["ex2_steady"]], ns),
                "rms_y_steady": _rms(a[i, ACC["ey2_steady"]], ns),
                "max_pos": float(a[i, ACC["max_pos"]]),
                "effort": _rms(a[i, ACC["effort2"]], n),
                "chattering": float(a[i, ACC["tv_torque"]] / max(result.duration, 1e-12)),
            }
        )
    pairs = []
    for i in range(1, R):
        n, ns = a[i, ACC["n"]], a[i, ACC["n_steady"]]
        pairs.append(
            {
                "name": f"{result.robots[i - 1]}-{result.robots[i]}",
                "rms_gap": _rms(a[i, ACC["gap2"]], n),
                "rms_gap_euclid": _rms(a[i, ACC["gap_euclid2"]], n),
                "max_gap": float(a[i, ACC["max_gap"]]),
                "rms_gap_steady": _rms(a[i, ACC["gap2_steady"]], ns),
                "rms_gap_euclid_steady": _rms(a[i, ACC["gap_euclid2_steady"]], ns),
                "max_gap_euclid": float(a[i, ACC["max_gap_euclid"]]),
            }
        )
    Z = len(result.zone_names)
    regions = {
        "zones": [(nm, NACC_BASE + 4 * k) for k, nm in enumerate(result.zone_names)]
        + [("default", NACC_BASE + 4 * Z)],
        "bumps": [(f"bump{b + 1}", NACC_BASE + 4 * (Z + 1) + 4 * b) for b in range(result.n_bumps)],
    }
    out: dict[str, Any] = {"robots": robots, "pairs": pairs}
    for key, items in regions.items():
        block: dict[str, Any] = {}
        for label, base in items:
            block[label] = {
                "robots": [
                    {
                        "name": result.robots[i],
                        "n": int(a[i, base]),
                        "rms_x": _rms(a[i, base + 1], a[i, base]),
                        "rms_y": _rms(a[i, base + 2], a[i, base]),
                    }
                    for i in range(R)
                ],
                "pairs": [
                    {
                        "name": f"{result.robots[i - 1]}-{result.robots[i]}",
                        "n": int(a[i, base]),
                        "rms_gap": _rms(a[i, base + 3], a[i, base]),
                    }
                    for i in range(1, R)
                ],
            }
        out[key] = block
    return out

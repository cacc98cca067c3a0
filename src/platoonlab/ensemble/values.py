"""The values of the paper's Tables I and II of one run, by name (docs/model.md §9.1, §9.4).

One flat view of a run's summary that the sensitivity probe, the ensemble tables and the
claims all read, so "every table value" means the same rows everywhere.
"""

from __future__ import annotations

from typing import Any, NamedTuple

WINDOWS = ("whole", "steady")


class Key(NamedTuple):
    """The name of one table value.

    Attributes
    ----------
    table : str
        ``table1_tracking`` or ``table2_gap``.
    row : str
        Robot name (Table I) or pair name ``a-b`` (Table II).
    quantity : str
        ``x``, ``y`` (RMS tracking error, m), ``gap`` (RMS gap error along the path, m)
        or ``gap_line`` (straight-line, m).
    window : str
        ``whole`` (the whole run) or ``steady`` (t ≥ timing.steady_after).
    """

    table: str
    row: str
    quantity: str
    window: str

    def label(self) -> str:
        """Words for a page: ``robot2 RMS x (steady)``."""
        what = {"x": "RMS x", "y": "RMS y", "gap": "RMS gap", "gap_line": "RMS straight-line gap"}
        return f"{self.row} {what[self.quantity]} ({self.window})"


def table_values(summary: dict[str, Any]) -> dict[Key, float]:
    """Every value of Tables I and II in a run's summary.

    Parameters
    ----------
    summary : dict
        :func:`platoonlab.metrics.summarize` of the run.

    Returns
    -------
    dict of Key to float
        RMS errors (m); NaN where the run has no sample in the window.
    """
    out: dict[Key, float] = {}
    for r in summary["robots"]:
        for q in ("x", "y"):
            out[Key("table1_tracking", r["name"], q, "whole")] = r[f"rms_{q}"]
            out[Key("table1_tracking", r["name"], q, "steady")] = r[f"rms_{q}_steady"]
    for p in summary["pairs"]:
        out[Key("table2_gap", p["name"], "gap", "whole")] = p["rms_gap"]
        out[Key("table2_gap", p["name"], "gap", "steady")] = p["rms_gap_steady"]
        out[Key("table2_gap", p["name"], "gap_line", "whole")] = p["rms_gap_euclid"]
        out[Key("table2_gap", p["name"], "gap_line", "steady")] = p["rms_gap_euclid_steady"]
    return out

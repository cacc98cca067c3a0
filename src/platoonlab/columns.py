"""What every logged column and exported field holds: the one place that says so.

Each entry gives a column's unit, what it is, and, for a column computed from others,
the formula as text, written in column names (``e_v`` is ``v − v_c``). The Parquet
field metadata and the ``platoonlab.columns`` JSON of ``timeseries.parquet``
(:mod:`platoonlab.report.timeseries`), the MCAP schemas
(:mod:`platoonlab.export.foxglove`), the ROS 2 bag's custom data
(:mod:`platoonlab.export.rosbag2`) and the README's column table
(``scripts/columns_table.py``, checked by a test) all read it; the signs are those of
the code that writes the data, which docs/model.md states (§6.3 for the speed errors,
§2.4 for the body force and torque, §9.4 for the gap errors).

The formulas use, besides column names, the symbols of :data:`SYMBOLS` (the robot's R
and L, T_c, d, φ_v, φ_ω, ``[i−1]`` and ``wrap``).

Only the standard library is imported, so that the engine-free parts (report, export,
scripts) can read it cheaply.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Column:
    """One column of ``timeseries.parquet`` or one field an exporter derives from them.

    Attributes
    ----------
    name : str
        Column name, as in the file.
    unit : str
        SI unit; ``"–"`` for a dimensionless or categorical column.
    description : str
        What the column holds, without the formula.
    formula : str
        The column in terms of others (column names and the :data:`SYMBOLS`); ``""``
        for a column the engine logs directly.
    section : str
        The section of docs/model.md that defines it (``"§6.3"``), or ``""``.
    """

    name: str
    unit: str
    description: str
    formula: str = ""
    section: str = ""

    @property
    def text(self) -> str:
        """The description with the formula and the model section, in one line."""
        out = self.description
        if self.formula:
            out += f": {self.name} = {self.formula}"
        if self.section:
            out += f" (docs/model.md {self.section})"
        return out

    def metadata(self) -> dict[str, str]:
        """``{"unit", "description"[, "formula"]}``: what a file stores for the column."""
        meta = {"unit": self.unit, "description": self.text}
        if self.formula:
            meta["formula"] = self.formula
        return meta


#: The symbols the formulas use besides column names, with their meaning.
SYMBOLS: tuple[tuple[str, str], ...] = (
    ("R", "the robot's wheel radius (docs/model.md §2.2)"),
    ("L", "the robot's half track (§2.2)"),
    ("T_c", "the control period (§1)"),
    (
        "d",
        "the spacing policy's desired gap: `platoon.gap`, plus h·v[i] with time headway h "
        "and the follower's speed v[i] (§8.6)",
    ),
    ("φ_v, φ_ω", "the sliding-variable gains of the controller (§7.1)"),
    ("[i−1]", "the robot ahead of robot i at the same instant"),
    (
        "wrap",
        "an angle wrapped to [−π, π), an arc-length difference to (−ℓ/2, ℓ/2] on a "
        "closed path of length ℓ (§9.4)",
    ),
)


def _c(name: str, unit: str, description: str, formula: str = "", section: str = "") -> Column:
    return Column(name, unit, description, formula, section)


_GAIN = "adaptive gain at t_k, before the law updates it"
_MJ = " (MuJoCo and DART runs only)"

#: The columns of ``timeseries.parquet``, in the order the file has them.
TIMESERIES: tuple[Column, ...] = (
    _c("controller", "–", "controller label of the run"),
    _c("robot", "–", "robot name, leader first"),
    _c("t", "s", "control instant t_k = k·T_c", section="§1"),
    _c("x", "m", "position x of the wheel axle's centre, world frame", section="§1"),
    _c("y", "m", "position y of the wheel axle's centre, world frame", section="§1"),
    _c("theta", "rad", "heading, counter-clockwise from +x, not wrapped", section="§1"),
    _c("v", "m/s", "forward speed (true state)", section="§1"),
    _c("omega", "rad/s", "yaw rate (true state)", section="§1"),
    _c("x_ref", "m", "reference position x", section="§8"),
    _c("y_ref", "m", "reference position y", section="§8"),
    _c("theta_ref", "rad", "reference heading", section="§8"),
    _c("v_c", "m/s", "forward speed commanded by the kinematic law", section="§6.2"),
    _c("omega_c", "rad/s", "yaw rate commanded by the kinematic law", section="§6.2"),
    _c(
        "e_v",
        "m/s",
        "speed error, measured minus commanded (v as the law measures it: the "
        "logged v unless sensing noise is on)",
        "v − v_c",
        "§6.3",
    ),
    _c(
        "e_omega",
        "rad/s",
        "yaw-rate error, measured minus commanded (ω as the law measures "
        "it: the logged omega unless sensing noise is on)",
        "omega − omega_c",
        "§6.3",
    ),
    _c(
        "F",
        "N",
        "body force the wheels apply, from the wheel torques after their clipping "
        "to ±τ_max (the law's request before the clipping is not logged)",
        "(tau_r + tau_l) / R",
        "§2.4",
    ),
    _c(
        "tau",
        "N·m",
        "yaw torque the wheels apply, from the clipped wheel torques",
        "L · (tau_r − tau_l) / R",
        "§2.4",
    ),
    _c("tau_r", "N·m", "right wheel torque, clipped to ±τ_max, held over the period", section="§2.4"),
    _c("tau_l", "N·m", "left wheel torque, clipped to ±τ_max, held over the period", section="§2.4"),
    _c("s_path", "m", "arc length of the robot's projection on the path", section="§8.1"),
    _c("s_ref", "m", "arc length of the robot's reference point", section="§8"),
    _c(
        "zone",
        "–",
        "friction zone under the robot's centre: its index in zone_names order; "
        "the number of zones stands for the default surface",
        section="§3.3",
    ),
    _c(
        "zone_name",
        "–",
        "friction zone under the robot's centre by name ('default' outside every zone)",
        section="§3.3",
    ),
    _c(
        "s_v",
        "m/s",
        "sliding variable of the force law (ASMCs; the PI law writes e_v)",
        "e_v + φ_v · int_ev",
        "§7.1",
    ),
    _c(
        "s_w",
        "rad/s",
        "sliding variable of the torque law (ASMCs; the PI law writes e_omega)",
        "e_omega + φ_ω · int_ew",
        "§7.1",
    ),
    _c(
        "rho_v",
        "N",
        "switching gain of the force law (standard ASMC: K_v; the PI law writes 0)",
        "K_v0 + K_v1 · hypot(e_v, int_ev) + K_w2 · hypot(e_omega, int_ew)",
        "§7.2",
    ),
    _c(
        "rho_w",
        "N·m",
        "switching gain of the torque law (standard ASMC: K_w; the PI law writes 0)",
        "K_w0 + K_w1 · hypot(e_omega, int_ew) + K_v2 · hypot(e_v, int_ev)",
        "§7.2",
    ),
    _c(
        "int_ev",
        "m",
        "integral of e_v over [0, t_k), a left Riemann sum (0 at t = 0)",
        "Σ_{j<k} e_v[j] · T_c",
        "§7.5",
    ),
    _c(
        "int_ew",
        "rad",
        "integral of e_omega over [0, t_k), a left Riemann sum (0 at t = 0)",
        "Σ_{j<k} e_omega[j] · T_c",
        "§7.5",
    ),
    _c("K_v", "N", f"standard ASMC's {_GAIN}", section="§7.6"),
    _c("K_w", "N·m", f"standard ASMC's {_GAIN}", section="§7.6"),
    _c("K_v0", "N", f"proposed ASMC's {_GAIN}", section="§7.3"),
    _c("K_v1", "N per unit ξ_v", f"proposed ASMC's {_GAIN}", section="§7.3"),
    _c("K_w2", "N per unit ξ_ω", f"proposed ASMC's {_GAIN}", section="§7.3"),
    _c("K_w0", "N·m", f"proposed ASMC's {_GAIN}", section="§7.3"),
    _c("K_w1", "N·m per unit ξ_ω", f"proposed ASMC's {_GAIN}", section="§7.3"),
    _c("K_v2", "N·m per unit ξ_v", f"proposed ASMC's {_GAIN}", section="§7.3"),
    _c(
        "gap_error",
        "m",
        "gap error to the predecessor along the path, positive when closer "
        "than d, the spacing policy's desired gap (Table II's); NaN for the leader",
        "d − wrap(s_path[i−1] − s_path[i])",
        "§9.4",
    ),
    _c(
        "gap_error_line",
        "m",
        "straight-line gap error to the predecessor, same d and sign; NaN for the leader",
        "d − hypot(x[i−1] − x[i], y[i−1] − y[i])",
        "§9.4",
    ),
    _c("lateral_slip", "m/s", f"sideways speed of the chassis, body frame{_MJ}", section="§10.5"),
    _c(
        "wheel_slip_r",
        "m/s",
        f"right rim speed R·φ̇_r minus the ground speed v + L·ω of the wheel centre{_MJ}",
        section="§10.5",
    ),
    _c(
        "wheel_slip_l",
        "m/s",
        f"left rim speed R·φ̇_l minus the ground speed v − L·ω of the wheel centre{_MJ}",
        section="§10.5",
    ),
    _c("pitch", "deg", f"chassis pitch{_MJ}", section="§10.5"),
    _c("z", "m", f"axle height above the road{_MJ}", section="§10.5"),
)

#: Fields the exporters compute from the columns (MCAP ``platoonlab.Tracking``, the bag).
DERIVED: tuple[Column, ...] = (
    _c("e_x", "m", "position error x, world frame", "x_ref − x", "§9.3"),
    _c("e_y", "m", "position error y, world frame", "y_ref − y", "§9.3"),
    _c("e_pos", "m", "distance to the reference point", "hypot(e_x, e_y)", "§9.3"),
    _c("e_theta", "rad", "heading error, wrapped to [−π, π)", "wrap(theta_ref − theta)", "§6.1"),
    _c("wheel_speed_r", "rad/s", "right wheel speed without slip", "(v + L · omega) / R", "§2.2"),
    _c("wheel_speed_l", "rad/s", "left wheel speed without slip", "(v − L · omega) / R", "§2.2"),
    _c(
        "wheel_angle_r",
        "rad",
        "right wheel angle without slip, 0 at the first sample: the "
        "trapezoidal integral of wheel_speed_r over the samples",
        "Σ_{j<k} (wheel_speed_r[j] + wheel_speed_r[j+1]) · T_c / 2",
        "§2.2",
    ),
    _c(
        "wheel_angle_l",
        "rad",
        "left wheel angle without slip, 0 at the first sample: the "
        "trapezoidal integral of wheel_speed_l over the samples",
        "Σ_{j<k} (wheel_speed_l[j] + wheel_speed_l[j+1]) · T_c / 2",
        "§2.2",
    ),
)

#: Name -> entry, the time-series columns and the derived fields together.
COLUMNS: dict[str, Column] = {c.name: c for c in (*TIMESERIES, *DERIVED)}

#: The README's column table: rows of (columns, what they are); units come from the entries.
README_ROWS: tuple[tuple[tuple[str, ...], str], ...] = (
    (("controller", "robot"), "run label, robot name (leader first)"),
    (("t",), "control instant"),
    (("x", "y", "theta"), "pose of the axle's centre in the world frame"),
    (("v", "omega"), "forward speed, yaw rate"),
    (("x_ref", "y_ref", "theta_ref"), "reference pose"),
    (("v_c", "omega_c"), "kinematic law's commands"),
    (("e_v", "e_omega"), "speed errors, measured minus commanded"),
    (("F", "tau"), "body force and yaw torque the clipped wheel torques apply"),
    (("tau_r", "tau_l"), "right and left wheel torque (clipped to ±τ_max)"),
    (("s_path", "s_ref"), "arc length of the robot's projection and of its reference"),
    (("zone", "zone_name"), "friction zone index and name (`default` outside every zone)"),
    (("s_v", "s_w"), "sliding variables (ASMCs)"),
    (("rho_v", "rho_w"), "switching gains (proposed ASMC; the standard's are K_v, K_w)"),
    (("int_ev", "int_ew"), "integrals of the speed errors over [0, t)"),
    (("K_v", "K_w"), "standard ASMC's adaptive gains"),
    (("K_v0", "K_v1", "K_w2"), "proposed ASMC's force-channel gains"),
    (("K_w0", "K_w1", "K_v2"), "proposed ASMC's torque-channel gains"),
    (
        ("gap_error", "gap_error_line"),
        "gap error to the predecessor along the path and straight-line (NaN for the leader)",
    ),
    (("lateral_slip", "wheel_slip_r", "wheel_slip_l", "pitch", "z"), "MuJoCo and DART runs only"),
)

_UNKNOWN = {"unit": "?", "description": "?"}


def column(name: str) -> Column:
    """The entry of a column or derived field.

    Parameters
    ----------
    name : str
        A name of :data:`COLUMNS`.

    Raises
    ------
    KeyError
        For a name the registry lacks.
    """
    return COLUMNS[name]


def metadata(names: list[str] | tuple[str, ...]) -> dict[str, dict[str, str]]:
    """Name -> ``{"unit", "description"[, "formula"]}`` for each of ``names``.

    Parameters
    ----------
    names : sequence of str
        Column names; one the registry lacks gets unit and description ``"?"``.
    """
    return {n: COLUMNS[n].metadata() if n in COLUMNS else dict(_UNKNOWN) for n in names}


def _cell(parts: list[str]) -> str:
    return parts[0] if len(set(parts)) == 1 else ", ".join(parts)


def markdown_table() -> str:
    """The README's Markdown table of the ``timeseries.parquet`` columns.

    One row per :data:`README_ROWS` entry: the columns, their units (one when they
    agree), the row's text and the formulas of its formula-defined columns; then a line
    with the :data:`SYMBOLS` the formulas use.

    Returns
    -------
    str
        The table, header and separator included, and the symbols' line, ending in a
        newline.
    """
    lines = ["| column | unit | what |", "|---|---|---|"]
    for names, what in README_ROWS:
        cols = [COLUMNS[n] for n in names]
        formulas = [f"`{c.name} = {c.formula}`" for c in cols if c.formula]
        text = what + (": " + ", ".join(formulas) if formulas else "")
        names_cell = ", ".join(f"`{n}`" for n in names)
        cells = [names_cell, _cell([c.unit for c in cols]), text]
        if any("|" in cell for cell in cells):
            raise ValueError(f"a '|' in the README row of {names_cell} would split its cell")
        lines.append("| " + " | ".join(cells) + " |")
    legend = "; ".join(f"{sym}: {what}" for sym, what in SYMBOLS)
    return "\n".join(lines) + f"\n\nIn the formulas {legend}.\n"

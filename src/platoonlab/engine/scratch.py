"""The block plant's working memory: the rows of the scratch vector and their offsets.

The block plant (:mod:`platoonlab.engine.plant`, :mod:`platoonlab.engine.plant_rhs`)
keeps everything it works on for one robot and one block of ``lanes`` consecutive worlds
in one float vector ``scr`` of ``NSCRATCH`` = (number of rows) × ``lanes`` entries: row
after row, each ``lanes`` values wide, world i of the block at column i. A row is named
by the offset of its first entry, ``index × lanes``; the offsets are module constants
(``X0``, ``K1``, ``MUR``, …) because constant offsets and trip counts are what lets the
compiler vectorize every loop without run-time alias checks. A *group* of five rows
(x, y, θ, v, ω, or their derivatives) is named by its first row; row q of a group is at
``base + q·Q``, with the row stride ``Q`` = ``lanes``.

The rows, in order (units SI, as ``docs/model.md`` §1):

- ``X0`` … ``W0``: the state (x, y, θ, v, ω) at the start of the physics step, advanced
  in place by the integrator (m, m, rad, m/s, rad/s);
- ``XS`` …: a Runge–Kutta stage's input state (same five rows);
- ``K1`` … ``K4``: the four stage derivatives (ẋ, ẏ, θ̇, v̇, ω̇), five rows each;
- ``COS``, ``SIN``: cos θ, sin θ of the state being evaluated;
- ``XR``, ``YR``, ``XL``, ``YL``: the right and left wheels' contact points (m);
- ``VR``, ``VL``: rim speeds v ± ωL (m/s); ``UR``, ``UL``: v_j/ε; ``TR``, ``TL``:
  tanh(v_j/ε), the smooth sign of §3.1;
- ``MUR``, ``CR``, ``MUL``, ``CL``: μ and c (N·s/m) of the surface under each wheel;
- ``GXR``, ``GYR``, ``GXL``, ``GYL``: the terrain gradient ∇h under each wheel;
- ``FORCE``, ``TORQUE``, ``MASS``, ``INERTIA``, ``HALF``, ``HALF_MG``, ``EPS``: the
  robot over the period: F (N), τ (N·m), m (kg), J (kg·m²), L (m), m g/2 (N), ε (m/s);
- ``DV1``, ``DW1``, ``DVM``, ``DWM``, ``DV4``, ``DW4``: d_v (N) and d_ω (N·m) at the
  step's start, middle and end (§5.1);
- ``NOISE_V``, ``NOISE_W``: the period's held noise of d_v, d_ω.

The module constants are the layout of blocks of :data:`~platoonlab.engine.vecmath.LANES`
worlds; :func:`layout` gives the layout of any width, which
:func:`platoonlab.engine.plant.variant` binds into the plant's helpers.
"""

from __future__ import annotations

from platoonlab.engine.vecmath import LANES

_ROWS = (
    "x0", "y0", "th0", "v0", "w0",  # the state at the start of the step
    "xs", "ys", "ths", "vs", "ws",  # a stage's input
    *(f"k{s}_{q}" for s in range(1, 5) for q in ("x", "y", "th", "v", "w")),  # stage derivatives
    "cos", "sin", "xr", "yr", "xl", "yl",  # heading; wheel contact points (right at −L)
    "vr", "vl", "ur", "ul", "tr", "tl",  # rim speeds v ± ωL, v_j/ε, tanh(v_j/ε)
    "mur", "cr", "mul", "cl", "gxr", "gyr", "gxl", "gyl",  # surface and slope under each wheel
    "force", "torque", "mass", "inertia", "half", "half_mg", "eps",  # the robot over the period
    "dv1", "dw1", "dvm", "dwm", "dv4", "dw4",  # d_v, d_ω at t, t + h/2, t + h
    "noise_v", "noise_w",  # the period's held noise of d_v, d_ω
)  # fmt: skip
#: Offset constant -> scratch row it names (the constants are ``row index × LANES``).
_CONSTANTS = {
    "X0": "x0", "Y0": "y0", "TH0": "th0", "V0": "v0", "W0": "w0", "XS": "xs",
    "K1": "k1_x", "K2": "k2_x", "K3": "k3_x", "K4": "k4_x",  # each 5 rows: ẋ, ẏ, θ̇, v̇, ω̇
    "COS": "cos", "SIN": "sin", "XR": "xr", "YR": "yr", "XL": "xl", "YL": "yl",
    "VR": "vr", "VL": "vl", "UR": "ur", "UL": "ul", "TR": "tr", "TL": "tl",
    "MUR": "mur", "CR": "cr", "MUL": "mul", "CL": "cl",
    "GXR": "gxr", "GYR": "gyr", "GXL": "gxl", "GYL": "gyl",
    "FORCE": "force", "TORQUE": "torque", "MASS": "mass", "INERTIA": "inertia",
    "HALF": "half", "HALF_MG": "half_mg", "EPS": "eps",
    "DV1": "dv1", "DW1": "dw1", "DVM": "dvm", "DWM": "dwm", "DV4": "dv4", "DW4": "dw4",
    "NOISE_V": "noise_v", "NOISE_W": "noise_w",
}  # fmt: skip


def layout(lanes: int) -> dict[str, int]:
    """The scratch layout for blocks of ``lanes`` worlds.

    Parameters
    ----------
    lanes : int
        Worlds per block, the width of every row (:data:`~platoonlab.engine.vecmath.LANES`
        for a batch that fills a block, 1 for a batch of fewer worlds).

    Returns
    -------
    dict of str to int
        Every offset constant of the module (``X0``, ``K1``, …: row index × ``lanes``),
        ``Q`` (the stride between the rows of a group, = ``lanes``), ``LANES``
        (= ``lanes``) and ``NSCRATCH`` (the length of the scratch vector).
    """
    out = {c: _ROWS.index(row) * lanes for c, row in _CONSTANTS.items()}
    out.update(Q=lanes, LANES=lanes, NSCRATCH=len(_ROWS) * lanes)
    return out


# The default layout (blocks of LANES worlds); plant.variant() rebinds them for others.
_DEFAULT = layout(LANES)
X0 = _DEFAULT["X0"]
Y0 = _DEFAULT["Y0"]
TH0 = _DEFAULT["TH0"]
V0 = _DEFAULT["V0"]
W0 = _DEFAULT["W0"]
XS = _DEFAULT["XS"]
K1 = _DEFAULT["K1"]
K2 = _DEFAULT["K2"]
K3 = _DEFAULT["K3"]
K4 = _DEFAULT["K4"]
COS = _DEFAULT["COS"]
SIN = _DEFAULT["SIN"]
XR = _DEFAULT["XR"]
YR = _DEFAULT["YR"]
XL = _DEFAULT["XL"]
YL = _DEFAULT["YL"]
VR = _DEFAULT["VR"]
VL = _DEFAULT["VL"]
UR = _DEFAULT["UR"]
UL = _DEFAULT["UL"]
TR = _DEFAULT["TR"]
TL = _DEFAULT["TL"]
MUR = _DEFAULT["MUR"]
CR = _DEFAULT["CR"]
MUL = _DEFAULT["MUL"]
CL = _DEFAULT["CL"]
GXR = _DEFAULT["GXR"]
GYR = _DEFAULT["GYR"]
GXL = _DEFAULT["GXL"]
GYL = _DEFAULT["GYL"]
FORCE = _DEFAULT["FORCE"]
TORQUE = _DEFAULT["TORQUE"]
MASS = _DEFAULT["MASS"]
INERTIA = _DEFAULT["INERTIA"]
HALF = _DEFAULT["HALF"]
HALF_MG = _DEFAULT["HALF_MG"]
EPS = _DEFAULT["EPS"]
DV1 = _DEFAULT["DV1"]
DW1 = _DEFAULT["DW1"]
DVM = _DEFAULT["DVM"]
DWM = _DEFAULT["DWM"]
DV4 = _DEFAULT["DV4"]
DW4 = _DEFAULT["DW4"]
NOISE_V = _DEFAULT["NOISE_V"]
NOISE_W = _DEFAULT["NOISE_W"]
Q = _DEFAULT["Q"]
NSCRATCH = _DEFAULT["NSCRATCH"]
#: Row name (``"x0"``, ``"k1_v"``, ``"mur"``, …) -> its offset in the default layout.
ROW = {name: i * LANES for i, name in enumerate(_ROWS)}

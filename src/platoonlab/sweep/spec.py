"""The sweep file: a base scenario, the controllers, and the factors to vary.

Example (``examples/sweep_q3_payload.toml``)::

    name = "q3_payload"
    base = "paper"                       # built-in name or scenario TOML (relative to this file)
    controllers = ["standard", "proposed"]

    [fixed]                              # set in every variant
    "timing.duration" = 75.0

    [factors."arena.zones.Q3.mu"]        # a grid: values = [...] or linspace = [a, b, n]
    linspace = [0.05, 0.25, 5]

    [factors."platoon.robot.payload"]
    values = [0.0, 0.5, 1.0, 1.5]

    [factors."disturbance.force_noise"]  # a seeded random factor
    dist = "uniform"                     # uniform (low, high), normal (mean, sigma), loguniform
    low = 0.0
    high = 0.5
    n = 8
    seed = 1

Factors combine as a cartesian product; factors that share a ``group`` are zipped
instead (equal lengths required), e.g. a joint Monte Carlo sample of several factors.
"""

from __future__ import annotations

import zlib
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from platoonlab.errors import ScenarioError
from platoonlab.input_files import read_toml
from platoonlab.validation import FiniteFloat, Name, StrictModel, format_validation_error

#: The engines a sweep may run on.
EngineName = Literal["embedded", "mujoco", "dart"]


class Factor(StrictModel):
    """One varied field: a grid (``values`` or ``linspace``) or a seeded distribution.

    Exactly one of ``values``, ``linspace`` and ``dist`` is given. A factor's values are
    in the unit of the scenario field its dotted path names (e.g. ``arena.zones.Q3.mu``:
    dimensionless, ``platoon.robot.payload``: kg); the validated scenario checks them.

    Attributes
    ----------
    values : list, optional
        Explicit grid: the values to run, in order (at least one; any type the field
        accepts).
    linspace : (float, float, int), optional
        ``[a, b, n]``: ``n`` ≥ 1 evenly spaced floats from ``a`` to ``b``, both included
        (:func:`numpy.linspace`).
    dist : {"uniform", "normal", "loguniform"}, optional
        A seeded random factor of ``n`` draws: uniform on [``low``, ``high``), normal of
        ``mean`` and ``sigma``, or log-uniform (``exp`` of a uniform on
        [ln ``low``, ln ``high``), needs ``low`` > 0).
    low, high : float, optional
        Bounds of a uniform or log-uniform ``dist`` (required there, ``high`` > ``low``).
    mean, sigma : float, optional
        Mean and standard deviation (> 0) of a normal ``dist`` (required there).
    n : int, optional
        Number of draws of a ``dist`` factor (≥ 1; required there).
    seed : int, optional
        Seed (≥ 0) of a ``dist`` factor's draws; ``None`` seeds them from the sweep's
        ``seed`` and the factor's path (see :meth:`expand`).
    group : str, optional
        Factors of one group are zipped (their i-th values go together, equal lengths
        required) instead of entering the cartesian product; ``None``: a factor of its own.
    """

    values: list[Any] | None = None
    linspace: tuple[FiniteFloat, FiniteFloat, int] | None = None
    dist: Literal["uniform", "normal", "loguniform"] | None = None
    low: FiniteFloat | None = None
    high: FiniteFloat | None = None
    mean: FiniteFloat | None = None
    sigma: FiniteFloat | None = None
    n: int | None = None
    seed: int | None = Field(default=None, ge=0)
    group: str | None = None

    @model_validator(mode="after")
    def _kind(self) -> Factor:
        given = [k for k in ("values", "linspace", "dist") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "needs exactly one of values = [...], linspace = [a, b, n] or dist = 'uniform' | 'normal'"
                f" | 'loguniform', got {', '.join(given) or 'none'}"
            )
        if self.values is not None and not self.values:
            raise ValueError("empty grid (values = []); give at least one value")
        if self.linspace is not None and self.linspace[2] < 1:
            raise ValueError(f"empty grid (linspace n must be ≥ 1, got {self.linspace[2]})")
        if self.dist is None:
            extra = [k for k in ("low", "high", "mean", "sigma", "n", "seed") if getattr(self, k) is not None]
            if extra:
                raise ValueError(f"keys {', '.join(extra)} are only for dist factors")
            return self
        if self.n is None or self.n < 1:
            raise ValueError(f"a dist factor needs n ≥ 1 samples, got n = {self.n}")
        if self.dist in ("uniform", "loguniform"):
            if self.low is None or self.high is None:
                raise ValueError(f"low and high are required for dist = {self.dist!r}")
            if not self.high > self.low:
                raise ValueError(
                    f"invalid distribution: high must be above low = {self.low:g}, got {self.high:g}"
                )
            if self.dist == "loguniform" and self.low <= 0:
                raise ValueError(f"invalid distribution: loguniform needs low > 0, got low = {self.low:g}")
        else:
            if self.mean is None or self.sigma is None:
                raise ValueError("mean and sigma are required for dist = 'normal'")
            if self.sigma <= 0:
                raise ValueError(f"invalid distribution: normal needs sigma > 0, got sigma = {self.sigma:g}")
        return self

    def expand(self, path: str, sweep_seed: int) -> list[Any]:
        """The factor's values: the grid, or ``n`` seeded draws.

        Without an explicit ``seed`` the draws are seeded by the sweep's ``seed`` and the
        factor's path, so two factors never share a stream by accident.

        Parameters
        ----------
        path : str
            The factor's dotted path (its key in ``[factors]``); its CRC-32 is part of
            the default seed.
        sweep_seed : int
            The sweep file's ``seed``, used when the factor has no ``seed`` of its own.

        Returns
        -------
        list
            The grid as given (``values``), the ``linspace`` points or the ``n`` draws,
            as Python floats except for ``values``.
        """
        if self.values is not None:
            return list(self.values)
        if self.linspace is not None:
            a, b, n = self.linspace
            return [float(v) for v in np.linspace(a, b, n)]
        seed = self.seed if self.seed is not None else [sweep_seed, zlib.crc32(path.encode())]
        rng = np.random.default_rng(seed)
        if self.dist == "uniform":
            draws = rng.uniform(self.low, self.high, self.n)
        elif self.dist == "loguniform":
            draws = np.exp(rng.uniform(np.log(self.low), np.log(self.high), self.n))
        else:
            draws = rng.normal(self.mean, self.sigma, self.n)
        return [float(v) for v in draws]


class SweepSpec(StrictModel):
    """A validated sweep file.

    Attributes
    ----------
    name : str
        Name of the sweep (a file-name-safe label, shown in the report); default
        ``"sweep"``.
    description : str
        Free text about the sweep.
    base : str
        The base scenario every variant starts from: a built-in name (default
        ``"paper"``) or a scenario TOML file, relative to the sweep file's folder.
    controllers : list of str, optional
        Controllers of the base scenario to run on every variant (at least one);
        ``None``: all of them.
    engine : {"embedded", "mujoco", "dart"} or list of them
        The engine of the runs (default ``"embedded"``, batched; the contact engines of
        docs/model.md §10.5 and §10.6 run a batch's worlds one at a time). The run hash
        includes it, so one results folder keeps each engine's runs apart. A list (no
        repeats) runs every variant on each engine: ``engine`` is then one more factor
        of the results.
    batch_size : int
        Most runs (worlds) per batch, i.e. per compiled kernel call (≥ 1, default 64);
        also what the memory budget is checked against.
    timeseries : bool
        Keep each run's full time series (``DIR/timeseries/<run_hash>.parquet``); off
        (default), a batch keeps only the running metrics.
    expect_divergence : bool
        Runs are expected to diverge (e.g. a sweep for the stability limit): diverged
        runs do not make ``platoonlab sweep`` exit with code 3.
    replicates : int
        Runs of each variant (≥ 1, default 1), with scenario seeds s, s + 1, … where s
        is the scenario's own ``seed`` (after ``fixed``): an extra ``seed`` axis, so no
        ``seed`` factor may be given.
    seed : int
        Seed (≥ 0) of the ``dist`` factors that have no ``seed`` of their own.
    fixed : dict
        Dotted path -> value set in every variant (before the factors; a path may not
        also be a factor).
    factors : dict of str to Factor
        Dotted path -> the values it takes, in sweep-file order.
    """

    name: Name = "sweep"
    description: str = ""
    base: str = "paper"
    controllers: list[str] | None = None
    engine: EngineName | list[EngineName] = "embedded"
    batch_size: int = Field(default=64, ge=1)
    timeseries: bool = False
    expect_divergence: bool = False
    replicates: int = Field(default=1, ge=1)
    seed: int = Field(default=0, ge=0)
    fixed: dict[str, Any] = Field(default_factory=dict)
    factors: dict[str, Factor] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _check(self) -> SweepSpec:
        if self.controllers is not None and not self.controllers:
            raise ValueError("controllers: empty; name at least one of the base scenario's controllers")
        if self.replicates > 1 and "seed" in self.factors:
            raise ValueError("replicates: cannot be combined with a 'seed' factor (both set the seed)")
        if isinstance(self.engine, list) and (not self.engine or len(set(self.engine)) < len(self.engine)):
            raise ValueError("engine: a list of distinct engines (embedded, mujoco, dart), at least one")
        if "engine" in self.factors or "engine" in self.fixed:
            raise ValueError("factors: 'engine' is not a scenario path; list the engines in engine = [...]")
        both = sorted(set(self.fixed) & set(self.factors))
        if both:
            raise ValueError(f"fixed: {', '.join(both)} is also a factor")
        return self

    @property
    def engines(self) -> list[str]:
        """The engines the sweep runs on, in file order (one, unless ``engine`` is a list)."""
        return list(self.engine) if isinstance(self.engine, list) else [self.engine]


def parse_sweep(data: dict[str, Any], source: str = "sweep") -> SweepSpec:
    """Validate a sweep mapping; raise :class:`ScenarioError` naming the field.

    Parameters
    ----------
    data : dict
        The sweep file's top-level table (as read from TOML).
    source : str
        Prefix of error messages: where the mapping came from (e.g. the file name).
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a sweep must be a table, got {type(data).__name__}")
    try:
        return SweepSpec.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(f"{source}: {format_validation_error(exc, model=SweepSpec)}") from None


def read_sweep(path: str | Path) -> tuple[SweepSpec, Path]:
    """Read and validate a sweep TOML file; return it and its folder.

    Parameters
    ----------
    path : str or Path
        The sweep TOML file.

    Returns
    -------
    (SweepSpec, Path)
        The validated sweep and the file's absolute folder (where a relative ``base``
        is looked up).
    """
    p = Path(path)
    return parse_sweep(read_toml(p, "sweep file"), source=p.name), p.resolve().parent

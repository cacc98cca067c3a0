"""The ``[ensemble]`` table: N replicas of a scenario and what differs between them.

A single run of a closed loop that is sensitive to its start (docs/model.md §12.1) is
one sample of a distribution. An ensemble runs ``size`` replicas that differ only by
the declared perturbations, in one batch, and reports every table value as a mean with
a confidence interval and every claim as a paired comparison of the laws on the same
replicas (docs/model.md §12.2). Replica 0 is always the scenario itself, unperturbed.

The sensitivity probe (docs/model.md §12.1) is part of the same table: twin runs whose
start differs by ``sensitivity_offset``.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from platoonlab.validation import NonNegFloat, StrictModel

#: Most replicas of one ensemble (one batch; memory grows with it only through the
#: per-replica metric sums, as replicas other than replica 0 keep no time series).
SIZE_MAX = 4096


class EnsembleConfig(StrictModel):
    """Replicas of one scenario (docs/model.md §12.2).

    Attributes
    ----------
    size : int
        Number of replicas N, 1 … 4096; 1 is a single run (no confidence intervals).
    seed : int
        Seed of the perturbations (replica i draws from ``seed`` and i); 0 ≤ seed < 2⁶³.
    start_offset : float
        Size of each robot's start displacement (m): every robot of replica i ≥ 1 starts
        this far from its nominal start, in a direction drawn uniformly.
    heading_offset : float
        Largest heading change at the start (rad), drawn uniformly in ±heading_offset.
    noise_seeds : bool
        Give every replica its own scenario seed (``seed`` of the scenario + i), so the
        sensing noise, message losses and disturbance noise differ between replicas.
    friction_jitter : float
        Relative jitter of every surface's Coulomb μ and viscous c: each is multiplied
        by 1 + u, u uniform in ±friction_jitter (per replica and surface), in [0, 0.9].
    confidence : float
        Level of the confidence intervals, in (0.5, 1).
    sensitivity_offset : float
        δ of the sensitivity probe (m): the start shift of its twin runs, > 0.
    sensitivity_twins : int
        Twin runs of the probe per controller (each shifted by δ in another direction),
        0 … 8; 0 switches the probe off.
    sensitivity_threshold : float
        Relative change of a table value above which the run is flagged sensitive.
    """

    size: int = Field(default=1, ge=1, le=SIZE_MAX)
    seed: int = Field(default=0, ge=0, lt=2**63)
    start_offset: Annotated[float, Field(ge=0, le=1.0, allow_inf_nan=False)] = 0.005
    heading_offset: Annotated[float, Field(ge=0, le=0.5, allow_inf_nan=False)] = 0.0
    noise_seeds: bool = True
    friction_jitter: Annotated[float, Field(ge=0, le=0.9, allow_inf_nan=False)] = 0.0
    confidence: Annotated[float, Field(gt=0.5, lt=1.0, allow_inf_nan=False)] = 0.95
    sensitivity_offset: Annotated[float, Field(gt=0, le=0.1, allow_inf_nan=False)] = 1e-9
    sensitivity_twins: int = Field(default=2, ge=0, le=8)
    sensitivity_threshold: Annotated[NonNegFloat, Field(le=1.0)] = 1e-3

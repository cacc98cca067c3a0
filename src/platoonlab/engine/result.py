"""What a run returns, whatever the engine: time series and running metrics."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from platoonlab.engine.layout import CH, CHANNELS

if TYPE_CHECKING:  # pandas is imported by to_frame, not by the engine's start-up
    import pandas as pd


@dataclass
class RunResult:
    """One world run with one controller.

    Attributes
    ----------
    scenario : str
        Scenario name.
    controller : str
        Controller label.
    engine : str
        ``"embedded"``, ``"mujoco"`` or ``"dart"``.
    robots : list of str
        Robot names, leader first.
    t : ndarray, shape (K,)
        Control instants (s).
    log : ndarray, shape (R, K, NCH) or None
        Channels of :data:`platoonlab.engine.layout.CHANNELS` per robot and sample.
    acc : ndarray, shape (R, n_acc)
        Running metric sums (see :mod:`platoonlab.engine.kernel`).
    zone_names : list of str
        Friction zone names; the region after them is the default surface.
    n_bumps : int
        Number of bumps.
    state_names : tuple of str
        Names of the controller state channels z0…
    gap : float
        Desired gap (m).
    duration : float
        Simulated time (s).
    extra : dict
        Engine-specific series (e.g. MuJoCo slip speeds), name -> (R, K) array.
    """

    scenario: str
    controller: str
    engine: str
    robots: list[str]
    t: np.ndarray
    log: np.ndarray | None
    acc: np.ndarray
    zone_names: list[str]
    n_bumps: int
    state_names: tuple[str, ...]
    gap: float
    duration: float
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    def head(self, n: int) -> RunResult:
        """The run's first ``n`` control samples (t < n·T_c): what a diverged run recorded.

        The metric sums ``acc`` are kept as they are (they cover the samples before the
        divergence); the time series and engine series are cut to ``n`` samples.

        Parameters
        ----------
        n : int
            Number of samples to keep.
        """
        n = max(int(n), 0)
        dt = float(self.t[1] - self.t[0]) if self.t.size > 1 else 0.0
        return dataclasses.replace(
            self,
            t=self.t[:n],
            log=None if self.log is None else self.log[:, :n],
            duration=max(n - 1, 0) * dt,
            extra={k: (a[:, :n] if a.ndim == 2 else a) for k, a in self.extra.items()},
        )

    def channel(self, name: str) -> np.ndarray:
        """A logged channel as an (R, K) array (``x``, ``tau_r``, ``K_v0``, …).

        Parameters
        ----------
        name : str
            A channel of :data:`platoonlab.engine.layout.CHANNELS` (in its SI unit), a
            controller state name of :attr:`state_names`, or a key of :attr:`extra`.

        Raises
        ------
        ValueError
            When the run kept no time series (``log=False``).
        KeyError
            For a name that is none of these.
        """
        if self.log is None:
            raise ValueError("this run kept no time series (log=False)")
        if name in self.state_names:
            return self.log[:, :, CH["z0"] + self.state_names.index(name)]
        if name in self.extra:
            return self.extra[name]
        return self.log[:, :, CH[name]]

    def to_frame(self) -> pd.DataFrame:
        """Long table: one row per robot and control sample, one column per channel."""
        import pandas as pd

        if self.log is None:
            raise ValueError("this run kept no time series (log=False)")
        R, K, _ = self.log.shape
        cols = {
            "controller": np.repeat(self.controller, R * K),
            "robot": np.repeat(np.array(self.robots), K),
            "t": np.tile(self.t, R),
        }
        for i, name in enumerate(CHANNELS):
            if name[0] == "z" and name[1:].isdigit():
                j = int(name[1:])
                if j >= len(self.state_names):
                    continue
                name = self.state_names[j]
            col = self.log[:, :, i].reshape(-1)
            cols[name] = col.astype(np.int16) if name == "zone" else col
        for name, arr in self.extra.items():
            cols[name] = arr.reshape(-1)
        return pd.DataFrame(cols)

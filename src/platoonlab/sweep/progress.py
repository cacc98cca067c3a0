"""A rich progress bar for sweeps: runs done, runs per second, time left."""

from __future__ import annotations

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

from platoonlab.sweep.runner import BatchDone


class RunsPerSecond(ProgressColumn):
    """Runs per second since the bar started (batches finish in bursts, so no moving window).

    Parameters
    ----------
    table_column : rich.table.Column, optional
        Passed to :class:`rich.progress.ProgressColumn`: the column's table settings.
    """

    def render(self, task: Task) -> Text:
        """The speed as ``12.34 runs/s`` (``–– runs/s`` before the first finished run).

        Parameters
        ----------
        task : rich.progress.Task
            The bar's task: completed runs and elapsed time (s).
        """
        elapsed = task.finished_time if task.finished else task.elapsed
        if not elapsed or not task.completed:
            return Text("–– runs/s", style="cyan")
        return Text(f"{task.completed / elapsed:.2f} runs/s", style="cyan")


class SweepProgress:
    """Context manager whose :meth:`start` and :meth:`batch` plug into ``run_sweep``.

    Pass ``on_start=progress.start, on_batch=progress.batch`` to
    :func:`platoonlab.sweep.runner.run_sweep`.

    Parameters
    ----------
    console : rich.console.Console
        Where the bar is drawn.
    label : str
        The bar's description (``(N stored)`` is added when runs were already stored).
    """

    def __init__(self, console: Console, label: str = "sweep") -> None:
        self.progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("runs"),
            RunsPerSecond(),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=console,
        )
        self.label = label
        self.task: int | None = None

    def __enter__(self) -> SweepProgress:
        self.progress.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.__exit__(*exc)  # type: ignore[arg-type]

    def start(self, pending: int, skipped: int) -> None:
        """Create the bar once the pending run count is known.

        Parameters
        ----------
        pending : int
            Runs to compute now (the bar's total).
        skipped : int
            Runs already stored, shown in the label.
        """
        label = f"{self.label} ({skipped} stored)" if skipped else self.label
        self.task = self.progress.add_task(label, total=pending)

    def batch(self, done: BatchDone) -> None:
        """Advance by a finished batch.

        Parameters
        ----------
        done : BatchDone
            The report of the stored batch; the bar moves to its ``done_runs``.
        """
        if self.task is not None:
            self.progress.update(self.task, completed=done.done_runs)

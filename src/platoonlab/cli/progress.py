"""Progress of long commands: a rich bar on a terminal, plain lines when piped."""

from __future__ import annotations

import time

from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from platoonlab.cli.common import VERBOSITY, console, err_console


class TrialProgress:
    """``with TrialProgress(label, total) as bar: ... bar.update(done, total, best)``.

    On a terminal a rich bar reading "trial N of M, best so far …"; when stdout is not
    a terminal (or with ``-v``) one line per update on stderr, each with the seconds
    since the bar was made; nothing with ``-q``.

    Parameters
    ----------
    label : str
        What is being run, shown before the bar and in every line.
    total : int
        Number of trials expected; :meth:`update` may change it.
    """

    def __init__(self, label: str, total: int) -> None:
        self.label, self.total = label, total
        self.live = console.is_terminal and not console.quiet and VERBOSITY["level"] == 0
        self.t0 = time.perf_counter()
        self.progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            TextColumn("trial {task.completed:.0f} of {task.total:.0f}"),
            TextColumn("best so far {task.fields[best]}"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=console,
            disable=not self.live,
        )
        self.task = self.progress.add_task(label, total=total, best="–")

    def __enter__(self) -> TrialProgress:
        self.progress.__enter__()
        if not self.live and not console.quiet:
            self._line(f"{self.label}: {self.total} trials")
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.__exit__(*exc)  # type: ignore[arg-type]

    def _line(self, msg: str) -> None:
        err_console.print(f"[{time.perf_counter() - self.t0:7.1f} s] {msg}", markup=False, soft_wrap=True)

    def update(self, done: int, total: int, best: float) -> None:
        """A round of trials finished (``on_batch`` of :func:`platoonlab.analysis.tune.tune`).

        Parameters
        ----------
        done : int
            New trials finished so far.
        total : int
            New trials asked for.
        best : float
            Lowest objective value so far, the starting gains' value included.
        """
        self.progress.update(self.task, completed=done, total=total, best=f"{best:.6g}")
        if not self.live and not console.quiet:
            self._line(f"{self.label}: trial {done} of {total}, best so far {best:.6g}")

"""``export``: a run folder as an MCAP file for Foxglove Studio and/or a ROS 2 bag."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from platoonlab.cli.common import ControllersOpt, console
from platoonlab.errors import ScenarioError


def register(app: typer.Typer) -> None:
    """Add ``export`` to ``app``.

    Parameters
    ----------
    app : typer.Typer
        The application the commands are registered on (:data:`platoonlab.cli.app`).
    """

    @app.command("export")
    def export_cmd(
        run_dir: Annotated[Path, typer.Argument(help="A run folder (platoonlab run/paper --out).")],
        mcap: Annotated[
            Path | None, typer.Option("--mcap", help="Write Foxglove schemas (JSON) to this .mcap file.")
        ] = None,
        rosbag2: Annotated[
            Path | None, typer.Option("--rosbag2", help="Write a ROS 2 bag (sqlite3) to this folder.")
        ] = None,
        controller: ControllersOpt = None,
    ) -> None:
        """Export a recorded run for Foxglove Studio (--mcap) or ROS 2 tools (--rosbag2).

        One message per logged sample on each topic /CONTROLLER/ROBOT/...: poses, references,
        tracking errors and wheel torques; the MCAP also carries the arena as a scene.
        """
        from platoonlab.export import load_run

        if mcap is None and rosbag2 is None:
            raise ScenarioError("export: give --mcap FILE and/or --rosbag2 DIR")
        if mcap is not None and mcap.suffix.lower() != ".mcap":
            raise ScenarioError(f"--mcap: use a file name ending in .mcap, got {mcap.name!r}")
        if rosbag2 is not None and rosbag2.exists() and not rosbag2.is_dir():
            raise ScenarioError(f"--rosbag2: {str(rosbag2)!r} is a file; give a folder")
        # import the writers first: a missing extra stops before anything is written
        if mcap is not None:
            import mcap as _mcap  # noqa: F401
        if rosbag2 is not None:
            import rosbags as _rosbags  # noqa: F401
        run = load_run(run_dir, controller)
        if mcap is not None:
            from platoonlab.export.foxglove import write_mcap

            with console.status(f"writing {mcap}…"):
                counts = write_mcap(run, mcap)
            n = sum(counts.values())
            console.print(f"wrote {mcap} ({len(counts)} topics, {n} messages, Foxglove schemas)")
        if rosbag2 is not None:
            from platoonlab.export.rosbag2 import write_rosbag2

            with console.status(f"writing {rosbag2}/…"):
                counts = write_rosbag2(run, rosbag2)
            n = sum(counts.values())
            console.print(f"wrote {rosbag2}/ ({len(counts)} topics, {n} messages, ROS 2 bag, sqlite3)")

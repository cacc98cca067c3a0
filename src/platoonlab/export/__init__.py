"""Export a run folder to the log formats robotics tools read.

:func:`write_mcap` writes Foxglove schemas as JSON channels (open the file in
Foxglove Studio); :func:`write_rosbag2` writes a ROS 2 bag of standard messages
(``ros2 bag play`` it beside a real robot's log). Both replay the run's
``timeseries.parquet``: one message per logged sample on each per-robot topic,
stamped with the simulation time ``t``.
"""

from __future__ import annotations

from pathlib import Path

from platoonlab.export.run import RunData, load_run, topic_name

__all__ = ["RunData", "load_run", "topic_name", "write_mcap", "write_rosbag2"]


def write_mcap(run: RunData, out: Path) -> dict[str, int]:
    """Write ``run`` as an MCAP file of Foxglove schemas (needs the ``export`` extra).

    Parameters
    ----------
    run : RunData
        The run, from :func:`load_run`.
    out : pathlib.Path
        The ``.mcap`` file to write (replaced if it exists).

    Returns
    -------
    dict
        Messages written per topic.
    """
    from platoonlab.export.foxglove import write_mcap as _write

    return _write(run, out)


def write_rosbag2(run: RunData, out: Path) -> dict[str, int]:
    """Write ``run`` as a ROS 2 bag folder of standard messages (needs the ``export`` extra).

    Parameters
    ----------
    run : RunData
        The run, from :func:`load_run`.
    out : pathlib.Path
        The bag folder to write (replaced if it exists).

    Returns
    -------
    dict
        Messages written per topic.
    """
    from platoonlab.export.rosbag2 import write_rosbag2 as _write

    return _write(run, out)

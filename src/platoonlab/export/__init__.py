"""Export a run folder to the log formats robotics tools read.

:func:`write_mcap` writes Foxglove schemas as JSON channels (open the file in
Foxglove Studio); :func:`write_rosbag2` writes a ROS 2 bag of standard messages
(``ros2 bag play`` it beside a real robot's log). Both replay the run's
``timeseries.parquet``: one message per logged sample on each per-robot topic,
stamped with the simulation time ``t`` (``docs/model.md``, "Outputs").
"""

from __future__ import annotations

from platoonlab.export.run import RunData, load_run, topic_name

__all__ = ["RunData", "load_run", "topic_name", "write_mcap", "write_rosbag2"]


def write_mcap(run: RunData, out, **kw):  # noqa: ANN001, ANN201 - re-exported lazily
    """See :func:`platoonlab.export.foxglove.write_mcap`."""
    from platoonlab.export.foxglove import write_mcap as _write

    return _write(run, out, **kw)


def write_rosbag2(run: RunData, out, **kw):  # noqa: ANN001, ANN201 - re-exported lazily
    """See :func:`platoonlab.export.rosbag2.write_rosbag2`."""
    from platoonlab.export.rosbag2 import write_rosbag2 as _write

    return _write(run, out, **kw)

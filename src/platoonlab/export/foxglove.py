"""MCAP with Foxglove schemas (JSON encoding): open the file in Foxglove Studio.

Per robot and controller, one message per logged sample on each topic:

* ``/<ctrl>/<robot>/pose`` and ``/reference``: ``foxglove.PoseInFrame`` in frame ``world``;
* ``/<ctrl>/<robot>/transform``: ``foxglove.FrameTransform`` world → ``<ctrl>/<robot>``
  (the 3D panel draws the robot's axes);
* ``/<ctrl>/<robot>/tracking``: ``platoonlab.Tracking`` — position, heading and velocity
  errors (m, rad, m/s, rad/s), commands and speeds, for the Plot panel;
* ``/<ctrl>/<robot>/wheels``: ``platoonlab.Wheels`` — wheel torques, force and torque (N·m, N);

and one ``foxglove.SceneUpdate`` on ``/arena`` at the first sample: friction zones
(shaded by μ), bumps and the path.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from platoonlab.columns import column
from platoonlab.export.run import (
    RunData,
    bump_boxes,
    derived_fields,
    stamp_ns,
    topic_name,
    yaw_quaternion,
    zone_boxes,
)
from platoonlab.io import atomic_write_bytes
from platoonlab.model.terrain import SURF_MU, ZONE_MU


def _obj(props: dict[str, Any], title: str | None = None, desc: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {"type": "object", "properties": props}
    if title:
        out["title"] = title
    if desc:
        out["description"] = desc
    return out


_NUM = {"type": "number"}
_TIME = _obj(
    {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
    }
)
_DURATION = _obj({"sec": {"type": "integer"}, "nsec": {"type": "integer", "minimum": 0}})
_VEC3 = _obj({"x": _NUM, "y": _NUM, "z": _NUM})
_QUAT = _obj({"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM})
_POSE = _obj({"position": _VEC3, "orientation": _QUAT})
_COLOR = _obj({"r": _NUM, "g": _NUM, "b": _NUM, "a": _NUM})
_STR = {"type": "string"}

SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.PoseInFrame": _obj(
        {"timestamp": _TIME, "frame_id": _STR, "pose": _POSE},
        "foxglove.PoseInFrame",
        "A timestamped pose for an object or reference frame in 3D space",
    ),
    "foxglove.FrameTransform": _obj(
        {
            "timestamp": _TIME,
            "parent_frame_id": _STR,
            "child_frame_id": _STR,
            "translation": _VEC3,
            "rotation": _QUAT,
        },
        "foxglove.FrameTransform",
        "A transform between two reference frames in 3D space",
    ),
    "foxglove.SceneUpdate": _obj(
        {
            "deletions": {
                "type": "array",
                "items": _obj({"timestamp": _TIME, "type": {"type": "integer"}, "id": _STR}),
            },
            "entities": {
                "type": "array",
                "items": _obj(
                    {
                        "timestamp": _TIME,
                        "frame_id": _STR,
                        "id": _STR,
                        "lifetime": _DURATION,
                        "frame_locked": {"type": "boolean"},
                        "metadata": {"type": "array", "items": _obj({"key": _STR, "value": _STR})},
                        "cubes": {
                            "type": "array",
                            "items": _obj({"pose": _POSE, "size": _VEC3, "color": _COLOR}),
                        },
                        "lines": {
                            "type": "array",
                            "items": _obj(
                                {
                                    "type": {"type": "integer"},
                                    "pose": _POSE,
                                    "thickness": _NUM,
                                    "scale_invariant": {"type": "boolean"},
                                    "points": {"type": "array", "items": _VEC3},
                                    "color": _COLOR,
                                    "colors": {"type": "array", "items": _COLOR},
                                    "indices": {"type": "array", "items": {"type": "integer"}},
                                }
                            ),
                        },
                        "texts": {
                            "type": "array",
                            "items": _obj(
                                {
                                    "pose": _POSE,
                                    "billboard": {"type": "boolean"},
                                    "font_size": _NUM,
                                    "scale_invariant": {"type": "boolean"},
                                    "color": _COLOR,
                                    "text": _STR,
                                }
                            ),
                        },
                    }
                ),
            },
        },
        "foxglove.SceneUpdate",
        "An update to the entities displayed in a 3D scene",
    ),
}

#: Fields of the two platoonlab channels; their units and meanings are :mod:`platoonlab.columns`'s.
TRACKING = ("e_x", "e_y", "e_pos", "e_theta", "e_v", "e_omega", "v", "omega", "v_c", "omega_c")
WHEELS = ("tau_r", "tau_l", "F", "tau")


def field_schema(name: str) -> dict[str, str]:
    """JSON schema of one number field: its registry description and unit.

    Parameters
    ----------
    name : str
        A name of :data:`platoonlab.columns.COLUMNS`.
    """
    c = column(name)
    return {"type": "number", "description": f"{c.text} ({c.unit})"}


for _name, _fields in (("platoonlab.Tracking", TRACKING), ("platoonlab.Wheels", WHEELS)):
    SCHEMAS[_name] = _obj(
        {"timestamp": _TIME, **{f: field_schema(f) for f in _fields}},
        _name,
        "platoonlab run series (SI units)",
    )


def _time(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _pose(x: float, y: float, th: float, z: float = 0.0) -> dict[str, Any]:
    qx, qy, qz, qw = yaw_quaternion(th)
    return {"position": {"x": x, "y": y, "z": z}, "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}}


def _arena(run: RunData, ns: int) -> dict[str, Any]:
    world = run.world
    ts = _time(ns)
    mu_range = float(np.ptp(world.zones[:, ZONE_MU])) if world.zones.size else 0.0
    lo, span = world.surface0[SURF_MU], max(mu_range, 0.05)
    cubes = []
    texts = []
    for name, x0, x1, y0, y1, mu in zone_boxes(world):
        shade = 0.15 + 0.5 * min(abs(mu - lo) / span, 1.0)
        cubes.append(
            {
                "pose": _pose((x0 + x1) / 2, (y0 + y1) / 2, 0.0, -0.006),
                "size": {"x": x1 - x0, "y": y1 - y0, "z": 0.01},
                "color": {"r": 0.55, "g": 0.35, "b": 0.15, "a": shade},
            }
        )
        texts.append(
            {
                "pose": _pose((x0 + x1) / 2, (y0 + y1) / 2, 0.0, 0.05),
                "billboard": True,
                "font_size": 14.0,
                "scale_invariant": True,
                "color": {"r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0},
                "text": f"{name} μ={mu:g}",
            }
        )
    for cx, cy, yaw, length, width, h in bump_boxes(world):
        cubes.append(
            {
                "pose": _pose(cx, cy, yaw, h / 2),
                "size": {"x": length, "y": width, "z": h},
                "color": {"r": 1.0, "g": 0.8, "b": 0.0, "a": 0.9},
            }
        )
    pts = [{"x": float(x), "y": float(y), "z": 0.0} for x, y in zip(world.path.x, world.path.y, strict=True)]
    line = {
        "type": 1 if world.path.closed else 0,
        "pose": _pose(0.0, 0.0, 0.0),
        "thickness": 2.0,
        "scale_invariant": True,
        "points": pts,
        "color": {"r": 0.2, "g": 0.2, "b": 0.2, "a": 1.0},
        "colors": [],
        "indices": [],
    }
    entity = {
        "timestamp": ts,
        "frame_id": "world",
        "id": "arena",
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [{"key": "scenario", "value": world.scenario.name}],
        "cubes": cubes,
        "lines": [line],
        "texts": texts,
    }
    return {"deletions": [], "entities": [entity]}


def write_mcap(run: RunData, out: Path) -> dict[str, int]:
    """Write ``run`` to the MCAP file ``out``; return the message count per topic.

    Parameters
    ----------
    run : RunData
        The run, from :func:`platoonlab.export.load_run`.
    out : pathlib.Path
        The ``.mcap`` file, written whole or not at all.
    """
    from mcap.writer import CompressionType, Writer

    counts: dict[str, int] = {}
    fh = io.BytesIO()
    w = Writer(fh, compression=CompressionType.ZSTD)
    w.start(profile="", library="platoonlab")
    sid = {n: w.register_schema(n, "jsonschema", json.dumps(s).encode()) for n, s in SCHEMAS.items()}

    def channel(topic: str, schema: str) -> int:
        counts[topic] = 0
        return w.register_channel(topic, "json", sid[schema])

    def put(ch: int, topic: str, ns: int, msg: dict[str, Any]) -> None:
        w.add_message(ch, log_time=ns, publish_time=ns, data=json.dumps(msg).encode(), sequence=counts[topic])
        counts[topic] += 1

    t0 = min(stamp_ns(float(df["t"].iloc[0])) for df in run.series.values())
    put(channel("/arena", "foxglove.SceneUpdate"), "/arena", t0, _arena(run, t0))
    for (c, r), df in run.series.items():
        topics = {
            leaf: topic_name(c, r, leaf) for leaf in ("pose", "reference", "transform", "tracking", "wheels")
        }
        chans = {
            leaf: channel(tp, s)
            for (leaf, tp), s in zip(
                topics.items(),
                (
                    "foxglove.PoseInFrame",
                    "foxglove.PoseInFrame",
                    "foxglove.FrameTransform",
                    "platoonlab.Tracking",
                    "platoonlab.Wheels",
                ),
                strict=True,
            )
        }
        col = derived_fields(df, run.world.robots[run.world.names.index(r)])
        child = f"{c}/{r}"
        for k in range(len(df)):
            ns = stamp_ns(col["t"][k])
            ts = _time(ns)
            x, y, th = col["x"][k], col["y"][k], col["theta"][k]
            put(
                chans["pose"],
                topics["pose"],
                ns,
                {"timestamp": ts, "frame_id": "world", "pose": _pose(x, y, th)},
            )
            put(
                chans["reference"],
                topics["reference"],
                ns,
                {
                    "timestamp": ts,
                    "frame_id": "world",
                    "pose": _pose(col["x_ref"][k], col["y_ref"][k], col["theta_ref"][k]),
                },
            )
            q = _pose(x, y, th)
            put(
                chans["transform"],
                topics["transform"],
                ns,
                {
                    "timestamp": ts,
                    "parent_frame_id": "world",
                    "child_frame_id": child,
                    "translation": q["position"],
                    "rotation": q["orientation"],
                },
            )
            put(
                chans["tracking"],
                topics["tracking"],
                ns,
                {"timestamp": ts, **{f: float(col[f][k]) for f in TRACKING}},
            )
            put(
                chans["wheels"],
                topics["wheels"],
                ns,
                {"timestamp": ts, **{f: float(col[f][k]) for f in WHEELS}},
            )
    w.add_metadata(
        "platoonlab",
        {"scenario": run.world.scenario.name, "controllers": ",".join(run.controllers), "units": "SI"},
    )
    w.finish()
    atomic_write_bytes(Path(out), fh.getvalue())
    return counts

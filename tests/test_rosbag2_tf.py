"""The ROS 2 bag places the robots: ``/tf`` from ``odom`` to each base frame, wheel angles.

A 2 s ``paper-short`` run (both controllers, 3 robots) is exported and read back with
``rosbags``: every logged instant has one ``tf2_msgs/msg/TFMessage`` with a transform
per robot and controller whose translation and yaw are the logged pose, and the
``JointState`` positions are the wheel speeds (v ± L·ω)/R integrated by the trapezoidal
rule from 0 at the first sample (``platoonlab.columns``: ``wheel_angle_r``, ``wheel_angle_l``).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from conftest import scenario_dict, world_from

from platoonlab.pipeline import run_experiment, write_outputs

pytest.importorskip("rosbags")

#: Wheel angles agree with the test's own integral of the logged speeds to this (rad).
ANGLE_ATOL = 1e-9
#: An instant checked sample by sample (t = 1.37 s).
K_SAMPLE = 137


@pytest.fixture(scope="module")
def bag(tmp_path_factory):  # noqa: ANN201
    """(world, timeseries.parquet read back, {topic: [(t_ns, message)]}, connections)."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from platoonlab.export import load_run, write_rosbag2

    world = world_from(scenario_dict("paper-short", timing__duration=2.0, timing__steady_after=1.0))
    base = tmp_path_factory.mktemp("bag")
    out = write_outputs(run_experiment(world), base / "run", figures=False)
    counts = write_rosbag2(load_run(out), base / "bag")
    store = get_typestore(Stores.ROS2_HUMBLE)
    msgs: dict[str, list] = {}
    with Reader(base / "bag") as reader:
        conns = {c.topic: c for c in reader.connections}
        wanted = [c for t, c in conns.items() if t == "/tf" or t.endswith("/joint_states")]
        for conn, t_ns, raw in reader.messages(connections=wanted):
            msgs.setdefault(conn.topic, []).append((t_ns, store.deserialize_cdr(raw, conn.msgtype)))
    return world, pd.read_parquet(out / "timeseries.parquet"), msgs, conns, counts


def _robot(ts: pd.DataFrame, controller: str, robot: str) -> pd.DataFrame:
    g = ts[(ts["controller"] == controller) & (ts["robot"] == robot)]
    return g.sort_values("t").reset_index(drop=True)


def test_tf_has_every_robot_at_every_instant(bag) -> None:  # noqa: ANN001
    world, ts, msgs, conns, counts = bag
    pairs = list(dict.fromkeys(zip(ts["controller"], ts["robot"], strict=True)))
    assert len(pairs) == 6
    n = ts["t"].nunique()
    assert n == 201
    assert conns["/tf"].msgtype == "tf2_msgs/msg/TFMessage" and conns["/tf"].msgcount == n == counts["/tf"]
    tf = msgs["/tf"]
    stamps = [t for t, _ in tf]
    assert stamps == sorted(stamps) and len(set(stamps)) == n
    for t_ns, m in tf:
        assert len(m.transforms) == len(pairs)
        assert {x.header.frame_id for x in m.transforms} == {"odom"}
        assert [x.child_frame_id for x in m.transforms] == [f"{c}/{r}/base_link" for c, r in pairs]
        assert all(x.header.stamp.sec * 10**9 + x.header.stamp.nanosec == t_ns for x in m.transforms)
    # The transform at one instant is the logged pose of each robot (the odom child frame).
    t_ns, m = tf[K_SAMPLE]
    assert t_ns == round(K_SAMPLE * world.scenario.timing.control_period * 1e9)
    for (c, r), x in zip(pairs, m.transforms, strict=True):
        row = _robot(ts, c, r).iloc[K_SAMPLE]
        assert x.transform.translation.x == pytest.approx(row["x"], abs=1e-12)
        assert x.transform.translation.y == pytest.approx(row["y"], abs=1e-12)
        assert x.transform.translation.z == 0.0
        q = x.transform.rotation
        assert (q.x, q.y) == (0.0, 0.0) and math.hypot(q.z, q.w) == pytest.approx(1.0)
        yaw = 2 * math.atan2(q.z, q.w)
        assert math.remainder(yaw - row["theta"], 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_joint_positions_integrate_the_wheel_speeds(bag) -> None:  # noqa: ANN001
    world, ts, msgs, _, _ = bag
    for c, r in (("proposed", "robot1"), ("standard", "robot3")):
        g = _robot(ts, c, r)
        rb = world.robots[world.names.index(r)]
        js = [m for _, m in msgs[f"/{c}/{r}/joint_states"]]
        assert len(js) == len(g)
        pos = np.array([m.position for m in js])
        vel = np.array([m.velocity for m in js])
        assert pos.shape == (len(g), 2) and list(js[0].name) == ["wheel_right_joint", "wheel_left_joint"]
        t, v, w = g["t"].to_numpy(), g["v"].to_numpy(), g["omega"].to_numpy()
        for j, sign in ((0, 1.0), (1, -1.0)):
            speed = (v + sign * rb.half_track * w) / rb.wheel_radius
            np.testing.assert_allclose(vel[:, j], speed, rtol=1e-12)
            angle = np.concatenate([[0.0], np.cumsum((speed[1:] + speed[:-1]) / 2 * np.diff(t))])
            np.testing.assert_allclose(pos[:, j], angle, rtol=0, atol=ANGLE_ATOL)
        # Rolling without slip: the wheels' mean angle times R is the distance driven,
        # here within 2 % of the robot's progress along the path over the 2 s (about 4.4 m).
        driven = rb.wheel_radius * pos.mean(axis=1)
        progress = math.remainder(g["s_path"].iloc[-1] - g["s_path"].iloc[0], world.path.length)
        assert driven[-1] > 1.0 and abs(driven[-1] - progress) < 0.02 * progress, (driven[-1], progress)

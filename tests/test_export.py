"""Export of a run folder to MCAP (Foxglove schemas) and a ROS 2 bag, read back."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections import Counter

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("mcap")
pytest.importorskip("rosbags")

CLI = [sys.executable, "-c", "from platoonlab.cli import main; main()"]


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    base = tmp_path_factory.mktemp("export")
    run = base / "run"
    p = cli("run", "paper-short", "--no-figures", "--out", str(run))
    assert p.returncode == 0, p.stderr
    p = cli("export", str(run), "--mcap", str(base / "run.mcap"), "--rosbag2", str(base / "bag"))
    assert p.returncode == 0, p.stderr
    ts = pd.read_parquet(run / "timeseries.parquet")
    return base, ts


def _samples(ts: pd.DataFrame) -> dict[tuple[str, str], pd.DataFrame]:
    return {k: g.sort_values("t").reset_index(drop=True) for k, g in ts.groupby(["controller", "robot"])}


def test_mcap_has_one_message_per_sample_on_every_topic(exported) -> None:
    from mcap.reader import make_reader

    base, ts = exported
    counts: Counter[str] = Counter()
    schemas: dict[str, str] = {}
    first: dict[str, dict] = {}
    last: dict[str, dict] = {}
    with open(base / "run.mcap", "rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages():
            counts[channel.topic] += 1
            schemas[channel.topic] = schema.name
            assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
            msg = json.loads(message.data)
            first.setdefault(channel.topic, msg)
            last[channel.topic] = msg
    samples = _samples(ts)
    assert len(samples) == 6  # 2 controllers x 3 robots, 1001 samples each (10 s at 100 Hz)
    assert counts.pop("/arena") == 1 and schemas["/arena"] == "foxglove.SceneUpdate"
    leaves = {
        "pose": "foxglove.PoseInFrame",
        "reference": "foxglove.PoseInFrame",
        "transform": "foxglove.FrameTransform",
        "tracking": "platoonlab.Tracking",
        "wheels": "platoonlab.Wheels",
    }
    assert set(counts) == {f"/{c}/{r}/{leaf}" for c, r in samples for leaf in leaves}
    for (c, r), df in samples.items():
        for leaf, schema in leaves.items():
            topic = f"/{c}/{r}/{leaf}"
            assert counts[topic] == len(df) == 1001, topic
            assert schemas[topic] == schema
        end = df.iloc[-1]
        pose = last[f"/{c}/{r}/pose"]
        assert pose["timestamp"] == {"sec": 10, "nsec": 0} and pose["frame_id"] == "world"
        assert pose["pose"]["position"]["x"] == pytest.approx(end["x"], abs=1e-12)
        q = pose["pose"]["orientation"]
        yaw = 2 * math.atan2(q["z"], q["w"])
        assert math.remainder(yaw - end["theta"], 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
        trk = last[f"/{c}/{r}/tracking"]
        assert trk["e_x"] == pytest.approx(end["x_ref"] - end["x"], abs=1e-12)
        assert trk["e_v"] == pytest.approx(end["e_v"], abs=1e-12)
        assert last[f"/{c}/{r}/wheels"]["tau_l"] == pytest.approx(end["tau_l"], abs=1e-12)
        assert first[f"/{c}/{r}/transform"]["child_frame_id"] == f"{c}/{r}"
    arena = first["/arena"]["entities"][0]
    # paper arena: four quadrant zones (Q3 slippery, shaded darker) and two bumps as cubes,
    # the figure-eight as a closed line
    assert len(arena["cubes"]) == 4 + 2 and arena["lines"][0]["type"] == 1
    assert [t["text"] for t in arena["texts"]] == ["Q1 μ=0.1", "Q2 μ=0.1", "Q3 μ=0.13", "Q4 μ=0.1"]
    alpha = [cube["color"]["a"] for cube in arena["cubes"][:4]]
    assert alpha[2] > max(alpha[0], alpha[1], alpha[3])
    assert arena["cubes"][4]["size"]["z"] == pytest.approx(0.015)
    assert len(arena["lines"][0]["points"]) > 1000


def test_rosbag2_has_one_message_per_sample_on_every_topic(exported) -> None:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    base, ts = exported
    store = get_typestore(Stores.ROS2_HUMBLE)
    samples = _samples(ts)
    types = {
        "odom": "nav_msgs/msg/Odometry",
        "cmd_vel": "geometry_msgs/msg/Twist",
        "reference": "geometry_msgs/msg/PoseStamped",
        "joint_states": "sensor_msgs/msg/JointState",
        "tracking_error": "std_msgs/msg/Float64MultiArray",
    }
    with Reader(base / "bag") as reader:
        conns = {c.topic: c for c in reader.connections}
        assert set(conns) == {"/tf"} | {f"/{c}/{r}/{leaf}" for c, r in samples for leaf in types}
        assert conns["/tf"].msgtype == "tf2_msgs/msg/TFMessage" and conns["/tf"].msgcount == 1001
        for (c, r), df in samples.items():
            for leaf, msgtype in types.items():
                conn = conns[f"/{c}/{r}/{leaf}"]
                assert conn.msgtype == msgtype and conn.msgcount == len(df) == 1001
        # read every message of one robot back and compare with the parquet series
        c, r = "proposed", "robot2"
        df = samples[(c, r)]
        want = [conns[f"/{c}/{r}/odom"], conns[f"/{c}/{r}/joint_states"], conns[f"/{c}/{r}/cmd_vel"]]
        got: dict[str, list] = {"odom": [], "joint_states": [], "cmd_vel": []}
        stamps = []
        for conn, t_ns, raw in reader.messages(connections=want):
            leaf = conn.topic.rsplit("/", 1)[1]
            got[leaf].append(store.deserialize_cdr(raw, conn.msgtype))
            if leaf == "odom":
                stamps.append(t_ns)
    assert np.array_equal(np.array(stamps), np.round(df["t"].to_numpy() * 1e9).astype(np.int64))
    odom = got["odom"]
    assert np.allclose([m.pose.pose.position.x for m in odom], df["x"], atol=1e-12)
    assert np.allclose([m.twist.twist.linear.x for m in odom], df["v"], atol=1e-12)
    assert odom[0].child_frame_id == "proposed/robot2/base_link"
    js = got["joint_states"]
    assert list(js[-1].name) == ["wheel_right_joint", "wheel_left_joint"]
    assert np.allclose([m.effort[0] for m in js], df["tau_r"], atol=1e-12)
    assert np.allclose([m.angular.z for m in got["cmd_vel"]], df["omega_c"], atol=1e-12)


def test_export_bad_input_exit_2_nothing_written(exported, tmp_path) -> None:
    base, _ = exported
    p = cli("export", str(base / "run"))
    assert p.returncode == 2 and "--mcap" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    p = cli("export", str(base / "run"), "--mcap", str(tmp_path / "x.bag"))
    assert p.returncode == 2 and ".mcap" in p.stderr
    p = cli("export", str(tmp_path), "--mcap", str(tmp_path / "x.mcap"))
    assert p.returncode == 2 and "not a run folder" in p.stderr
    p = cli("export", str(base / "run"), "--mcap", str(tmp_path / "x.mcap"), "-c", "nope")
    assert p.returncode == 2 and "'nope'" in p.stderr
    assert list(tmp_path.iterdir()) == []

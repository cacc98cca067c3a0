"""A ROS 2 bag of standard messages, written with ``rosbags`` (no ROS install needed).

One topic for every robot, so that RViz can place them (fixed frame ``odom``):

* ``/tf``: ``tf2_msgs/msg/TFMessage`` — at each logged instant, one
  ``geometry_msgs/msg/TransformStamped`` per robot and controller, from ``odom`` to
  ``<ctrl>/<robot>/base_link``: the logged pose (x, y, θ) of the axle's centre.

Per robot and controller, one message per logged sample on each topic:

* ``/<ctrl>/<robot>/odom``: ``nav_msgs/msg/Odometry`` — pose in ``odom``, body twist
  (v, ω) in ``<ctrl>/<robot>/base_link``, as a TurtleBot3 publishes it;
* ``/<ctrl>/<robot>/cmd_vel``: ``geometry_msgs/msg/Twist`` — the kinematic controller's
  commands (v_c, ω_c);
* ``/<ctrl>/<robot>/reference``: ``geometry_msgs/msg/PoseStamped`` — the reference pose;
* ``/<ctrl>/<robot>/joint_states``: ``sensor_msgs/msg/JointState`` — wheel angles (rad,
  the no-slip wheel speeds integrated from 0 at the first sample), wheel speeds (rad/s)
  and torques (N·m) of ``wheel_right_joint`` / ``wheel_left_joint``;
* ``/<ctrl>/<robot>/tracking_error``: ``std_msgs/msg/Float64MultiArray`` labelled
  e_x, e_y (m), e_theta (rad), e_v (m/s), e_omega (rad/s).

The bag is rosbag2 format version 8 with sqlite3 storage (``ros2 bag play DIR``),
stamped with the simulation time. Its ``metadata.yaml`` custom data holds, under
``platoonlab.columns``, the unit, description and formula of every number the messages
carry beyond the standard fields' own meaning (:data:`BAG_FIELDS`, from
:mod:`platoonlab.columns`).
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from platoonlab.columns import metadata
from platoonlab.export.run import RunData, derived_fields, stamp_ns, topic_name, yaw_quaternion

#: Labels of the tracking-error array, in order.
ERROR_LABELS = ("e_x", "e_y", "e_theta", "e_v", "e_omega")
#: The numbers the bag carries, in :mod:`platoonlab.columns`'s names: the error array,
#: the commands (``cmd_vel``) and the wheels' angles, speeds and torques (``joint_states``).
BAG_FIELDS = (
    *ERROR_LABELS,
    "v_c",
    "omega_c",
    "wheel_angle_r",
    "wheel_angle_l",
    "wheel_speed_r",
    "wheel_speed_l",
    "tau_r",
    "tau_l",
)
#: The transforms' topic, its type, and the frame every robot's transform starts from.
TF_TOPIC, TF_TYPE, TF_PARENT = "/tf", "tf2_msgs/msg/TFMessage", "odom"
#: TurtleBot3's wheel joint names.
WHEEL_JOINTS = ["wheel_right_joint", "wheel_left_joint"]
TOPICS = {
    "odom": "nav_msgs/msg/Odometry",
    "cmd_vel": "geometry_msgs/msg/Twist",
    "reference": "geometry_msgs/msg/PoseStamped",
    "joint_states": "sensor_msgs/msg/JointState",
    "tracking_error": "std_msgs/msg/Float64MultiArray",
}


def write_rosbag2(run: RunData, out: Path) -> dict[str, int]:
    """Write ``run`` as a ROS 2 bag folder ``out`` (replaced if it exists); return counts per topic.

    Parameters
    ----------
    run : RunData
        The run, from :func:`platoonlab.export.load_run`.
    out : pathlib.Path
        The bag folder; written beside it first and moved into place when complete.
    """
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Vec3, Point, Quat = (
        T["geometry_msgs/msg/Vector3"],
        T["geometry_msgs/msg/Point"],
        T["geometry_msgs/msg/Quaternion"],
    )
    Pose, Twist = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/Twist"]
    Transform, TfStamped, TFMessage = (
        T["geometry_msgs/msg/Transform"],
        T["geometry_msgs/msg/TransformStamped"],
        T[TF_TYPE],
    )
    PoseCov, TwistCov = T["geometry_msgs/msg/PoseWithCovariance"], T["geometry_msgs/msg/TwistWithCovariance"]
    Odom, PoseStamped, Joint = (
        T["nav_msgs/msg/Odometry"],
        T["geometry_msgs/msg/PoseStamped"],
        T["sensor_msgs/msg/JointState"],
    )
    F64Array, Layout, Dim = (
        T["std_msgs/msg/Float64MultiArray"],
        T["std_msgs/msg/MultiArrayLayout"],
        T["std_msgs/msg/MultiArrayDimension"],
    )
    layout = Layout(
        dim=[Dim(label=",".join(ERROR_LABELS), size=len(ERROR_LABELS), stride=len(ERROR_LABELS))],
        data_offset=0,
    )
    zero_cov = np.zeros(36)

    def pose(x: float, y: float, th: float) -> object:
        qx, qy, qz, qw = yaw_quaternion(th)
        return Pose(position=Point(x=x, y=y, z=0.0), orientation=Quat(x=qx, y=qy, z=qz, w=qw))

    def transform(x: float, y: float, th: float) -> object:
        qx, qy, qz, qw = yaw_quaternion(th)
        return Transform(
            translation=Vec3(x=float(x), y=float(y), z=0.0), rotation=Quat(x=qx, y=qy, z=qz, w=qw)
        )

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    counts: dict[str, int] = {}
    # Stamp -> the transforms of every robot logged at it, written after the robots' topics.
    tf_at: dict[int, list[object]] = {}
    try:
        with Writer(work / out.name, version=8) as writer:
            writer.set_custom_data("platoonlab.columns", json.dumps(metadata(BAG_FIELDS), ensure_ascii=False))
            tf_conn = writer.add_connection(TF_TOPIC, TF_TYPE, typestore=store)
            for (c, r), df in run.series.items():
                conns = {}
                for leaf, msgtype in TOPICS.items():
                    topic = topic_name(c, r, leaf)
                    conns[leaf] = (topic, writer.add_connection(topic, msgtype, typestore=store))
                    counts[topic] = 0
                col = derived_fields(df, run.world.robots[run.world.names.index(r)])
                err = np.column_stack([col[f] for f in ERROR_LABELS])
                base = f"{c}/{r}/base_link"
                for k in range(len(df)):
                    ns = stamp_ns(col["t"][k])
                    stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
                    v, w = float(col["v"][k]), float(col["omega"][k])
                    tf_at.setdefault(ns, []).append(
                        TfStamped(
                            header=Header(stamp=stamp, frame_id=TF_PARENT),
                            child_frame_id=base,
                            transform=transform(col["x"][k], col["y"][k], col["theta"][k]),
                        )
                    )
                    msgs = {
                        "odom": Odom(
                            header=Header(stamp=stamp, frame_id=TF_PARENT),
                            child_frame_id=base,
                            pose=PoseCov(
                                pose=pose(col["x"][k], col["y"][k], col["theta"][k]), covariance=zero_cov
                            ),
                            twist=TwistCov(
                                twist=Twist(linear=Vec3(x=v, y=0.0, z=0.0), angular=Vec3(x=0.0, y=0.0, z=w)),
                                covariance=zero_cov,
                            ),
                        ),
                        "cmd_vel": Twist(
                            linear=Vec3(x=float(col["v_c"][k]), y=0.0, z=0.0),
                            angular=Vec3(x=0.0, y=0.0, z=float(col["omega_c"][k])),
                        ),
                        "reference": PoseStamped(
                            header=Header(stamp=stamp, frame_id=TF_PARENT),
                            pose=pose(col["x_ref"][k], col["y_ref"][k], col["theta_ref"][k]),
                        ),
                        "joint_states": Joint(
                            header=Header(stamp=stamp, frame_id=base),
                            name=WHEEL_JOINTS,
                            position=np.array([col["wheel_angle_r"][k], col["wheel_angle_l"][k]]),
                            velocity=np.array([col["wheel_speed_r"][k], col["wheel_speed_l"][k]]),
                            effort=np.array([col["tau_r"][k], col["tau_l"][k]]),
                        ),
                        "tracking_error": F64Array(layout=layout, data=err[k].copy()),
                    }
                    for leaf, msg in msgs.items():
                        topic, conn = conns[leaf]
                        writer.write(conn, ns, store.serialize_cdr(msg, TOPICS[leaf]))
                        counts[topic] += 1
            for ns in sorted(tf_at):
                writer.write(tf_conn, ns, store.serialize_cdr(TFMessage(transforms=tf_at[ns]), TF_TYPE))
            counts[TF_TOPIC] = len(tf_at)
        if out.exists():
            shutil.rmtree(out)
        (work / out.name).rename(out)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return counts

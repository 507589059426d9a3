"""Builders of test logs shared by the log-reader tests (foreign MCAP, ROS 2, MAT) and the fuzz tests."""

from __future__ import annotations

import io
import json
import math

import numpy as np
from mcap.writer import CompressionType, IndexType, Writer

FS = 500.0
T0_NS = 1_700_000_000_000_000_000  # an absolute epoch time, as ROS and Foxglove log


def truth(n: int, fs: float = FS, jitter: float = 0.0, seed: int = 0):
    """Sample times [s] and smooth signals (pitch, yaw in rad, voltages in V)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    if jitter:
        t = t + rng.uniform(-jitter, jitter, n) / fs
    pitch = 0.3 * np.sin(2 * np.pi * 0.5 * t)
    yaw = 0.2 * np.cos(2 * np.pi * 0.3 * t) + 0.1 * t
    return t, {"pitch": pitch, "yaw": yaw, "voltage0": 5.0 + pitch, "voltage1": -3.0 + yaw}


NO_SUMMARY = dict(
    index_types=IndexType.NONE,
    repeat_channels=False,
    repeat_schemas=False,
    use_statistics=False,
    use_summary_offsets=False,
)


def write_json_mcap(
    out,
    n: int = 1000,
    *,
    compression=CompressionType.ZSTD,
    chunked: bool = True,
    summary: bool = True,
    shuffle: bool = False,
    renamed: bool = False,
    schema: bool = True,
    chunk_size: int = 1 << 20,
    jitter: float = 0.0,
    cmd_every: int = 1,
    gap=None,
    seed: int = 0,
):
    """A foreign JSON MCAP: /att (attitude) and /cmd (voltages), one message per sample.

    ``renamed``: nested and renamed fields (pitch in degrees at euler.p_deg, the
    voltages as an array v[0], v[1]); otherwise the fields carry canonical names.
    """
    t, sig = truth(n, jitter=jitter, seed=seed)
    kw = {} if summary else NO_SUMMARY
    w = Writer(out, compression=compression, use_chunking=chunked, chunk_size=chunk_size, **kw)
    w.start(profile="", library="some-other-logger")
    sid = w.register_schema("Obj", "jsonschema", json.dumps({"type": "object"}).encode()) if schema else 0
    att = w.register_channel("/att", "json", sid)
    cmd = w.register_channel("/cmd", "json", sid)
    msgs = []
    for i in range(n):
        if gap is not None and gap[0] <= i < gap[1]:
            continue
        ns = T0_NS + int(round(t[i] * 1e9))
        if renamed:
            a = {"stamp": ns, "euler": {"p_deg": math.degrees(sig["pitch"][i]), "y": sig["yaw"][i]}}
            c = {"stamp": ns, "v": [sig["voltage0"][i], sig["voltage1"][i]]}
        else:
            a = {"pitch": sig["pitch"][i], "yaw": sig["yaw"][i]}
            c = {"voltage0": sig["voltage0"][i], "voltage1": sig["voltage1"][i]}
        msgs.append((att, ns, a))
        if i % cmd_every == 0:
            msgs.append((cmd, ns, c))
    if shuffle:
        order = np.random.default_rng(seed + 1).permutation(len(msgs))
        msgs = [msgs[k] for k in order]
    for ch, ns, d in msgs:
        w.add_message(ch, ns, json.dumps(d).encode(), ns)
    w.finish()
    return t, sig


def mcap_bytes(**kw) -> bytes:
    buf = io.BytesIO()
    write_json_mcap(buf, **kw)
    return buf.getvalue()


RENAMED_MAP = "/att.euler.p_deg=pitch[deg],/att.euler.y=yaw,/cmd.v.0=voltage0,/cmd.v.1=voltage1"


SEP = "=" * 80
JOINT_STATE = f"""std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
{SEP}
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
{SEP}
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""
FLOAT64_MULTI_ARRAY = f"""std_msgs/MultiArrayLayout layout
float64[] data
{SEP}
MSG: std_msgs/MultiArrayLayout
MultiArrayDimension[] dim
uint32 data_offset
{SEP}
MSG: std_msgs/MultiArrayDimension
string label
uint32 size
uint32 stride
"""


def write_ros2(path, n: int = 500):
    from mcap_ros2.writer import Writer as Ros2Writer

    t, sig = truth(n)
    with open(path, "wb") as f:
        w = Ros2Writer(f)
        js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE)
        ma = w.register_msgdef("std_msgs/msg/Float64MultiArray", FLOAT64_MULTI_ARRAY)
        rate = np.gradient(sig["pitch"], t)
        for i in range(n):
            ns = T0_NS + int(round(t[i] * 1e9))
            stamp = {"sec": ns // 10**9, "nanosec": ns % 10**9}
            w.write_message(
                "/joint_states",
                js,
                {
                    "header": {"stamp": stamp, "frame_id": "aero2"},
                    "name": ["yaw", "pitch"],
                    "position": [sig["yaw"][i], sig["pitch"][i]],
                    "velocity": [0.1, rate[i]],
                    "effort": [],
                },
                log_time=ns,
            )
            w.write_message(
                "/motor_voltage",
                ma,
                {"layout": {"dim": [], "data_offset": 0}, "data": [sig["voltage0"][i], sig["voltage1"][i]]},
                log_time=ns,
            )
        w.finish()
    return t, sig, rate


def pd_2dof(n: int = 2500, fs: float = FS):
    """A Quanser 2-DOF PD example log: rows t, Vp, pitch_ref, pitch, Vy, yaw_ref, yaw (s, V, rad)."""
    t = np.arange(n) / fs
    pitch_ref = np.where(t % 4 < 2, 0.2, -0.2)
    pitch = 0.2 * np.sin(2 * np.pi * 0.5 * t)
    yaw_ref = np.where(t % 5 < 2.5, 0.5, -0.5)
    yaw = 0.5 * np.sin(2 * np.pi * 0.2 * t)
    vp = 3.0 + 10 * (pitch_ref - pitch)
    vy = 1.0 + 5 * (yaw_ref - yaw)
    return np.vstack([t, vp, pitch_ref, pitch, vy, yaw_ref, yaw])

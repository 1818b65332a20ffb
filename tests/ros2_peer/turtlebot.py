"""A TurtleBot3 played by code nobody in this project wrote: eclipse-zenoh (the Zenoh protocol)
and rosbags (ROS 2 CDR and type hashes). It speaks rmw_zenoh's wire (or zenoh-bridge-ros2dds'),
publishes scan, odometry, IMU, camera and clock, integrates the cmd_vel it receives into its
pose inside a 4 m x 4 m box, and reports as JSON on stdout what it saw of the agent:

- every cmd_vel sample on the exact key, with (rmw) a valid 33-byte attachment whose sequence
  numbers increase by one;
- the pose it drove to (the robot starts 0.6 m from a wall, facing it: it must turn away);
- the agent's liveliness tokens (its node, its cmd_vel publisher, its subscriptions);
- halfway through, bad input on every key it publishes, after which commands must still come.
"""

import argparse
import json
import math
import os
import struct
import sys
import time

import zenoh
from rosbags.typesys import Stores, get_typestore

HALF = 2.0  # the box: walls at x = +-2 and y = +-2 (odometry frame)
BEAMS = 360


def parse():
    p = argparse.ArgumentParser()
    p.add_argument("--connect", required=True)
    p.add_argument("--namespace", default="robot0")
    p.add_argument("--domain", type=int, default=0)
    p.add_argument("--distro", choices=["jazzy", "humble"], default="jazzy")
    p.add_argument("--keys", choices=["rmw", "bridge"], default="rmw")
    p.add_argument("--seconds", type=float, default=12.0)
    return p.parse_args()


class Wire:
    """Keys, type hashes and attachments, from rosbags' type store."""

    def __init__(self, args):
        self.args = args
        store = Stores.ROS2_JAZZY if args.distro == "jazzy" else Stores.ROS2_HUMBLE
        self.ts = get_typestore(store)
        self.seq = {}
        self.gid = os.urandom(16)

    def type_hash(self, typ):
        if self.args.distro == "humble":
            return "TypeHashNotSupported"
        return self.ts.hash_rihs01(typ)

    @staticmethod
    def dds_name(typ):
        pkg, _, name = typ.split("/")
        return f"{pkg}::msg::dds_::{name}_"

    def key(self, topic, typ):
        if self.args.keys == "bridge":
            # One bridge per robot, namespace robotN: every topic under it, /clock included.
            return f"{self.args.namespace}/{topic.lstrip('/')}"
        fq = topic if topic.startswith("/") else f"/{self.args.namespace}/{topic}"
        return f"{self.args.domain}/{fq.lstrip('/')}/{self.dds_name(typ)}/{self.type_hash(typ)}"

    def attachment(self, key):
        if self.args.keys == "bridge":
            return None
        n = self.seq.get(key, 0) + 1
        self.seq[key] = n
        return struct.pack("<qq", n, time.time_ns()) + bytes([16]) + self.gid

    def cdr(self, msg, typ):
        return bytes(self.ts.serialize_cdr(msg, typ))

    def msg(self, typ):
        return self.ts.types[typ]


def stamp(wire, t_ns):
    Time = wire.msg("builtin_interfaces/msg/Time")
    return Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)


def header(wire, t_ns, frame):
    return wire.msg("std_msgs/msg/Header")(stamp=stamp(wire, t_ns), frame_id=frame)


def ray(x, y, a):
    """Distance from (x, y) along heading a to the box's walls."""
    best = math.inf
    dx, dy = math.cos(a), math.sin(a)
    for wall, d, p in ((HALF, dx, x), (-HALF, dx, x), (HALF, dy, y), (-HALF, dy, y)):
        if abs(d) > 1e-9:
            t = (wall - p) / d
            if t > 0:
                best = min(best, t)
    return best


def main():
    args = parse()
    wire = Wire(args)
    import numpy as np

    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([args.connect]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(conf)

    T = {
        "scan": "sensor_msgs/msg/LaserScan",
        "odom": "nav_msgs/msg/Odometry",
        "imu": "sensor_msgs/msg/Imu",
        "camera/image_raw/compressed": "sensor_msgs/msg/CompressedImage",
        "/clock": "rosgraph_msgs/msg/Clock",
    }
    cmd_type = "geometry_msgs/msg/TwistStamped" if args.distro == "jazzy" else "geometry_msgs/msg/Twist"
    cmd_key = wire.key("cmd_vel", cmd_type)

    state = {"x": 1.4, "y": 0.0, "th": 0.0, "v": 0.0, "w": 0.0}
    seen = {"commands": 0, "bad_attachments": 0, "gaps": 0, "last_seq": None, "undecodable": 0,
            "wrong_keys": 0, "after_bad_input": 0, "bad_input_done": False}

    def on_cmd(sample):
        if str(sample.key_expr) != cmd_key:
            seen["wrong_keys"] += 1
            return
        try:
            m = wire.ts.deserialize_cdr(sample.payload.to_bytes(), cmd_type)
        except Exception:
            seen["undecodable"] += 1
            return
        twist = m.twist if args.distro == "jazzy" else m
        state["v"], state["w"] = float(twist.linear.x), float(twist.angular.z)
        seen["commands"] += 1
        if seen["bad_input_done"]:
            seen["after_bad_input"] += 1
        if args.keys == "rmw":
            a = sample.attachment.to_bytes() if sample.attachment is not None else b""
            if len(a) != 33 or a[16] != 16:
                seen["bad_attachments"] += 1
                return
            n = struct.unpack("<q", a[:8])[0]
            if seen["last_seq"] is not None and n != seen["last_seq"] + 1:
                seen["gaps"] += 1
            seen["last_seq"] = n

    # Every cmd_vel on the robot's namespace, so a sample on a wrong key is seen too.
    watch = f"{args.domain}/{args.namespace}/cmd_vel/**" if args.keys == "rmw" else f"{args.namespace}/cmd_vel"
    sub = session.declare_subscriber(watch, on_cmd)
    # Announce the cmd_vel subscriber as the real stacks do: an rmw_zenoh subscription token, or
    # the bridge's route token (zenoh-plugin-ros2dds' liveliness_mgt.rs).
    zid = str(session.info.zid())
    if args.keys == "rmw":
        ns = args.namespace
        announce = (f"@ros2_lv/{args.domain}/{zid}/0/1/MS/%/%{ns}/turtlebot3/%{ns}%cmd_vel/"
                    f"{wire.dds_name(cmd_type)}/{wire.type_hash(cmd_type)}/::,10:,:,:,,")
    else:
        announce = f"@/{zid}/@ros2_lv/MS/{cmd_key.replace('/', '§')}/{cmd_type.replace('/', '§')}/:::"
    token = session.liveliness().declare_token(announce)
    pubs = {t: session.declare_publisher(wire.key(t, typ)) for t, typ in T.items()}

    def put(topic, payload):
        k = wire.key(topic, T[topic])
        a = wire.attachment(k)
        if a is None:
            pubs[topic].put(payload)
        else:
            pubs[topic].put(payload, attachment=a)

    def scan_msg(t_ns, ranges):
        return wire.msg(T["scan"])(
            header=header(wire, t_ns, "base_scan"), angle_min=0.0, angle_max=2 * math.pi,
            angle_increment=2 * math.pi / BEAMS, time_increment=0.0, scan_time=0.2,
            range_min=0.12, range_max=3.5, ranges=np.array(ranges, dtype=np.float32),
            intensities=np.zeros(0, dtype=np.float32))

    def odom_msg(t_ns, x, y, th):
        g = wire.msg
        pose = g("geometry_msgs/msg/PoseWithCovariance")(
            pose=g("geometry_msgs/msg/Pose")(
                position=g("geometry_msgs/msg/Point")(x=x, y=y, z=0.0),
                orientation=g("geometry_msgs/msg/Quaternion")(x=0.0, y=0.0, z=math.sin(th / 2), w=math.cos(th / 2))),
            covariance=np.zeros(36))
        twist = g("geometry_msgs/msg/TwistWithCovariance")(
            twist=g("geometry_msgs/msg/Twist")(
                linear=g("geometry_msgs/msg/Vector3")(x=state["v"], y=0.0, z=0.0),
                angular=g("geometry_msgs/msg/Vector3")(x=0.0, y=0.0, z=state["w"])),
            covariance=np.zeros(36))
        return g(T["odom"])(header=header(wire, t_ns, "odom"), child_frame_id="base_footprint", pose=pose, twist=twist)

    def imu_msg(t_ns):
        g = wire.msg
        v3 = g("geometry_msgs/msg/Vector3")
        return g(T["imu"])(
            header=header(wire, t_ns, "imu_link"),
            orientation=g("geometry_msgs/msg/Quaternion")(x=0.0, y=0.0, z=math.sin(state["th"] / 2), w=math.cos(state["th"] / 2)),
            orientation_covariance=np.zeros(9), angular_velocity=v3(x=0.0, y=0.0, z=state["w"]),
            angular_velocity_covariance=np.zeros(9), linear_acceleration=v3(x=0.0, y=0.0, z=9.81),
            linear_acceleration_covariance=np.zeros(9))

    jpeg = bytes([0xFF, 0xD8, 0xFF, 0xE0, 0, 16]) + b"JFIF\x00" + bytes(64) + bytes([0xFF, 0xD9])

    def image_msg(t_ns, data):
        return wire.msg(T["camera/image_raw/compressed"])(
            header=header(wire, t_ns, "camera"), format="jpeg", data=np.frombuffer(data, dtype=np.uint8))

    def bad_inputs():
        """On every key: truncated CDR, wrong encapsulation, absurd lengths, NaN, not a JPEG."""
        t = time.time_ns()
        sent = 0
        good = {
            "scan": wire.cdr(scan_msg(t, [1.0] * BEAMS), T["scan"]),
            "odom": wire.cdr(odom_msg(t, 0.0, 0.0, 0.0), T["odom"]),
            "imu": wire.cdr(imu_msg(t), T["imu"]),
            "camera/image_raw/compressed": wire.cdr(image_msg(t, jpeg), T["camera/image_raw/compressed"]),
            "/clock": wire.cdr(wire.msg(T["/clock"])(clock=stamp(wire, t)), T["/clock"]),
        }
        for topic, b in good.items():
            for bad in (b[: len(b) // 2], b"\x00\x00\x00\x00" + b[4:], b[:3], b + bytes(16)):
                put(topic, bad)
                sent += 1
        # A scan claiming 2^31 beams, scans of NaN, an odometry pose of NaN, an image that is not a JPEG.
        b = bytearray(good["scan"])
        off = 4 + 8 + 4 + len("base_scan") + 1
        off += (-(off - 4)) % 4 + 7 * 4
        b[off:off + 4] = struct.pack("<I", 0x7FFFFFFF)
        put("scan", bytes(b))
        put("scan", wire.cdr(scan_msg(t, [math.nan] * BEAMS), T["scan"]))
        put("scan", wire.cdr(scan_msg(t, [math.nan] + [3.0] * (BEAMS - 1)), T["scan"]))
        put("odom", wire.cdr(odom_msg(t, math.nan, 0.0, 0.0), T["odom"]))
        put("camera/image_raw/compressed", wire.cdr(image_msg(t, b"GIF89a not a jpeg"), T["camera/image_raw/compressed"]))
        return sent + 5

    start = time.time()
    last = start
    tick = 0
    min_wall = math.inf
    heading_change = 0.0
    bad_sent = 0
    while time.time() - start < args.seconds:
        time.sleep(0.05)
        now = time.time()
        dt, last = now - last, now
        # Integrate the latest command (the robot stops for no one: it is a unicycle).
        state["th"] = (state["th"] + state["w"] * dt + math.pi) % (2 * math.pi) - math.pi
        heading_change = max(heading_change, abs(state["th"]))
        state["x"] += state["v"] * dt * math.cos(state["th"])
        state["y"] += state["v"] * dt * math.sin(state["th"])
        min_wall = min(min_wall, HALF - abs(state["x"]), HALF - abs(state["y"]))
        t = time.time_ns()
        tick += 1
        put("odom", wire.cdr(odom_msg(t, state["x"], state["y"], state["th"]), T["odom"]))
        put("imu", wire.cdr(imu_msg(t), T["imu"]))
        put("/clock", wire.cdr(wire.msg(T["/clock"])(clock=stamp(wire, t)), T["/clock"]))
        if tick % 4 == 0:
            ranges = [ray(state["x"], state["y"], state["th"] + i * 2 * math.pi / BEAMS) for i in range(BEAMS)]
            put("scan", wire.cdr(scan_msg(t, ranges), T["scan"]))
        if tick % 20 == 0:
            put("camera/image_raw/compressed", wire.cdr(image_msg(t, jpeg), T["camera/image_raw/compressed"]))
        if not seen["bad_input_done"] and now - start > args.seconds / 2:
            bad_sent = bad_inputs()
            seen["bad_input_done"] = True

    tokens = [str(r.ok.key_expr) for r in session.liveliness().get(f"@ros2_lv/{args.domain}/**", timeout=3.0) if r.ok is not None]
    sub.undeclare()
    token.undeclare()
    session.close()
    print(json.dumps({
        "cmd_key": cmd_key,
        "commands": seen["commands"],
        "wrong_keys": seen["wrong_keys"],
        "undecodable": seen["undecodable"],
        "bad_attachments": seen["bad_attachments"],
        "sequence_gaps": seen["gaps"],
        "last_sequence": seen["last_seq"],
        "commands_after_bad_input": seen["after_bad_input"],
        "bad_inputs_sent": bad_sent,
        "min_distance_to_wall": min_wall,
        "max_heading_change": heading_change,
        "tokens": tokens,
        "hashes": {typ: wire.type_hash(typ) for typ in list(T.values()) + [cmd_type]},
    }))


if __name__ == "__main__":
    sys.exit(main())

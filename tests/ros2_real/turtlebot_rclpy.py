"""A TurtleBot3 on a real ROS 2 stack: an rclpy node over Fast DDS (the ros-jazzy-* wheels), with no
Zenoh in it. The test runs it inside a network namespace holding only lo, beside
`swarm-ros2-bridge`, which carries its topics to Zenoh under the bridge's namespace.

The node publishes what a TurtleBot's drivers do (scan at 5 Hz with the sensor-data QoS, odometry
and IMU at 20 Hz, optionally `/clock`), subscribes to `cmd_vel` as Twist (Humble) or TwistStamped
(Jazzy on), integrates the commands it receives into its pose inside a 4 m x 4 m box (starting
0.6 m from a wall, facing it), and prints as JSON what it saw of the agent.
"""

import argparse
import json
import math
import sys
import time

import rclpy
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, LaserScan

HALF = 2.0  # the box: walls at x = +-2 and y = +-2 (odometry frame)
BEAMS = 360
SIM_EPOCH_S = 1000  # where /clock starts: far from the wall clock, so stamps tell which one was used


def parse():
    p = argparse.ArgumentParser()
    p.add_argument("--cmd-type", choices=["twist", "twist-stamped"], default="twist-stamped")
    p.add_argument("--seconds", type=float, default=12.0)
    p.add_argument("--clock", action="store_true", help="publish /clock and stamp sensors with 0")
    return p.parse_args()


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
    rclpy.init()
    node = rclpy.create_node("turtlebot3")
    state = {"x": 1.4, "y": 0.0, "th": 0.0, "v": 0.0, "w": 0.0}
    seen = {"commands": 0, "frames": set(), "stamps_s": []}
    sim = {"ns": SIM_EPOCH_S * 1_000_000_000}

    def on_cmd(msg):
        twist = msg.twist if args.cmd_type == "twist-stamped" else msg
        state["v"], state["w"] = float(twist.linear.x), float(twist.angular.z)
        seen["commands"] += 1
        if args.cmd_type == "twist-stamped":
            seen["frames"].add(msg.header.frame_id)
            seen["stamps_s"].append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)

    cmd_type = TwistStamped if args.cmd_type == "twist-stamped" else Twist
    node.create_subscription(cmd_type, "cmd_vel", on_cmd, 10)
    scan_pub = node.create_publisher(LaserScan, "scan", qos_profile_sensor_data)
    odom_pub = node.create_publisher(Odometry, "odom", 10)
    imu_pub = node.create_publisher(Imu, "imu", 10)
    clock_pub = node.create_publisher(Clock, "/clock", 10) if args.clock else None

    def stamp(msg):
        if args.clock:
            return  # a driver that leaves stamps at 0: the agent must take /clock's time
        t = time.time_ns()
        msg.header.stamp.sec, msg.header.stamp.nanosec = t // 1_000_000_000, t % 1_000_000_000

    start = time.time()
    last = start
    tick = 0
    min_wall = math.inf
    heading_change = 0.0
    clocks = 0
    while time.time() - start < args.seconds:
        rclpy.spin_once(node, timeout_sec=0.05)
        now = time.time()
        if now - last < 0.05:
            continue
        dt, last = now - last, now
        sim["ns"] += int(dt * 1e9)
        # Integrate the latest command (a unicycle that stops for no one).
        state["th"] = (state["th"] + state["w"] * dt + math.pi) % (2 * math.pi) - math.pi
        heading_change = max(heading_change, abs(state["th"]))
        state["x"] += state["v"] * dt * math.cos(state["th"])
        state["y"] += state["v"] * dt * math.sin(state["th"])
        min_wall = min(min_wall, HALF - abs(state["x"]), HALF - abs(state["y"]))
        tick += 1
        if clock_pub is not None:
            c = Clock()
            c.clock.sec, c.clock.nanosec = sim["ns"] // 1_000_000_000, sim["ns"] % 1_000_000_000
            clock_pub.publish(c)
            clocks += 1
        o = Odometry()
        stamp(o)
        o.header.frame_id, o.child_frame_id = "odom", "base_footprint"
        o.pose.pose.position.x, o.pose.pose.position.y = state["x"], state["y"]
        o.pose.pose.orientation.z = math.sin(state["th"] / 2)
        o.pose.pose.orientation.w = math.cos(state["th"] / 2)
        o.twist.twist.linear.x, o.twist.twist.angular.z = state["v"], state["w"]
        odom_pub.publish(o)
        m = Imu()
        stamp(m)
        m.header.frame_id = "imu_link"
        m.orientation.z, m.orientation.w = o.pose.pose.orientation.z, o.pose.pose.orientation.w
        m.angular_velocity.z = state["w"]
        m.linear_acceleration.z = 9.81
        imu_pub.publish(m)
        if tick % 4 == 0:
            s = LaserScan()
            stamp(s)
            s.header.frame_id = "base_scan"
            s.angle_min, s.angle_max = 0.0, 2 * math.pi
            s.angle_increment = 2 * math.pi / BEAMS
            s.scan_time, s.range_min, s.range_max = 0.2, 0.12, 3.5
            s.ranges = [ray(state["x"], state["y"], state["th"] + i * 2 * math.pi / BEAMS) for i in range(BEAMS)]
            scan_pub.publish(s)

    stamps = seen["stamps_s"]
    print(json.dumps({
        "commands": seen["commands"],
        "min_distance_to_wall": min_wall,
        "max_heading_change": heading_change,
        "clocks_published": clocks,
        "frame_ids": sorted(seen["frames"]),
        "first_stamp_s": stamps[0] if stamps else None,
        "last_stamp_s": stamps[-1] if stamps else None,
        "sim_clock_end_s": sim["ns"] / 1e9,
    }))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    sys.exit(main())

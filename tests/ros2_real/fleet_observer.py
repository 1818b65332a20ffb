"""What a ROS user sees of the simulated fleet with their own tools: an rclpy node that subscribes,
over DDS, to every robot's odometry, scan and cmd_vel (what `ros2 topic echo /robotN/odom` would
print), while `world-service --ros2 --ros-keys bridge` and the agents run on Zenoh behind
`swarm-ros2-bridge`. Prints as JSON how many messages of each it got and where the robots were.
"""

import argparse
import json
import math
import sys
import time

import rclpy
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--robots", type=int, required=True)
    p.add_argument("--seconds", type=float, default=20.0)
    args = p.parse_args()
    rclpy.init()
    node = rclpy.create_node("fleet_observer")
    seen = {r: {"odom": 0, "scan": 0, "cmd_vel": 0, "x": [], "y": [], "beams": 0, "speeds": []}
            for r in range(args.robots)}

    def on_odom(r):
        def f(m):
            seen[r]["odom"] += 1
            seen[r]["x"].append(m.pose.pose.position.x)
            seen[r]["y"].append(m.pose.pose.position.y)
        return f

    def on_scan(r):
        def f(m):
            seen[r]["scan"] += 1
            seen[r]["beams"] = len(m.ranges)
        return f

    def on_cmd(r):
        def f(m):
            seen[r]["cmd_vel"] += 1
            seen[r]["speeds"].append(abs(m.twist.linear.x))
        return f

    for r in range(args.robots):
        node.create_subscription(Odometry, f"/robot{r}/odom", on_odom(r), 10)
        node.create_subscription(LaserScan, f"/robot{r}/scan", on_scan(r), qos_profile_sensor_data)
        node.create_subscription(TwistStamped, f"/robot{r}/cmd_vel", on_cmd(r), 10)
    end = time.time() + args.seconds
    while time.time() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    report = {}
    for r, s in seen.items():
        xs, ys = s["x"], s["y"]
        report[str(r)] = {
            "odom": s["odom"], "scan": s["scan"], "cmd_vel": s["cmd_vel"], "beams": s["beams"],
            "x_range": [min(xs), max(xs)] if xs else None,
            "y_range": [min(ys), max(ys)] if ys else None,
            "travelled": sum(math.hypot(xs[i + 1] - xs[i], ys[i + 1] - ys[i]) for i in range(len(xs) - 1)),
            "max_speed": max(s["speeds"]) if s["speeds"] else None,
        }
    print(json.dumps(report))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    sys.exit(main())

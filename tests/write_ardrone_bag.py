#!/usr/bin/python3
"""Writes a ROS 1 bag as ardrone_autonomy records one, for the bag import's tests: navdata at
RATE Hz on /ardrone/navdata (ardrone_autonomy/Navdata, its newest definition) with the drone's
clock in tm, and commands at 30 Hz on /cmd_vel (geometry_msgs/Twist), both stamped on the host's
clock with a link latency of 2-20 ms, received in order. The values are simple functions of the drone's time t (s):
vx = 400 sin t mm/s, vy = -200 mm/s, altd = 1000 + 100 t mm, rotX = 2, rotY = -3, rotZ = 170 + 5 t
deg, state 3 (flying); linear.x = 0.5 sin t, linear.y = -0.25, linear.z = 0.1, angular.z = 0.3.
KIND: good, wrong-type (a Twist on the navdata topic), no-tm (tm stays 0).
Usage: write_ardrone_bag.py OUT.bag [SECONDS] [RATE] [KIND]"""
import math
import random
import sys

import genpy
import genpy.dynamic
import rosbag

HEADER = "uint32 seq\ntime stamp\nstring frame_id\n"
NAVDATA = """Header header
float32 batteryPercent
uint32 state
int32 magX
int32 magY
int32 magZ
int32 pressure
int32 temp
float32 wind_speed
float32 wind_angle
float32 wind_comp_angle
float32 rotX
float32 rotY
float32 rotZ
int32 altd
float32 vx
float32 vy
float32 vz
float32 ax
float32 ay
float32 az
uint8 motor1
uint8 motor2
uint8 motor3
uint8 motor4
uint32 tags_count
uint32[] tags_type
uint32[] tags_xc
uint32[] tags_yc
uint32[] tags_width
uint32[] tags_height
float32[] tags_orientation
float32[] tags_distance
float32 tm
================================================================================
MSG: std_msgs/Header
""" + HEADER
TWIST = """Vector3 linear
Vector3 angular
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
"""


def main():
    out = sys.argv[1]
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 60.0
    rate = float(sys.argv[3]) if len(sys.argv) > 3 else 200.0
    kind = sys.argv[4] if len(sys.argv) > 4 else "good"
    Navdata = genpy.dynamic.generate_dynamic("ardrone_autonomy/Navdata", NAVDATA)["ardrone_autonomy/Navdata"]
    Twist = genpy.dynamic.generate_dynamic("geometry_msgs/Twist", TWIST)["geometry_msgs/Twist"]
    rng = random.Random(7)
    host_offset = 1.7e9  # s, the host's clock against the drone's
    boot = 12.0  # s, the drone's clock at the first sample
    with rosbag.Bag(out, "w") as bag:
        n = int(seconds * rate)
        stamp = 0.0
        for i in range(n):
            t = i / rate
            m = Navdata()
            m.header.seq = i
            # Received in the order sent: a late packet holds back the next.
            stamp = max(stamp + 1e-5, boot + t + host_offset + rng.uniform(0.002, 0.020))
            m.header.stamp = genpy.Time.from_sec(stamp)
            m.state = 3
            m.rotX, m.rotY, m.rotZ = 2.0, -3.0, 170.0 + 5.0 * t
            m.altd = int(round(1000 + 100 * t))
            m.vx, m.vy = 400.0 * math.sin(t), -200.0
            m.tm = 0.0 if kind == "no-tm" else (boot + t) * 1e6
            if kind == "wrong-type":
                w = Twist()
                bag.write("/ardrone/navdata", w, m.header.stamp)
            else:
                bag.write("/ardrone/navdata", m, m.header.stamp)
        for i in range(int(seconds * 30)):
            t = i / 30.0
            c = Twist()
            c.linear.x, c.linear.y, c.linear.z, c.angular.z = 0.5 * math.sin(t), -0.25, 0.1, 0.3
            bag.write("/cmd_vel", c, genpy.Time.from_sec(boot + t + host_offset))


if __name__ == "__main__":
    main()

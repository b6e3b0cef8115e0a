#!/usr/bin/env python3
"""A client of the AR.Drone protocol that is not colibri, for bench/capture_ident.sh.

It does what another driver (a gamepad app, a lab's own script) does for an identification flight:
wakes the navdata up, turns demo mode off, takes off, sends multi-level random AT*PCMD on all four
channels at 33 Hz for --seconds, lands, and keeps the navdata coming a few seconds more. It uses
only the Python standard library and shares no code with colibri: what colibri then imports from
a capture of this session is what it would import of anybody's.
"""
import argparse
import random
import select
import socket
import struct
import time

REF_BASE = 0x11540000
REF_TAKE_OFF = 1 << 9
STATE_FLYING = 1 << 0
STATE_COMMAND_ACK = 1 << 6


class Drone:
    def __init__(self, host, port_base):
        self.nav_addr = (host, port_base)
        self.at_addr = (host, port_base + 2)
        self.nav = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.nav.bind(("0.0.0.0", 0))
        self.at = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.seq = 1
        self.state = 0
        self.packets = 0

    def send(self, name, args=""):
        text = "AT*%s=%d%s\r" % (name, self.seq, "," + args if args else "")
        self.seq += 1
        self.at.sendto(text.encode(), self.at_addr)

    def poll(self, timeout):
        """Reads what navdata came within timeout s; keeps the last state word."""
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            ready, _, _ = select.select([self.nav], [], [], left)
            if not ready:
                return
            data = self.nav.recv(4096)
            if len(data) >= 8 and struct.unpack_from("<I", data, 0)[0] == 0x55667788:
                self.state = struct.unpack_from("<I", data, 4)[0]
                self.packets += 1

    def until(self, every, done, seconds, send):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            send()
            self.poll(every)
            if done():
                return True
        return False


def pcmd(d, u):
    """u = [forward, left, up, counter-clockwise] in [-1, 1]; the SDK's roll, pitch, gaz, yaw."""
    roll, pitch, gaz, yaw = -u[1], -u[0], u[2], -u[3]
    bits = [struct.unpack("<i", struct.pack("<f", v))[0] for v in (roll, pitch, gaz, yaw)]
    d.send("PCMD", "1,%d,%d,%d,%d" % tuple(bits))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port-base", type=int, default=5554)
    ap.add_argument("--seconds", type=float, default=130.0)
    ap.add_argument("--amplitude", type=float, default=0.4)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    d = Drone(a.host, a.port_base)
    if not d.until(0.2, lambda: d.packets > 0, 5.0, lambda: d.nav.sendto(b"\x01\x00\x00\x00", d.nav_addr)):
        raise SystemExit("no navdata")
    d.until(0.2, lambda: d.state & STATE_COMMAND_ACK, 5.0, lambda: d.send("CONFIG", '"general:navdata_demo","FALSE"'))
    d.until(0.2, lambda: not d.state & STATE_COMMAND_ACK, 5.0, lambda: d.send("CTRL", "5,0"))
    d.send("FTRIM")
    if not d.until(0.03, lambda: d.state & STATE_FLYING, 10.0, lambda: d.send("REF", str(REF_BASE | REF_TAKE_OFF))):
        raise SystemExit("did not take off")
    d.until(0.03, lambda: False, 4.0, lambda: d.send("REF", str(REF_BASE | REF_TAKE_OFF)))  # the climb
    # Multi-level random steps, each channel on its own clock, held 0.3-1.5 s.
    level = [0.0] * 4
    change = [0.0] * 4
    start = time.monotonic()
    while time.monotonic() - start < a.seconds:
        now = time.monotonic() - start
        for k in range(4):
            if now >= change[k]:
                level[k] = a.amplitude * rng.choice([-1.0, -0.5, 0.5, 1.0])
                change[k] = now + rng.uniform(0.3, 1.5)
        pcmd(d, level)
        d.poll(0.03)
    landed = d.until(0.03, lambda: not d.state & STATE_FLYING, 10.0, lambda: d.send("REF", str(REF_BASE)))
    d.until(0.2, lambda: False, 6.0, lambda: d.send("COMWDG"))  # standing, still streaming
    print("other client: %d navdata packets, %d AT commands, %s" % (d.packets, d.seq - 1, "landed" if landed else "not landed"))


if __name__ == "__main__":
    main()

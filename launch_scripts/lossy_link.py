#!/usr/bin/env python3
"""A network link with delay and loss, in userspace: what `tc qdisc ... netem delay D loss L`
does on a veth pair, for kernels built without sch_netem (this machine's is one).

It creates two TAP devices, A and B, and forwards every Ethernet frame from one to the other
after DELAY ms, dropping each with probability LOSS (drawn from --seed). Move the devices into
two network namespaces, give them addresses, and the namespaces talk as over a cable; ARP and
multicast (DDS discovery) pass like everything else. Needs CAP_NET_ADMIN (root, or root in
the user namespace of a private network namespace), and only the standard library.

Prints "ready" once both devices exist; on SIGINT or SIGTERM prints one JSON line with the
frames forwarded and dropped each way, and exits 0.

Usage: lossy_link.py A B [--delay-ms D] [--loss L] [--seed S]
"""

import argparse
import fcntl
import json
import os
import queue
import random
import signal
import struct
import sys
import threading
import time

TUNSETIFF = 0x400454CA
IFF_TAP = 0x0002
IFF_NO_PI = 0x1000


def open_tap(name):
    fd = os.open("/dev/net/tun", os.O_RDWR)
    fcntl.ioctl(fd, TUNSETIFF, struct.pack("16sH", name.encode(), IFF_TAP | IFF_NO_PI))
    return fd


class Direction:
    """Frames read from `src`, held DELAY seconds, written to `dst`: a reader thread and a
    writer thread joined by a FIFO (one delay for all keeps the frames in order)."""

    def __init__(self, src, dst, delay, loss, rng):
        self.src, self.dst, self.delay, self.loss, self.rng = src, dst, delay, loss, rng
        self.forwarded = self.dropped = 0
        self.held = queue.SimpleQueue()
        for target in (self.read, self.write):
            threading.Thread(target=target, daemon=True).start()

    def read(self):
        while True:
            frame = os.read(self.src, 65536)
            if self.rng.random() < self.loss:
                self.dropped += 1
            else:
                self.held.put((time.monotonic() + self.delay, frame))

    def write(self):
        while True:
            due, frame = self.held.get()
            wait = due - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            try:
                os.write(self.dst, frame)
                self.forwarded += 1
            except OSError:  # the far device is down: the frame is lost, as on a cable
                self.dropped += 1


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--delay-ms", type=float, default=0.0)
    parser.add_argument("--loss", type=float, default=0.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.delay_ms < 0 or not 0 <= args.loss <= 1:
        parser.error("--delay-ms must be >= 0 and --loss in [0, 1]")
    rng = random.Random(args.seed)
    a, b = open_tap(args.a), open_tap(args.b)
    delay = args.delay_ms / 1000
    # One generator each way, seeded from the one seed, so the two threads never share one.
    ab = Direction(a, b, delay, args.loss, random.Random(rng.random()))
    ba = Direction(b, a, delay, args.loss, random.Random(rng.random()))
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    print("ready", flush=True)
    stop.wait()
    counts = {
        "a_to_b": {"forwarded": ab.forwarded, "dropped": ab.dropped},
        "b_to_a": {"forwarded": ba.forwarded, "dropped": ba.dropped},
    }
    print(json.dumps(counts), flush=True)
    sys.exit(0)


if __name__ == "__main__":
    main()

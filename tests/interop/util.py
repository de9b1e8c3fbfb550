"""Helpers for the rclpy side of the interop tests (what ros2 CLI tools would do)."""
import json
import time

import rclpy
from rclpy.node import Node
from lander_msgs.msg import LanderState, ThrustCommand


def spin_until(node: Node, predicate, timeout: float, what: str):
    """Spins until predicate() is true; fails the test with `what` after timeout seconds."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise SystemExit(f"timed out after {timeout}s waiting for {what}")
        rclpy.spin_once(node, timeout_sec=0.05)


def resend_until(node: Node, send, predicate, timeout: float, what: str, every: float = 0.2):
    """Calls send() until predicate(), again every `every` seconds: the sim reads commands
    best effort, so one can be lost (a repeated one it answers again, and does not apply)."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise SystemExit(f"timed out after {timeout}s waiting for {what}")
        send()
        until = time.monotonic() + every
        while not predicate() and time.monotonic() < until:
            rclpy.spin_once(node, timeout_sec=0.02)


def call(node: Node, client, request, timeout: float = 10.0, retry_every: float = None):
    """Calls a service once it is available and returns the response. With `retry_every`,
    calls again after that many seconds without an answer (for a server that reads requests
    best effort: one sent before the server matched this client is lost)."""
    if not client.wait_for_service(timeout_sec=timeout):
        raise SystemExit(f"service {client.srv_name} not available")
    deadline = time.monotonic() + timeout
    futures = []
    while True:
        futures.append(client.call_async(request))
        wait = timeout if retry_every is None else retry_every
        until = min(deadline, time.monotonic() + wait)
        while time.monotonic() < until and not any(f.done() for f in futures):
            rclpy.spin_once(node, timeout_sec=0.05)
        done = [f for f in futures if f.done()]
        if done:
            return done[0].result()
        if time.monotonic() >= deadline:
            raise SystemExit(f"timed out after {timeout}s waiting for a response from {client.srv_name}")


def report(result):
    print("RESULT " + json.dumps(result), flush=True)


def heuristic(s, continuous=False):
    """Gymnasium's heuristic controller."""
    angle_targ = max(-0.4, min(0.4, s[0] * 0.5 + s[2] * 1.0))
    hover_targ = 0.55 * abs(s[0])
    angle_todo = (angle_targ - s[4]) * 0.5 - s[5] * 1.0
    hover_todo = (hover_targ - s[1]) * 0.5 - s[3] * 0.5
    if s[6] or s[7]:
        angle_todo = 0.0
        hover_todo = -s[3] * 0.5
    if continuous:
        clip = lambda x: max(-1.0, min(1.0, x))
        return [clip(hover_todo * 20 - 1), clip(-angle_todo * 20)]
    if hover_todo > abs(angle_todo) and hover_todo > 0.05:
        return 2
    if angle_todo < -0.05:
        return 3
    if angle_todo > 0.05:
        return 1
    return 0


def observation(m):
    return [m.x, m.y, m.vx, m.vy, m.angle, m.angular_velocity, m.leg0_contact, m.leg1_contact]


class LockStepDriver:
    """Flies the lander on `commands`' topic in lock-step with Gymnasium's heuristic: answers
    each state of the episode it was started on once (then calls `on_command(cmd)`), and
    keeps the episode's last state in `last`."""

    def __init__(self, node: Node, namespace: str = "/lander", on_command=None):
        self.commands = node.create_publisher(ThrustCommand, f"{namespace}/thrust", 10)
        node.create_subscription(LanderState, f"{namespace}/state", self.answer, 10)
        self._on_command = on_command
        self.start(None)

    def start(self, state):
        """Drives the episode `state` (a reset's first state) begins."""
        self.episode, self.answered, self.last, self.command, self.sent_at = (
            None if state is None else state.episode, -1, None, None, 0.0)
        if state is not None:
            self.answer(state)

    def answer(self, m):
        if m.episode != self.episode or m.step < self.answered:
            return
        if m.step == self.answered:
            # The sim re-published the state answered (after 200 ms without an answer): the
            # command was lost. Resend it; the sim answers a repeated command again and does
            # not apply it twice. Not sooner: a copy of a state arriving within a round trip
            # (the reset's own, or the sim's answer to a repeat) is no loss, and resending on
            # it would make the two answer each other for ever.
            if time.monotonic() - self.sent_at > 0.1:
                self.commands.publish(self.command)
                self.sent_at = time.monotonic()
            return
        if m.terminated or m.truncated:
            self.last = m
            return
        self.command = ThrustCommand(episode=m.episode, step=m.step, action=heuristic(observation(m)))
        self.commands.publish(self.command)
        self.answered, self.sent_at = m.step, time.monotonic()
        if self._on_command is not None:
            self._on_command(self.command)

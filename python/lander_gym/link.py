"""The rclpy side of one or more `lander sim` landers: endpoints, the lock-step protocol with
resend, and clear errors. `env.py` and `vector.py` are Gymnasium's API over this."""
from __future__ import annotations

import io
import os
import re
import time
from dataclasses import dataclass

import numpy as np
import PIL.Image
import rclpy
from rclpy.context import Context
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from rclpy.signals import SignalHandlerOptions

from rcl_interfaces.srv import SetParameters

from lander_msgs.msg import LanderState, SimStatus, ThrustCommand
from lander_msgs.srv import Claim, Render, Reset

OUTCOMES = ("none", "landed", "crashed", "truncated")


class LanderGymError(RuntimeError):
    """Something about the sim node keeps the environment from working."""


class SimNotFound(LanderGymError):
    """No sim node answered within the timeout."""


class ActionSpaceMismatch(LanderGymError):
    """The sim flies the other action space."""


class NotLockStep(LanderGymError):
    """The sim steps on its own clock (real-time mode), not on the environment's commands."""


class SimTimeout(LanderGymError, TimeoutError):
    """The sim stopped answering."""


class LanderTaken(LanderGymError):
    """The lander wanted is flown by another commander, or the sim has no free lander."""


@dataclass(frozen=True)
class Options:
    """What every lander of an environment shares."""

    continuous: bool
    timeout: float
    resend_after: float


# States and commands: best effort, as the Rust learner does. A reliable writer in the sim
# would wait on a hard-killed Python reader for its whole lease; a lost datagram is resent
# here instead (the sim answers a repeated command again, and re-publishes an unanswered
# state after 200 ms).
_LOCK_STEP_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST)


def lander_namespaces(namespace: str, count: int) -> list[str]:
    """The namespaces `lander sim --namespace NS --landers N` hosts: NS itself for one lander,
    NS_0 .. NS_{N-1} for several."""
    if count < 1:
        raise ValueError(f"num_envs must be at least 1, not {count}")
    if count == 1:
        return [namespace]
    return [f"{namespace.rstrip('/')}_{i}" for i in range(count)]


def observation(m: LanderState) -> np.ndarray:
    return np.array(
        [m.x, m.y, m.vx, m.vy, m.angle, m.angular_velocity, m.leg0_contact, m.leg1_contact],
        dtype=np.float32,
    )


def info(m: LanderState) -> dict:
    """What Gymnasium's env does not say, in SI units. Nothing run-dependent (episode ids,
    sim time), so the same seed and actions give the same info."""
    return {
        "step": int(m.step),
        "outcome": OUTCOMES[m.outcome] if m.outcome < len(OUTCOMES) else f"unknown({m.outcome})",
        "position": np.array(m.position, dtype=np.float64),
        "velocity": np.array(m.velocity, dtype=np.float64),
        "angle": float(m.angle_rad),
        "angular_velocity": float(m.angular_velocity_rad),
        "legs_contact": np.array(m.legs_contact, dtype=bool),
        "main_engine": float(m.main_engine),
        "side_engine": float(m.side_engine),
    }


class Lander:
    """One lander of a sim node: its topics, its reset service, and the key (episode, step)
    of the state the next command answers."""

    def __init__(self, node, namespace: str, sim_node: str, options: Options):
        self.namespace = namespace
        self.options = options
        self._node = node
        self._commands = node.create_publisher(ThrustCommand, f"{namespace}/thrust", _LOCK_STEP_QOS)
        node.create_subscription(LanderState, f"{namespace}/state", self._on_state, _LOCK_STEP_QOS)
        # Checked before every step: the mode and the action space can change under the env.
        node.create_subscription(SimStatus, f"{namespace}/sim_status", self._on_status, 10)
        self._reset = node.create_client(Reset, f"{namespace}/reset")
        # Made at the first render(): most environments never draw.
        self._render = None
        self.sim_node = f"{namespace.rstrip('/')}/{sim_node}"
        self.status: SimStatus | None = None
        # The state the next command answers, and the one it waits for.
        self.current: LanderState | None = None
        self._wanted: tuple[int, int] | None = None
        self._arrived: LanderState | None = None
        # The sim's own reset after an episode's last state: (episode + 1, step 0).
        self._auto_reset: LanderState | None = None
        self._last_command: ThrustCommand | None = None
        self._sent_at = 0.0
        self._skipped: LanderState | None = None

    def _on_status(self, m: SimStatus):
        self.status = m

    def _on_state(self, m: LanderState):
        key = (m.episode, m.step)
        if key == self._wanted:
            self._arrived = m
        elif self.current is not None and m.episode == self.current.episode + 1 and m.step == 0:
            self._auto_reset = m
        elif (
            self._wanted is not None
            and m.episode == self._wanted[0]
            and m.step > self._wanted[1]
        ):
            # Steps this environment did not command: a real-time sim, or another commander.
            self._skipped = m

    def check_status(self):
        """Refuses a sim that cannot serve this environment (from its latest sim_status)."""
        s = self.status
        if s.mode != "lock_step":
            raise NotLockStep(
                f"the sim at {self.namespace} runs in {s.mode} mode, which steps on its own clock: "
                f"a Gymnasium env needs lock-step (lander sim --mode lock-step, or "
                f"ros2 param set {self.sim_node} mode lock_step)"
            )
        if s.continuous != self.options.continuous:
            have, want = ("continuous", "discrete") if s.continuous else ("discrete", "continuous")
            raise ActionSpaceMismatch(
                f"the sim at {self.namespace} is {have} but this env is {want}: make the env with "
                f"continuous={s.continuous}, or start the sim {'with' if not s.continuous else 'without'} --continuous"
            )

    # --- reset -----------------------------------------------------------------------
    def request_reset(self, seed: int | None):
        request = Reset.Request(use_seed=seed is not None, seed=0 if seed is None else int(seed))
        self._auto_reset = None
        return self._reset.call_async(request)

    def begin(self, state: LanderState):
        """Makes `state` (step 0 of an episode) the one the next command answers."""
        self.current = state
        self._wanted = None
        self._arrived = None
        self._skipped = None
        self._auto_reset = None

    def take_auto_reset(self) -> LanderState | None:
        """The sim's own next episode, if its first state has arrived."""
        s, self._auto_reset = self._auto_reset, None
        return s

    # --- render ----------------------------------------------------------------------
    def render_client(self):
        if self._render is None:
            self._render = self._node.create_client(Render, f"{self.namespace}/render")
        return self._render

    # --- step ------------------------------------------------------------------------
    def send(self, action):
        """Publishes the command answering the current state."""
        c = self.current
        cmd = ThrustCommand(episode=c.episode, step=c.step)
        if self.options.continuous:
            cmd.throttle = [float(action[0]), float(action[1])]
        else:
            cmd.action = int(action)
        self._wanted = (c.episode, c.step + 1)
        self._arrived = None
        self._skipped = None
        self._last_command = cmd
        self._commands.publish(cmd)
        self._sent_at = time.monotonic()

    def poll(self, now: float) -> LanderState | None:
        """The state answering the command sent, once it has arrived; resends the command
        when it has not for `resend_after` seconds (a datagram lost either way)."""
        if self._arrived is not None:
            self.current, self._arrived, self._wanted = self._arrived, None, None
            return self.current
        if self._skipped is not None:
            raise NotLockStep(
                f"the sim at {self.namespace} went from step {self.current.step} to "
                f"{self._skipped.step} of episode {self.current.episode} without this env's "
                f"commands: it was switched to real-time mode, or another node commands it "
                f"(sim_status shows command_publishers)"
            )
        if now - self._sent_at >= self.options.resend_after:
            self._commands.publish(self._last_command)
            self._sent_at = now
        return None


class Session:
    """One rclpy context and node for an environment's landers, so environments neither
    share state with each other nor with the user's own `rclpy.init()`."""

    _count = 0

    def __init__(self, sim_node: str, options: Options, domain_id: int | None):
        if not options.timeout > 0:
            raise ValueError(f"timeout must be above 0 s, not {options.timeout}")
        if not options.resend_after > 0:
            raise ValueError(f"resend_after must be above 0 s, not {options.resend_after}")
        self.options = options
        self.sim_node = sim_node
        self._context = Context()
        rclpy.init(context=self._context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        # One name per environment, so several in one graph stay apart in `ros2 node list`.
        Session._count += 1
        name = f"lander_gym_{os.getpid()}_{Session._count}"
        self._node = rclpy.create_node(name, context=self._context, enable_rosout=False)
        # rclpy's events executor: 1.2-1.3x the steps/s of SingleThreadedExecutor here
        # (launch_scripts/bench-gym.sh), which rebuilds a wait set on every spin.
        self._executor = EventsExecutor(context=self._context)
        self._executor.add_node(self._node)
        self.landers: list[Lander] = []
        # The claim service the landers came from, while this session holds them.
        self._claims = None
        self.closed = False

    @classmethod
    def open(cls, namespace: str, count: int | None, sim_node: str, options: Options, domain_id: int | None,
             physics: dict) -> "Session":
        """A session with landers claimed from the sim process (`claim`) whose sim nodes
        answered and serve the environment, with the physics parameters set (a failure closes
        it again, releasing the claims)."""
        session = cls(sim_node, options, domain_id)
        try:
            session.landers = [Lander(session._node, ns, sim_node, options) for ns in session.claim(namespace, count)]
            session.connect()
            session.set_parameters(physics)
        except BaseException:
            session.close()
            raise
        return session

    def claim(self, namespace: str, count: int | None) -> list[str]:
        """Claims landers through a sim process's claim service: with `count` None, any free
        lander of the process at `namespace` (or `namespace` itself, when it names one lander
        of a process, e.g. /lander_3 of /lander); else the `count` landers of
        `lander_namespaces(namespace, count)`. Returns their namespaces."""
        if count is None:
            candidates = [(f"{namespace.rstrip('/')}/claim", [""])]
            process = re.fullmatch(r"(.+)_\d+", namespace)
            if process:
                candidates.append((f"{process.group(1)}/claim", [namespace]))
        else:
            candidates = [(f"{namespace.rstrip('/')}/claim", lander_namespaces(namespace, count))]
        clients = [(self._node.create_client(Claim, service), wanted) for service, wanted in candidates]
        ready = lambda: [c for c in clients if c[0].service_is_ready()]
        try:
            self.spin_until(lambda: ready(), "sim", error=SimNotFound)
        except SimNotFound:
            raise SimNotFound(
                f"no lander sim answered at {namespace} within {self.options.timeout:g} s "
                f"(no claim service {' or '.join(s for s, _ in candidates)}): start one (lander sim; with "
                f"num_envs N, lander sim --landers N) on the same ROS_DOMAIN_ID"
            ) from None
        client, wanted = ready()[0]
        for other, _ in clients:
            if other is not client:
                self._node.destroy_client(other)
        self._claims = client
        claimant = self._node.get_fully_qualified_name()
        answers = self.call_again([(client, Claim.Request(claimant=claimant, lander=w)) for w in wanted],
                                  "claim service answer")
        refused = [a for a in answers if a.verdict != Claim.Response.GRANTED]
        if refused:
            error = SimNotFound if refused[0].verdict == Claim.Response.UNKNOWN_LANDER else LanderTaken
            raise error(f"no lander for this env from {client.srv_name}: {refused[0].reason}")
        return [a.lander for a in answers]

    def call_again(self, calls: list, what: str, timeout: float | None = None) -> list:
        """The answers to `calls`, (client, request) pairs of idempotent requests, each sent
        again while unanswered every 0.1 s: a RustDDS server may answer before it has matched
        this client's reader, and that answer is lost (or comes ~3 s later)."""
        futures = [None] * len(calls)
        sent = 0.0

        def answered():
            nonlocal sent
            if all(f is not None and f.done() for f in futures):
                return True
            if time.monotonic() - sent >= 0.1:
                for i, f in enumerate(futures):
                    if f is None or not f.done():
                        client, request = calls[i]
                        futures[i] = client.call_async(request)
                sent = time.monotonic()
            return False

        self.spin_until(answered, what, timeout)
        return [f.result() for f in futures]

    def release(self):
        """Gives the claimed landers back (best effort: the sim may be gone)."""
        client, self._claims = self._claims, None
        if client is None or not client.service_is_ready():
            return
        request = Claim.Request(claimant=self._node.get_fully_qualified_name(), release=True)
        try:
            self.call_again([(client, request)], "claim service answer", timeout=min(1.0, self.options.timeout))
        except SimTimeout:
            pass

    def close(self):
        if self.closed:
            return
        self.closed = True
        self.release()
        self._executor.shutdown()
        self._node.destroy_node()
        self._context.try_shutdown()

    def spin_until(self, done, what: str, timeout: float | None = None, error=SimTimeout):
        """Spins until `done()`; raises `error` naming `what` after the timeout."""
        timeout = self.options.timeout if timeout is None else timeout
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                raise error(f"no {what} within {timeout:g} s")
            self._executor.spin_once(timeout_sec=0.01)

    def connect(self):
        """Waits for every lander's sim node (its reset service and a sim_status) and
        refuses one that cannot serve the environment."""
        missing = lambda: [l for l in self.landers if l.status is None or not l._reset.service_is_ready()]
        names = lambda: ", ".join(l.namespace for l in missing())
        try:
            self.spin_until(lambda: not missing(), "sim", error=SimNotFound)
        except SimNotFound:
            raise SimNotFound(
                f"no lander sim answered at {names()} within {self.options.timeout:g} s "
                f"(no reset service and sim_status there): start one (lander sim; with "
                f"num_envs N, lander sim --landers N) on the same ROS_DOMAIN_ID"
            ) from None
        for l in self.landers:
            l.check_status()

    def set_parameters(self, values: dict):
        """Sets the sim nodes' parameters (they apply from the next episode). The clients
        live only for the call."""
        params = [Parameter(k, value=v) for k, v in values.items()]
        request = SetParameters.Request(parameters=[p.to_parameter_msg() for p in params])
        clients = [(l, self._node.create_client(SetParameters, f"{l.sim_node}/set_parameters")) for l in self.landers]
        try:
            ready = lambda: all(c.service_is_ready() for _, c in clients)
            self.spin_until(ready, "parameter services of the sim node", error=SimNotFound)
            answers = self.call_again([(c, request) for _, c in clients], "parameter service answer")
        finally:
            for _, c in clients:
                self._node.destroy_client(c)
        for (l, _), answer in zip(clients, answers):
            for p, r in zip(params, answer.results):
                if not r.successful:
                    raise ValueError(f"{l.sim_node} refused {p.name}={p.value}: {r.reason}")

    def reset(self, which: list[int], seeds: list[int | None]) -> None:
        """Starts a new episode on the landers `which` through their reset services."""
        futures = [(self.landers[i], self.landers[i].request_reset(s)) for i, s in zip(which, seeds)]
        self.spin_until(lambda: all(f.done() for _, f in futures), "reset service answer")
        for l, f in futures:
            l.begin(f.result().state)

    def adopt_auto_resets(self, which: list[int]) -> None:
        """Continues the landers `which` with the episode the sim started itself after their
        last one (the unseeded next episode, as Gymnasium's reset() gives)."""
        pending = {i: None for i in which}

        def arrived():
            for i in pending:
                if pending[i] is None:
                    pending[i] = self.landers[i].take_auto_reset()
            return all(s is not None for s in pending.values())

        self.spin_until(arrived, "first state of the next episode")
        for i, s in pending.items():
            self.landers[i].begin(s)

    def render(self, which: list[int]) -> list[np.ndarray]:
        """The pictures of the landers `which` in their current states (Gymnasium's
        rgb_array), from the sims' render services."""
        landers = [self.landers[i] for i in which]
        clients = [l.render_client() for l in landers]
        self.spin_until(lambda: all(c.service_is_ready() for c in clients),
                        "render service (is the sim older than render_mode support?)", error=SimNotFound)
        answers = self.call_again(
            [(c, Render.Request(episode=l.current.episode, step=l.current.step)) for l, c in zip(landers, clients)],
            "render service answer")
        return [frame(l.namespace, l.current, a) for l, a in zip(landers, answers)]

    def step(self, which: list[int], actions) -> dict[int, LanderState]:
        """Commands the landers `which` and waits for every answer, resending lost ones."""
        for i in which:
            self.landers[i].check_status()
        for i, a in zip(which, actions):
            self.landers[i].send(a)
        out: dict[int, LanderState] = {}

        def answered():
            now = time.monotonic()
            for i in which:
                if i not in out:
                    s = self.landers[i].poll(now)
                    if s is not None:
                        out[i] = s
            return len(out) == len(which)

        self.spin_until(answered, "answer to a command (is the sim still running?)")
        return out


def frame(namespace: str, current: LanderState, response) -> np.ndarray:
    """The picture a render answer holds for the state `current` of the lander at
    `namespace`, as Gymnasium's rgb_array: (400, 600, 3) uint8."""
    if (response.episode, response.step) != (current.episode, current.step):
        raise LanderGymError(
            f"the sim at {namespace} drew episode {response.episode} step {response.step}, "
            f"not the env's episode {current.episode} step {current.step}: another node "
            f"commands this lander"
        )
    m = response.image
    if m.format != "png":
        raise LanderGymError(f"the sim at {namespace} sent a {m.format!r} image, not a png")
    with PIL.Image.open(io.BytesIO(bytes(m.data))) as picture:
        return np.asarray(picture.convert("RGB"))


def discrete_action(a) -> int:
    """Gymnasium's Discrete(4) action as an int; anything else is a clear error."""
    try:
        if isinstance(a, (bool, np.bool_)) or np.ndim(a) != 0:
            raise TypeError
        value = int(a)
        if value != a:
            raise TypeError
    except (TypeError, ValueError):
        raise ValueError(f"a discrete action is an integer 0..3, not {a!r}") from None
    if not 0 <= value <= 3:
        raise ValueError(f"a discrete action is 0 (no-op), 1 (left), 2 (main) or 3 (right), not {value}")
    return value


def continuous_action(a) -> np.ndarray:
    """Gymnasium's Box(-1, 1, (2,)) action, clipped as Gymnasium clips it; NaN or the wrong
    shape is a clear error."""
    try:
        v = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"a continuous action is two floats [main, lateral], not {a!r}") from None
    if v.shape != (2,):
        raise ValueError(f"a continuous action is two floats [main, lateral], not shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"a continuous action must be finite, not {v.tolist()}")
    return np.clip(v, -1.0, 1.0)

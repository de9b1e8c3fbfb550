"""N landers of one `lander sim --landers N` through its batch endpoint: one ThrustCommands
message out and one LanderStates message back per vector step, in one rclpy context, with
Stable-Baselines3's vector-env conventions (same-step autoreset, `terminal_observation`,
`TimeLimit.truncated`, seeds for the next reset). `sb3.py` wraps it in SB3's `VecEnv`; this
part needs no SB3."""
from __future__ import annotations

import time

import numpy as np
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from lander_msgs.msg import LanderState, LanderStates, SimStatus, ThrustCommand, ThrustCommands
from lander_msgs.srv import Render, Reset

from .link import (
    ActionSpaceMismatch,
    NotLockStep,
    Options,
    Session,
    SimNotFound,
    continuous_action,
    frame,
    discrete_action,
    info,
    observation,
)

# As the Rust learner's batch link: best effort, resent on a timeout.
_BATCH_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST)


class BatchLanders:
    """The landers `NAMESPACE_0` .. `NAMESPACE_{N-1}` (or `NAMESPACE` for N = 1), claimed
    from the sim process at `namespace` and flown through its batch endpoint in lock-step.

    `step(actions)` returns SB3's `(obs, rewards, dones, infos)`: a lander whose episode
    ended reports `dones[i]`, its last observation in `infos[i]["terminal_observation"]`,
    `infos[i]["TimeLimit.truncated"]`, and as `obs[i]` the first observation of the episode
    the sim started itself (the unseeded next episode)."""

    def __init__(self, num_envs: int, namespace: str = "/lander", continuous: bool = False, *,
                 sim_node: str = "sim", timeout: float = 10.0, resend_after: float = 0.05,
                 domain_id: int | None = None):
        self.num_envs = num_envs
        self.continuous = bool(continuous)
        self.options = Options(continuous=self.continuous, timeout=timeout, resend_after=resend_after)
        self.current: list[LanderState | None] = [None] * num_envs
        # States that arrived, by lander, keyed by (episode, step); filled from construction
        # on (the sim re-publishes unanswered states).
        self._inbox: list[dict[tuple[int, int], LanderState]] = [{} for _ in range(num_envs)]
        self._renders = None
        self.session = Session(sim_node, self.options, domain_id)
        try:
            self.namespaces = self.session.claim(namespace, num_envs)
            node = self.session._node
            base = namespace.rstrip("/")
            self._commands = node.create_publisher(ThrustCommands, f"{base}/batch/thrust", _BATCH_QOS)
            node.create_subscription(LanderStates, f"{base}/batch/states", self._on_states, _BATCH_QOS)
            self._status: SimStatus | None = None
            node.create_subscription(SimStatus, f"{self.namespaces[0]}/sim_status", self._on_status, 10)
            self._resets = [node.create_client(Reset, f"{ns}/reset") for ns in self.namespaces]
            self.session.spin_until(
                lambda: self._status is not None and all(c.service_is_ready() for c in self._resets)
                and self._commands.get_subscription_count() > 0,
                "batch endpoint, reset services and sim_status of the landers")
            self._check_status()
        except BaseException:
            self.session.close()
            raise

    def _on_status(self, m: SimStatus):
        self._status = m

    def _on_states(self, m: LanderStates):
        for lander, state in zip(m.landers, m.states):
            if lander < self.num_envs:
                self._inbox[lander][(state.episode, state.step)] = state

    def _check_status(self):
        s = self._status
        if s.mode != "lock_step":
            raise NotLockStep(f"the sim at {self.namespaces[0]} runs in {s.mode} mode: the batch endpoint needs lock-step")
        if s.continuous != self.continuous:
            raise ActionSpaceMismatch(
                f"the sim at {self.namespaces[0]} is {'continuous' if s.continuous else 'discrete'}: "
                f"make the env with continuous={s.continuous}")

    def reset(self, seeds: list[int | None] | None = None) -> np.ndarray:
        """New episodes on every lander through their reset services (lander i seeded by
        `seeds[i]`, Gymnasium's episode for it; None: the sim's unseeded next); the first
        observations."""
        seeds = [None] * self.num_envs if seeds is None else list(seeds)
        if len(seeds) != self.num_envs:
            raise ValueError(f"{len(seeds)} seeds for {self.num_envs} envs")
        futures = [c.call_async(Reset.Request(use_seed=s is not None, seed=0 if s is None else int(s)))
                   for c, s in zip(self._resets, seeds)]
        self.session.spin_until(lambda: all(f.done() for f in futures), "reset service answer")
        for i, f in enumerate(futures):
            self.current[i] = f.result().state
            self._inbox[i].clear()
        return np.stack([observation(s) for s in self.current])

    def infos(self) -> list[dict]:
        """What Gymnasium's `info` says of each lander's current state."""
        return [info(s) for s in self.current]

    def render(self) -> list[np.ndarray]:
        """Every lander's picture of its current state (Gymnasium's rgb_array), from the sim
        nodes' render services."""
        if self._renders is None:
            self._renders = [self.session._node.create_client(Render, f"{ns}/render") for ns in self.namespaces]
        self.session.spin_until(lambda: all(c.service_is_ready() for c in self._renders), "render services",
                                error=SimNotFound)
        answers = self.session.call_again(
            [(c, Render.Request(episode=s.episode, step=s.step)) for c, s in zip(self._renders, self.current)],
            "render service answer")
        return [frame(ns, s, a) for ns, s, a in zip(self.namespaces, self.current, answers)]

    def _command(self, i: int, action) -> ThrustCommand:
        c = self.current[i]
        cmd = ThrustCommand(episode=c.episode, step=c.step)
        if self.continuous:
            a = continuous_action(action)
            cmd.throttle = [float(a[0]), float(a[1])]
        else:
            cmd.action = discrete_action(action)
        return cmd

    def step(self, actions):
        """One vector step: every lander's command in one message, every answer awaited
        (commands unanswered for `resend_after` are sent again)."""
        if any(c is None for c in self.current):
            raise RuntimeError("call reset() before step()")
        if len(actions) != self.num_envs:
            raise ValueError(f"{len(actions)} actions for {self.num_envs} envs")
        commands = []
        for i, a in enumerate(actions):
            try:
                commands.append(self._command(i, a))
            except ValueError as e:
                raise ValueError(f"env {i}: {e}") from None
        if self._status.mode != "lock_step" or self._status.continuous != self.continuous:
            self._check_status()
        wanted = [(c.episode, c.step + 1) for c in self.current]
        message = ThrustCommands(landers=list(range(self.num_envs)), commands=commands)
        self._commands.publish(message)
        sent = time.monotonic()
        answers: dict[int, LanderState] = {}

        def answered():
            nonlocal sent
            for i in range(self.num_envs):
                if i not in answers:
                    s = self._inbox[i].pop(wanted[i], None)
                    if s is not None:
                        answers[i] = s
            if len(answers) == self.num_envs:
                return True
            if time.monotonic() - sent >= self.options.resend_after:
                missing = [i for i in range(self.num_envs) if i not in answers]
                self._commands.publish(ThrustCommands(landers=missing, commands=[commands[i] for i in missing]))
                sent = time.monotonic()
            return False

        self.session.spin_until(answered, "answer from the batch endpoint (is the sim still running?)")
        obs = np.empty((self.num_envs, 8), dtype=np.float32)
        rewards = np.empty(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos = []
        for i in range(self.num_envs):
            s = answers[i]
            rewards[i] = s.reward
            extra = info(s)
            if s.terminated or s.truncated:
                dones[i] = True
                extra["terminal_observation"] = observation(s)
                extra["TimeLimit.truncated"] = bool(s.truncated and not s.terminated)
                following = (s.episode + 1, 0)
                self.session.spin_until(lambda: following in self._inbox[i], "first state of the next episode")
                s = self._inbox[i].pop(following)
            self.current[i] = s
            # Anything older than the state now current is a duplicate answer.
            self._inbox[i] = {k: v for k, v in self._inbox[i].items() if k > (s.episode, s.step)}
            obs[i] = observation(s)
            infos.append(extra)
        return obs, rewards, dones, infos

    def close(self):
        self.session.close()

"""The tutorial's REINFORCE loop (rl-foundations: "Implementation through Gymnasium"),
unchanged but for the environment: Gymnasium's LunarLander-v3 served by a `lander sim` node.

    lander sim &                                   # or launch_scripts/sim.sh
    python python/examples/reinforce.py --steps 800000

Needs PyTorch (pip install torch) beside lander_gym in the project's venv."""
import argparse

import gymnasium as gym
import numpy as np
import torch
import torch.nn as nn
from torch.distributions import Categorical

import lander_gym  # noqa: F401  (registers lander/LunarLander-v3)

parser = argparse.ArgumentParser()
parser.add_argument("--namespace", default="/lander")
parser.add_argument("--steps", type=int, default=800_000)
parser.add_argument("--batch", type=int, default=5000, help="environment steps per update")
parser.add_argument("--lr", type=float, default=0.005)
parser.add_argument("--gamma", type=float, default=0.99)
parser.add_argument("--seed", type=int, default=0)
args = parser.parse_args()
torch.manual_seed(args.seed)


def mlp(sizes, activation):
    layers = []
    for i in range(len(sizes) - 1):
        layers += [nn.Linear(sizes[i], sizes[i + 1])]
        if i < len(sizes) - 2:
            layers += [activation()]
    return nn.Sequential(*layers)


class CategoricalActor(nn.Module):
    """Discrete policy: state -> logits -> Categorical distribution."""

    def __init__(self, obs_dim, n_actions, hidden=(64, 64)):
        super().__init__()
        self.logits_net = mlp([obs_dim, *hidden, n_actions], nn.Tanh)

    def distribution(self, obs):
        return Categorical(logits=self.logits_net(obs))


def discount_cumsum(x, discount):
    out = np.zeros_like(x, dtype=np.float32)
    running = 0.0
    for t in reversed(range(len(x))):
        running = x[t] + discount * running
        out[t] = running
    return out


env = gym.make("lander/LunarLander-v3", namespace=args.namespace)
env.reset(seed=args.seed)
env.action_space.seed(args.seed)
actor = CategoricalActor(env.observation_space.shape[0], env.action_space.n)
pi_opt = torch.optim.Adam(actor.parameters(), lr=args.lr)

step = 0
while step < args.steps:
    # 1. Collect a batch of complete episodes with the current policy.
    b_obs, b_act, b_ret, ep_returns = [], [], [], []
    collected = 0
    while collected < args.batch:
        obs, _ = env.reset()
        ep_obs, ep_act, ep_rew = [], [], []
        done = False
        while not done:
            with torch.no_grad():
                a = actor.distribution(torch.as_tensor(obs)).sample()
            next_obs, reward, terminated, truncated, _ = env.step(int(a))
            ep_obs.append(obs)
            ep_act.append(int(a))
            ep_rew.append(reward)
            obs = next_obs
            done = terminated or truncated
        step += len(ep_rew)
        collected += len(ep_rew)
        ep_returns.append(sum(ep_rew))
        b_obs.extend(ep_obs)
        b_act.extend(ep_act)
        b_ret.extend(discount_cumsum(np.asarray(ep_rew, dtype=np.float32), args.gamma))

    obs_t = torch.as_tensor(np.asarray(b_obs), dtype=torch.float32)
    act_t = torch.as_tensor(np.asarray(b_act), dtype=torch.float32)
    ret_t = torch.as_tensor(np.asarray(b_ret), dtype=torch.float32)
    # 2. Centre the return (the baseline).
    adv = (ret_t - ret_t.mean()) / (ret_t.std() + 1e-8)
    # 3. One policy-gradient step on the surrogate objective.
    pi_loss = -(actor.distribution(obs_t).log_prob(act_t) * adv).mean()
    pi_opt.zero_grad()
    pi_loss.backward()
    pi_opt.step()
    print(f"steps {step:7d}  episodes {len(ep_returns):3d}  mean return {np.mean(ep_returns):8.1f}", flush=True)
env.close()

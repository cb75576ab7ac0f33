"""PPO over quadseek.VectorEnv in the style of CleanRL's ppo.py: one file, top to bottom,
numpy only (a tanh MLP with hand-written gradients and Adam).

    python python/examples/ppo.py --env 1.1 --total-steps 300000

It is a readable starting point for Python-side research, not the fast path: the Rust
trainer (`quadseek.train`, `quadseek train`) is many times quicker.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import quadseek


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="1.1", help="test-grid cell (or grid)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--num-steps", type=int, default=128, help="rollout length per env")
    p.add_argument("--total-steps", type=int, default=300_000)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae-lambda", type=float, default=0.95)
    p.add_argument("--epochs", type=int, default=4)
    p.add_argument("--minibatches", type=int, default=4)
    p.add_argument("--clip", type=float, default=0.2)
    p.add_argument("--ent-coef", type=float, default=0.01)
    p.add_argument("--vf-coef", type=float, default=0.5)
    p.add_argument("--hidden", type=int, default=64)
    return p.parse_args()


class Mlp:
    """obs → tanh → tanh → (logits, value), with its gradients by hand."""

    def __init__(self, sizes: list[int], rng: np.random.Generator) -> None:
        self.params = []
        for i, (fan_in, fan_out) in enumerate(zip(sizes[:-1], sizes[1:])):
            gain = 0.01 if i == len(sizes) - 2 else np.sqrt(2)
            w = rng.standard_normal((fan_in, fan_out)).astype(np.float32) * gain / np.sqrt(fan_in)
            self.params += [w, np.zeros(fan_out, np.float32)]

    def forward(self, x: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        activations = [x]
        for i in range(0, len(self.params), 2):
            x = x @ self.params[i] + self.params[i + 1]
            if i < len(self.params) - 2:
                x = np.tanh(x)
            activations.append(x)
        return x, activations

    def backward(self, activations: list[np.ndarray], grad: np.ndarray) -> list[np.ndarray]:
        grads = [None] * len(self.params)
        for layer in reversed(range(len(self.params) // 2)):
            inputs = activations[layer]
            grads[2 * layer] = inputs.T @ grad
            grads[2 * layer + 1] = grad.sum(0)
            if layer > 0:
                grad = (grad @ self.params[2 * layer].T) * (1 - inputs**2)
        return grads


class Adam:
    def __init__(self, params: list[np.ndarray], lr: float) -> None:
        self.params, self.lr, self.t = params, lr, 0
        self.m = [np.zeros_like(p) for p in params]
        self.v = [np.zeros_like(p) for p in params]

    def step(self, grads: list[np.ndarray]) -> None:
        self.t += 1
        norm = np.sqrt(sum(float((g**2).sum()) for g in grads))
        scale = min(1.0, 0.5 / (norm + 1e-8))  # clip the global gradient norm at 0.5
        for p, g, m, v in zip(self.params, grads, self.m, self.v):
            g = g * scale
            m *= 0.9
            m += 0.1 * g
            v *= 0.999
            v += 0.001 * g * g
            p -= self.lr * (m / (1 - 0.9**self.t)) / (np.sqrt(v / (1 - 0.999**self.t)) + 1e-5)


def log_softmax(logits: np.ndarray) -> np.ndarray:
    shifted = logits - logits.max(-1, keepdims=True)
    return shifted - np.log(np.exp(shifted).sum(-1, keepdims=True))


def main() -> None:
    args = parse_args()
    rng = np.random.default_rng(args.seed)
    envs = quadseek.VectorEnv(args.num_envs, env=args.env, seed=args.seed)
    obs_size = envs.single_observation_space.shape[0]
    actions_n = envs.single_action_space.n
    actor = Mlp([obs_size, args.hidden, args.hidden, actions_n], rng)
    critic = Mlp([obs_size, args.hidden, args.hidden, 1], rng)
    optimizer = Adam(actor.params + critic.params, args.lr)

    T, N = args.num_steps, args.num_envs
    obs_buf = np.zeros((T, N, obs_size), np.float32)
    act_buf = np.zeros((T, N), np.int64)
    logp_buf = np.zeros((T, N), np.float32)
    rew_buf = np.zeros((T, N), np.float32)
    done_buf = np.zeros((T, N), np.float32)
    val_buf = np.zeros((T, N), np.float32)

    next_obs, _ = envs.reset(seed=args.seed)
    next_obs = next_obs.copy()
    successes, episodes, start = 0, 0, time.time()
    for update in range(1, args.total_steps // (T * N) + 1):
        for t in range(T):
            obs_buf[t] = next_obs
            logits, _ = actor.forward(next_obs)
            value, _ = critic.forward(next_obs)
            logp = log_softmax(logits)
            # Gumbel-max: one categorical draw per row.
            action = np.argmax(logp + rng.gumbel(size=logp.shape), axis=1)
            act_buf[t], logp_buf[t], val_buf[t] = action, logp[np.arange(N), action], value[:, 0]
            obs, reward, terminated, truncated, infos = envs.step(action)
            rew_buf[t], done_buf[t] = reward, terminated | truncated
            # An episode cut short by the step limit is bootstrapped from its final
            # observation (its row already holds the next episode's first).
            if truncated.any():
                for i in np.flatnonzero(truncated):
                    tail, _ = critic.forward(infos["final_obs"][i][None, :])
                    rew_buf[t, i] += args.gamma * tail[0, 0]
            if "final_info" in infos:
                ended = infos["_final_info"]
                episodes += int(ended.sum())
                successes += int((infos["final_info"]["outcome"][ended] == "reached_target").sum())
            next_obs = obs.copy()

        # Generalised advantage estimation.
        next_value = critic.forward(next_obs)[0][:, 0]
        advantages = np.zeros((T, N), np.float32)
        last = np.zeros(N, np.float32)
        for t in reversed(range(T)):
            following = next_value if t == T - 1 else val_buf[t + 1]
            not_done = 1.0 - done_buf[t]
            delta = rew_buf[t] + args.gamma * following * not_done - val_buf[t]
            last = delta + args.gamma * args.gae_lambda * not_done * last
            advantages[t] = last
        returns = advantages + val_buf

        b_obs, b_act = obs_buf.reshape(-1, obs_size), act_buf.reshape(-1)
        b_logp, b_adv, b_ret = logp_buf.reshape(-1), advantages.reshape(-1), returns.reshape(-1)
        batch = T * N
        size = batch // args.minibatches
        for _ in range(args.epochs):
            order = rng.permutation(batch)
            for lo in range(0, batch, size):
                mb = order[lo : lo + size]
                adv = (b_adv[mb] - b_adv[mb].mean()) / (b_adv[mb].std() + 1e-8)
                logits, actor_acts = actor.forward(b_obs[mb])
                logp_all = log_softmax(logits)
                probs = np.exp(logp_all)
                ratio = np.exp(logp_all[np.arange(len(mb)), b_act[mb]] - b_logp[mb])
                clipped = (ratio < 1 - args.clip) & (adv < 0) | (ratio > 1 + args.clip) & (adv > 0)
                # d(-min(r·A, clip(r)·A))/d logπ(a) = -r·A where unclipped, 0 where clipped.
                d_logp_a = np.where(clipped, 0.0, -ratio * adv) / len(mb)
                one_hot = np.zeros_like(probs)
                one_hot[np.arange(len(mb)), b_act[mb]] = 1.0
                d_logits = d_logp_a[:, None] * (one_hot - probs)
                # The entropy bonus: d(-c·H)/d logits = c·p·(logp + H).
                entropy = -(probs * logp_all).sum(1, keepdims=True)
                d_logits += args.ent_coef * probs * (logp_all + entropy) / len(mb)
                values, critic_acts = critic.forward(b_obs[mb])
                d_values = args.vf_coef * (values[:, 0] - b_ret[mb])[:, None] / len(mb)
                optimizer.step(actor.backward(actor_acts, d_logits) + critic.backward(critic_acts, d_values))

        steps = update * T * N
        rate = successes / max(episodes, 1)
        print(f"{steps:>9} steps | {episodes:>5} episodes | success {rate:.2f} | "
              f"{steps / (time.time() - start):,.0f} steps/s", flush=True)
        successes, episodes = 0, 0


if __name__ == "__main__":
    main()

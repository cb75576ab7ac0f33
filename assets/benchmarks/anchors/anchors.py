#!/usr/bin/env python3
"""Anchors of issue 34: steps/s of one drone in PyFlyt and in crazyflow, beside quadseek.

Both anchors are 3D quadrotor simulators; quadseek is a 2D top-down model, so the ratios
are not like for like (README.md beside this file says what each one simulates).

PyFlyt (numpy < 2) and crazyflow 0.4 (numpy >= 2) cannot share one environment, so each runs
in its own virtual environment as a worker process that this driver (standard library only)
starts once and then asks for one timed round at a time. With --quadseek, every round also
runs the quadseek benches, so the three are measured alternately, round by round.

    python3 anchors.py [--quadseek /path/to/quadseek] [--rounds 3] [--out results.json]

Prints one JSON object: settings, versions, per-round figures, medians and ratios.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))

# The quadseek benches run each round (random actions, auto-reset, one thread).
QUADSEEK_BENCHES = {
    "quadrotor_256envs": ["--dynamics", "quadrotor", "--keep-obstacles", "--steps", "3000000"],
    "quadrotor_1env": ["--dynamics", "quadrotor", "--keep-obstacles", "--envs", "1", "--steps", "3000000"],
    "kinematic_256envs": ["--steps", "3000000"],
}


def versions(names):
    from importlib import metadata

    out = {"python": platform.python_version()}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def loadavg():
    try:
        return round(os.getloadavg()[0], 2)
    except OSError:
        return None


# ---------------------------------------------------------------------------------------------
# Workers. Each runs inside its simulator's venv, keeps the real stdout for the protocol (one
# JSON line per message) and points fd 1 at /dev/null, since PyBullet prints to it from C.


class Protocol:
    def __init__(self):
        self.out = os.fdopen(os.dup(1), "w", buffering=1)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        sys.stdout = sys.stderr

    def send(self, obj):
        self.out.write(json.dumps(obj) + "\n")
        self.out.flush()

    def commands(self):
        for line in sys.stdin:
            line = line.strip()
            if line == "quit":
                return
            yield int(line)


class PyFlytBench:
    def __init__(self, args):
        import gymnasium
        import numpy as np
        import PyFlyt.gym_envs  # noqa: F401  (registers the PyFlyt/ envs)

        self.np = np
        self.steps = args.pyflyt_steps
        ids = [k for k in gymnasium.envs.registry if k.startswith("PyFlyt/QuadX-Hover")]
        self.env_id = args.pyflyt_env or sorted(ids)[-1]
        t = time.perf_counter()
        self.env = gymnasium.make(self.env_id, render_mode=None, disable_env_checker=True)
        self.env.reset(seed=args.seed)
        self.env.action_space.seed(args.seed)
        base = self.env.unwrapped
        aviary = base.env  # the PyBullet Aviary, built by reset()
        physics_hz = int(aviary.physics_hz)
        control_hz = physics_hz // int(aviary.updates_per_step)
        self.physics_per_step = int(base.env_step_ratio) * int(aviary.updates_per_step)
        for _ in range(args.warmup):
            self._one_step()
        self.info = {
            "env_id": self.env_id,
            "registered_quadx_envs": sorted(k for k in gymnasium.envs.registry if k.startswith("PyFlyt/QuadX")),
            "agent_hz": physics_hz // self.physics_per_step,
            "flight_controller_hz": control_hz,
            "physics_hz": physics_hz,
            "physics_steps_per_env_step": self.physics_per_step,
            "flight_mode": int(base.flight_mode),
            "action_space": str(self.env.action_space),
            "observation_shape": list(self.env.observation_space.shape),
            "steps_per_round": self.steps,
            "setup_s": round(time.perf_counter() - t, 2),
        }

    def _one_step(self):
        _, _, term, trunc, _ = self.env.step(self.env.action_space.sample())
        if term or trunc:
            self.env.reset()
            return True
        return False

    def round(self, r):
        env, steps = self.env, self.steps
        sample, step, reset, clock = env.action_space.sample, env.step, env.reset, time.perf_counter
        in_step = 0.0
        episodes = 0
        t0 = clock()
        for _ in range(steps):
            a = sample()
            t = clock()
            _, _, term, trunc, _ = step(a)
            in_step += clock() - t
            if term or trunc:
                reset()
                episodes += 1
        total = clock() - t0
        return {
            "env_steps_per_s": steps / total,
            "env_steps_per_s_step_only": steps / in_step,
            "physics_steps_per_s": steps * self.physics_per_step / total,
            "episodes": episodes,
            "mean_episode_steps": steps / max(episodes, 1),
            "reset_share": 1 - in_step / total,
        }


class CrazyflowBench:
    def __init__(self, args):
        os.environ.setdefault("JAX_PLATFORMS", "cpu")
        import gymnasium
        import jax
        import jax.numpy as jnp
        import numpy as np
        import crazyflow.envs  # noqa: F401  (registers the Drone*-v0 vector envs)
        from crazyflow.envs.drone_env import action_space
        from crazyflow.sim import Sim

        self.jax, self.jnp = jax, jnp
        self.steps, self.env_steps, self.batch = args.cf_steps, args.cf_env_steps, args.batch
        self.batch_steps = args.cf_batch_steps
        rng = np.random.default_rng(args.seed)
        t = time.perf_counter()

        # One drone in one world, Sim defaults (first-principles dynamics, attitude control).
        self.sim1 = Sim(n_worlds=1, n_drones=1, device="cpu")
        self.sim1.reset()
        space = action_space(self.sim1.control, self.sim1.dynamics, self.sim1.drone)
        lo, hi = np.asarray(space.low, np.float32), np.asarray(space.high, np.float32)
        cmds = rng.uniform(lo, hi, size=(self.steps, 1, 1, 4)).astype(np.float32)
        self.cmds1 = [jnp.asarray(c) for c in cmds]
        self.fused_n = 500
        # Many worlds of one drone each: a batched figure, counted in drone-steps.
        self.simb = Sim(n_worlds=self.batch, n_drones=1, device="cpu")
        self.simb.reset()
        cmds = rng.uniform(lo, hi, size=(16, self.batch, 1, 4)).astype(np.float32)
        self.cmdsb = [jnp.asarray(c) for c in cmds]
        self.fused_b = 50
        # The Gymnasium vector env, one env and many (random actions, auto-reset inside).
        self.env1 = gymnasium.make_vec("DroneReachPos-v0", num_envs=1, device="cpu")
        self.envb = gymnasium.make_vec("DroneReachPos-v0", num_envs=self.batch, device="cpu")
        for env in (self.env1, self.envb):
            env.reset(seed=args.seed)
            env.action_space.seed(args.seed)
        compile_start = time.perf_counter()
        for _ in range(args.warmup):  # compiles every jitted path used below
            self._sim1_steps(self.cmds1[:1])
            self.sim1.step(self.fused_n)
            self._simb_steps(1)
            self.simb.step(self.fused_b)
            self.env1.step(self.env1.action_space.sample())
            self.envb.step(self.envb.action_space.sample())
        jax.block_until_ready(self.sim1.data)
        u = self.env1.unwrapped if hasattr(self.env1, "unwrapped") else self.env1
        self.info = {
            "jax_backend": jax.default_backend(),
            "sim": {
                "drone": str(self.sim1.drone),
                "dynamics": str(self.sim1.dynamics),
                "control": str(self.sim1.control),
                "integrator": str(self.sim1.integrator),
                "physics_hz": int(self.sim1.freq),
                "control_hz": int(self.sim1.control_freq),
            },
            "env": {
                "id": "DroneReachPos-v0",
                "drone": str(u.sim.drone),
                "dynamics": str(u.sim.dynamics),
                "control": str(u.sim.control),
                "env_hz": int(u.freq),
                "physics_hz": int(u.sim.freq),
                "control_hz": int(u.sim.control_freq),
                "physics_steps_per_env_step": int(u.n_substeps),
            },
            "batch_worlds": self.batch,
            "setup_s": round(compile_start - t, 2),
            "compile_warmup_s": round(time.perf_counter() - compile_start, 2),
        }

    def _sim1_steps(self, cmds):
        sim = self.sim1
        for c in cmds:
            sim.attitude_control(c)
            sim.step(1)

    def _simb_steps(self, n):
        sim, cmds = self.simb, self.cmdsb
        for i in range(n):
            sim.attitude_control(cmds[i % len(cmds)])
            sim.step(1)

    def round(self, r):
        jax, clock = self.jax, time.perf_counter
        out = {}
        t = clock()
        self._sim1_steps(self.cmds1)
        jax.block_until_ready(self.sim1.data)
        out["sim_1drone_steps_per_s"] = self.steps / (clock() - t)

        reps = max(1, self.steps // self.fused_n)
        t = clock()
        for _ in range(reps):
            self.sim1.step(self.fused_n)
        jax.block_until_ready(self.sim1.data)
        out["sim_1drone_fused_physics_steps_per_s"] = reps * self.fused_n / (clock() - t)

        env, sample = self.env1, self.env1.action_space.sample
        t = clock()
        for _ in range(self.env_steps):
            obs, *_ = env.step(sample())
        jax.block_until_ready(obs)
        out["env_1drone_steps_per_s"] = self.env_steps / (clock() - t)

        t = clock()
        self._simb_steps(self.batch_steps)
        jax.block_until_ready(self.simb.data)
        out["sim_batched_drone_steps_per_s"] = self.batch * self.batch_steps / (clock() - t)

        reps = max(1, self.batch_steps // self.fused_b)
        t = clock()
        for _ in range(reps):
            self.simb.step(self.fused_b)
        jax.block_until_ready(self.simb.data)
        out["sim_batched_fused_drone_physics_steps_per_s"] = (
            self.batch * reps * self.fused_b / (clock() - t)
        )

        env, sample = self.envb, self.envb.action_space.sample
        t = clock()
        for _ in range(self.batch_steps):
            obs, *_ = env.step(sample())
        jax.block_until_ready(obs)
        out["env_batched_drone_steps_per_s"] = self.batch * self.batch_steps / (clock() - t)
        return out


WORKERS = {
    "pyflyt": (PyFlytBench, ["PyFlyt", "pybullet", "gymnasium", "numpy"]),
    "crazyflow": (
        CrazyflowBench,
        ["crazyflow", "jax", "jaxlib", "mujoco", "mujoco-mjx", "gymnasium", "numpy"],
    ),
}


def worker_main(args):
    proto = Protocol()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})
    cls, packages = WORKERS[args.worker]
    try:
        bench = cls(args)
    except Exception as e:  # reported, not raised: the driver goes on with the others
        proto.send({"error": f"{type(e).__name__}: {e}", "versions": versions(packages)})
        return
    proto.send({"ready": True, "info": bench.info, "versions": versions(packages)})
    for r in proto.commands():
        res = bench.round(r)
        res["loadavg_1m"] = loadavg()
        proto.send(res)


# ---------------------------------------------------------------------------------------------
# Driver.


def run_quadseek(binary, flags, cpu):
    cmd = [binary, "bench", "sim", "--threads", "1", *flags]
    pre = (lambda: os.sched_setaffinity(0, {cpu})) if cpu is not None else None
    p = subprocess.run(cmd, capture_output=True, text=True, preexec_fn=pre)
    m = re.search(r"steps_per_s:\s*([0-9.]+)", p.stdout)
    if p.returncode != 0 or not m:
        return {"error": (p.stderr or p.stdout).strip()[-300:]}
    ep = re.search(r"episodes:\s*(\d+)\s*\(mean length ([0-9.]+)", p.stdout)
    return {
        "steps_per_s": float(m.group(1)),
        "mean_episode_steps": float(ep.group(2)) if ep else None,
    }


def med(rounds, key):
    vals = [r[key] for r in rounds if isinstance(r.get(key), (int, float))]
    return statistics.median(vals) if vals else None


def driver_main(args):
    cpu = None
    if not args.no_pin:
        cpu = max(os.sched_getaffinity(0))
    log = open(args.log, "w")
    pythons = {"pyflyt": args.pyflyt_python, "crazyflow": args.crazyflow_python}
    passthrough = [
        "--pyflyt-steps", str(args.pyflyt_steps), "--cf-steps", str(args.cf_steps),
        "--cf-env-steps", str(args.cf_env_steps), "--cf-batch-steps", str(args.cf_batch_steps),
        "--batch", str(args.batch), "--warmup", str(args.warmup), "--seed", str(args.seed),
    ]
    if args.pyflyt_env:
        passthrough += ["--pyflyt-env", args.pyflyt_env]
    if cpu is not None:
        passthrough += ["--cpu", str(cpu)]
    env = dict(os.environ, JAX_PLATFORMS="cpu", PYTHONUNBUFFERED="1")
    t_start = time.perf_counter()
    result = {
        "date": datetime.date.today().isoformat(),
        "machine": {"cpu": cpu_model(), "cores": os.cpu_count(), "pinned_cpu": cpu},
        "settings": {k: v for k, v in vars(args).items() if k not in ("worker", "cpu", "log")},
        "anchors": {},
    }
    procs = {}
    for name in args.only or list(WORKERS):
        py = pythons[name]
        if not os.path.exists(py):
            result["anchors"][name] = {"error": f"no interpreter at {py}"}
            continue
        procs[name] = subprocess.Popen(
            [py, os.path.abspath(__file__), "--worker", name, *passthrough],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=log, text=True, env=env,
            cwd=tempfile.gettempdir(),  # MuJoCo drops MUJOCO_LOG.TXT into the working directory
        )
    for name, p in list(procs.items()):  # both set up at once; timing starts after
        line = p.stdout.readline()
        msg = json.loads(line) if line else {"error": f"worker exited ({p.wait()}), see {args.log}"}
        result["anchors"][name] = {k: v for k, v in msg.items() if k != "ready"}
        result["anchors"][name]["rounds"] = []
        if "error" in msg:
            p.kill()
            del procs[name]
    quadseek_rounds = []
    if args.quadseek:
        qv = subprocess.run([args.quadseek, "--version"], capture_output=True, text=True).stdout.strip()
        result["quadseek"] = {"binary": args.quadseek, "version": qv, "rounds": []}
    for r in range(args.rounds):
        for name, p in procs.items():
            p.stdin.write(f"{r}\n")
            p.stdin.flush()
            line = p.stdout.readline()
            res = json.loads(line) if line else {"error": f"worker died, see {args.log}"}
            result["anchors"][name]["rounds"].append(res)
            print(f"round {r} {name}: {json.dumps(res)}", file=sys.stderr)
        if args.quadseek:
            qr = {k: run_quadseek(args.quadseek, f, cpu) for k, f in QUADSEEK_BENCHES.items()}
            qr["loadavg_1m"] = loadavg()
            quadseek_rounds.append(qr)
            result["quadseek"]["rounds"].append(qr)
            print(f"round {r} quadseek: {json.dumps(qr)}", file=sys.stderr)
    for p in procs.values():
        p.stdin.write("quit\n")
        p.stdin.flush()
        p.wait()

    medians = {}
    for name, a in result["anchors"].items():
        rounds = a.get("rounds", [])
        if rounds:
            keys = [k for k in rounds[0] if k != "loadavg_1m"]
            medians[name] = {k: med(rounds, k) for k in keys}
    if quadseek_rounds:
        medians["quadseek"] = {
            k: statistics.median(
                [q[k]["steps_per_s"] for q in quadseek_rounds if "steps_per_s" in q[k]] or [float("nan")]
            )
            for k in QUADSEEK_BENCHES
        }
    result["medians"] = medians
    result["ratios"] = ratios(medians)
    # The same ratios taken within each round (the sims ran back to back), then their median:
    # steadier than the ratio of medians when the shared machine's load drifts.
    per_round = []
    for r, qr in enumerate(quadseek_rounds):
        m = {"quadseek": {k: v.get("steps_per_s") for k, v in qr.items() if isinstance(v, dict)}}
        for name, a in result["anchors"].items():
            if len(a.get("rounds", [])) > r:
                m[name] = a["rounds"][r]
        per_round.append(ratios(m))
    if per_round:
        result["ratios_within_round_median"] = {
            k: round(statistics.median([p[k] for p in per_round if k in p]), 1) for k in per_round[0]
        }
    result["runtime_s"] = round(time.perf_counter() - t_start, 1)
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text + "\n")


def ratios(m):
    q = m.get("quadseek")
    if not q:
        return {}
    pf, cf = m.get("pyflyt", {}), m.get("crazyflow", {})
    pairs = {
        "quadrotor_1env / pyflyt_env": ("quadrotor_1env", pf.get("env_steps_per_s")),
        "quadrotor_1env / pyflyt_env_step_only": ("quadrotor_1env", pf.get("env_steps_per_s_step_only")),
        "quadrotor_256envs / pyflyt_env": ("quadrotor_256envs", pf.get("env_steps_per_s")),
        "quadrotor_1env / crazyflow_sim_1drone": ("quadrotor_1env", cf.get("sim_1drone_steps_per_s")),
        "quadrotor_1env / crazyflow_env_1drone": ("quadrotor_1env", cf.get("env_1drone_steps_per_s")),
        "quadrotor_256envs / crazyflow_sim_batched": ("quadrotor_256envs", cf.get("sim_batched_drone_steps_per_s")),
        "quadrotor_256envs / crazyflow_sim_batched_fused": ("quadrotor_256envs", cf.get("sim_batched_fused_drone_physics_steps_per_s")),
        "quadrotor_256envs / crazyflow_env_batched": ("quadrotor_256envs", cf.get("env_batched_drone_steps_per_s")),
    }
    return {k: round(q[a] / b, 1) for k, (a, b) in pairs.items() if b and q.get(a)}


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pyflyt-python", default="/var/tmp/anchors-venv/bin/python")
    ap.add_argument("--crazyflow-python", default="/var/tmp/anchors-venv-crazyflow/bin/python")
    ap.add_argument("--quadseek", help="quadseek binary: also run its benches each round, alternated")
    ap.add_argument("--only", action="append", choices=list(WORKERS), help="run only this anchor")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--pyflyt-env", help="Gymnasium id [default: the newest PyFlyt/QuadX-Hover]")
    ap.add_argument("--pyflyt-steps", type=int, default=3000, help="PyFlyt env steps per round")
    ap.add_argument("--cf-steps", type=int, default=2000, help="crazyflow single-drone sim steps per round")
    ap.add_argument("--cf-env-steps", type=int, default=1000, help="crazyflow single-env steps per round")
    ap.add_argument("--cf-batch-steps", type=int, default=200, help="crazyflow batched steps per round")
    ap.add_argument("--batch", type=int, default=1024, help="crazyflow worlds in the batched figures")
    ap.add_argument("--warmup", type=int, default=50, help="untimed steps before the first round")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-pin", action="store_true", help="do not pin everything to one CPU")
    ap.add_argument("--out", help="also write the JSON here")
    ap.add_argument("--log", default="/tmp/anchors-workers.log", help="the workers' stderr")
    ap.add_argument("--worker", choices=list(WORKERS), help=argparse.SUPPRESS)
    ap.add_argument("--cpu", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker_main(args)
    else:
        driver_main(args)


if __name__ == "__main__":
    main()

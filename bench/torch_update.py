#!/usr/bin/python3
"""PyTorch reference of our learner's update, for `./opac bench learner`.

This is the update of src/rl/update_rule.cpp (BasicLearner::update), one preset
at a time, written in plain PyTorch (CPU, float32, autograd, torch.optim.Adam)
so that the speed ratio `./opac bench learner` prints compares like with
like: the same networks, the same batch, the same random draws, the same
losses, the same optimiser steps, in the same order. It is also the
documentation of that comparison; `--self-check` shows that it computes the
update of the definition (see "Self-check" below).

usage: torch_update.py [--algo opac|opac_mean|opac_median|sac|td3] [--threads N]
                       [--steps N | --seconds S] [--obs 17] [--act 6] [--batch N]
                       [--hidden H1,H2] [--seed 0] [--foreach | --no-foreach]
       torch_update.py --self-check
prints one line:
  <algo> torch preset=<preset> hidden=<h1,h2> batch=<n> threads=<n> updates_per_s=<x>
(`--algo opac` is opac_mean, the name ./opac passes.) `--self-check` prints a
line per preset and "self-check passed", or exits 1.

How it mirrors our update, line by line (ours -> here):

  Configuration (src/rl/learner_config.cpp, LearnerConfig::preset_config)
  - the four presets and the defaults are PRESETS and DEFAULTS below, field by
    field: gamma 0.99, tau 0.005, critic/actor/alpha lr 3e-4, Adam betas
    (0.9, 0.999), epsilon 1e-8, batch 256, log_alpha starts at 0,
    target_entropy = -act_dim, log_std in [-5, 2]; hidden 256-256 (sac's;
    the other three presets take the TD3 paper's 400-300, lr 1e-3 and batch
    100); --hidden and --batch give another network and batch.
  - opac_mean / opac_median: 3 critics, target = mean of the two smallest /
    median of the three, Gaussian actor with a target copy pi', smoothing
    noise sigma 0.2 clipped at 0.5, policy_delay 2, entropy on, actor loss
    on Q_1.
  - sac: 2 critics, target = min, Gaussian actor without a target copy (a'
    comes from pi itself), no smoothing, policy_delay 1, entropy on, actor
    loss on min(Q_1, Q_2).
  - td3: 2 critics, target = min, deterministic actor tanh(mu(s)) with a
    target copy, smoothing 0.2 clipped at 0.5, policy_delay 2, no entropy
    (alpha = 0), actor loss on Q_1.

  Networks (src/nn/mlp.cpp, src/rl/critic_ensemble.cpp, src/rl/actors.cpp)
  - Mlp: Linear layers with ReLU between them, none after the last; every
    weight and bias initialised U(-1/sqrt(fan_in), 1/sqrt(fan_in)) (ours:
    Mlp::initialize; here mlp(), explicitly, the same law as nn.Linear's).
  - critic i: Q_i(s, a) = Mlp(obs+act -> hidden -> 1) of concat(s, a); each
    target critic Q'_i starts as a copy of Q_i (CriticEnsemble::initialize).
  - Gaussian actor: one Mlp(obs -> hidden -> 2*act); rows [0, act) are the
    mean mu, rows [act, 2 act) squashed as log_std = min + (max-min)/2
    (tanh(o) + 1); std = exp(log_std); u = mu + std * eps; a = tanh(u);
    log pi(a|s) = sum_k -eps^2/2 - log_std - log sqrt(2 pi)
                        - 2 (log 2 - u - softplus(-2u))
    (GaussianActor::sample, the same expression; autograd's gradient of it
    is GaussianActor::backward_into's: eps is a constant draw).
  - deterministic actor: a = tanh(Mlp(obs -> hidden -> act)).
  - the actor target, where the preset keeps one, starts as a copy.

  One update (BasicLearner::update), with n = batch size
  - policy_step = (number of updates so far) % policy_delay == 0, counted
    from 0 and over the warm-up too (ours: updates_).
  - alpha = exp(log_alpha) with entropy, else 0, read once before the step.
  - the random draws of the step, in our order, each act x n standard
    normal: the target policy's eps (Gaussian actors), the smoothing eps
    (target_noise > 0), the actor's eps (policy steps, Gaussian actors).
  - line 1: a', log pi'(a'|s') from pi' on s' (pi for sac; tanh(mu'(s'))
    and log pi' = 0 for td3); then target smoothing
    a' = clip(a' + clip(sigma eps, -c, c), -1, 1), with log pi' taken before
    the smoothing (ours: slice_target, the paper's open point settled so).
  - line 2: Q'_i(s', a') of every target critic, combined per transition:
    min (sac, td3), mean of the two smallest of three (opac_mean), median
    of three (opac_median) (ours: combine_target_values, by sorting).
  - line 3: y = r + gamma (1 - d) (combined - alpha log pi'), no gradient.
  - line 4: critic loss sum_i mean_b (Q_i(s_b, a_b) - y_b)^2, its gradient
    with respect to every critic, a finiteness check (ours throws
    DivergenceError before any step on a non-finite y, loss or gradient
    norm), one Adam step on every critic (ours: one Adam per critic; here
    one torch.optim.Adam over all of them, which is the same arithmetic:
    Adam acts element by element and every critic has taken the same number
    of steps).
  - line 5, on policy steps only, after the critic step (so with the
    updated critics, as ours):
    * actor loss mean_b(alpha log pi(a~_b|s_b) - Q(s_b, a~_b)), a~ the
      reparameterised sample of pi (mu(s) for td3), Q = Q_1 (opac, td3) or
      min_i Q_i (sac; the gradient goes to the critic that gives the min);
      its gradient with respect to the actor only (ours computes no critic
      parameter gradient there: here backward(inputs=actor parameters)),
      the finiteness check, one Adam step on the actor (lr actor_lr);
    * with entropy: temperature loss -log_alpha * (mean_b log pi(a~_b|s_b)
      + target_entropy), the log-probabilities of that same actor pass
      taken as constants, its gradient, the check, one Adam step on
      log_alpha (lr alpha_lr) and a check that exp(log_alpha) is finite;
    * Polyak averaging target = tau * online + (1 - tau) * target of every
      critic and of the actor target where the preset keeps one.
  - Adam (src/nn/adam.cpp) is torch's: m = b1 m + (1-b1) g,
    v = b2 v + (1-b2) g^2, p -= lr/(1-b1^t) * m / (sqrt(v)/sqrt(1-b2^t) + eps),
    the same formula; torch.optim.Adam runs with foreach=True (its
    multi-tensor kernels; --no-foreach for its per-tensor loop).

  The benchmark (bench/bench_learner.cpp)
  - Walker2d shapes: obs 17, act 6, the preset's batch; a synthetic buffer of 10000
    transitions (s, s' ~ N(0, 1), a ~ U(-1, 1), r ~ N(0, 1), done with
    probability 0.01), one batch drawn uniformly with replacement per update
    and gathered into its own tensors, inside the timed loop as ours;
    20 warm-up updates; then --steps updates, or rounds of 10 updates until
    --seconds have passed (ours: 3 s by default).
  - threads: torch.set_num_threads(threads) and, as torch does not do it
    itself, OpenBLAS (torch's BLAS on Debian) set to the same count, so that
    "threads=1" is one core. Ours splits the batch over its own threads with
    single-threaded OpenBLAS in each; torch threads inside each operation.
    That difference is the one the comparison measures. (torch's OpenMP
    threads wait by spinning: on a machine whose cores other jobs keep
    busy, its threads=2 figure collapses; measure on an idle machine.)

Not mirrored exactly (none changes the work of an update measurably):
  - the random generators differ (ours xoshiro256** with Box-Muller,
    torch's Mersenne Twister); the draws have the same law and shape.
  - softplus is F.softplus, which returns x itself beyond x = 20 where ours
    computes max(x, 0) + log1p(exp(-|x|)); the two differ by less than
    exp(-20), below float32's resolution there.
  - the finiteness checks test each gradient tensor's norm (ours the
    squared norm of each network's gradient); they differ only for
    gradients so large that the squared norm overflows and the norm does
    not. The checks name what diverged, as ours does, but by message only.
  - Polyak and Adam run as torch's kernels, float32, in their own order of
    operations; the results agree to rounding.
  - ours keeps the batch column-major (features x batch) and multiplies
    W x; torch keeps it row-major and multiplies x W^T: the same products.

Self-check (--self-check): for every preset, a tiny float64 learner (obs 3,
act 2, hidden 5-4, batch 7) whose target networks are perturbed away from
the online ones (so that using the wrong network shows), on a fixed batch
with fixed draws (scaled to reach the smoothing and action clips), runs
three updates. Around each, from the networks before it, numpy code written
from the definition above (not sharing this file's torch code) computes
y per transition (sorting the three values, clipping elementwise), and
central finite differences of the critic loss and, with the critics after
their step, of the actor loss; the check compares those with y and the
gradients the reference used, the temperature gradient with
-(mean log pi + target_entropy), every parameter after the update with a
hand-written Adam step from the parameters before, the targets with the
Polyak formula, and, on steps that are not policy steps, that the actor,
log_alpha and targets did not move. Deterministic (seeded, one thread), a
few seconds of CPU.
"""
import argparse
import copy
import ctypes
import math
import sys
import time

import torch
import torch.nn as nn
import torch.nn.functional as F

# ---------------------------------------------------------------------------
# The configuration: LearnerConfig's defaults and its four presets.

DEFAULTS = dict(
    gamma=0.99,
    tau=0.005,
    critic_lr=3e-4,
    actor_lr=3e-4,
    alpha_lr=3e-4,
    adam_beta1=0.9,
    adam_beta2=0.999,
    adam_epsilon=1e-8,
    batch_size=256,
    initial_log_alpha=0.0,
    log_std_min=-5.0,
    log_std_max=2.0,
    hidden=(256, 256),
)

# The TD3 paper's network and optimizer: td3's, and OPAC's by the settings
# study, as ours (sac keeps the SAC paper's, DEFAULTS).
TD3_PAPER_NETWORK = dict(hidden=(400, 300), actor_lr=1e-3, critic_lr=1e-3, batch_size=100)

PRESETS = {
    "opac_mean": dict(num_critics=3, target_rule="mean_of_smaller_two", actor_kind="gaussian", actor_target=True,
                      target_noise=0.2, target_noise_clip=0.5, policy_delay=2, entropy=True, policy_critics="first",
                      **TD3_PAPER_NETWORK),
    "opac_median": dict(num_critics=3, target_rule="median", actor_kind="gaussian", actor_target=True,
                        target_noise=0.2, target_noise_clip=0.5, policy_delay=2, entropy=True,
                        policy_critics="first", **TD3_PAPER_NETWORK),
    "sac": dict(num_critics=2, target_rule="min", actor_kind="gaussian", actor_target=False, target_noise=0.0,
                target_noise_clip=0.0, policy_delay=1, entropy=True, policy_critics="min"),
    "td3": dict(num_critics=2, target_rule="min", actor_kind="deterministic", actor_target=True, target_noise=0.2,
                target_noise_clip=0.5, policy_delay=2, entropy=False, policy_critics="first",
                **TD3_PAPER_NETWORK),
}

ALIASES = {"opac": "opac_mean"}  # the name ./opac bench passes


def preset_config(name, obs_dim, act_dim, **overrides):
    c = dict(DEFAULTS)
    c.update(PRESETS[ALIASES.get(name, name)])
    c.update(preset=ALIASES.get(name, name), obs_dim=obs_dim, act_dim=act_dim, target_entropy=-float(act_dim))
    c.update(overrides)
    return c


LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)
LOG2 = math.log(2.0)


class DivergenceError(RuntimeError):
    pass


def require_finite(value, where, what):
    if not bool(torch.isfinite(value).all()):
        raise DivergenceError(f"{where}: {what}")


if hasattr(torch, "_foreach_norm"):
    def gradient_norms(grads):
        return torch.stack(torch._foreach_norm(grads))
else:  # older torch
    def gradient_norms(grads):
        return torch.stack([g.norm() for g in grads])


# ---------------------------------------------------------------------------
# The networks.

def mlp(sizes):
    """Mlp<T>(sizes): Linear, ReLU between layers, U(+-1/sqrt(fan_in)) init."""
    layers = []
    for i in range(len(sizes) - 1):
        lin = nn.Linear(sizes[i], sizes[i + 1])
        bound = 1.0 / math.sqrt(sizes[i])
        with torch.no_grad():
            lin.weight.uniform_(-bound, bound)
            lin.bias.uniform_(-bound, bound)
        layers.append(lin)
        if i + 2 < len(sizes):
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class Batch:
    __slots__ = ("obs", "action", "reward", "next_obs", "done")

    def __init__(self, obs, action, reward, next_obs, done):
        self.obs, self.action, self.reward, self.next_obs, self.done = obs, action, reward, next_obs, done


class Reference:
    """The learner: networks, optimisers, log_alpha, the update counter."""

    def __init__(self, c, dtype=torch.float32, foreach=True):
        self.c = c
        self.dtype = dtype
        obs, act, hidden = c["obs_dim"], c["act_dim"], list(c["hidden"])
        self.act_dim = act
        self.gaussian = c["actor_kind"] == "gaussian"
        self.critics = [mlp([obs + act] + hidden + [1]).to(dtype) for _ in range(c["num_critics"])]
        self.critic_targets = [copy.deepcopy(q) for q in self.critics]
        self.actor = mlp([obs] + hidden + [2 * act if self.gaussian else act]).to(dtype)
        self.actor_target = copy.deepcopy(self.actor) if c["actor_target"] else None
        self.log_alpha = torch.full((1,), c["initial_log_alpha"], dtype=dtype, requires_grad=True)
        self.critic_params = [p for q in self.critics for p in q.parameters()]
        self.actor_params = list(self.actor.parameters())
        # Polyak pairs: every critic, then the actor target if there is one.
        self.target_params = [p for q in self.critic_targets for p in q.parameters()]
        self.online_params = list(self.critic_params)
        if self.actor_target is not None:
            self.target_params += list(self.actor_target.parameters())
            self.online_params += self.actor_params
        for p in self.target_params:
            p.requires_grad_(False)

        def adam(params, lr):
            return torch.optim.Adam(params, lr=lr, betas=(c["adam_beta1"], c["adam_beta2"]),
                                    eps=c["adam_epsilon"], foreach=foreach)

        self.critic_opt = adam(self.critic_params, c["critic_lr"])
        self.actor_opt = adam(self.actor_params, c["actor_lr"])
        self.alpha_opt = adam([self.log_alpha], c["alpha_lr"])
        self.updates = 0
        self.half_range = 0.5 * (c["log_std_max"] - c["log_std_min"])
        self.last_y = None

    # -- the parts ---------------------------------------------------------

    def gaussian_sample(self, net, obs, eps):
        out = net(obs)
        mu, pre = out[:, :self.act_dim], out[:, self.act_dim:]
        log_std = self.c["log_std_min"] + self.half_range * (torch.tanh(pre) + 1.0)
        u = mu + torch.exp(log_std) * eps
        action = torch.tanh(u)
        log_prob = (-0.5 * eps * eps - log_std - LOG_SQRT_2PI - 2.0 * (LOG2 - u - F.softplus(-2.0 * u))).sum(1)
        return action, log_prob

    def alpha(self):
        if not self.c["entropy"]:
            return None
        return self.log_alpha.detach().exp()

    def target(self, batch, policy_noise, smoothing_noise, alpha):
        c = self.c
        with torch.no_grad():
            next_obs = batch.next_obs
            log_prob = None
            policy = self.actor_target if c["actor_target"] else self.actor
            if self.gaussian:
                next_action, log_prob = self.gaussian_sample(policy, next_obs, policy_noise)
            else:
                next_action = torch.tanh(policy(next_obs))
            if c["target_noise"] > 0:
                clip = c["target_noise_clip"]
                noise = (c["target_noise"] * smoothing_noise).clamp(-clip, clip)
                next_action = (next_action + noise).clamp(-1.0, 1.0)
            x = torch.cat([next_obs, next_action], 1)
            q = torch.stack([qt(x).squeeze(1) for qt in self.critic_targets], 0)  # critics x batch
            rule = c["target_rule"]
            if rule == "min":
                combined = q.min(0).values
            else:
                ordered = q.sort(0).values
                combined = ordered[1] if rule == "median" else 0.5 * (ordered[0] + ordered[1])
            if alpha is not None:
                combined = combined - alpha * log_prob
            return batch.reward + c["gamma"] * (1.0 - batch.done) * combined

    def critic_loss(self, batch, y):
        x = torch.cat([batch.obs, batch.action], 1)
        loss = None
        for q in self.critics:
            term = (q(x).squeeze(1) - y).square().mean()
            loss = term if loss is None else loss + term
        return loss

    def actor_loss(self, obs, noise, alpha):
        if self.gaussian:
            action, log_prob = self.gaussian_sample(self.actor, obs, noise)
        else:
            action, log_prob = torch.tanh(self.actor(obs)), None
        x = torch.cat([obs, action], 1)
        if self.c["policy_critics"] == "first":
            q = self.critics[0](x).squeeze(1)
        else:
            q = torch.stack([qi(x).squeeze(1) for qi in self.critics], 0).min(0).values
        if alpha is not None:
            return (alpha * log_prob - q).mean(), log_prob
        return (-q).mean(), log_prob

    def temperature_loss(self, log_prob):
        return -self.log_alpha * (log_prob.detach().mean() + self.c["target_entropy"])

    def draw_noise(self, n):
        """The step's standard normal draws, in our order (act x n each, here n x act)."""
        c = self.c
        shape = (n, self.act_dim)
        policy = torch.randn(shape, dtype=self.dtype) if self.gaussian else None
        smoothing = torch.randn(shape, dtype=self.dtype) if c["target_noise"] > 0 else None
        policy_step = self.updates % c["policy_delay"] == 0
        actor = torch.randn(shape, dtype=self.dtype) if policy_step and self.gaussian else None
        return policy, smoothing, actor

    # -- one update ----------------------------------------------------------

    def update(self, batch, noise=None):
        c = self.c
        n = batch.obs.shape[0]
        if n != c["batch_size"]:
            raise ValueError(f"batch has {n} transitions, batch_size is {c['batch_size']}")
        policy_step = self.updates % c["policy_delay"] == 0
        alpha = self.alpha()
        policy_noise, smoothing_noise, actor_noise = noise if noise is not None else self.draw_noise(n)

        # Lines 1-4: the target, the critic loss, one Adam step on the critics.
        y = self.target(batch, policy_noise, smoothing_noise, alpha)
        self.last_y = y
        loss = self.critic_loss(batch, y)
        if not bool(torch.isfinite(loss)):
            require_finite(y, "target", "y is not finite")
            raise DivergenceError("critics: their loss is not finite")
        self.critic_opt.zero_grad(set_to_none=True)
        loss.backward()
        require_finite(gradient_norms([p.grad for p in self.critic_params]), "critics", "a gradient is not finite")
        self.critic_opt.step()

        # Line 5, every policy_delay-th update: actor, temperature, targets.
        if policy_step:
            actor_loss, log_prob = self.actor_loss(batch.obs, actor_noise, alpha)
            require_finite(actor_loss, "actor", "its loss is not finite")
            self.actor_opt.zero_grad(set_to_none=True)
            actor_loss.backward(inputs=self.actor_params)
            require_finite(gradient_norms([p.grad for p in self.actor_params]), "actor", "its gradient is not finite")
            self.actor_opt.step()
            if c["entropy"]:
                self.alpha_opt.zero_grad(set_to_none=True)
                self.temperature_loss(log_prob).backward()
                require_finite(self.log_alpha.grad, "log_alpha", "its gradient is not finite")
                self.alpha_opt.step()
                require_finite(self.log_alpha.detach().exp(), "log_alpha", "its temperature is not finite")
            with torch.no_grad():
                tau = c["tau"]
                torch._foreach_mul_(self.target_params, 1.0 - tau)
                torch._foreach_add_(self.target_params, self.online_params, alpha=tau)
        self.updates += 1
        return policy_step


class SyntheticBuffer:
    """bench_learner.cpp's replay buffer: 10000 random transitions."""

    def __init__(self, obs, act, size=10000, dtype=torch.float32):
        self.size = size
        self.obs = torch.randn(size, obs, dtype=dtype)
        self.action = torch.rand(size, act, dtype=dtype) * 2.0 - 1.0
        self.reward = torch.randn(size, dtype=dtype)
        self.next_obs = torch.randn(size, obs, dtype=dtype)
        self.done = (torch.rand(size) < 0.01).to(dtype)

    def sample(self, n):
        i = torch.randint(self.size, (n,))
        return Batch(self.obs.index_select(0, i), self.action.index_select(0, i), self.reward.index_select(0, i),
                     self.next_obs.index_select(0, i), self.done.index_select(0, i))


def set_threads(threads):
    torch.set_num_threads(threads)
    # torch.set_num_threads leaves OpenBLAS (torch's BLAS on Debian) at its
    # own count, every core; set it to the same.
    try:
        ctypes.CDLL("libopenblas.so.0").openblas_set_num_threads(threads)
    except (OSError, AttributeError):
        pass


def bench(args):
    set_threads(args.threads)
    torch.manual_seed(args.seed)
    overrides = {}
    if args.hidden:
        overrides["hidden"] = tuple(int(h) for h in args.hidden.split(","))
    if args.batch:
        overrides["batch_size"] = args.batch
    c = preset_config(args.algo, args.obs, args.act, **overrides)
    args.batch = c["batch_size"]
    learner = Reference(c, foreach=args.foreach)
    buffer = SyntheticBuffer(args.obs, args.act)
    for _ in range(20):  # warm-up, as ours
        learner.update(buffer.sample(args.batch))
    updates = 0
    start = time.perf_counter()
    if args.steps is not None:
        for _ in range(args.steps):
            learner.update(buffer.sample(args.batch))
        updates = args.steps
    else:
        while True:
            for _ in range(10):
                learner.update(buffer.sample(args.batch))
            updates += 10
            if time.perf_counter() - start >= args.seconds:
                break
    elapsed = time.perf_counter() - start
    hidden = ",".join(str(h) for h in c["hidden"])
    print(f"{args.algo} torch preset={c['preset']} hidden={hidden} batch={c['batch_size']} threads={args.threads} "
          f"updates_per_s={updates / elapsed:.1f}", flush=True)


# ---------------------------------------------------------------------------
# Self-check: the definition in numpy, finite differences, hand-written Adam.

def self_check():
    import numpy as np

    torch.set_num_threads(1)
    dtype = torch.float64
    obs_dim, act_dim, hidden, n = 3, 2, (5, 4), 7
    fd_step, grad_tol, exact_tol = 1e-6, 1e-6, 1e-10
    failures = []

    def layers_of(net):
        lin = [m for m in net if isinstance(m, nn.Linear)]
        return [[m.weight.detach().numpy().copy(), m.bias.detach().numpy().copy()] for m in lin]

    def grads_of(net):
        lin = [m for m in net if isinstance(m, nn.Linear)]
        return [[m.weight.grad.numpy().copy(), m.bias.grad.numpy().copy()] for m in lin]

    def snapshot(R):
        return dict(critics=[layers_of(q) for q in R.critics], targets=[layers_of(q) for q in R.critic_targets],
                    actor=layers_of(R.actor), actor_target=layers_of(R.actor_target) if R.actor_target else None,
                    log_alpha=R.log_alpha.detach().numpy().copy())

    def forward(layers, x):
        for k, (w, b) in enumerate(layers):
            x = x @ w.T + b
            if k + 1 < len(layers):
                x = np.maximum(x, 0.0)
        return x

    def q_value(layers, s, a):
        return forward(layers, np.concatenate([s, a], 1))[:, 0]

    def gaussian(c, layers, s, eps):
        out = forward(layers, s)
        mu, pre = out[:, :act_dim], out[:, act_dim:]
        log_std = c["log_std_min"] + 0.5 * (c["log_std_max"] - c["log_std_min"]) * (np.tanh(pre) + 1.0)
        std = np.exp(log_std)
        u = mu + std * eps
        a = np.tanh(u)
        # log N(u; mu, std) - log |da/du|, da/du = 1 - tanh(u)^2 = 1 / cosh(u)^2,
        # with log cosh(u) = |u| + log(1 + exp(-2|u|)) - log 2 (1 - a^2 itself
        # loses its digits at the large u the scaled draws reach).
        log_cosh = np.abs(u) + np.log1p(np.exp(-2.0 * np.abs(u))) - np.log(2.0)
        log_prob = (-0.5 * ((u - mu) / std) ** 2 - log_std - 0.5 * np.log(2 * np.pi) + 2.0 * log_cosh).sum(1)
        return a, log_prob

    def combine(rule, values):
        v = sorted(values)
        if rule == "min":
            return v[0]
        if rule == "median":
            return v[1]
        return 0.5 * (v[0] + v[1])

    def hand_target(c, snap, batch, noise, clips):
        policy_noise, smoothing_noise, _ = noise
        alpha = math.exp(snap["log_alpha"][0]) if c["entropy"] else 0.0
        policy = snap["actor_target"] if c["actor_target"] else snap["actor"]
        if c["actor_kind"] == "gaussian":
            a2, log_prob = gaussian(c, policy, batch["next_obs"], policy_noise)
        else:
            a2, log_prob = np.tanh(forward(policy, batch["next_obs"])), np.zeros(n)
        a2 = a2.copy()
        if c["target_noise"] > 0:
            lim = c["target_noise_clip"]
            for b in range(n):
                for k in range(act_dim):
                    e = c["target_noise"] * smoothing_noise[b, k]
                    if abs(e) > lim:
                        clips["noise"] += 1
                        e = lim if e > 0 else -lim
                    v = a2[b, k] + e
                    if abs(v) > 1.0:
                        clips["action"] += 1
                        v = 1.0 if v > 0 else -1.0
                    a2[b, k] = v
        q = [q_value(t, batch["next_obs"], a2) for t in snap["targets"]]
        y = np.empty(n)
        for b in range(n):
            comb = combine(c["target_rule"], [qi[b] for qi in q])
            y[b] = batch["reward"][b] + c["gamma"] * (1.0 - batch["done"][b]) * (comb - alpha * log_prob[b])
        return y

    def hand_critic_loss(critics, batch, y):
        return sum(np.mean((q_value(q, batch["obs"], batch["action"]) - y) ** 2) for q in critics)

    def hand_actor_loss(c, actor, critics, alpha, s, eps):
        if c["actor_kind"] == "gaussian":
            a, log_prob = gaussian(c, actor, s, eps)
        else:
            a, log_prob = np.tanh(forward(actor, s)), np.zeros(n)
        used = critics[:1] if c["policy_critics"] == "first" else critics
        q = np.min(np.stack([q_value(qi, s, a) for qi in used]), 0)
        return np.mean(alpha * log_prob - q), log_prob

    def finite_difference(f, nets):
        """Central differences of f() over every array of `nets` (changed in place, restored)."""
        out = []
        for layers in nets:
            g_layers = []
            for arr in [x for wb in layers for x in wb]:
                g = np.zeros_like(arr)
                for idx in np.ndindex(arr.shape):
                    keep = arr[idx]
                    arr[idx] = keep + fd_step
                    up = f()
                    arr[idx] = keep - fd_step
                    down = f()
                    arr[idx] = keep
                    g[idx] = (up - down) / (2 * fd_step)
                g_layers.append(g)
            out.append(g_layers)
        return out

    def flat(nested):
        parts = []

        def walk(x):
            if isinstance(x, np.ndarray):
                parts.append(x.ravel())
            else:
                for e in x:
                    walk(e)
        walk(nested)
        return np.concatenate(parts) if parts else np.zeros(0)

    def rel_err(got, want):
        got, want = flat(got), flat(want)
        return float(np.max(np.abs(got - want)) / max(np.max(np.abs(want)), 1e-12))

    def abs_err(got, want):
        got, want = flat(got), flat(want)
        return float(np.max(np.abs(got - want))) if got.size else 0.0

    class HandAdam:
        def __init__(self, c, lr):
            self.b1, self.b2, self.eps, self.lr = c["adam_beta1"], c["adam_beta2"], c["adam_epsilon"], lr
            self.t, self.m, self.v = 0, None, None

        def step(self, params, grads):
            p, g = flat(params), flat(grads)
            if self.m is None:
                self.m, self.v = np.zeros_like(p), np.zeros_like(p)
            self.t += 1
            self.m = self.b1 * self.m + (1 - self.b1) * g
            self.v = self.b2 * self.v + (1 - self.b2) * g * g
            step = self.lr / (1 - self.b1 ** self.t)
            return p - step * self.m / (np.sqrt(self.v) / math.sqrt(1 - self.b2 ** self.t) + self.eps)

    for name in PRESETS:
        c = preset_config(name, obs_dim, act_dim, batch_size=n, hidden=hidden)
        torch.manual_seed(1234)
        R = Reference(c, dtype=dtype)
        with torch.no_grad():
            # Targets unlike the online networks, and a temperature other than 1.
            for p in R.target_params:
                p.add_(0.5 * torch.randn_like(p))
            R.log_alpha.fill_(-0.7)
        rng = np.random.default_rng(99)
        batch = dict(obs=rng.normal(size=(n, obs_dim)), action=rng.uniform(-1, 1, size=(n, act_dim)),
                     reward=rng.normal(size=n), next_obs=rng.normal(size=(n, obs_dim)),
                     done=np.array([0, 0, 1, 0, 0, 1, 0], dtype=np.float64))
        tbatch = Batch(*(torch.tensor(batch[k]) for k in ("obs", "action", "reward", "next_obs", "done")))
        adam = dict(critics=HandAdam(c, c["critic_lr"]), actor=HandAdam(c, c["actor_lr"]),
                    log_alpha=HandAdam(c, c["alpha_lr"]))
        clips = dict(noise=0, action=0)
        worst = dict(target=0.0, critic_grad=0.0, actor_grad=0.0, alpha_grad=0.0, adam=0.0, polyak=0.0, frozen=0.0)
        policy_steps = 0
        for step in range(3):
            draws = [3.0 * rng.normal(size=(n, act_dim)) for _ in range(3)]  # scaled to reach the clips
            policy_step = step % c["policy_delay"] == 0
            noise = (draws[0] if c["actor_kind"] == "gaussian" else None,
                     draws[1] if c["target_noise"] > 0 else None,
                     draws[2] if policy_step and c["actor_kind"] == "gaussian" else None)
            before = snapshot(R)
            R.update(tbatch, noise=tuple(None if x is None else torch.tensor(x) for x in noise))
            after = snapshot(R)

            y = hand_target(c, before, batch, noise, clips)
            worst["target"] = max(worst["target"], rel_err(R.last_y.numpy(), y))
            crit = copy.deepcopy(before["critics"])
            fd = finite_difference(lambda: hand_critic_loss(crit, batch, y), crit)
            worst["critic_grad"] = max(worst["critic_grad"], rel_err([grads_of(q) for q in R.critics], fd))
            want = adam["critics"].step(before["critics"], [grads_of(q) for q in R.critics])
            worst["adam"] = max(worst["adam"], abs_err(after["critics"], want))

            if policy_step:
                policy_steps += 1
                alpha = math.exp(before["log_alpha"][0]) if c["entropy"] else 0.0
                act = copy.deepcopy(before["actor"])
                # With the critics after their step, as in our update.
                fd = finite_difference(
                    lambda: hand_actor_loss(c, act, after["critics"], alpha, batch["obs"], noise[2])[0], [act])
                worst["actor_grad"] = max(worst["actor_grad"], rel_err(grads_of(R.actor), fd[0]))
                want = adam["actor"].step(before["actor"], grads_of(R.actor))
                worst["adam"] = max(worst["adam"], abs_err(after["actor"], want))
                if c["entropy"]:
                    _, log_prob = hand_actor_loss(c, before["actor"], after["critics"], alpha, batch["obs"], noise[2])
                    want_grad = -(np.mean(log_prob) + c["target_entropy"])
                    worst["alpha_grad"] = max(worst["alpha_grad"],
                                              abs(float(R.log_alpha.grad[0]) - want_grad) / abs(want_grad))
                    want = adam["log_alpha"].step(before["log_alpha"], [np.array([want_grad])])
                    worst["adam"] = max(worst["adam"], abs_err(after["log_alpha"], want))
                else:
                    worst["frozen"] = max(worst["frozen"], abs_err(after["log_alpha"], before["log_alpha"]))
                tau = c["tau"]
                for i in range(c["num_critics"]):
                    want = tau * flat(after["critics"][i]) + (1 - tau) * flat(before["targets"][i])
                    worst["polyak"] = max(worst["polyak"], abs_err(after["targets"][i], want))
                if c["actor_target"]:
                    want = tau * flat(after["actor"]) + (1 - tau) * flat(before["actor_target"])
                    worst["polyak"] = max(worst["polyak"], abs_err(after["actor_target"], want))
            else:
                # Not a policy step: actor, temperature and targets stay.
                for key in ("actor", "actor_target", "targets", "log_alpha"):
                    if after[key] is not None:
                        worst["frozen"] = max(worst["frozen"], abs_err(after[key], before[key]))

        ok = (worst["target"] < exact_tol and worst["critic_grad"] < grad_tol and worst["actor_grad"] < grad_tol
              and worst["alpha_grad"] < exact_tol and worst["adam"] < exact_tol and worst["polyak"] < exact_tol
              and worst["frozen"] == 0.0 and policy_steps == (3 if c["policy_delay"] == 1 else 2))
        if c["target_noise"] > 0 and (clips["noise"] == 0 or clips["action"] == 0):
            ok = False  # the clips were not exercised
        print(f"self-check preset={name} policy_steps={policy_steps}/3 target_rel_err={worst['target']:.1e} "
              f"critic_grad_rel_err={worst['critic_grad']:.1e} actor_grad_rel_err={worst['actor_grad']:.1e} "
              f"alpha_grad_rel_err={worst['alpha_grad']:.1e} adam_err={worst['adam']:.1e} "
              f"polyak_err={worst['polyak']:.1e} frozen_err={worst['frozen']:.1e} "
              f"clips={clips['noise']}+{clips['action']} {'ok' if ok else 'FAILED'}", flush=True)
        if not ok:
            failures.append(name)
    if failures:
        print("self-check FAILED: " + ", ".join(failures))
        return 1
    print("self-check passed")
    return 0


def main():
    ap = argparse.ArgumentParser(description="PyTorch reference of our learner's update (see the module docstring).")
    ap.add_argument("--algo", "--preset", dest="algo", default="opac", choices=sorted(list(PRESETS) + list(ALIASES)))
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--steps", type=int, default=None, help="timed updates (default: --seconds)")
    ap.add_argument("--seconds", type=float, default=3.0, help="time to measure for, without --steps")
    ap.add_argument("--obs", type=int, default=17)
    ap.add_argument("--act", type=int, default=6)
    ap.add_argument("--batch", type=int, default=None, help="batch size (default: the preset's)")
    ap.add_argument("--hidden", default=None, help="hidden sizes, e.g. 400,300 (default: the preset's)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--foreach", action=argparse.BooleanOptionalAction, default=True,
                    help="Adam's multi-tensor implementation (default on)")
    ap.add_argument("--self-check", action="store_true", help="check the update against its definition, then exit")
    args = ap.parse_args()
    if args.self_check:
        return self_check()
    if args.threads < 1 or (args.steps is not None and args.steps < 1) or args.seconds <= 0:
        ap.error("--threads and --steps must be positive, --seconds above 0")
    bench(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""PyTorch reference of our learner's update, for `./opac bench learner`.

This is the update of src/learner/update_rule.cpp (BasicLearner::update), one preset
at a time, written in plain PyTorch (CPU, float32, autograd, torch.optim.Adam)
so that the speed ratio `./opac bench learner` prints compares like with
like: the same networks, the same batch, the same random draws, the same
losses, the same optimiser steps, in the same order. It is also the
documentation of that comparison; `--self-check` shows that it computes the
update of the definition (see "Self-check" below).

usage: torch_update.py [--opac-train PATH | --config-json FILE|-] [--algo PRESET]
                       [--set KEY=VALUE ...] [--threads N] [--steps N | --seconds S]
                       [--batch N] [--hidden H1,H2] [--obs N] [--act N] [--seed N]
                       [--foreach | --no-foreach]
       torch_update.py [--opac-train PATH | --config-json FILE|-] [--algo PRESET] --self-check
prints one line:
  <algo> torch preset=<preset> hidden=<h1,h2> batch=<n> threads=<n> updates_per_s=<x>
(`--algo opac` is opac_mean, the name ./opac passes, and the default.)
`--self-check` prints a line per preset and "self-check passed", or exits 1.
Without a configuration (see below), or given one it does not implement, it
says why and exits 2.

Where the configuration comes from: the C++ trainer, never this file. The
file holds no preset and no default of any setting; it runs
  opac_train --task walker2d --preset <algo> --threads 1 --print-config --json
(--opac-train PATH, by default <repo>/.ws/devel/lib/opac/opac_train found from
this file's place, so built by ./opac setup), with --set precision=fp32 (the
presets' own; a run's default is bf16 where the CPU runs it), --set
hidden=..., --set batch_size=... for --hidden and --batch, and --set
KEY=VALUE passed on, and reads the "learner" object of the JSON it prints:
the preset's own settings, from LearnerConfig::preset_config
(src/learner/learner_config.cpp).
Or --config-json FILE (- for stdin) reads such an already printed JSON, of
one preset; --hidden and --batch then override its sizes here (--set needs
opac_train). `--self-check` takes the presets from `opac_train
--list-presets` (or only --algo's, or the one of --config-json).
  - read, each by its name in config.yaml's learner settings (READS below):
    preset, obs_dim, act_dim, hidden, num_critics, target_rule, actor_kind,
    actor_target, target_noise, target_noise_clip, policy_delay, entropy,
    policy_critics, gamma, tau, critic_lr, actor_lr, alpha_lr, adam_beta1,
    adam_beta2, adam_epsilon, batch_size, initial_log_alpha, target_entropy,
    log_std_min, log_std_max; a missing one or one of another type is an
    error. seed and threads, where present, are the defaults of --seed
    (torch.manual_seed) and --threads.
  - explicit arguments over them: --hidden, --batch (also through opac_train,
    which validates them), --obs and --act (the shapes only: target_entropy
    stays the printed one), --threads, --seed.
  - refused: a choice the reference does not implement (target_rule other
    than min, mean_of_smaller_two, median; actor_kind other than gaussian,
    deterministic; policy_critics other than first, min), and precision
    other than fp32 (the reference is float32 only; a JSON for --config-json
    is printed with --set precision=fp32 on a CPU that runs bf16).
  - ignored: exploration_noise (it acts when collecting data, not in the
    update), bf16_fp32_actor_gradient (bf16 only), the "trainer" object, and
    any learner key not named here (a newer option), with a note on stderr
    naming it and its value: check such a note before trusting a ratio.

How it mirrors our update, line by line (ours -> here):

  Configuration, by setting (the values are the printed ones)
  - num_critics critics; target_rule min, mean_of_smaller_two (the mean of
    the two smallest of three) or median (of three).
  - actor_kind gaussian (tanh-squashed Gaussian) or deterministic
    (tanh(mu(s))); actor_target: whether a target copy pi' is kept and gives
    a' (otherwise a' comes from pi itself).
  - target_noise sigma, clipped at +-target_noise_clip (0: no smoothing);
    policy_delay; entropy: the alpha log pi terms and a learned temperature
    (without it alpha = 0 and log_alpha never moves); policy_critics: the
    actor's loss on Q_1 (first) or on min_i Q_i (min).
  - gamma, tau, Adam's learning rates (critic_lr, actor_lr, alpha_lr),
    betas and epsilon, batch_size, initial_log_alpha, target_entropy,
    log_std in [log_std_min, log_std_max], hidden.

  Networks (src/nn/mlp.cpp, src/learner/critic_ensemble.cpp, src/learner/actors.cpp)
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
  - line 1: a', log pi'(a'|s') from pi' on s' (pi without actor_target;
    tanh(mu'(s')) and log pi' = 0 for the deterministic actor); then target
    smoothing
    a' = clip(a' + clip(sigma eps, -c, c), -1, 1), with log pi' taken before
    the smoothing (ours: slice_target, the paper's open point settled so).
  - line 2: Q'_i(s', a') of every target critic, combined per transition
    by target_rule: min, mean of the two smallest of three, median of three
    (ours: combine_target_values, by sorting).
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
      reparameterised sample of pi (tanh(mu(s)) for the deterministic
      actor), Q = Q_1 (policy_critics first) or min_i Q_i (min; the gradient
      goes to the critic that gives the min);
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
  - Walker2d's shapes (the printed obs_dim and act_dim), the preset's
    batch_size; a synthetic buffer of 10000 transitions (s, s' ~ N(0, 1),
    a ~ U(-1, 1), r ~ N(0, 1), done with probability 0.01), one batch
    drawn uniformly with replacement per update and gathered into its own
    tensors, inside the timed loop as ours;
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

Self-check (--self-check): for every preset opac_train lists, its printed
configuration as a tiny float64 learner (obs 3, act 2, hidden 5-4, batch 7,
under SALE zs_dim 4, sale_hidden 5 and a target refresh every 2 updates: all
but the shapes through opac_train's --set; target_entropy stays the printed
one) whose target networks are perturbed away from
the online ones (so that using the wrong network shows), on a fixed batch
with fixed draws (scaled to reach the smoothing and action clips), runs
three updates (four under SALE, below). Around each, from the networks
before it, numpy code written from the definition above (not sharing this
file's torch code) computes
y per transition (sorting the three values, clipping elementwise), and
central finite differences of the critic loss and, with the critics after
their step, of the actor loss; the check compares those with y and the
gradients the reference used, the temperature gradient with
-(mean log pi + target_entropy), every parameter after the update with a
hand-written Adam step from the parameters before, the targets with the
Polyak formula, and, on steps that are not policy steps, that the actor,
log_alpha and targets did not move.
Under SALE (td7, opac_sale) the numpy code also writes SALE's networks
(the encoder's ELU layers and AvgL1Norm, the critics' and the actor's heads
and bodies), and the fixed and fixed target encoders are perturbed too,
away from the encoder and from each other. There are four updates, with a
refresh after the second and after the fourth. The third is the first whose
target clip has a range (before the first refresh every combined value is
clamped into [0, 0], so y = r); the fourth is the first where the target
networks, copied at the refresh, differ from the online ones, which have
stepped since. Besides the above, the check compares: the encoder's
gradient with finite differences of its loss (zs(s') held fixed), and its
Adam step; y with the numpy target, which reads the fixed target encoder
and clamps to a clip range the numpy code keeps itself (the online critics'
output layer is scaled up so that some combined values are clamped and some
not; the check fails unless both happen); the critics' gradient with finite
differences of the replay's loss (LAP's, or the squared one) on the fixed
encoder's zs and zsa (under LAP it fails unless some TDs fall on each side
of lap_min_priority); the priorities; the actor's gradient, which reaches
the critics through the action's two paths (their head and zsa). At a
refresh, it checks that the target networks became copies of the online
ones, the fixed target encoder a copy of the fixed encoder before the
refresh, the fixed encoder a copy of the encoder after its step, and the
clip range that of every y so far; between refreshes, that none of them
moved.
Deterministic (seeded, one thread), a few seconds of CPU.
"""
import argparse
import copy
import ctypes
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import torch
import torch.nn as nn
import torch.nn.functional as F

# ---------------------------------------------------------------------------
# The configuration: the learner section of `opac_train --print-config --json`.
# No setting's value is written here; only which settings the reference reads.

REPO = Path(__file__).resolve().parent.parent
DEFAULT_OPAC_TRAIN = REPO / ".ws" / "devel" / "lib" / "opac" / "opac_train"
TASK = "walker2d"  # bench_learner.cpp's shapes
ALIASES = {"opac": "opac_mean"}  # the name ./opac bench passes

# The learner settings the reference reads, each with the JSON type it takes.
READS = dict(
    preset=str, obs_dim=int, act_dim=int, hidden=list, num_critics=int, target_rule=str, actor_kind=str,
    actor_target=bool, target_noise=float, target_noise_clip=float, policy_delay=int, entropy=bool,
    policy_critics=str, gamma=float, tau=float, critic_lr=float, actor_lr=float, alpha_lr=float, adam_beta1=float,
    adam_beta2=float, adam_epsilon=float, batch_size=int, initial_log_alpha=float, target_entropy=float,
    log_std_min=float, log_std_max=float,
    # TD7's parts (SaleReference; the plain Reference refuses them but for
    # their neutral values).
    representation=str, sale_zs_dim=int, sale_hidden=int, encoder_lr=float, replay=str, lap_alpha=float,
    lap_min_priority=float, target_clip=bool, target_update=str, target_refresh_interval=int,
)
# Two more it reads when present, as the defaults of --seed (torch.manual_seed)
# and --threads (the torch and OpenBLAS thread count).
ARGUMENT_DEFAULTS = dict(seed=int, threads=int)
# The named choices it implements (another value: refused).
CHOICES = dict(target_rule=("min", "mean_of_smaller_two", "median"), actor_kind=("gaussian", "deterministic"),
               policy_critics=("first", "min", "mean"), representation=("none", "sale"), replay=("uniform", "lap"),
               target_update=("polyak", "hard"))
# Settings it does not implement, each at the value that changes nothing;
# another value is refused.
NEUTRAL = dict(precision="fp32")
# Settings that do not reach an fp32 update (exploration_noise acts when
# collecting data; the bf16_* ones under bf16 only): ignored.
INERT = ("exploration_noise", "bf16_fp32_actor_gradient", "bf16_fp32_first_layer", "bf16_fp32_critic_output")
# Any other key (a learner option newer than this file) is ignored, with a
# note on stderr naming it.

HOW_TO_CONFIGURE = ("the reference takes its configuration from opac_train: build it (./opac setup) or point "
                    "--opac-train PATH at it; or give an already printed configuration with --config-json FILE "
                    "(- for stdin), the output of `opac_train --task walker2d --preset NAME --threads 1 "
                    "--print-config --json`")


class ConfigError(RuntimeError):
    """No usable configuration: main() prints it and exits 2."""


def run_opac_train(binary, arguments):
    binary = Path(binary)
    if not binary.is_file() or not os.access(binary, os.X_OK):
        raise ConfigError(f"{binary} is not an executable; {HOW_TO_CONFIGURE}")
    command = [str(binary)] + list(arguments)
    try:
        done = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise ConfigError(f"`{' '.join(command)}` failed: {e}")
    if done.returncode != 0:
        said = done.stderr.strip() or done.stdout.strip()
        hint = ""
        if "unknown option" in said:
            hint = ("\n(this opac_train predates --print-config --json or --list-presets: rebuild it, or give an "
                    "already printed configuration with --config-json FILE)")
        raise ConfigError(f"`{' '.join(command)}` exited {done.returncode}" + (f": {said}" if said else "") + hint)
    return done.stdout


def list_presets(binary):
    names = [line.strip() for line in run_opac_train(binary, ["--list-presets"]).splitlines() if line.strip()]
    if not names:
        raise ConfigError(f"`{binary} --list-presets` printed no preset")
    return names


def printed_config(binary, preset, sets):
    """The JSON object opac_train prints for `preset` on walker2d, one learner thread, with --set KEY=VALUE."""
    arguments = ["--task", TASK, "--preset", preset, "--threads", "1", "--print-config", "--json"]
    for kv in sets:
        arguments += ["--set", kv]
    text = run_opac_train(binary, arguments)
    try:
        return json.loads(text)
    except ValueError as e:
        raise ConfigError(f"`{binary} {' '.join(arguments)}` did not print one JSON object ({e}); "
                          "does it take --json?")


def read_config_json(path):
    try:
        text = sys.stdin.read() if path == "-" else Path(path).read_text()
    except OSError as e:
        raise ConfigError(f"--config-json: {e}")
    try:
        return json.loads(text)
    except ValueError as e:
        raise ConfigError(f"--config-json {path}: not one JSON object ({e})")


_noted = set()


def learner_config(printed, source):
    """The reference's configuration from a printed {"trainer": ..., "learner": ...} object (or its learner part)."""
    learner = printed.get("learner", printed) if isinstance(printed, dict) else None
    if not isinstance(learner, dict):
        raise ConfigError(f"{source}: no learner object")

    def typed(key, kind):
        v = learner[key]
        ok = {int: isinstance(v, int) and not isinstance(v, bool),
              float: isinstance(v, (int, float)) and not isinstance(v, bool),
              bool: isinstance(v, bool),
              str: isinstance(v, str),
              list: isinstance(v, list) and len(v) > 0 and all(isinstance(h, int) and not isinstance(h, bool)
                                                             for h in v)}[kind]
        if not ok:
            raise ConfigError(f"{source}: learner.{key} = {json.dumps(v)} is not "
                              + {int: "an integer", float: "a number", bool: "a boolean", str: "a string",
                                 list: "a non-empty list of integers"}[kind])
        return float(v) if kind is float else tuple(v) if kind is list else v

    missing = [k for k in READS if k not in learner]
    if missing:
        raise ConfigError(f"{source}: learner lacks {', '.join(missing)}")
    c = {k: typed(k, kind) for k, kind in READS.items()}
    c.update({k: typed(k, kind) for k, kind in ARGUMENT_DEFAULTS.items() if k in learner})
    for key, allowed in CHOICES.items():
        if c[key] not in allowed:
            raise ConfigError(f"{source}: learner.{key} = {c[key]} is not implemented by the reference "
                              f"(it implements {', '.join(allowed)})")
    for key, neutral in NEUTRAL.items():
        if key in learner and learner[key] != neutral:
            raise ConfigError(f"{source}: learner.{key} = {json.dumps(learner[key])} is not implemented by the "
                              f"reference (only {json.dumps(neutral)}; print it with --set {key}={neutral})")
    if c["target_rule"] != "min" and c["num_critics"] != 3:
        raise ConfigError(f"{source}: target_rule {c['target_rule']} needs num_critics = 3")
    if c["entropy"] and c["actor_kind"] != "gaussian":
        raise ConfigError(f"{source}: entropy needs the gaussian actor")
    if c["representation"] == "none" and (c["replay"] != "uniform" or c["target_clip"] or c["target_update"] != "polyak"):
        raise ConfigError(f"{source}: TD7's parts (replay lap, target_clip, target_update hard) are implemented by "
                          "the reference with representation sale only")
    ignored = sorted(set(learner) - set(READS) - set(ARGUMENT_DEFAULTS) - set(NEUTRAL) - set(INERT) - _noted)
    if ignored:
        _noted.update(ignored)
        print("torch_update.py: note: the reference does not implement, and ignores, learner "
              + ", ".join(f"{k}={json.dumps(learner[k])}" for k in ignored), file=sys.stderr, flush=True)
    return c


def parse_hidden(text):
    try:
        hidden = tuple(int(h) for h in text.split(","))
    except ValueError:
        hidden = ()
    if not hidden or min(hidden) < 1:
        raise ConfigError(f"--hidden takes positive widths like 400,300, got '{text}'")
    return hidden


def load_config(args, preset, overrides=None):
    """The configuration of `preset` (None: the JSON's own), with the learner
    settings of `overrides` (a dict such as hidden=(5, 4), batch_size=7; a
    value None: not overridden) set.

    From --config-json when given (the overrides then set here), else from
    --opac-train (through its --set, with args.set, so that opac_train
    validates them)."""
    overrides = {k: v for k, v in (overrides or {}).items() if v is not None}
    if args.config_json is not None:
        if args.set:
            raise ConfigError("--set goes to opac_train; with --config-json, edit the JSON instead")
        source = "--config-json " + args.config_json
        c = learner_config(read_config_json(args.config_json), source)
        if preset is not None and c["preset"] != preset:
            raise ConfigError(f"{source} holds preset {c['preset']}, not {preset}")
        c.update(overrides)
        return c
    binary = args.opac_train or DEFAULT_OPAC_TRAIN
    preset = preset or ALIASES["opac"]

    def setting(v):
        return ",".join(str(h) for h in v) if isinstance(v, tuple) else str(v)

    # The reference is the fp32 update (as are the presets; a run's default
    # precision is bf16 where the CPU runs it).
    sets = ["precision=fp32"] + list(args.set) + [f"{k}={setting(v)}" for k, v in overrides.items()]
    c = learner_config(printed_config(binary, preset, sets), f"{binary} --preset {preset}")
    if c["preset"] != preset:
        raise ConfigError(f"{binary} --preset {preset} printed preset {c['preset']}")
    wrong = [k for k, v in overrides.items() if c[k] != v]
    if wrong:
        raise ConfigError(f"{binary} printed " + ", ".join(f"{k}={setting(c[k])}" for k in wrong) + " for --set "
                          + ", ".join(f"{k}={setting(overrides[k])}" for k in wrong))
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
        self.finish_init(foreach)

    def finish_init(self, foreach):
        """What every learner of the reference has beside its networks (set
        before): log_alpha, the parameter lists, the Polyak pairs, the
        optimisers, the counters."""
        c = self.c
        self.log_alpha = torch.full((1,), c["initial_log_alpha"], dtype=self.dtype, requires_grad=True)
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
        self.critic_opt = self.adam(self.critic_params, c["critic_lr"], foreach)
        self.actor_opt = self.adam(self.actor_params, c["actor_lr"], foreach)
        self.alpha_opt = self.adam([self.log_alpha], c["alpha_lr"], foreach)
        self.updates = 0
        self.half_range = 0.5 * (c["log_std_max"] - c["log_std_min"])
        self.last_y = None

    def adam(self, params, lr, foreach):
        c = self.c
        return torch.optim.Adam(params, lr=lr, betas=(c["adam_beta1"], c["adam_beta2"]), eps=c["adam_epsilon"],
                                foreach=foreach)

    # -- the parts ---------------------------------------------------------

    def gaussian_sample(self, net, obs, eps):
        return self.squashed_gaussian(net(obs), eps)

    def squashed_gaussian(self, out, eps):
        """(tanh(u), log pi) of the squashed Gaussian of an actor's output."""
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
            next_action = self.smoothed(next_action, smoothing_noise)
            x = torch.cat([next_obs, next_action], 1)
            q = torch.stack([qt(x).squeeze(1) for qt in self.critic_targets], 0)  # critics x batch
            combined = self.combined(q, alpha, log_prob)
            return batch.reward + c["gamma"] * (1.0 - batch.done) * combined

    def smoothed(self, next_action, smoothing_noise):
        """Target policy smoothing: clip(a' + clip(sigma eps, -c, c), -1, 1), or a' without it."""
        c = self.c
        if c["target_noise"] <= 0:
            return next_action
        clip = c["target_noise_clip"]
        return (next_action + (c["target_noise"] * smoothing_noise).clamp(-clip, clip)).clamp(-1.0, 1.0)

    def combined(self, q, alpha, log_prob):
        """The target rule over q (critics x batch), minus alpha log pi' with entropy."""
        rule = self.c["target_rule"]
        if rule == "min":
            combined = q.min(0).values
        else:
            ordered = q.sort(0).values
            combined = ordered[1] if rule == "median" else 0.5 * (ordered[0] + ordered[1])
        return combined if alpha is None else combined - alpha * log_prob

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
        elif self.c["policy_critics"] == "mean":
            q = torch.stack([qi(x).squeeze(1) for qi in self.critics], 0).mean(0)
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


# ---------------------------------------------------------------------------
# SALE (representation: sale; the td7 and opac_sale presets), as TD7's
# authors write it in PyTorch: modules with autograd, one Adam per module.
#
#   encoder   zs = AvgL1Norm(f(s)), zsa = g([zs; a]); f, g: Linear ELU Linear ELU Linear
#   critic    Q = body([AvgL1Norm(head([s; a])); zsa; zs]); head one Linear, body ELU
#   actor     out = body([AvgL1Norm(head(s)); zs]); body ReLU; tanh(out), or a
#             squashed Gaussian of out as the plain Gaussian actor
#   one update (ours: update_rule.cpp with sale_model.cpp):
#     0. encoder loss mse(g(f(s), a), f(s') without gradient), Adam step;
#     1-3. a' of the actor target (or the actor) at (s', zs' of the fixed
#        target encoder), smoothing, the target critics at (s', a', zsa', zs'),
#        combined by target_rule, minus alpha log pi', clipped to the range
#        of the targets seen until the last refresh under target_clip, y;
#     4. the critics at (s, a, zsa, zs) of the fixed encoder, no gradient into
#        it; the loss sum_k mean_b (Q_k - y)^2, or LAP's Huber loss
#        (0.5 d^2 below lap_min_priority, k |d| beyond); the priorities
#        max(max_k |Q_k - y|, min)^alpha back into the buffer; Adam step;
#     5. every policy_delay-th: the actor's loss through a's two paths (the
#        critics' head and zsa = g~(zs, a)), on Q_1, min or mean; temperature;
#        Polyak averaging under target_update polyak;
#     every target_refresh_interval updates: hard copies of every target under
#     target_update hard, fixed target encoder <- fixed encoder <- encoder,
#     the buffer's highest priority reset, the clip's new range.

def avg_l1_norm(x, eps=1e-8):
    return x / x.abs().mean(-1, keepdim=True).clamp(min=eps)


def elu_mlp(sizes):
    """mlp() with ELU between the layers (Mlp with Activation::kElu)."""
    net = mlp(sizes)
    return nn.Sequential(*[nn.ELU() if isinstance(m, nn.ReLU) else m for m in net])


class SaleEncoderModule(nn.Module):
    def __init__(self, obs, act, zs_dim, hidden):
        super().__init__()
        self.f = elu_mlp([obs, hidden, hidden, zs_dim])
        self.g = elu_mlp([zs_dim + act, hidden, hidden, zs_dim])

    def zs(self, s):
        return avg_l1_norm(self.f(s))

    def zsa(self, zs, a):
        return self.g(torch.cat([zs, a], 1))


class SaleCriticModule(nn.Module):
    def __init__(self, obs, act, zs_dim, hidden):
        super().__init__()
        self.head = mlp([obs + act, hidden])
        self.body = elu_mlp([hidden + 2 * zs_dim, hidden, hidden, 1])

    def forward(self, s, a, zsa, zs):
        h = avg_l1_norm(self.head(torch.cat([s, a], 1)))
        return self.body(torch.cat([h, zsa, zs], 1)).squeeze(1)


class SaleActorModule(nn.Module):
    def __init__(self, obs, zs_dim, hidden, outputs):
        super().__init__()
        self.head = mlp([obs, hidden])
        self.body = mlp([hidden + zs_dim, hidden, hidden, outputs])

    def forward(self, s, zs):
        return self.body(torch.cat([avg_l1_norm(self.head(s)), zs], 1))


class SaleReference(Reference):
    """The learner under representation sale: SALE's networks and TD7's parts."""

    def __init__(self, c, dtype=torch.float32, foreach=True):
        self.c = c
        self.dtype = dtype
        obs, act, zs_dim, hidden = c["obs_dim"], c["act_dim"], c["sale_zs_dim"], c["sale_hidden"]
        self.act_dim = act
        self.gaussian = c["actor_kind"] == "gaussian"
        self.encoder = SaleEncoderModule(obs, act, zs_dim, hidden).to(dtype)
        self.fixed = copy.deepcopy(self.encoder)
        self.fixed_target = copy.deepcopy(self.encoder)
        self.critics = [SaleCriticModule(obs, act, zs_dim, hidden).to(dtype) for _ in range(c["num_critics"])]
        self.critic_targets = [copy.deepcopy(q) for q in self.critics]
        self.actor = SaleActorModule(obs, zs_dim, hidden, 2 * act if self.gaussian else act).to(dtype)
        self.actor_target = copy.deepcopy(self.actor) if c["actor_target"] else None
        self.finish_init(foreach)
        for net in (self.fixed, self.fixed_target):
            for p in net.parameters():
                p.requires_grad_(False)
        self.encoder_opt = self.adam(self.encoder.parameters(), c["encoder_lr"], foreach)
        self.clip = (0.0, 0.0)                       # [0, 0] before the first refresh, as TD7
        self.seen = (math.inf, -math.inf)
        self.priorities = None                       # the last update's, for the buffer under LAP
        self.refreshed = False

    def policy_action(self, net, s, zs, eps):
        out = net(s, zs)
        return self.squashed_gaussian(out, eps) if self.gaussian else (torch.tanh(out), None)

    def update(self, batch, noise=None):
        c = self.c
        n = batch.obs.shape[0]
        policy_step = self.updates % c["policy_delay"] == 0
        alpha = self.alpha()
        policy_noise, smoothing_noise, actor_noise = noise if noise is not None else self.draw_noise(n)

        # 0. The encoder.
        with torch.no_grad():
            next_zs = self.encoder.zs(batch.next_obs)
        encoder_loss = F.mse_loss(self.encoder.zsa(self.encoder.zs(batch.obs), batch.action), next_zs)
        require_finite(encoder_loss, "encoder", "its loss is not finite")
        self.encoder_opt.zero_grad(set_to_none=True)
        encoder_loss.backward()
        self.encoder_opt.step()

        # 1-3. The target.
        with torch.no_grad():
            zs_next = self.fixed_target.zs(batch.next_obs)
            policy = self.actor_target if self.actor_target is not None else self.actor
            next_action, log_prob = self.policy_action(policy, batch.next_obs, zs_next, policy_noise)
            next_action = self.smoothed(next_action, smoothing_noise)
            zsa_next = self.fixed_target.zsa(zs_next, next_action)
            q = torch.stack([qt(batch.next_obs, next_action, zsa_next, zs_next) for qt in self.critic_targets], 0)
            combined = self.combined(q, alpha, log_prob)
            if c["target_clip"]:
                combined = combined.clamp(self.clip[0], self.clip[1])
            y = batch.reward + c["gamma"] * (1.0 - batch.done) * combined
            if c["target_clip"]:
                self.seen = (min(self.seen[0], float(y.min())), max(self.seen[1], float(y.max())))
            zs = self.fixed.zs(batch.obs)
            zsa = self.fixed.zsa(zs, batch.action)
        self.last_y = y

        # 4. The critics.
        td = torch.stack([qk(batch.obs, batch.action, zsa, zs) for qk in self.critics], 0) - y
        k = c["lap_min_priority"]
        if c["replay"] == "lap":
            size = td.abs()
            loss = torch.where(size < k, 0.5 * td.square(), k * size).mean(1).sum()
            with torch.no_grad():
                self.priorities = size.max(0).values.clamp(min=k).pow(c["lap_alpha"])
        else:
            loss = td.square().mean(1).sum()
        if not bool(torch.isfinite(loss)):
            raise DivergenceError("critics: their loss is not finite")
        self.critic_opt.zero_grad(set_to_none=True)
        loss.backward()
        require_finite(gradient_norms([p.grad for p in self.critic_params]), "critics", "a gradient is not finite")
        self.critic_opt.step()

        # 5. The actor, the temperature, Polyak.
        if policy_step:
            action, log_prob = self.policy_action(self.actor, batch.obs, zs, actor_noise)
            zsa_pi = self.fixed.zsa(zs, action)
            used = self.critics[:1] if c["policy_critics"] == "first" else self.critics
            qs = torch.stack([qk(batch.obs, action, zsa_pi, zs) for qk in used], 0)
            q = qs.mean(0) if c["policy_critics"] == "mean" else qs.min(0).values
            actor_loss = (alpha * log_prob - q).mean() if alpha is not None else (-q).mean()
            require_finite(actor_loss, "actor", "its loss is not finite")
            self.actor_opt.zero_grad(set_to_none=True)
            actor_loss.backward(inputs=self.actor_params)
            self.actor_opt.step()
            if c["entropy"]:
                self.alpha_opt.zero_grad(set_to_none=True)
                self.temperature_loss(log_prob).backward()
                self.alpha_opt.step()
            if c["target_update"] == "polyak":
                with torch.no_grad():
                    torch._foreach_mul_(self.target_params, 1.0 - c["tau"])
                    torch._foreach_add_(self.target_params, self.online_params, alpha=c["tau"])
        self.updates += 1
        self.refreshed = self.updates % c["target_refresh_interval"] == 0
        if self.refreshed:
            with torch.no_grad():
                if c["target_update"] == "hard":
                    for t, o in zip(self.target_params, self.online_params):
                        t.copy_(o)
                self.fixed_target.load_state_dict(self.fixed.state_dict())
                self.fixed.load_state_dict(self.encoder.state_dict())
            if c["target_clip"]:
                self.clip = self.seen
        return policy_step


def make_reference(c, dtype=torch.float32, foreach=True):
    return SaleReference(c, dtype, foreach) if c["representation"] == "sale" else Reference(c, dtype, foreach)


class SyntheticBuffer:
    """bench_learner.cpp's replay buffer: 10000 random transitions, sampled
    uniformly, or under LAP (`prioritized`) in proportion to priorities kept
    as TD7's authors keep them (a tensor, its cumulative sum searched), new
    and updated from each update's, the highest reset at each refresh."""

    def __init__(self, obs, act, size=10000, dtype=torch.float32, prioritized=False):
        self.size = size
        self.obs = torch.randn(size, obs, dtype=dtype)
        self.action = torch.rand(size, act, dtype=dtype) * 2.0 - 1.0
        self.reward = torch.randn(size, dtype=dtype)
        self.next_obs = torch.randn(size, obs, dtype=dtype)
        self.done = (torch.rand(size) < 0.01).to(dtype)
        self.priority = torch.ones(size, dtype=dtype) if prioritized else None
        self.max_priority = 1.0
        self.last = None

    def sample(self, n):
        if self.priority is None:
            i = torch.randint(self.size, (n,))
        else:
            csum = torch.cumsum(self.priority, 0)
            i = torch.searchsorted(csum, torch.rand(n, dtype=csum.dtype) * csum[-1]).clamp(max=self.size - 1)
        self.last = i
        return Batch(self.obs.index_select(0, i), self.action.index_select(0, i), self.reward.index_select(0, i),
                     self.next_obs.index_select(0, i), self.done.index_select(0, i))

    def after_update(self, learner):
        if self.priority is None or getattr(learner, "priorities", None) is None:
            return
        self.priority[self.last] = learner.priorities
        self.max_priority = max(self.max_priority, float(learner.priorities.max()))
        if learner.refreshed:
            self.max_priority = float(self.priority.max())


def set_threads(threads):
    torch.set_num_threads(threads)
    # torch.set_num_threads leaves OpenBLAS (torch's BLAS on Debian) at its
    # own count, every core; set it to the same.
    try:
        ctypes.CDLL("libopenblas.so.0").openblas_set_num_threads(threads)
    except (OSError, AttributeError):
        pass


def bench(args):
    preset = None if args.algo is None else ALIASES.get(args.algo, args.algo)
    hidden = parse_hidden(args.hidden) if args.hidden is not None else None
    c = load_config(args, preset, dict(hidden=hidden, batch_size=args.batch))
    algo = args.algo or c["preset"]
    # Explicit arguments over the configuration: the task's shapes (the
    # configuration's target_entropy stays), threads and seed.
    if args.obs is not None:
        c["obs_dim"] = args.obs
    if args.act is not None:
        c["act_dim"] = args.act
    threads = args.threads if args.threads is not None else c.get("threads", 1)
    seed = args.seed if args.seed is not None else c.get("seed", 0)
    if threads < 1:
        raise ConfigError(f"threads must be positive, got {threads}")
    set_threads(threads)
    torch.manual_seed(seed)
    args.batch = c["batch_size"]
    learner = make_reference(c, foreach=args.foreach)
    buffer = SyntheticBuffer(c["obs_dim"], c["act_dim"], prioritized=c["replay"] == "lap")

    def step():
        learner.update(buffer.sample(args.batch))
        buffer.after_update(learner)

    for _ in range(20):  # warm-up, as ours
        step()
    updates = 0
    start = time.perf_counter()
    if args.steps is not None:
        for _ in range(args.steps):
            step()
        updates = args.steps
    else:
        while True:
            for _ in range(10):
                step()
            updates += 10
            if time.perf_counter() - start >= args.seconds:
                break
    elapsed = time.perf_counter() - start
    hidden = ",".join(str(h) for h in c["hidden"])
    sale = (f" representation=sale zs_dim={c['sale_zs_dim']} sale_hidden={c['sale_hidden']}"
            if c["representation"] == "sale" else "")
    print(f"{algo} torch preset={c['preset']} hidden={hidden}{sale} batch={c['batch_size']} threads={threads} "
          f"updates_per_s={updates / elapsed:.1f}", flush=True)


# ---------------------------------------------------------------------------
# Self-check: the definition in numpy, finite differences, hand-written Adam.

def self_check(args):
    import numpy as np

    dtype = torch.float64
    obs_dim, act_dim, n = 3, 2, 7
    # The small sizes, set through opac_train's --set: the plain networks'
    # widths and the batch; SALE's widths and a target refresh every second
    # update (the plain reference reads none of the last three).
    sizes = dict(hidden=(5, 4), batch_size=n, sale_zs_dim=4, sale_hidden=5, target_refresh_interval=2)
    # Every preset opac_train lists (or --algo's, or the one of --config-json),
    # as it prints it, with those sizes, and the task's shapes here
    # (target_entropy stays the printed one).
    if args.config_json is not None:
        configs = [load_config(args, None, sizes)]
    else:
        names = list_presets(args.opac_train or DEFAULT_OPAC_TRAIN)
        if args.algo is not None:
            names = [ALIASES.get(args.algo, args.algo)]
        configs = [load_config(args, name, sizes) for name in names]
    torch.set_num_threads(1)
    fd_step, grad_tol, exact_tol = 1e-6, 1e-6, 1e-10
    failures = []

    # -- the reference's parameters as numpy arrays --------------------------

    def arrays_of(net, grad=False):
        """Copies of a network's weights and biases (or of their gradients):
        [[W, b], ...] per Linear layer of an nn.Sequential; for a module of
        parts (SALE's encoder f, g; critic and actor head, body) a dict of its
        parts' by name; None for None."""
        if net is None:
            return None
        if isinstance(net, nn.Sequential):
            return [[(p.grad if grad else p).detach().numpy().copy() for p in (m.weight, m.bias)]
                    for m in net if isinstance(m, nn.Linear)]
        return {name: arrays_of(part, grad) for name, part in net.named_children()}

    def snapshot(R):
        sale = isinstance(R, SaleReference)
        return dict(critics=[arrays_of(q) for q in R.critics], targets=[arrays_of(q) for q in R.critic_targets],
                    actor=arrays_of(R.actor), actor_target=arrays_of(R.actor_target),
                    log_alpha=R.log_alpha.detach().numpy().copy(), clip=np.array(R.clip) if sale else None,
                    **{k: arrays_of(getattr(R, k)) if sale else None for k in ("encoder", "fixed", "fixed_target")})

    # -- the definition in numpy ------------------------------------------
    # The networks take an encoder `enc` (SALE's, as a snapshot's encoder,
    # fixed or fixed_target), or None for the plain networks.

    def relu(x):
        return np.maximum(x, 0.0)

    def elu(x):
        return np.where(x > 0, x, np.expm1(np.minimum(x, 0.0)))

    def forward(layers, x, activation=relu):
        """Linear layers with `activation` between them, none after the last."""
        for k, (w, b) in enumerate(layers):
            x = x @ w.T + b
            if k + 1 < len(layers):
                x = activation(x)
        return x

    def cat(*xs):
        return np.concatenate(xs, 1)

    def avg_l1(x):
        return x / np.maximum(np.mean(np.abs(x), 1, keepdims=True), 1e-8)

    def zs_of(enc, s):
        return avg_l1(forward(enc["f"], s, elu))

    def zsa_of(enc, zs, a):
        return forward(enc["g"], cat(zs, a), elu)

    def q_value(q, s, a, enc=None):
        """Q(s, a): plain, of [s; a]; SALE, body([AvgL1Norm(head([s; a])); zsa; zs]) with enc's zs, zsa."""
        if enc is None:
            return forward(q, cat(s, a))[:, 0]
        zs = zs_of(enc, s)
        return forward(q["body"], cat(avg_l1(forward(q["head"], cat(s, a))), zsa_of(enc, zs, a), zs), elu)[:, 0]

    def gaussian(c, out, eps):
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

    def policy(c, actor, s, eps, enc=None):
        """(a, log pi(a|s)) of the actor (log pi 0 for the deterministic one):
        plain, of s; SALE, of body([AvgL1Norm(head(s)); zs]) with enc's zs."""
        if enc is None:
            out = forward(actor, s)
        else:
            out = forward(actor["body"], cat(avg_l1(forward(actor["head"], s)), zs_of(enc, s)))
        if c["actor_kind"] == "gaussian":
            return gaussian(c, out, eps)
        return np.tanh(out), np.zeros(len(s))

    def combine(rule, values):
        v = sorted(values)
        if rule == "min":
            return v[0]
        if rule == "median":
            return v[1]
        return 0.5 * (v[0] + v[1])

    def hand_target(c, snap, batch, noise, clips, clip):
        """y per transition (SALE's networks read the fixed target encoder),
        the combined value clamped to `clip` unless it is None; the clips
        counted in `clips`."""
        policy_noise, smoothing_noise, _ = noise
        alpha = math.exp(snap["log_alpha"][0]) if c["entropy"] else 0.0
        enc = snap["fixed_target"]
        actor = snap["actor_target"] if c["actor_target"] else snap["actor"]
        a2, log_prob = policy(c, actor, batch["next_obs"], policy_noise, enc)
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
        q = [q_value(t, batch["next_obs"], a2, enc) for t in snap["targets"]]
        y = np.empty(n)
        for b in range(n):
            comb = combine(c["target_rule"], [qi[b] for qi in q]) - alpha * log_prob[b]
            if clip is not None:
                lo, hi = clip
                if lo < hi:  # (not the empty range before the first refresh, where every value is clamped)
                    clips["in_range"] += 1
                    if not lo <= comb <= hi:
                        clips["clamped"] += 1
                comb = min(max(comb, lo), hi)
            y[b] = batch["reward"][b] + c["gamma"] * (1.0 - batch["done"][b]) * comb
        return y

    def hand_td(critics, batch, y, enc):
        return np.stack([q_value(q, batch["obs"], batch["action"], enc) for q in critics]) - y

    def hand_critic_loss(c, critics, batch, y, enc):
        td = hand_td(critics, batch, y, enc)
        if c["replay"] == "lap":  # Huber-like: 0.5 td^2 below k, k |td| beyond
            k = c["lap_min_priority"]
            return np.sum(np.mean(np.where(np.abs(td) < k, 0.5 * td ** 2, k * np.abs(td)), 1))
        return np.sum(np.mean(td ** 2, 1))

    def hand_priorities(c, critics, batch, y, enc):
        td = hand_td(critics, batch, y, enc)
        return np.maximum(np.max(np.abs(td), 0), c["lap_min_priority"]) ** c["lap_alpha"]

    def hand_actor_loss(c, actor, critics, alpha, s, eps, enc):
        a, log_prob = policy(c, actor, s, eps, enc)
        used = critics[:1] if c["policy_critics"] == "first" else critics
        qs = np.stack([q_value(qi, s, a, enc) for qi in used])
        q = qs.mean(0) if c["policy_critics"] == "mean" else qs.min(0)
        return np.mean(alpha * log_prob - q), log_prob

    def hand_encoder_loss(enc, batch, next_zs):
        """SALE's line 0: mean (g([zs(s); a]) - zs(s'))^2, zs(s') given (held fixed)."""
        zs = zs_of(enc, batch["obs"])
        return np.mean((zsa_of(enc, zs, batch["action"]) - next_zs) ** 2)

    # -- finite differences, errors, Adam by hand ----------------------------

    def finite_difference(f, nested):
        """Central differences of f() with respect to every array of `nested`
        (changed in place, restored), in the order of leaves()."""
        out = []
        for arr in list(leaves(nested)):
            g = np.zeros_like(arr)
            for idx in np.ndindex(arr.shape):
                keep = arr[idx]
                arr[idx] = keep + fd_step
                up = f()
                arr[idx] = keep - fd_step
                down = f()
                arr[idx] = keep
                g[idx] = (up - down) / (2 * fd_step)
            out.append(g)
        return out

    def leaves(nested):
        """The arrays of nested lists and dicts, in order (the arrays themselves)."""
        if isinstance(nested, np.ndarray):
            yield nested
        elif isinstance(nested, dict):
            for e in nested.values():
                yield from leaves(e)
        elif nested is not None:
            for e in nested:
                yield from leaves(e)

    def flat(nested):
        parts = [x.ravel() for x in leaves(nested)]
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

    # -- three updates per preset -------------------------------------------

    for c in configs:
        name = c["preset"]
        sale = c["representation"] == "sale"
        c = dict(c, obs_dim=obs_dim, act_dim=act_dim)
        # Three updates; under SALE four, with refreshes after the 2nd and the
        # 4th: the 3rd is the first whose clip has a range (before it, under
        # target_clip, every combined value is clamped into [0, 0]), the 4th
        # the first where, under target_update hard, the targets it reads
        # differ from their networks (which have stepped since the copy).
        updates = 4 if sale else 3
        torch.manual_seed(1234)
        R = make_reference(c, dtype=dtype)
        with torch.no_grad():
            # Targets unlike the online networks (under SALE, the fixed and
            # fixed target encoders unlike the encoder and each other too), and
            # a temperature other than 1.
            copies = list(R.target_params)
            if sale:
                copies += list(R.fixed.parameters()) + list(R.fixed_target.parameters())
            for p in copies:
                p.add_(0.5 * torch.randn_like(p))
            R.log_alpha.fill_(-0.7)
            if sale and c["target_clip"]:
                # Until the first refresh every combined value is clamped into
                # [0, 0], so y = r and the clip's range becomes the rewards';
                # the critics' output layer scaled up so that their values
                # spread beyond it: after the refresh some combined values are
                # clamped and some not.
                for q in R.critics:
                    for p in q.body[-1].parameters():
                        p.mul_(4.0)
        rng = np.random.default_rng(99)
        batch = dict(obs=rng.normal(size=(n, obs_dim)), action=rng.uniform(-1, 1, size=(n, act_dim)),
                     reward=rng.normal(size=n), next_obs=rng.normal(size=(n, obs_dim)),
                     done=np.array([0, 0, 1, 0, 0, 1, 0], dtype=np.float64))
        tbatch = Batch(*(torch.tensor(batch[k]) for k in ("obs", "action", "reward", "next_obs", "done")))
        adam = dict(critics=HandAdam(c, c["critic_lr"]), actor=HandAdam(c, c["actor_lr"]),
                    log_alpha=HandAdam(c, c["alpha_lr"]), encoder=HandAdam(c, c["encoder_lr"]))
        clips = dict(noise=0, action=0, in_range=0, clamped=0, td=0, linear=0)
        worst = dict(target=0.0, critic_grad=0.0, actor_grad=0.0, alpha_grad=0.0, adam=0.0, polyak=0.0, frozen=0.0,
                     encoder_grad=0.0, priority=0.0, refresh=0.0)
        clip = (0.0, 0.0) if sale and c["target_clip"] else None  # as TD7, until the first refresh
        seen = (math.inf, -math.inf)
        policy_steps = refreshes = 0
        for step in range(updates):
            draws = [3.0 * rng.normal(size=(n, act_dim)) for _ in range(3)]  # scaled to reach the clips
            policy_step = step % c["policy_delay"] == 0
            refreshed = sale and (step + 1) % c["target_refresh_interval"] == 0
            noise = (draws[0] if c["actor_kind"] == "gaussian" else None,
                     draws[1] if c["target_noise"] > 0 else None,
                     draws[2] if policy_step and c["actor_kind"] == "gaussian" else None)
            before = snapshot(R)
            R.update(tbatch, noise=tuple(None if x is None else torch.tensor(x) for x in noise))
            after = snapshot(R)
            fixed = before["fixed"]  # the critics' and the actor's encoder (None: plain networks)

            if sale:
                # Line 0: the encoder's gradient, zs(s') of the encoder before the step held fixed.
                enc = copy.deepcopy(before["encoder"])
                next_zs = zs_of(before["encoder"], batch["next_obs"])
                fd = finite_difference(lambda: hand_encoder_loss(enc, batch, next_zs), enc)
                grads = arrays_of(R.encoder, grad=True)
                worst["encoder_grad"] = max(worst["encoder_grad"], rel_err(grads, fd))
                want = adam["encoder"].step(before["encoder"], grads)
                worst["adam"] = max(worst["adam"], abs_err(after["encoder"], want))

            y = hand_target(c, before, batch, noise, clips, clip)
            worst["target"] = max(worst["target"], rel_err(R.last_y.numpy(), y))
            crit = copy.deepcopy(before["critics"])
            fd = finite_difference(lambda: hand_critic_loss(c, crit, batch, y, fixed), crit)
            grads = [arrays_of(q, grad=True) for q in R.critics]
            worst["critic_grad"] = max(worst["critic_grad"], rel_err(grads, fd))
            want = adam["critics"].step(before["critics"], grads)
            worst["adam"] = max(worst["adam"], abs_err(after["critics"], want))
            if c["replay"] == "lap":
                td = hand_td(before["critics"], batch, y, fixed)
                clips["td"] += td.size
                clips["linear"] += int(np.sum(np.abs(td) >= c["lap_min_priority"]))
                want = hand_priorities(c, before["critics"], batch, y, fixed)
                worst["priority"] = max(worst["priority"], abs_err(R.priorities.numpy(), want))

            if policy_step:
                policy_steps += 1
                alpha = math.exp(before["log_alpha"][0]) if c["entropy"] else 0.0
                act = copy.deepcopy(before["actor"])
                # With the critics after their step, as in our update.
                fd = finite_difference(
                    lambda: hand_actor_loss(c, act, after["critics"], alpha, batch["obs"], noise[2], fixed)[0], act)
                worst["actor_grad"] = max(worst["actor_grad"], rel_err(arrays_of(R.actor, grad=True), fd))
                want = adam["actor"].step(before["actor"], arrays_of(R.actor, grad=True))
                worst["adam"] = max(worst["adam"], abs_err(after["actor"], want))
                if c["entropy"]:
                    _, log_prob = hand_actor_loss(c, before["actor"], after["critics"], alpha, batch["obs"],
                                                  noise[2], fixed)
                    want_grad = -(np.mean(log_prob) + c["target_entropy"])
                    worst["alpha_grad"] = max(worst["alpha_grad"],
                                              abs(float(R.log_alpha.grad[0]) - want_grad) / abs(want_grad))
                    want = adam["log_alpha"].step(before["log_alpha"], [np.array([want_grad])])
                    worst["adam"] = max(worst["adam"], abs_err(after["log_alpha"], want))
            # What must stay: the actor off policy steps, log_alpha without entropy.
            stays = [] if policy_step else ["actor"]
            if not (policy_step and c["entropy"]):
                stays.append("log_alpha")
            for key in stays:
                worst["frozen"] = max(worst["frozen"], abs_err(after[key], before[key]))

            # The targets: Polyak on policy steps under target_update polyak;
            # copies of their networks at a refresh under hard; else unchanged.
            hard = c["target_update"] == "hard"
            for key, online in (("targets", "critics"), ("actor_target", "actor")):
                if before[key] is None:
                    continue
                if hard and refreshed:
                    worst["refresh"] = max(worst["refresh"], abs_err(after[key], after[online]))
                elif not hard and policy_step:
                    want = c["tau"] * flat(after[online]) + (1 - c["tau"]) * flat(before[key])
                    worst["polyak"] = max(worst["polyak"], abs_err(after[key], want))
                else:
                    worst["frozen"] = max(worst["frozen"], abs_err(after[key], before[key]))
            if sale:
                # At a refresh: fixed target <- fixed <- encoder, in that order
                # (fixed is the encoder after line 0's step); else unchanged.
                if refreshed:
                    refreshes += 1
                    worst["refresh"] = max(worst["refresh"], abs_err(after["fixed_target"], before["fixed"]),
                                           abs_err(after["fixed"], after["encoder"]))
                else:
                    worst["frozen"] = max(worst["frozen"], abs_err(after["fixed_target"], before["fixed_target"]),
                                          abs_err(after["fixed"], before["fixed"]))
            if clip is not None:
                # The clip's range: at a refresh, that of every y so far.
                seen = (min(seen[0], float(y.min())), max(seen[1], float(y.max())))
                if refreshed:
                    clip = seen
                worst["refresh"] = max(worst["refresh"], abs_err(after["clip"], np.array(clip)))

        ok = (worst["target"] < exact_tol and worst["critic_grad"] < grad_tol and worst["actor_grad"] < grad_tol
              and worst["alpha_grad"] < exact_tol and worst["adam"] < exact_tol and worst["polyak"] < exact_tol
              and worst["frozen"] == 0.0 and policy_steps == len(range(0, updates, c["policy_delay"])))
        if c["target_noise"] > 0 and (clips["noise"] == 0 or clips["action"] == 0):
            ok = False  # the clips were not exercised
        fields = [f"policy_steps={policy_steps}/{updates}", f"target_rel_err={worst['target']:.1e}"]
        if sale:
            ok = (ok and worst["encoder_grad"] < grad_tol and worst["priority"] < exact_tol
                  and worst["refresh"] < exact_tol and 0 < refreshes < updates)
            # Exercised: some combined values clamped and some not after a
            # refresh; some TDs on each side of LAP's k.
            if c["target_clip"] and not 0 < clips["clamped"] < clips["in_range"]:
                ok = False
            if c["replay"] == "lap" and not 0 < clips["linear"] < clips["td"]:
                ok = False
            fields.append(f"encoder_grad_rel_err={worst['encoder_grad']:.1e}")
        fields += [f"critic_grad_rel_err={worst['critic_grad']:.1e}", f"actor_grad_rel_err={worst['actor_grad']:.1e}",
                   f"alpha_grad_rel_err={worst['alpha_grad']:.1e}", f"adam_err={worst['adam']:.1e}"]
        if sale:
            fields += [f"priority_err={worst['priority']:.1e}", f"refresh_err={worst['refresh']:.1e}"]
        fields += [f"polyak_err={worst['polyak']:.1e}", f"frozen_err={worst['frozen']:.1e}",
                   f"clips={clips['noise']}+{clips['action']}"]
        if sale:
            fields += [f"refreshes={refreshes}/{updates}", f"target_clamps={clips['clamped']}/{clips['in_range']}",
                       f"lap_linear={clips['linear']}/{clips['td']}"]
        print(f"self-check preset={name} {' '.join(fields)} {'ok' if ok else 'FAILED'}", flush=True)
        if not ok:
            failures.append(name)
    if failures:
        print("self-check FAILED: " + ", ".join(failures))
        return 1
    print("self-check passed")
    return 0


def main():
    ap = argparse.ArgumentParser(description="PyTorch reference of our learner's update (see the module docstring).")
    source = ap.add_mutually_exclusive_group()
    source.add_argument("--opac-train", metavar="PATH", default=None,
                        help="opac_train, run with --print-config --json for the configuration "
                             "(default: <repo>/.ws/devel/lib/opac/opac_train)")
    source.add_argument("--config-json", metavar="FILE", default=None,
                        help="an already printed `opac_train --print-config --json` (- for stdin) instead")
    ap.add_argument("--algo", "--preset", dest="algo", default=None,
                    help="preset, as opac_train --list-presets names it, or opac (= opac_mean; the default with "
                         "opac_train); with --config-json, the JSON's")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a learner setting, passed to opac_train's --set (repeatable)")
    ap.add_argument("--threads", type=int, default=None, help="threads (default: the configuration's, 1)")
    ap.add_argument("--steps", type=int, default=None, help="timed updates (default: --seconds)")
    ap.add_argument("--seconds", type=float, default=3.0, help="time to measure for, without --steps")
    ap.add_argument("--obs", type=int, default=None, help="observation size (default: the configuration's obs_dim)")
    ap.add_argument("--act", type=int, default=None, help="action size (default: the configuration's act_dim)")
    ap.add_argument("--batch", type=int, default=None, help="batch size (default: the preset's)")
    ap.add_argument("--hidden", default=None, help="hidden sizes, e.g. 400,300 (default: the preset's)")
    ap.add_argument("--seed", type=int, default=None, help="torch's seed (default: the configuration's)")
    ap.add_argument("--foreach", action=argparse.BooleanOptionalAction, default=True,
                    help="Adam's multi-tensor implementation (default on)")
    ap.add_argument("--self-check", action="store_true", help="check the update against its definition, then exit")
    args = ap.parse_args()
    if args.config_json is None and args.algo is None and not args.self_check:
        args.algo = "opac"
    if ((args.threads is not None and args.threads < 1) or (args.steps is not None and args.steps < 1)
            or args.seconds <= 0 or any(x is not None and x < 1 for x in (args.obs, args.act, args.batch))):
        ap.error("--threads, --steps, --obs, --act and --batch must be positive, --seconds above 0")
    try:
        if args.self_check:
            return self_check(args)
        bench(args)
    except ConfigError as e:
        print(f"torch_update.py: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

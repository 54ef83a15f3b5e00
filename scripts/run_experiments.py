#!/usr/bin/python3
"""Runs opac_train over tasks x presets x seeds, a few at a time.

usage: run_experiments.py [--tasks T ...] [--presets P ...] [--seeds S ...]
                          [--steps N] [--jobs J] [--threads K] [--out DIR]
                          [--trainer PATH] [--dry-run] [--status]
                          [--slurm [--parallel K] [--cpus-per-task C] [--mem M]
                           [--time T] [--partition P] [--account A]
                           [--signal-seconds S] [--sbatch-line OPTION ...]]
                          [-- OPAC_TRAIN_OPTIONS ...]

--status prints one line per run (state, step, last evaluation, SLURM job
and array index) and runs nothing. --slurm submits the runs that are not
done as one SLURM job array instead of running them here (sweep_slurm.py;
--dry-run prints the sbatch script and submits nothing).

Each run lives in <out>/<task>/<preset>/seed<seed>/ (opac_train's --output:
config.yaml, eval.csv, episodes.csv, values.csv, checkpoint.bin, DONE) and
gets its stdout and stderr appended to log.txt there. Everything after "--"
goes to every opac_train call unchanged (e.g. -- --eval-episodes 10
--random-steps 5000); the options the driver sets itself (--task, --preset,
--seed, --steps, --output, --resume, --threads) are refused there.

What happens to each run (see decide()):
  DONE with the requested steps (or more)    skipped
  DONE with fewer steps                      extended: resumed from its
                                             checkpoint with the larger --steps
  no DONE, a checkpoint                      resumed from <run>/checkpoint.bin
                                             (eval.csv, episodes.csv and
                                             values.csv rows after the
                                             checkpoint's step, and a last
                                             row cut short, are dropped
                                             first, as they will be redone)
  no DONE, no checkpoint                     started afresh (logs of an attempt
                                             that died before its first
                                             checkpoint are moved to *.old)
  DONE with fewer steps and no checkpoint,   error: left alone, counted as
  or an unreadable checkpoint                failed

--steps defaults to the paper's budget of each task (Hopper and
InvertedPendulum 1M, Ant, HalfCheetah and Walker2d 3M, Humanoid 10M).
Prints a line per started, finished, failed or skipped run and a summary;
exits 1 if any run failed (2 for bad arguments, 128 + the signal number when
interrupted by Ctrl-C, SIGTERM or SIGHUP, which stop the running runs first).
"""
import argparse
import collections
import json
import os
import re
import signal
import subprocess
import sys
import time

import sweep_slurm

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_TRAINER = os.path.join(REPO_ROOT, ".ws", "devel", "lib", "opac", "opac_train")
DEFAULT_TASKS = ["walker2d", "hopper", "half_cheetah", "ant", "humanoid", "inverted_pendulum"]
DEFAULT_PRESETS = ["opac_mean", "opac_median", "sac", "td3"]
DEFAULT_SEEDS = [0, 200, 872, 2359, 6574]
PAPER_STEPS = {"hopper": 1000000, "inverted_pendulum": 1000000, "ant": 3000000, "half_cheetah": 3000000,
               "walker2d": 3000000, "humanoid": 10000000}
# Options of opac_train that the driver sets and the pass-through must not.
DRIVER_OPTIONS = {"--task", "--preset", "--seed", "--steps", "--output", "--resume", "--threads"}

# The CSV logs opac_train appends to, each with the step as its first column.
LOG_FILES = ("eval.csv", "episodes.csv", "values.csv")

RunSpec = collections.namedtuple("RunSpec", "task preset seed steps dir")
# done_steps: the step in DONE (None: no DONE or an unreadable one);
# checkpoint_step: the step in checkpoint.bin (None: none or unreadable, see
# checkpoint_error); has_logs: one of LOG_FILES exists.
RunState = collections.namedtuple("RunState", "exists done_steps done_error checkpoint_step checkpoint_error has_logs")
Planned = collections.namedtuple("Planned", "spec action reason state")

START, RESUME, EXTEND, SKIP, ERROR = "start", "resume", "extend", "skip", "error"


# ---------------------------------------------------------------------------
# Reading a run folder (no side effects)
# ---------------------------------------------------------------------------
def run_dir(out, task, preset, seed):
    return os.path.join(out, task, preset, "seed%d" % seed)


def describe_checkpoint(path, trainer=DEFAULT_TRAINER):
    """What a checkpoint holds, as `opac_train --describe` prints it (a dict:
    task, preset, step, evaluations, ...): the trainer reads its own format,
    so this script copies none of it. Raises ValueError for a file that is
    not a whole, intact checkpoint (the trainer's reason) or when the trainer
    cannot be run."""
    try:
        proc = subprocess.run([trainer, "--describe", path], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              timeout=60)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise ValueError("cannot run %s --describe: %s" % (trainer, e))
    if proc.returncode != 0:
        lines = proc.stderr.decode(errors="replace").strip().splitlines()
        raise ValueError(lines[-1] if lines else "%s --describe exited %d" % (trainer, proc.returncode))
    try:
        return json.loads(proc.stdout.decode())
    except ValueError as e:
        raise ValueError("%s --describe printed no JSON (%s)" % (trainer, e))


def checkpoint_step(path, trainer=DEFAULT_TRAINER):
    """The training step stored in a checkpoint (describe_checkpoint's)."""
    step = describe_checkpoint(path, trainer).get("step")
    if not isinstance(step, int) or step < 0:
        raise ValueError("no valid step in the checkpoint's description")
    return step


def inspect_run(directory, trainer=DEFAULT_TRAINER):
    """The state of one run folder, read from its DONE and checkpoint.bin
    (described by `trainer`)."""
    exists = os.path.isdir(directory)
    done_steps = done_error = ckpt_step = ckpt_error = None
    has_logs = False
    if exists:
        done_path = os.path.join(directory, "DONE")
        if os.path.exists(done_path):
            try:
                with open(done_path) as f:
                    done_steps = int(f.read().strip())
            except (OSError, ValueError):
                done_error = "unreadable DONE file"
        ckpt = os.path.join(directory, "checkpoint.bin")
        if os.path.exists(ckpt):
            try:
                ckpt_step = checkpoint_step(ckpt, trainer)
            except ValueError as e:
                ckpt_error = "checkpoint.bin unreadable (%s)" % e
        has_logs = any(os.path.exists(os.path.join(directory, n)) for n in LOG_FILES)
    return RunState(exists, done_steps, done_error, ckpt_step, ckpt_error, has_logs)


# ---------------------------------------------------------------------------
# Planning (pure)
# ---------------------------------------------------------------------------
def decide(state, steps):
    """What to do with a run in `state` asked to reach `steps` total steps:
    (action, reason), action one of start, resume, extend, skip, error."""
    if state.done_steps is not None:
        if state.done_steps == steps:
            return SKIP, "done (%d steps)" % steps
        if state.done_steps > steps:
            return SKIP, "done with %d steps, more than the %d asked for" % (state.done_steps, steps)
        if state.checkpoint_step is None:
            why = state.checkpoint_error or "no checkpoint.bin"
            return ERROR, "done with %d of %d steps but cannot be extended: %s" % (state.done_steps, steps, why)
        return EXTEND, "done with %d steps, extending from its checkpoint (step %d) to %d" % (
            state.done_steps, state.checkpoint_step, steps)
    done_note = " (%s)" % state.done_error if state.done_error else ""
    if state.checkpoint_step is not None:
        return RESUME, "interrupted%s, resuming from its checkpoint at step %d to %d" % (
            done_note, state.checkpoint_step, steps)
    if state.checkpoint_error:
        return ERROR, "interrupted%s and its %s" % (done_note, state.checkpoint_error)
    if state.exists and state.has_logs:
        return START, "interrupted before its first checkpoint%s, starting afresh (%d steps)" % (done_note, steps)
    return START, "new run (%d steps)" % steps


def plan(specs_and_states):
    """[(RunSpec, RunState)] -> [Planned], in the same order."""
    return [Planned(spec, *decide(state, spec.steps), state=state) for spec, state in specs_and_states]


def known_presets(trainer):
    """The presets `trainer` knows (opac_train --list-presets), or the
    default four when it cannot be asked (it is not built yet)."""
    try:
        listed = subprocess.run([trainer, "--list-presets"], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return DEFAULT_PRESETS
    names = listed.stdout.split()
    return names if listed.returncode == 0 and names else DEFAULT_PRESETS


def run_specs(out, tasks, presets, seeds, steps=None):
    """Every run of tasks x presets x seeds, in that order; `steps` None: the
    paper's budget of each task."""
    specs = []
    for task in tasks:
        total = steps if steps is not None else PAPER_STEPS.get(task)
        if total is None:
            raise ValueError("no paper budget known for task %r; give --steps" % task)
        for preset in presets:
            for seed in seeds:
                specs.append(RunSpec(task, preset, seed, total, run_dir(out, task, preset, seed)))
    return specs


def plan_runs(out, tasks, presets, seeds, steps=None, trainer=DEFAULT_TRAINER):
    """Reads the run folders under `out` (changing nothing) and plans every run."""
    return plan([(spec, inspect_run(spec.dir, trainer)) for spec in run_specs(out, tasks, presets, seeds, steps)])


def build_command(trainer, planned, threads, extra):
    """The opac_train command line of a planned run (start, resume or extend)."""
    spec = planned.spec
    cmd = [trainer, "--task", spec.task, "--preset", spec.preset, "--seed", str(spec.seed),
           "--steps", str(spec.steps), "--output", spec.dir, "--threads", str(threads)]
    if planned.action in (RESUME, EXTEND):
        cmd += ["--resume", os.path.join(spec.dir, "checkpoint.bin")]
    return cmd + list(extra)


def check_extra(extra):
    """Raises ValueError if the pass-through options set one the driver owns."""
    for a in extra:
        if a.split("=", 1)[0] in DRIVER_OPTIONS:
            raise ValueError("%s is set by run_experiments.py (use its own option), not after --" % a)


# ---------------------------------------------------------------------------
# Preparing a run folder (side effects)
# ---------------------------------------------------------------------------
def trim_csv(path, max_step):
    """Drops the rows of a step-first CSV (eval.csv, episodes.csv,
    values.csv) whose step is after max_step, and any unreadable row, and a
    last line without its newline (cut short when the run stopped; opac_train
    appends to the file, so it would run into the next row); rewrites the
    file atomically. Returns the number of rows dropped."""
    if not os.path.exists(path):
        return 0
    with open(path) as f:
        text = f.read()
    lines = text.splitlines()
    if not lines:
        return 0
    kept, dropped = [lines[0]], 0
    if len(lines) > 1 and not text.endswith(("\n", "\r")) and lines[-1].strip():
        lines.pop()
        dropped += 1
    for line in lines[1:]:
        if not line.strip():
            continue
        try:
            ok = int(float(line.split(",", 1)[0])) <= max_step
        except ValueError:
            ok = False
        if ok:
            kept.append(line)
        else:
            dropped += 1
    if dropped:
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            f.write("\n".join(kept) + "\n")
        os.replace(tmp, path)
    return dropped


def prepare(planned):
    """Gets a run folder ready for its action; returns a note or ''."""
    d = planned.spec.dir
    os.makedirs(d, exist_ok=True)
    notes = []
    if planned.action == START and planned.state.has_logs:
        for name in LOG_FILES:
            path = os.path.join(d, name)
            if os.path.exists(path):
                os.replace(path, path + ".old")
                notes.append("%s moved to %s.old" % (name, name))
    if planned.action in (RESUME, EXTEND):
        step = planned.state.checkpoint_step
        for name in LOG_FILES:
            n = trim_csv(os.path.join(d, name), step)
            if n:
                notes.append("%d row(s) after step %d dropped from %s" % (n, step, name))
    done = os.path.join(d, "DONE")
    if planned.action != SKIP and os.path.exists(done):
        os.remove(done)
    return "; ".join(notes)


# ---------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------
def run_name(spec):
    return "%s/%s/seed%d" % (spec.task, spec.preset, spec.seed)


def last_line(path):
    try:
        with open(path, "rb") as f:
            f.seek(max(0, os.path.getsize(path) - 4096))
            tail = f.read().decode("utf-8", "replace").replace("\r", "\n").splitlines()
    except OSError:
        return ""
    tail = [t.strip() for t in tail if t.strip()]
    errors = [t for t in tail if "error" in t.lower()]
    return (errors or tail or [""])[-1]


def fmt_seconds(s):
    s = int(round(s))
    if s < 60:
        return "%ds" % s
    if s < 3600:
        return "%dm%02ds" % (s // 60, s % 60)
    return "%dh%02dm" % (s // 3600, s % 3600 // 60)


def execute(planned_runs, trainer, jobs, threads, extra, out=sys.stdout, poll_s=0.5):
    """Runs the planned runs, at most `jobs` at once. Returns a Counter of
    outcomes (skipped, finished, failed) and the list of failed runs."""
    total = len(planned_runs)
    width = len(str(total))
    counts = collections.Counter()
    failed = []

    def say(i, what, text):
        print("[%*d/%d] %-8s %s" % (width, i + 1, total, what, text), file=out, flush=True)

    queue = []
    for i, p in enumerate(planned_runs):
        if p.action == SKIP:
            counts["skipped"] += 1
            say(i, "skip", "%s: %s" % (run_name(p.spec), p.reason))
        elif p.action == ERROR:
            counts["failed"] += 1
            failed.append((p, p.reason))
            say(i, "FAILED", "%s: %s" % (run_name(p.spec), p.reason))
        else:
            queue.append((i, p))

    running = {}  # Popen -> (index, planned, log file, start time)
    try:
        while queue or running:
            while queue and len(running) < jobs:
                i, p = queue.pop(0)
                note = prepare(p)
                cmd = build_command(trainer, p, threads, extra)
                log_path = os.path.join(p.spec.dir, "log.txt")
                log = open(log_path, "a")
                log.write("=== %s %s: %s\n=== %s\n" % (time.strftime("%Y-%m-%d %H:%M:%S"), p.action, p.reason,
                                                     " ".join(cmd)))
                log.flush()
                try:
                    # A session of its own: a Ctrl-C at the terminal reaches the
                    # driver only, which then sends each run one SIGTERM. (A
                    # second signal makes opac_train give up its final
                    # checkpoint, so the terminal's must not reach it too.)
                    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                            start_new_session=True)
                except OSError as e:
                    log.write("=== cannot start: %s\n" % e)
                    log.close()
                    counts["failed"] += 1
                    failed.append((p, "cannot start %s: %s" % (trainer, e)))
                    say(i, "FAILED", "%s: cannot start %s: %s" % (run_name(p.spec), trainer, e))
                    continue
                running[proc] = (i, p, log, time.time())
                say(i, p.action, "%s: %s%s (log %s)" % (run_name(p.spec), p.reason, "; " + note if note else "",
                                                       log_path))
            time.sleep(poll_s)
            for proc in [q for q in running if q.poll() is not None]:
                i, p, log, t0 = running.pop(proc)
                log.write("=== exit status %d after %s\n" % (proc.returncode, fmt_seconds(time.time() - t0)))
                log.close()
                state = inspect_run(p.spec.dir, trainer)
                if proc.returncode == 0 and state.done_steps is not None and state.done_steps >= p.spec.steps:
                    counts["finished"] += 1
                    say(i, "finished", "%s in %s (step %d)" % (run_name(p.spec), fmt_seconds(time.time() - t0),
                                                               state.done_steps))
                else:
                    why = "exit status %d" % proc.returncode if proc.returncode != 0 else "no DONE with %d steps" % (
                        p.spec.steps)
                    detail = last_line(os.path.join(p.spec.dir, "log.txt"))
                    counts["failed"] += 1
                    failed.append((p, why))
                    say(i, "FAILED", "%s: %s after %s: %s" % (run_name(p.spec), why, fmt_seconds(time.time() - t0),
                                                             detail))
    except KeyboardInterrupt as e:
        for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGUSR1):
            signal.signal(signum, signal.SIG_IGN)  # no second interruption of the clean-up
        # Each run gets exactly one SIGTERM. In a SLURM array task, SLURM's own
        # SIGTERM (a requeue, a preemption, scancel) reaches the runs as it
        # reaches the driver: a second one from here would stop them at once,
        # without their final checkpoint. Its time-limit warning (SIGUSR1,
        # --signal=B:USR1@...) reaches the driver alone, which passes it on.
        slurm_signalled_runs = (isinstance(e, Interrupted) and e.signum == signal.SIGTERM
                                and os.environ.get(SLURM_SIGNALS_RUNS) == "1")
        if not slurm_signalled_runs:
            for proc in running:
                proc.terminate()
        for proc, (i, p, log, t0) in running.items():
            try:
                proc.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            log.write("=== interrupted\n")
            log.close()
            say(i, "stopped", "%s (resumes from its last checkpoint next time)" % run_name(p.spec))
        raise
    return counts, failed


# Set in the environment of the driver by a SLURM sweep's array task: SLURM
# signals the runs themselves on a requeue or cancel (see execute()).
SLURM_SIGNALS_RUNS = "OPAC_SWEEP_SLURM"
# What a run's log.txt says when its array task requeued itself at the time limit.
REQUEUED_MARK = "=== requeued at the time limit"


def requeue_after_time_limit(planned, out, scontrol="scontrol"):
    """In a SLURM array task at its time-limit warning: marks the runs'
    logs and requeues the task itself (scontrol requeue JOB_INDEX), which
    resumes them from their final checkpoints in its next allocation."""
    job, index = os.environ.get("SLURM_ARRAY_JOB_ID"), os.environ.get("SLURM_ARRAY_TASK_ID")
    target = "%s_%s" % (job, index) if job and index else os.environ.get("SLURM_JOB_ID")
    for p in planned:
        if p.action in (START, RESUME, EXTEND) and not os.path.exists(os.path.join(p.spec.dir, "DONE")):
            with open(os.path.join(p.spec.dir, "log.txt"), "a") as log:
                log.write("%s (SLURM job %s): it resumes from its checkpoint in the next allocation\n" % (
                    REQUEUED_MARK, target))
    if not target:
        print("run_experiments: the time limit's warning, but no SLURM job to requeue", file=out, flush=True)
        return
    try:
        proc = subprocess.run([scontrol, "requeue", target], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              timeout=60)
        said = (proc.stdout + proc.stderr).decode(errors="replace").strip()
        ok = proc.returncode == 0
    except (OSError, subprocess.TimeoutExpired) as e:
        said, ok = str(e), False
    print("run_experiments: the time limit is near: %s %s%s" % (
        "requeued" if ok else "could not requeue", target, "" if ok else " (%s); submit the sweep again" % said),
        file=out, flush=True)
# A run stopped by a signal finishes its training episode first (at most the
# task's 1,000 steps) and writes its final checkpoint; after this long it is killed.
STOP_TIMEOUT_S = 240


class Interrupted(KeyboardInterrupt):
    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


def _raise_interrupted(signum, frame):
    raise Interrupted(signum)


# ---------------------------------------------------------------------------
# Status (reading only)
# ---------------------------------------------------------------------------
SLURM_RUNNING = {"RUNNING", "COMPLETING", "CONFIGURING", "RESIZING", "SIGNALING", "STAGE_OUT"}


def last_csv_row(path):
    """The last complete row of a step-first CSV as a list of strings, or None."""
    line = last_line(path)
    if not line or line.startswith("step"):
        return None
    row = line.split(",")
    try:
        int(float(row[0]))
        return row
    except (ValueError, IndexError):
        return None


def log_state(directory):
    """What log.txt says of the last attempt: running (started, no end yet),
    failed (a non-zero exit status), stopped (interrupted), ended (exit
    status 0), or None without a log."""
    try:
        with open(os.path.join(directory, "log.txt"), errors="replace") as f:
            marks = [line for line in f if line.startswith("=== ")]
    except OSError:
        return None
    if not marks:
        return None
    last = marks[-1]
    if re.match(r"=== \S+ \S+ (%s|%s|%s): " % (START, RESUME, EXTEND), last) or last.startswith("=== /"):
        return "running"
    if last.startswith(REQUEUED_MARK):
        return "requeued"
    if "interrupted" in last:
        return "stopped"
    if "exit status 0 " in last:
        return "ended"
    return "failed"


def run_status(spec, queue, submitted):
    """One run's status: a dict with state (queued, running, done, failed,
    stopped, not started), step, last evaluation (step, mean) and the SLURM
    job and array index where there is one. queue = sweep_slurm.queue_states()
    (None: no SLURM to ask); submitted = sweep_slurm.submitted_tasks()."""
    d = spec.dir
    status = {"run": run_name(spec), "state": "not started", "step": None, "eval": None, "slurm": None}
    episode = last_csv_row(os.path.join(d, "episodes.csv"))
    if episode:
        status["step"] = int(float(episode[0]))
    evaluation = last_csv_row(os.path.join(d, "eval.csv"))
    if evaluation and len(evaluation) > 1:
        status["eval"] = (int(float(evaluation[0])), float(evaluation[1]))
    task = sweep_slurm.run_slurm_task(d) or submitted.get(os.path.abspath(d))
    status["slurm"] = task
    try:
        with open(os.path.join(d, "DONE")) as f:
            done_steps = int(f.read().strip())
    except (OSError, ValueError):
        done_steps = None
    in_queue = queue.get(task) if (task and queue is not None) else None
    if status["eval"] and (status["step"] is None or status["eval"][0] > status["step"]):
        status["step"] = status["eval"][0]
    if done_steps is not None:
        status["step"] = done_steps
    if done_steps is not None and done_steps >= spec.steps:
        status["state"] = "done"
    elif done_steps is not None and not in_queue:
        status["state"] = "done at %d of %d steps" % (done_steps, spec.steps)
    elif in_queue:
        status["state"] = "running" if in_queue in SLURM_RUNNING else "queued" if in_queue == "PENDING" \
            else in_queue.lower()
        if status["state"] == "queued" and log_state(d) == "requeued":
            status["state"] = "requeued at the time limit, queued to resume"
    else:
        logged = log_state(d)
        if task is not None and logged in (None, "running", "ended"):
            # SLURM no longer has it and it is not done: it died (a killed node, a time limit without requeue).
            status["state"] = "failed"
        elif logged == "ended":
            status["state"] = "failed"  # exited 0 short of its steps
        elif logged:
            status["state"] = logged
    return status


def format_status(status):
    parts = [status["state"]]
    parts.append("step %d" % status["step"] if status["step"] is not None else "no step yet")
    if status["eval"]:
        parts.append("last evaluation %.1f @ %d" % (status["eval"][1], status["eval"][0]))
    if status["slurm"]:
        parts.append("SLURM job %s array index %d" % status["slurm"])
    return "%s: %s" % (status["run"], ", ".join(parts))


def print_status(args, out):
    specs = run_specs(args.out, args.tasks, args.presets, args.seeds, args.steps)
    submitted = sweep_slurm.submitted_tasks(args.out)
    queue = sweep_slurm.queue_states(args.squeue) if submitted or any(
        sweep_slurm.run_slurm_task(s.dir) for s in specs) else {}
    counts = collections.Counter()
    for spec in specs:
        status = run_status(spec, queue if queue is not None else {}, submitted)
        counts[status["state"]] += 1
        print(format_status(status), file=out)
    print("run_experiments: %d runs under %s: %s%s" % (
        len(specs), args.out, ", ".join("%d %s" % (n, s) for s, n in sorted(counts.items())),
        "" if queue is not None else " (squeue could not be asked: SLURM states unknown)"), file=out)
    return 0


def submit_to_slurm(args, planned, out):
    """--slurm: the array of the runs not done, as one sbatch script."""
    todo = [p.spec for p in planned if p.action in (START, RESUME, EXTEND)]
    errors = [p for p in planned if p.action == ERROR]
    for p in errors:
        print("  error   %s: %s" % (run_name(p.spec), p.reason), file=out)
    if not todo:
        print("run_experiments: nothing to submit: every run is done%s" % (" or in error" if errors else ""), file=out)
        return 1 if errors else 0
    options = {"parallel": args.parallel or len(todo), "cpus_per_task": args.cpus_per_task, "mem": args.mem,
               "time": args.time, "partition": args.partition, "account": args.account,
               "signal_seconds": args.signal_seconds, "sbatch_lines": args.sbatch_line, "python": sys.executable}
    script = sweep_slurm.sbatch_script(todo, os.path.abspath(__file__), args.trainer, args.out, args.extra, options)
    if args.dry_run:
        print(script, end="", file=out)
        return 0
    if not os.access(args.trainer, os.X_OK):
        print("run_experiments: trainer %s is not an executable (build it on the login node, or give --trainer)"
              % args.trainer, file=sys.stderr)
        return 2
    try:
        job, path = sweep_slurm.submit(script, todo, args.out, args.sbatch)
    except RuntimeError as e:
        print("run_experiments: %s" % e, file=sys.stderr)
        return 1
    print("run_experiments: submitted job %s: %d array task(s), at most %d at once (script %s); logs: each run's "
          "log.txt, and %s/%s_<index>.out" % (job, len(todo), min(options["parallel"], len(todo)), path,
                                             sweep_slurm.sweep_dir(os.path.abspath(args.out)), job), file=out)
    print("run_experiments: follow it with: ./opac experiment --status (the same --tasks, --presets, --seeds, --out)",
          file=out)
    return 0


def parse_args(argv):
    if "--" in argv:
        k = argv.index("--")
        argv, extra = argv[:k], argv[k + 1:]
    else:
        extra = []
    p = argparse.ArgumentParser(
        description=__doc__.split("\n")[0],
        usage="%(prog)s [options] [-- OPAC_TRAIN_OPTIONS ...]",
        epilog="Options after -- go to every opac_train call, e.g. -- --eval-episodes 10 --random-steps 5000.")
    p.add_argument("--tasks", nargs="+", default=DEFAULT_TASKS, metavar="TASK",
                   help="tasks (default: all six, %s)" % " ".join(DEFAULT_TASKS))
    p.add_argument("--presets", nargs="+", default=DEFAULT_PRESETS, metavar="PRESET",
                   help="presets (default: all four, %s)" % " ".join(DEFAULT_PRESETS))
    p.add_argument("--seeds", nargs="+", type=int, default=DEFAULT_SEEDS, metavar="SEED",
                   help="seeds (default: the paper's five, %s)" % " ".join(str(s) for s in DEFAULT_SEEDS))
    p.add_argument("--steps", type=int, help="total steps of every run (default: the paper's budget of each task)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="runs at once (default: the CPU count)")
    p.add_argument("--threads", type=int, help="--threads of each run (default 1 when --jobs > 1, else 2)")
    p.add_argument("--out", default=os.path.join("results", "runs"), help="results tree (default results/runs)")
    p.add_argument("--trainer", default=DEFAULT_TRAINER, help="opac_train binary (default %(default)s)")
    p.add_argument("--dry-run", action="store_true", help="print the plan only (with --slurm: the sbatch script)")
    p.add_argument("--status", action="store_true",
                   help="one line per run: state, step, last evaluation, SLURM job and array index; runs nothing")
    slurm = p.add_argument_group("SLURM (--slurm: submit the runs not done as one job array; see docs/cluster.md)")
    slurm.add_argument("--slurm", action="store_true", help="submit to SLURM instead of running here")
    slurm.add_argument("--parallel", type=int, help="array tasks at once, the array's %%K (default: all)")
    slurm.add_argument("--cpus-per-task", type=int, default=1,
                       help="CPUs of each array task; its run gets as many learner threads (default 1)")
    slurm.add_argument("--mem", default="2G", help="memory of each array task (default 2G)")
    slurm.add_argument("--time", default="02:00:00", help="time limit of each array task (default 02:00:00)")
    slurm.add_argument("--partition", help="partition")
    slurm.add_argument("--account", help="account")
    slurm.add_argument("--signal-seconds", type=int, default=sweep_slurm.SIGNAL_SECONDS,
                       help="the warning (SIGUSR1) this many seconds before the time limit (default %(default)s)")
    slurm.add_argument("--sbatch-line", action="append", default=[], metavar="OPTION",
                       help="another #SBATCH option, e.g. --sbatch-line=--qos=low (repeatable)")
    slurm.add_argument("--sbatch", default="sbatch", help=argparse.SUPPRESS)
    slurm.add_argument("--squeue", default="squeue", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.slurm and args.status:
        p.error("--slurm submits, --status reports: give one")
    if args.parallel is not None and args.parallel < 1:
        p.error("--parallel must be at least 1")
    if args.cpus_per_task < 1:
        p.error("--cpus-per-task must be at least 1")
    if args.signal_seconds < 1:
        p.error("--signal-seconds must be positive")
    if args.jobs < 1:
        p.error("--jobs must be at least 1")
    if args.steps is not None and args.steps < 1:
        p.error("--steps must be positive")
    if args.threads is None:
        args.threads = 1 if args.jobs > 1 else 2
    if args.threads < 1:
        p.error("--threads must be at least 1")
    # Checked here, before any run folder is made: opac_train would refuse
    # them only once started.
    for name, given, known in (("task", args.tasks, DEFAULT_TASKS), ("preset", args.presets, known_presets(args.trainer))):
        unknown = [x for x in given if x not in known]
        if unknown:
            p.error("unknown %s %s (known: %s)" % (name, ", ".join(repr(x) for x in unknown), ", ".join(known)))
    try:
        check_extra(extra)
    except ValueError as e:
        p.error(str(e))
    args.extra = extra
    return args


def main(argv=None, out=sys.stdout):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        if args.status:
            return print_status(args, out)
        planned = plan_runs(args.out, args.tasks, args.presets, args.seeds, args.steps, args.trainer)
    except ValueError as e:
        print("run_experiments: %s" % e, file=sys.stderr)
        return 2
    if args.slurm:
        return submit_to_slurm(args, planned, out)
    actions = collections.Counter(p.action for p in planned)
    print("run_experiments: %d runs (%s) under %s, %d at once, %d thread(s) each%s" % (
        len(planned), ", ".join("%d %s" % (n, a) for a, n in sorted(actions.items())), args.out, args.jobs,
        args.threads, "; passing on: " + " ".join(args.extra) if args.extra else ""), file=out, flush=True)
    if args.dry_run:
        for p in planned:
            print("  %-7s %s: %s" % (p.action, run_name(p.spec), p.reason), file=out)
        return 0
    if any(p.action in (START, RESUME, EXTEND) for p in planned) and not os.access(args.trainer, os.X_OK):
        print("run_experiments: trainer %s is not an executable (build it, or give --trainer)" % args.trainer,
              file=sys.stderr)
        return 2
    t0 = time.time()
    # SIGTERM (and SIGHUP) stop the runs as Ctrl-C does, rather than leaving them running unattended.
    previous = {}
    for signum in (signal.SIGTERM, signal.SIGHUP, signal.SIGUSR1):
        previous[signum] = signal.signal(signum, _raise_interrupted)
    try:
        counts, failed = execute(planned, args.trainer, args.jobs, args.threads, args.extra, out=out)
    except KeyboardInterrupt as e:
        signum = e.signum if isinstance(e, Interrupted) else signal.SIGINT
        if signum == signal.SIGUSR1 and os.environ.get(SLURM_SIGNALS_RUNS) == "1":
            # SLURM's time-limit warning: the run has written its final
            # checkpoint; the array task requeues itself, so that a run
            # longer than the partition's limit goes on in the next
            # allocation from that checkpoint.
            requeue_after_time_limit(planned, out)
            return 128 + signum
        print("run_experiments: interrupted (%s) after %s; run again to resume" % (
            signal.Signals(signum).name, fmt_seconds(time.time() - t0)), file=out, flush=True)
        return 128 + signum
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    print("run_experiments: %d runs in %s: %d finished, %d skipped, %d failed" % (
        len(planned), fmt_seconds(time.time() - t0), counts["finished"], counts["skipped"], counts["failed"]),
        file=out, flush=True)
    for p, why in failed:
        print("  failed: %s: %s (%s)" % (run_name(p.spec), why, os.path.join(p.spec.dir, "log.txt")), file=out)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""The experiment driver's sweeps on SLURM: one sbatch script, a job array
with one array task per run (run_experiments.py --slurm).

Each array task runs the driver itself for its one run (--jobs 1, one
learner thread per CPU SLURM gives it), in the run's folder on the shared
filesystem, so that an array task does what a local sweep does for that
run: a finished run (DONE) is skipped, an interrupted one resumes from its
newest checkpoint, a new one starts. The script asks SLURM for SIGUSR1
before the time limit (--signal=B:USR1@SECONDS, to the batch shell: the
driver) and is requeueable (--requeue): the driver passes the warning on to
opac_train as its one SIGTERM; a requeue, a preemption or scancel sends
SIGTERM to every process of the job, opac_train included, and the driver
then only waits. Either way opac_train writes its final checkpoint and the
requeued array task resumes from it.

Files, under <out>/.slurm/:
  sweep-<stamp>.sbatch    the script submitted
  <jobid>.json            the sweep: {"job": id, "runs": [run folder, ...]}
                          (array index i runs runs[i])
  <jobid>_<index>.out     each array task's stdout and stderr (appended over
                          requeues); each run's own log stays its log.txt
and in each run folder, slurm.json: {"job": id, "index": i} of the array
task that runs it.
"""
import json
import os
import shlex
import subprocess
import time

SLURM_DIR = ".slurm"
SIGNAL_SECONDS = 300  # the warning this long before the time limit: enough for a final checkpoint with its buffer


def sweep_dir(out):
    return os.path.join(out, SLURM_DIR)


def quote_all(args):
    return " ".join(shlex.quote(str(a)) for a in args)


def sbatch_script(runs, driver, trainer, out, extra, options):
    """The sbatch script of a sweep (a string). runs = [RunSpec] (the array,
    in order); driver = path of run_experiments.py; options: dict with
    parallel (the array's %K), cpus_per_task, mem, time, partition, account,
    signal_seconds, sbatch_lines (other "#SBATCH ..." options, as given),
    python (the interpreter of the driver)."""
    if not runs:
        raise ValueError("no run to submit")
    logs = os.path.join(os.path.abspath(out), SLURM_DIR)
    lines = ["#!/bin/bash",
             "# opac sweep: %d run(s), one array task each (scripts/sweep_slurm.py)." % len(runs),
             "#SBATCH --job-name=opac-sweep",
             "#SBATCH --array=0-%d%%%d" % (len(runs) - 1, max(1, min(options["parallel"], len(runs)))),
             "#SBATCH --cpus-per-task=%d" % options["cpus_per_task"],
             "#SBATCH --mem=%s" % options["mem"],
             "#SBATCH --time=%s" % options["time"]]
    if options.get("partition"):
        lines.append("#SBATCH --partition=%s" % options["partition"])
    if options.get("account"):
        lines.append("#SBATCH --account=%s" % options["account"])
    lines += ["#SBATCH --signal=B:USR1@%d" % options["signal_seconds"],
              "#SBATCH --requeue",
              "#SBATCH --open-mode=append",
              "#SBATCH --output=%s/%%A_%%a.out" % logs]
    for extra_line in options.get("sbatch_lines") or []:
        lines.append("#SBATCH %s" % extra_line)
    lines += ["set -euo pipefail",
              "# One line per array task: task, preset, seed, total steps.",
              "RUNS=("]
    lines += ["  %s" % shlex.quote("%s %s %d %d" % (r.task, r.preset, r.seed, r.steps)) for r in runs]
    lines += [")",
              'read -r TASK PRESET SEED STEPS <<< "${RUNS[$SLURM_ARRAY_TASK_ID]}"',
              "OUT=%s" % shlex.quote(os.path.abspath(out)),
              'RUN="$OUT/$TASK/$PRESET/seed$SEED"',
              'mkdir -p "$RUN"',
              "# Which array task runs this folder, for run_experiments.py --status.",
              'printf \'{"job": "%s", "index": %s}\\n\' "$SLURM_ARRAY_JOB_ID" "$SLURM_ARRAY_TASK_ID" > "$RUN/slurm.json"',
              "echo \"opac sweep: array task $SLURM_ARRAY_TASK_ID of job $SLURM_ARRAY_JOB_ID (restart "
              "${SLURM_RESTART_COUNT:-0}): $TASK/$PRESET/seed$SEED on $(hostname), "
              "${SLURM_CPUS_PER_TASK:-1} CPU(s)\"",
              "# The driver (not exec'd opac_train) takes SLURM's time-limit warning (SIGUSR1) and passes it on",
              "# to the run as a SIGTERM; SLURM's own SIGTERM (requeue, preemption) reaches the run directly. The",
              "# run writes its final checkpoint, a requeued task resumes from it; a finished run is skipped.",
              "export OPAC_SWEEP_SLURM=1",
              "exec %s %s --tasks \"$TASK\" --presets \"$PRESET\" --seeds \"$SEED\" --steps \"$STEPS\" --jobs 1 "
              "--threads \"${SLURM_CPUS_PER_TASK:-1}\" --out \"$OUT\" --trainer %s%s" % (
                  shlex.quote(options.get("python", "/usr/bin/python3")), shlex.quote(os.path.abspath(driver)),
                  shlex.quote(os.path.abspath(trainer)), (" -- " + quote_all(extra)) if extra else "")]
    return "\n".join(lines) + "\n"


def submit(script, runs, out, sbatch="sbatch"):
    """Writes the script under <out>/.slurm/, submits it, records the sweep;
    returns (job id, script path). Raises RuntimeError with sbatch's words
    when it refuses."""
    d = sweep_dir(out)
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "sweep-%s-%d.sbatch" % (time.strftime("%Y%m%d-%H%M%S"), os.getpid()))
    with open(path, "w") as f:
        f.write(script)
    try:
        proc = subprocess.run([sbatch, "--parsable", path], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              timeout=120)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise RuntimeError("cannot run %s: %s" % (sbatch, e))
    if proc.returncode != 0:
        raise RuntimeError("sbatch refused %s: %s" % (path, proc.stderr.decode(errors="replace").strip()))
    job = proc.stdout.decode().strip().split(";")[0]
    if not job.isdigit():
        raise RuntimeError("sbatch printed no job id: %r" % proc.stdout.decode())
    record = {"job": job, "script": path, "runs": [os.path.abspath(r.dir) for r in runs]}
    with open(os.path.join(d, "%s.json" % job), "w") as f:
        json.dump(record, f, indent=1)
    return job, path


def queue_states(squeue="squeue"):
    """{(job, index): SLURM state} of the array tasks SLURM still knows
    (pending, running, ...); None when squeue cannot be asked."""
    try:
        proc = subprocess.run([squeue, "-h", "-r", "-o", "%F %K %T"], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if proc.returncode != 0:
        return None
    states = {}
    for line in proc.stdout.decode().splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1].isdigit():
            states[(parts[0], int(parts[1]))] = parts[2]
    return states


def run_slurm_task(run_folder):
    """(job, index) of the array task recorded in a run folder, or None."""
    try:
        with open(os.path.join(run_folder, "slurm.json")) as f:
            d = json.load(f)
        return str(d["job"]), int(d["index"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def submitted_tasks(out):
    """{run folder: (job, index)} of every sweep submitted under `out`, the
    newest submission of a folder winning."""
    d = sweep_dir(out)
    found = {}
    if not os.path.isdir(d):
        return found
    records = []
    for name in os.listdir(d):
        if name.endswith(".json"):
            try:
                with open(os.path.join(d, name)) as f:
                    records.append(json.load(f))
            except (OSError, ValueError):
                continue
    for record in sorted(records, key=lambda r: int(r.get("job", 0))):
        for i, folder in enumerate(record.get("runs", [])):
            found[os.path.abspath(folder)] = (str(record["job"]), i)
    return found

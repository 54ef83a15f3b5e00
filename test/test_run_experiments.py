#!/usr/bin/python3
"""Tests of scripts/run_experiments.py: the planning (which runs to start,
skip, resume or extend) on temp folders with fake DONE and checkpoint files,
the command lines, the log trimming before a resume, the arguments, and the
scheduler driving a fake trainer (a few-line script; no real training).
Plain unittest (catkin_add_nosetests runs it)."""
import contextlib
import io
import os
import shutil
import stat
import json
import subprocess
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True  # leave no __pycache__ in scripts/
SCRIPTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scripts")
sys.path.insert(0, SCRIPTS)

import run_experiments as rx  # noqa: E402


# The fake trainer's checkpoints: JSON that its --describe prints back (the
# driver reads checkpoints only through `<trainer> --describe`; the real
# opac_train's format is tested in RealTrainerDescribeTest).
FAKE_DESCRIBER = r'''#!/usr/bin/python3
import json, sys
if sys.argv[1:2] == ["--describe"]:
    try:
        d = json.load(open(sys.argv[2]))
        assert isinstance(d.get("step"), int)
    except Exception:
        print("opac_train: error: '%s' is not an opac checkpoint" % sys.argv[2], file=sys.stderr)
        sys.exit(1)
    print(json.dumps(d))
    sys.exit(0)
'''


def checkpoint_bytes(step, task="hopper", preset="sac"):
    """A checkpoint as the fake trainer writes and describes it."""
    return json.dumps({"task": task, "preset": preset, "step": step}).encode()


def write_describer(directory):
    path = os.path.join(directory, "describe_only")
    with open(path, "w") as f:
        f.write(FAKE_DESCRIBER + "sys.exit(2)\n")
    os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR)
    return path


def make_run(directory, done=None, checkpoint=None, logs=False, raw_checkpoint=None, raw_done=None):
    os.makedirs(directory, exist_ok=True)
    if done is not None or raw_done is not None:
        with open(os.path.join(directory, "DONE"), "w") as f:
            f.write(raw_done if raw_done is not None else "%d\n" % done)
    if checkpoint is not None or raw_checkpoint is not None:
        with open(os.path.join(directory, "checkpoint.bin"), "wb") as f:
            f.write(raw_checkpoint if raw_checkpoint is not None else checkpoint_bytes(checkpoint))
    if logs:
        with open(os.path.join(directory, "eval.csv"), "w") as f:
            f.write("step,mean,std,min,max,wall_s\n1000,1,0,1,1,1\n")


class TempDirTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="test_run_experiments_")
        self.out = os.path.join(self.tmp, "runs")
        self.describer = write_describer(self.tmp)

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def run_path(self, task="hopper", preset="sac", seed=0):
        return rx.run_dir(self.out, task, preset, seed)


class CheckpointTest(TempDirTest):
    def test_reads_the_step(self):
        make_run(self.tmp, checkpoint=123456)
        self.assertEqual(rx.checkpoint_step(os.path.join(self.tmp, "checkpoint.bin"), self.describer), 123456)

    def test_refuses_damaged_files(self):
        good = checkpoint_bytes(5000)
        path = os.path.join(self.tmp, "checkpoint.bin")
        for bad in (b"", b"not a checkpoint at all", good[:-10]):
            with open(path, "wb") as f:
                f.write(bad)
            with self.assertRaisesRegex(ValueError, "is not an opac checkpoint"):
                rx.checkpoint_step(path, self.describer)
        with self.assertRaisesRegex(ValueError, "cannot run"):
            rx.checkpoint_step(path, os.path.join(self.tmp, "no_such_trainer"))


class DecideTest(TempDirTest):
    def decide(self, steps=3000, **files):
        make_run(self.tmp, **files)
        return rx.decide(rx.inspect_run(self.tmp, self.describer), steps)

    def test_no_folder_starts(self):
        action, reason = rx.decide(rx.inspect_run(os.path.join(self.tmp, "absent"), self.describer), 3000)
        self.assertEqual(action, rx.START)
        self.assertEqual(reason, "new run (3000 steps)")

    def test_done_with_the_steps_is_skipped(self):
        self.assertEqual(self.decide(done=3000, checkpoint=3000)[0], rx.SKIP)

    def test_done_with_more_steps_is_skipped(self):
        action, reason = self.decide(done=5000, checkpoint=5000)
        self.assertEqual(action, rx.SKIP)
        self.assertIn("more than the 3000", reason)

    def test_done_with_fewer_steps_is_extended(self):
        action, reason = self.decide(done=2000, checkpoint=2000)
        self.assertEqual(action, rx.EXTEND)
        self.assertIn("from its checkpoint (step 2000) to 3000", reason)

    def test_done_with_fewer_steps_and_no_checkpoint_is_an_error(self):
        action, reason = self.decide(done=2000)
        self.assertEqual(action, rx.ERROR)
        self.assertIn("no checkpoint.bin", reason)

    def test_interrupted_with_a_checkpoint_resumes(self):
        action, reason = self.decide(checkpoint=1000, logs=True)
        self.assertEqual(action, rx.RESUME)
        self.assertIn("at step 1000", reason)

    def test_unreadable_done_with_a_checkpoint_resumes(self):
        self.assertEqual(self.decide(raw_done="", checkpoint=3000)[0], rx.RESUME)

    def test_interrupted_before_a_checkpoint_starts_afresh(self):
        action, reason = self.decide(logs=True)
        self.assertEqual(action, rx.START)
        self.assertIn("before its first checkpoint", reason)

    def test_damaged_checkpoint_is_an_error(self):
        action, reason = self.decide(raw_checkpoint=b"garbage", logs=True)
        self.assertEqual(action, rx.ERROR)
        self.assertIn("checkpoint.bin unreadable", reason)

    def test_decide_is_pure(self):
        state = rx.RunState(exists=True, done_steps=None, done_error=None, checkpoint_step=500,
                            checkpoint_error=None, has_logs=True)
        self.assertEqual(rx.decide(state, 3000)[0], rx.RESUME)
        self.assertEqual(rx.decide(state._replace(done_steps=3000), 3000)[0], rx.SKIP)
        self.assertEqual(rx.decide(state._replace(done_steps=500), 3000)[0], rx.EXTEND)


class PlanTest(TempDirTest):
    def test_plan_over_a_tree(self):
        make_run(self.run_path(seed=0), done=3000, checkpoint=3000, logs=True)   # skip
        make_run(self.run_path(seed=1), checkpoint=1000, logs=True)              # resume
        make_run(self.run_path(seed=2), done=2000, checkpoint=2000, logs=True)   # extend
        make_run(self.run_path(preset="td3", seed=0), logs=True)                 # restart
        before = sorted(os.walk(self.out))
        planned = rx.plan_runs(self.out, ["hopper"], ["sac", "td3"], [0, 1, 2], 3000, self.describer)
        self.assertEqual(sorted(os.walk(self.out)), before)  # planning changes nothing
        got = [(p.spec.preset, p.spec.seed, p.action) for p in planned]
        self.assertEqual(got, [("sac", 0, rx.SKIP), ("sac", 1, rx.RESUME), ("sac", 2, rx.EXTEND),
                               ("td3", 0, rx.START), ("td3", 1, rx.START), ("td3", 2, rx.START)])
        self.assertEqual(planned[1].spec.dir, os.path.join(self.out, "hopper", "sac", "seed1"))

    def test_default_steps_are_the_paper_budgets(self):
        specs = rx.run_specs(self.out, ["hopper", "humanoid", "ant"], ["sac"], [0])
        self.assertEqual([s.steps for s in specs], [1000000, 10000000, 3000000])
        with self.assertRaises(ValueError):
            rx.run_specs(self.out, ["no_such_task"], ["sac"], [0])
        self.assertEqual(len(rx.run_specs(self.out, rx.DEFAULT_TASKS, rx.DEFAULT_PRESETS, rx.DEFAULT_SEEDS)),
                         6 * 4 * 5)

    def test_commands(self):
        start, resume = rx.plan([
            (rx.RunSpec("hopper", "sac", 0, 3000, "/r/a"), rx.inspect_run(os.path.join(self.tmp, "absent"), self.describer)),
            (rx.RunSpec("hopper", "td3", 5, 9000, "/r/b"),
             rx.RunState(True, None, None, 1000, None, True)),
        ])
        self.assertEqual(rx.build_command("/bin/t", start, 1, ["--eval-episodes", "2"]),
                         ["/bin/t", "--task", "hopper", "--preset", "sac", "--seed", "0", "--steps", "3000",
                          "--output", "/r/a", "--threads", "1", "--eval-episodes", "2"])
        self.assertEqual(rx.build_command("/bin/t", resume, 2, [])[-4:],
                         ["--threads", "2", "--resume", "/r/b/checkpoint.bin"])


class PrepareTest(TempDirTest):
    def test_trim_csv(self):
        path = os.path.join(self.tmp, "eval.csv")
        with open(path, "w") as f:
            f.write("step,mean\n1000,1\n2000,2\n3000,3\n2500,x\n4000,4")
        self.assertEqual(rx.trim_csv(path, 2000), 3)
        with open(path) as f:
            self.assertEqual(f.read(), "step,mean\n1000,1\n2000,2\n")
        self.assertEqual(rx.trim_csv(path, 2000), 0)
        self.assertEqual(rx.trim_csv(os.path.join(self.tmp, "absent.csv"), 0), 0)

    def test_resume_drops_rows_after_the_checkpoint(self):
        d = self.run_path()
        make_run(d, checkpoint=1000, logs=True)
        with open(os.path.join(d, "eval.csv"), "a") as f:
            f.write("2000,2,0,2,2,2\n")
        (planned,) = rx.plan_runs(self.out, ["hopper"], ["sac"], [0], 3000, self.describer)
        note = rx.prepare(planned)
        self.assertIn("1 row(s) after step 1000 dropped from eval.csv", note)
        with open(os.path.join(d, "eval.csv")) as f:
            self.assertEqual(f.read().splitlines()[-1], "1000,1,0,1,1,1")

    def test_trim_csv_drops_a_cut_last_line(self):
        path = os.path.join(self.tmp, "values.csv")
        with open(path, "w") as f:
            f.write("step,estimate\n1000,1\n2000,2.5")  # the run stopped while writing step 2000's row
        self.assertEqual(rx.trim_csv(path, 5000), 1)
        with open(path) as f:
            self.assertEqual(f.read(), "step,estimate\n1000,1\n")
        with open(path, "w") as f:
            f.write("step,estimate")  # a header alone is left alone
        self.assertEqual(rx.trim_csv(path, 5000), 0)

    def test_resume_drops_values_rows_after_the_checkpoint(self):
        d = self.run_path()
        make_run(d, checkpoint=1000, logs=True)
        with open(os.path.join(d, "values.csv"), "w") as f:
            f.write("step,estimate,return,bias,critic_std,alpha,entropy\n"
                    "1000,5,4,1,0.5,0.2,-3\n2000,nan,nan,nan,nan,0.1,nan\n3000,6,4,2,0.5,0.1,-3\n")
        (planned,) = rx.plan_runs(self.out, ["hopper"], ["sac"], [0], 3000, self.describer)
        note = rx.prepare(planned)
        self.assertIn("2 row(s) after step 1000 dropped from values.csv", note)
        self.assertNotIn("eval.csv", note)  # its one row is at the checkpoint's step
        with open(os.path.join(d, "values.csv")) as f:
            self.assertEqual(f.read().splitlines(), ["step,estimate,return,bias,critic_std,alpha,entropy",
                                                     "1000,5,4,1,0.5,0.2,-3"])

    def test_restart_moves_old_values(self):
        d = self.run_path()
        os.makedirs(d)
        with open(os.path.join(d, "values.csv"), "w") as f:
            f.write("step,estimate,return,bias,critic_std,alpha,entropy\n1000,5,4,1,0.5,0.2,-3\n")
        (planned,) = rx.plan_runs(self.out, ["hopper"], ["sac"], [0], 3000, self.describer)
        self.assertEqual(planned.action, rx.START)
        self.assertIn("before its first checkpoint", planned.reason)
        self.assertIn("values.csv moved to values.csv.old", rx.prepare(planned))
        self.assertFalse(os.path.exists(os.path.join(d, "values.csv")))
        self.assertTrue(os.path.exists(os.path.join(d, "values.csv.old")))

    def test_restart_moves_old_logs_and_extend_removes_done(self):
        make_run(self.run_path(seed=0), logs=True)
        make_run(self.run_path(seed=1), done=1000, checkpoint=1000)
        restart, extend = rx.plan_runs(self.out, ["hopper"], ["sac"], [0, 1], 3000, self.describer)
        rx.prepare(restart)
        self.assertFalse(os.path.exists(os.path.join(restart.spec.dir, "eval.csv")))
        self.assertTrue(os.path.exists(os.path.join(restart.spec.dir, "eval.csv.old")))
        rx.prepare(extend)
        self.assertFalse(os.path.exists(os.path.join(extend.spec.dir, "DONE")))
        self.assertTrue(os.path.exists(os.path.join(extend.spec.dir, "checkpoint.bin")))


class ArgsTest(unittest.TestCase):
    def test_defaults(self):
        a = rx.parse_args(["--jobs", "2"])
        self.assertEqual(a.tasks, rx.DEFAULT_TASKS)
        self.assertEqual(a.presets, ["opac_mean", "opac_median", "sac", "td3"])
        self.assertEqual(a.seeds, [0, 200, 872, 2359, 6574])
        self.assertEqual(a.threads, 1)
        self.assertEqual(a.extra, [])
        self.assertIsNone(a.steps)
        self.assertEqual(rx.parse_args(["--jobs", "1"]).threads, 2)
        self.assertEqual(rx.parse_args(["--jobs", "3", "--threads", "2"]).threads, 2)

    def test_unknown_tasks_and_presets_are_refused_before_anything_starts(self):
        for args, word in ((["--tasks", "hopper", "halfcheetah"], "unknown task 'halfcheetah'"),
                           (["--presets", "opac", "sac"], "unknown preset 'opac'")):
            err = io.StringIO()
            with contextlib.redirect_stderr(err), self.assertRaises(SystemExit) as exit_:
                rx.parse_args(args)
            self.assertEqual(exit_.exception.code, 2)
            self.assertIn(word, err.getvalue())
            self.assertIn("half_cheetah" if "task" in word else "opac_mean", err.getvalue())  # the known names

    def test_pass_through(self):
        a = rx.parse_args(["--seeds", "0", "1", "--", "--random-steps", "500", "--eval-episodes", "2"])
        self.assertEqual(a.seeds, [0, 1])
        self.assertEqual(a.extra, ["--random-steps", "500", "--eval-episodes", "2"])
        with contextlib.redirect_stderr(io.StringIO()):
            for bad in (["--", "--steps", "5"], ["--", "--resume=x"], ["--jobs", "0"]):
                with self.assertRaises(SystemExit):
                    rx.parse_args(bad)


FAKE_TRAINER = FAKE_DESCRIBER + r'''
# Fake opac_train: writes eval.csv, a checkpoint and DONE; seed 13 fails,
# seed 99 runs for a minute. Logs its calls and start/end times next to the runs tree.
import os, time
a = dict(zip(sys.argv[1::2], sys.argv[2::2]))
out, steps, seed = a["--output"], int(a["--steps"]), int(a["--seed"])
top = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(out))))
with open(os.path.join(top, "calls"), "a") as f:
    f.write("start %s %s %s\n" % (a["--task"], seed, "--resume" in a))
with open(os.path.join(top, "times"), "a") as f:
    f.write("%r 1\n" % time.time())
if seed == 99:
    import signal
    def on_signal(signum, frame):
        # As opac_train: the first SIGINT or SIGTERM writes the final
        # checkpoint and exits 0; a second one gives up at once.
        with open(os.path.join(out, "signals"), "a") as f:
            f.write("%d\n" % signum)
        if getattr(on_signal, "seen", False):
            os._exit(3)
        on_signal.seen = True
        time.sleep(0.5)
        sys.exit(0)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    open(os.path.join(out, "pid"), "w").write(str(os.getpid()))
    time.sleep(60)
time.sleep(0.3)
with open(os.path.join(top, "times"), "a") as f:
    f.write("%r -1\n" % time.time())
print("fake trainer", " ".join(sys.argv[1:]))
if seed == 13:
    print("opac_train: error: something broke", file=sys.stderr)
    sys.exit(1)
with open(os.path.join(out, "eval.csv"), "a") as f:
    f.write("%d,1,0,1,1,1\n" % steps)
json.dump({"task": "t", "preset": "p", "step": steps}, open(os.path.join(out, "checkpoint.bin"), "w"))
open(os.path.join(out, "DONE"), "w").write("%d\n" % steps)
'''


class ExecuteTest(TempDirTest):
    def setUp(self):
        super().setUp()
        self.trainer = os.path.join(self.tmp, "fake_train")
        with open(self.trainer, "w") as f:
            f.write(FAKE_TRAINER)
        os.chmod(self.trainer, os.stat(self.trainer).st_mode | stat.S_IXUSR)

    def main(self, *args):
        out = io.StringIO()
        with contextlib.redirect_stderr(io.StringIO()):
            rc = rx.main(["--tasks", "hopper", "--presets", "sac", "--out", self.out, "--trainer", self.trainer,
                          "--jobs", "2", "--steps", "3000"] + list(args), out=out)
        return rc, out.getvalue()

    def calls(self):
        with open(os.path.join(self.tmp, "calls")) as f:
            return f.read().splitlines()

    def test_runs_then_skips_then_extends(self):
        rc, text = self.main("--seeds", "0", "1", "2", "--", "--eval-episodes", "2")
        self.assertEqual(rc, 0, text)
        self.assertEqual(text.count(" start "), 3)
        self.assertEqual(text.count(" finished "), 3)
        self.assertIn("3 runs in", text)
        self.assertIn("3 finished, 0 skipped, 0 failed", text)
        with open(os.path.join(self.run_path(seed=1), "log.txt")) as f:
            log = f.read()
        self.assertIn("--eval-episodes 2", log)
        self.assertIn("=== exit status 0", log)
        rc, text = self.main("--seeds", "0", "1", "2")
        self.assertEqual(rc, 0)
        self.assertIn("0 finished, 3 skipped, 0 failed", text)
        self.assertEqual(len(self.calls()), 3)
        rc, text = self.main("--seeds", "0", "--steps", "6000")
        self.assertEqual(rc, 0, text)
        self.assertIn(" extend ", text)
        self.assertEqual(self.calls()[-1], "start hopper 0 True")
        with open(os.path.join(self.run_path(seed=0), "DONE")) as f:
            self.assertEqual(f.read().strip(), "6000")

    def test_at_most_jobs_runs_at_once(self):
        rc, text = self.main("--seeds", "0", "1", "2", "3", "4")
        self.assertEqual(rc, 0, text)
        with open(os.path.join(self.tmp, "times")) as f:
            events = sorted((float(t), int(d)) for t, d in (line.split() for line in f))
        running, most = 0, 0
        for _, d in events:
            running += d
            most = max(most, running)
        self.assertEqual(len(events), 10)
        self.assertLessEqual(most, 2)

    def test_a_failed_run_fails_the_whole(self):
        rc, text = self.main("--seeds", "0", "13")
        self.assertEqual(rc, 1)
        self.assertIn("1 finished, 0 skipped, 1 failed", text)
        self.assertIn("FAILED   hopper/sac/seed13: exit status 1", text)
        self.assertIn("opac_train: error: something broke", text)

    def test_sigterm_stops_the_runs(self):
        import signal
        import subprocess
        import time
        cmd = [sys.executable, os.path.join(SCRIPTS, "run_experiments.py"), "--tasks", "hopper", "--presets", "sac",
               "--seeds", "99", "--steps", "3000", "--out", self.out, "--trainer", self.trainer]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True,
                                env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"))
        pid_file = os.path.join(self.run_path(seed=99), "pid")
        deadline = time.time() + 20
        while not os.path.exists(pid_file) and time.time() < deadline:
            time.sleep(0.05)
        time.sleep(0.1)
        with open(pid_file) as f:
            child = int(f.read())
        proc.send_signal(signal.SIGTERM)
        text, _ = proc.communicate(timeout=30)
        self.assertEqual(proc.returncode, 128 + signal.SIGTERM, text)
        self.assertIn("stopped  hopper/sac/seed99", text)
        self.assertIn("interrupted (SIGTERM)", text)
        with self.assertRaises(ProcessLookupError):  # the trainer was stopped and reaped
            os.kill(child, 0)

    def test_ctrl_c_reaches_each_run_once(self):
        # A Ctrl-C at a terminal is a SIGINT to the whole foreground process
        # group: the driver's, here a session of its own. As in a terminal's
        # foreground, SIGINT is not ignored (a test run in the background, as
        # CI may be, inherits it ignored, and Python then keeps ignoring it).
        import signal
        import subprocess
        import time
        cmd = [sys.executable, os.path.join(SCRIPTS, "run_experiments.py"), "--tasks", "hopper", "--presets", "sac",
               "--seeds", "99", "--steps", "3000", "--out", self.out, "--trainer", self.trainer]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True,
                                env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"), start_new_session=True,
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        pid_file = os.path.join(self.run_path(seed=99), "pid")
        deadline = time.time() + 20
        while not os.path.exists(pid_file) and time.time() < deadline:
            time.sleep(0.05)
        time.sleep(0.1)
        os.killpg(proc.pid, signal.SIGINT)
        text, _ = proc.communicate(timeout=30)
        self.assertEqual(proc.returncode, 128 + signal.SIGINT, text)
        self.assertIn("stopped  hopper/sac/seed99", text)
        with open(os.path.join(self.run_path(seed=99), "signals")) as f:
            self.assertEqual(f.read().split(), [str(int(signal.SIGTERM))])  # one signal: its final checkpoint
        with open(os.path.join(self.run_path(seed=99), "log.txt")) as f:
            self.assertIn("=== interrupted", f.read())

    def test_dry_run_starts_nothing(self):
        rc, text = self.main("--seeds", "0", "1", "--dry-run")
        self.assertEqual(rc, 0)
        self.assertIn("2 start", text)
        self.assertFalse(os.path.exists(self.out))

    def test_missing_trainer(self):
        with contextlib.redirect_stderr(io.StringIO()):
            rc = rx.main(["--tasks", "hopper", "--presets", "sac", "--seeds", "0", "--out", self.out,
                          "--trainer", os.path.join(self.tmp, "absent")], out=io.StringIO())
        self.assertEqual(rc, 2)


class StatusTest(TempDirTest):
    """--status from what a run folder holds (no SLURM here)."""

    def status(self, queue=None, submitted=None, steps=3000):
        spec = rx.RunSpec("hopper", "sac", 0, steps, self.run_path())
        return rx.run_status(spec, queue or {}, submitted or {})

    def write_log(self, *marks):
        os.makedirs(self.run_path(), exist_ok=True)
        with open(os.path.join(self.run_path(), "log.txt"), "w") as f:
            f.write("".join(m + "\n" for m in marks))

    def test_states_from_the_log_and_done(self):
        self.assertEqual(self.status()["state"], "not started")
        self.write_log("=== 2026-12-16 09:00:00 start: new run (3000 steps)", "=== /x/opac_train --task hopper")
        self.assertEqual(self.status()["state"], "running")
        self.write_log("=== 2026-12-16 09:00:00 start: new run (3000 steps)", "=== /x/opac_train", "=== interrupted")
        self.assertEqual(self.status()["state"], "stopped")
        self.write_log("=== 2026-12-16 09:00:00 resume: interrupted", "=== /x/opac_train", "=== exit status 1 after 3s")
        self.assertEqual(self.status()["state"], "failed")
        make_run(self.run_path(), done=3000, logs=True)
        st = self.status()
        self.assertEqual((st["state"], st["step"], st["eval"]), ("done", 3000, (1000, 1.0)))
        self.assertEqual(self.status(steps=6000)["state"], "done at 3000 of 6000 steps")

    def test_slurm_states(self):
        self.write_log("=== 2026-12-16 09:00:00 start: new run (3000 steps)", "=== /x/opac_train")
        submitted = {os.path.abspath(self.run_path()): ("41", 2)}
        self.assertEqual(self.status({("41", 2): "PENDING"}, submitted)["state"], "queued")
        self.assertEqual(self.status({("41", 2): "RUNNING"}, submitted)["state"], "running")
        st = self.status({}, submitted)  # SLURM no longer has it, and it is not done
        self.assertEqual((st["state"], st["slurm"]), ("failed", ("41", 2)))
        self.assertIn("SLURM job 41 array index 2", rx.format_status(st))


class SbatchScriptTest(TempDirTest):
    def test_the_script_carries_every_option(self):
        import sweep_slurm
        runs = [rx.RunSpec("hopper", "sac", s, 3000, self.run_path(seed=s)) for s in (0, 1, 2)]
        text = sweep_slurm.sbatch_script(runs, "/r/scripts/run_experiments.py", "/r/opac_train", self.out,
                                         ["--set", "precision=bf16"],
                                         {"parallel": 2, "cpus_per_task": 4, "mem": "1G", "time": "01:00:00",
                                          "partition": "cpu", "account": "lab", "signal_seconds": 120,
                                          "sbatch_lines": ["--qos=low"]})
        for line in ("#SBATCH --array=0-2%2", "#SBATCH --cpus-per-task=4", "#SBATCH --mem=1G",
                     "#SBATCH --time=01:00:00", "#SBATCH --partition=cpu", "#SBATCH --account=lab",
                     "#SBATCH --signal=B:USR1@120", "export OPAC_SWEEP_SLURM=1", "#SBATCH --requeue", "#SBATCH --qos=low",
                     "  'hopper sac 2 3000'", '--threads "${SLURM_CPUS_PER_TASK:-1}"', "-- --set precision=bf16"):
            self.assertIn(line, text)
        with self.assertRaises(ValueError):
            sweep_slurm.sbatch_script([], "d", "t", self.out, [], {})

    def test_dry_run_prints_the_script_and_submits_nothing(self):
        out = io.StringIO()
        with contextlib.redirect_stderr(io.StringIO()):
            rc = rx.main(["--slurm", "--dry-run", "--tasks", "hopper", "--presets", "sac", "--seeds", "0", "1",
                          "--steps", "3000", "--out", self.out, "--trainer", self.describer,
                          "--sbatch", os.path.join(self.tmp, "no_sbatch")], out=out)
        self.assertEqual(rc, 0)
        self.assertIn("#SBATCH --array=0-1%2", out.getvalue())
        self.assertFalse(os.path.exists(os.path.join(self.out, ".slurm")))


class RealTrainerDescribeTest(TempDirTest):
    """The driver reads a real checkpoint through the real opac_train."""

    def test_the_step_and_state_of_a_real_checkpoint(self):
        self.assertTrue(os.access(rx.DEFAULT_TRAINER, os.X_OK), "%s is not built" % rx.DEFAULT_TRAINER)
        run = os.path.join(self.tmp, "run")
        subprocess.run([rx.DEFAULT_TRAINER, "--task", "inverted_pendulum", "--steps", "400", "--random-steps", "100",
                        "--eval-interval", "200", "--eval-episodes", "2", "--value-episodes", "0", "--threads", "1",
                        "--output", run, "--checkpoint-buffer", "--set", "hidden=8,8", "--set", "batch_size=8"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        path = os.path.join(run, "checkpoint.bin")
        self.assertEqual(rx.checkpoint_step(path), 400)
        d = rx.describe_checkpoint(path)
        self.assertEqual((d["task"], d["preset"], d["learner"]["hidden"]), ("inverted_pendulum", "opac_mean", "[8, 8]"))
        self.assertEqual([e["step"] for e in d["evaluations"]], [200, 400])
        self.assertEqual((d["replay_buffer"]["obs_dim"], d["replay_buffer"]["size"]), (4, 400))
        state = rx.inspect_run(run)
        self.assertEqual((state.done_steps, state.checkpoint_step), (400, 400))
        # A damaged copy is refused with the trainer's reason.
        with open(path, "rb") as f:
            data = bytearray(f.read())
        data[len(data) // 2] ^= 0xFF
        with open(path, "wb") as f:
            f.write(bytes(data))
        with self.assertRaisesRegex(ValueError, "checksum|corrupt|CRC"):
            rx.checkpoint_step(path)


if __name__ == "__main__":
    unittest.main()

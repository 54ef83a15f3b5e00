#!/usr/bin/python3
"""opac_train's options and --print-config --json, from the outside:

  - the JSON is the YAML's settings, key for key, every value typed;
  - each trainer setting is an option of its name with dashes, and
    --set takes it as trainer.NAME and as a bare NAME; --set learner.NAME
    and a bare learner NAME set the learner's;
  - a learner field the run sets itself (the seed, the sizes) is refused,
    so is an unknown field, naming the fields there are;
  - --list-presets names the presets --preset takes.

Plain unittest (catkin_add_nosetests runs it)."""
import json
import os
import subprocess
import sys
import unittest

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from built_binaries import binary  # noqa: E402

TRAIN = binary("opac_train")
TASK = ["--task", "inverted_pendulum", "--threads", "1"]


def run(*args):
    proc = subprocess.run([TRAIN, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    return proc.returncode, proc.stdout.decode(), proc.stderr.decode()


def printed(*args):
    rc, out, err = run(*TASK, *args, "--print-config", "--json")
    assert rc == 0, err
    return json.loads(out)


def yaml_sections(text):
    """{section: {key: value text}} of --print-config's YAML."""
    out, section = {}, None
    for line in text.splitlines():
        if not line.startswith(" "):
            section = out.setdefault(line.rstrip(":"), {})
        else:
            key, _, value = line.strip().partition(":")
            section[key] = value.strip()
    return out


class PrintConfigTest(unittest.TestCase):
    def test_the_json_holds_the_yamls_settings_typed(self):
        for preset in ("opac_mean", "sac", "td3"):
            rc, out, err = run(*TASK, "--preset", preset, "--print-config")
            self.assertEqual(rc, 0, err)
            yaml = yaml_sections(out)
            js = printed("--preset", preset)
            self.assertEqual(sorted(js), ["learner", "trainer"])
            for section in ("trainer", "learner"):
                self.assertEqual(sorted(js[section]), sorted(yaml[section]), section)
                for key, text in yaml[section].items():
                    value = js[section][key]
                    if isinstance(value, str):
                        self.assertEqual(value, text.strip('"'), key)
                    else:
                        self.assertEqual(value, json.loads(text), key)
            self.assertEqual(js["learner"]["preset"], preset)
        self.assertIsInstance(js["learner"]["hidden"], list)
        self.assertIsInstance(js["learner"]["actor_target"], bool)
        self.assertIsInstance(js["trainer"]["total_steps"], int)

    def test_json_needs_print_config(self):
        rc, _, err = run(*TASK, "--json")
        self.assertEqual(rc, 2)
        self.assertIn("--json goes with --print-config", err)


class OptionsTest(unittest.TestCase):
    def test_every_trainer_setting_is_an_option_and_a_set(self):
        base = printed()["trainer"]
        changed = {"total_steps": 1234, "random_steps": 77, "updates_per_step": 2, "eval_interval": 500,
                   "eval_episodes": 3, "value_episodes": 0, "value_horizon": 40, "checkpoint_interval": 700,
                   "checkpoint_replay_buffer": True, "checkpoint_keep": 5, "replay_capacity": 5000, "seed": 9,
                   "output_dir": "/tmp/x", "progress_interval_s": 2.5}
        self.assertEqual(sorted(changed), sorted(k for k in base if k != "task"))
        for key, value in changed.items():
            text = json.dumps(value) if not isinstance(value, str) else value
            for args in (["--" + key.replace("_", "-"), text], ["--set", "trainer.%s=%s" % (key, text)],
                         ["--set", "%s=%s" % (key, text)]):
                got = printed(*args)["trainer"]
                self.assertEqual(got[key], value, args)
                self.assertEqual({k: v for k, v in got.items() if k != key},
                                 {k: v for k, v in base.items() if k != key}, args)

    def test_the_short_forms(self):
        self.assertEqual(printed("--steps", "999")["trainer"]["total_steps"], 999)
        self.assertEqual(printed("--output", "/tmp/y")["trainer"]["output_dir"], "/tmp/y")
        self.assertTrue(printed("--checkpoint-buffer")["trainer"]["checkpoint_replay_buffer"])
        self.assertEqual(printed("--progress-interval", "7")["trainer"]["progress_interval_s"], 7)
        self.assertEqual(printed("--threads", "1")["learner"]["threads"], 1)

    def test_learner_fields_bare_and_qualified(self):
        self.assertEqual(printed("--set", "hidden=8,8")["learner"]["hidden"], [8, 8])
        self.assertEqual(printed("--set", "learner.batch_size=12")["learner"]["batch_size"], 12)
        # a bare seed is the run's: the learner's follows it
        both = printed("--set", "seed=4")
        self.assertEqual((both["trainer"]["seed"], both["learner"]["seed"]), (4, 4))

    def test_fields_a_run_sets_and_unknown_fields_are_refused(self):
        for field in ("learner.seed=3", "learner.obs_dim=3", "obs_dim=3", "trainer.task=hopper"):
            rc, out, err = run(*TASK, "--set", field, "--print-config")
            self.assertEqual(rc, 2, field)
            self.assertEqual(out, "")
            self.assertIn("a run sets it" if "task" not in field else "--task", err)
        rc, out, err = run(*TASK, "--set", "trainer.nope=1", "--print-config")
        self.assertNotEqual(rc, 0)
        self.assertIn("unknown field 'nope'", err)
        self.assertIn("updates_per_step", err)  # the known ones are named
        rc, _, err = run(*TASK, "--updates-per-step", "0", "--print-config")
        self.assertNotEqual(rc, 0)
        self.assertIn("updates_per_step", err)

    def test_list_presets_names_what_preset_takes(self):
        rc, out, err = run("--list-presets")
        self.assertEqual(rc, 0, err)
        presets = out.split()
        self.assertEqual(presets, ["opac_mean", "opac_median", "sac", "td3", "td7", "opac_sale"])
        for p in presets:
            self.assertEqual(printed("--preset", p)["learner"]["preset"], p)
        rc, _, err = run(*TASK, "--preset", "nope", "--print-config")
        self.assertNotEqual(rc, 0)
        self.assertIn("opac_mean, opac_median, sac, td3, td7, opac_sale", err)

    def test_help_lists_every_setting(self):
        rc, _, err = run("--help")
        self.assertEqual(rc, 2)
        js = printed()
        for section in ("trainer", "learner"):
            for key in js[section]:
                if key in ("preset", "obs_dim", "act_dim"):
                    continue
                self.assertIn("\n  %s" % key, err, key)


if __name__ == "__main__":
    unittest.main()

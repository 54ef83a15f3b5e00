"""The settings opac_train would run with, as it prints them
(`opac_train --print-config --json`): every trainer and learner setting,
typed. The one place the scripts learn a preset's settings, so that no copy
of a preset lives in Python.

  printed_config(*args)     {"trainer": {...}, "learner": {...}} for
                            opac_train's options `args`
  preset_learner(preset)    a preset's learner settings (Walker2d's sizes)
  typed_setting(text)       a config.yaml value as the JSON prints it
                            ("[256, 256]" -> [256, 256], "0.001" -> 0.001)

The binary is $OPAC_TRAIN, else the workspace's (.ws/devel/lib/opac/
opac_train, which ./opac setup builds).
"""
import functools
import json
import os
import subprocess

from reports.published import REPO_ROOT


def opac_train_binary():
    path = os.environ.get("OPAC_TRAIN") or os.path.join(REPO_ROOT, ".ws", "devel", "lib", "opac", "opac_train")
    if not os.access(path, os.X_OK):
        raise RuntimeError("%s is not built: ./opac setup builds it (or set OPAC_TRAIN)" % path)
    return path


@functools.lru_cache(maxsize=None)
def printed_config(*args):
    proc = subprocess.run([opac_train_binary(), *args, "--print-config", "--json"], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE)
    if proc.returncode != 0:
        raise RuntimeError("opac_train %s --print-config --json failed: %s"
                           % (" ".join(args), proc.stderr.decode(errors="replace").strip()))
    return json.loads(proc.stdout.decode())


def preset_learner(preset):
    return printed_config("--task", "walker2d", "--preset", preset, "--threads", "1")["learner"]


def typed_setting(text):
    """A config.yaml value as a typed value: numbers, booleans and lists as
    JSON reads them (config.yaml prints them so), anything else as text."""
    try:
        return json.loads(text)
    except ValueError:
        return text

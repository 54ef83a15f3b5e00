#!/usr/bin/env bash
# Compares each of our models with the Gym -v2 reference model of the same
# robot, loaded in the same MuJoCo: every physical figure (masses, inertias,
# joints, geoms, actuators, options) and the trajectories under one seeded
# random control sequence (max |qpos| and |qvel| differences at steps 1, 10,
# 100 and N). Exit status 0 when every model passes.
#
# usage: scripts/compare_models.sh REFERENCE_DIR [STEPS]
#   REFERENCE_DIR: a folder with Gym's -v2 MuJoCo models (walker2d.xml,
#   hopper.xml, half_cheetah.xml, ant.xml, humanoid.xml,
#   inverted_pendulum.xml), which we cannot ship: get them from the openai/gym
#   repository, gym/envs/mujoco/assets/ of a 0.x release (the -v2 tasks' files,
#   MIT licence). See docs/tasks.md.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
[[ $# -ge 1 ]] || { echo "usage: scripts/compare_models.sh REFERENCE_DIR [STEPS] (Gym's -v2 models: see docs/tasks.md)" >&2; exit 2; }
REF="$1"
STEPS="${2:-1000}"
TOOL="$ROOT/.ws/devel/lib/opac/opac_compare_models"
[[ -x "$TOOL" ]] || { echo "build first: ./opac setup" >&2; exit 1; }
[[ -d "$REF" ]] || { echo "no reference models in $REF" >&2; exit 1; }
status=0
for entry in walker2d:4 hopper:4 half_cheetah:5 ant:5 humanoid:5 inverted_pendulum:2; do
  model=${entry%%:*}
  skip=${entry##*:}
  echo "== $model (frame skip $skip, $STEPS control steps)"
  "$TOOL" "$ROOT/models/$model.xml" "$REF/$model.xml" --frame-skip "$skip" --steps "$STEPS" | grep -E "PASS|FAIL|max" || status=1
  [[ ${PIPESTATUS[0]} -eq 0 ]] || status=1
done
exit $status

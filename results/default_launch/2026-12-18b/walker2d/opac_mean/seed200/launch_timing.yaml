seed: 200
threshold: 3000
reached: true
step: 175000
mean: 3401.9
launch_s: 354.1
trainer_s: 351.6
step_budget: 300000
code_version: 96012d1-dirty
command: "roslaunch opac train_walker.launch seed:=200"
machine: "AMD EPYC, 2 cores"
date: 2026-12-18 14:03

seed: 6574
threshold: 3000
reached: true
step: 275000
mean: 3077.7
launch_s: 595.6
trainer_s: 593.7
step_budget: 300000
code_version: 96012d1-dirty
command: "roslaunch opac train_walker.launch seed:=6574"
machine: "AMD EPYC, 2 cores"
date: 2026-12-18 14:30

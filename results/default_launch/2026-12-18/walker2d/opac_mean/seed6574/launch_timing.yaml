seed: 6574
threshold: 3000
reached: true
step: 275000
mean: 3077.7
launch_s: 639.7
trainer_s: 637.7
step_budget: 300000
code_version: 710fa3e
command: "roslaunch opac train_walker.launch seed:=6574"
machine: "AMD EPYC, 2 cores"
date: 2026-12-18 12:06

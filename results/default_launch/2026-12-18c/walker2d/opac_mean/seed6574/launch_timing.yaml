seed: 6574
threshold: 3000
reached: true
step: 275000
mean: 3077.7
launch_s: 515.9
trainer_s: 514.1
step_budget: 300000
code_version: f922172
command: "roslaunch opac train_walker.launch seed:=6574"
machine: "AMD EPYC, 2 cores"
date: 2026-12-18 16:48

seed: 2359
threshold: 3000
reached: true
step: 300000
mean: 3004.6
launch_s: 526.3
trainer_s: 524.6
step_budget: 300000
code_version: f922172
command: "roslaunch opac train_walker.launch seed:=2359"
machine: "AMD EPYC, 2 cores"
date: 2026-12-18 16:40

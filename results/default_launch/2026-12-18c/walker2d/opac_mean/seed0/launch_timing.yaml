seed: 0
threshold: 3000
reached: true
step: 245000
mean: 3392.2
launch_s: 488.4
trainer_s: 486.8
step_budget: 300000
code_version: f922172
command: "roslaunch opac train_walker.launch seed:=0"
machine: "AMD EPYC, 2 cores"
date: 2026-12-18 16:16

seed: 0
threshold: 3000
reached: true
step: 245000
mean: 3392.2
launch_s: 467.2
trainer_s: 465.3
step_budget: 300000
code_version: 96012d1-dirty
command: "roslaunch opac train_walker.launch seed:=0"
machine: "AMD EPYC, 2 cores"
date: 2026-12-18 13:57

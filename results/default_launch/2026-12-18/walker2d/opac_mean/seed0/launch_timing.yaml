seed: 0
threshold: 3000
reached: true
step: 245000
mean: 3392.2
launch_s: 574.9
trainer_s: 573.1
step_budget: 300000
code_version: d27d21a
command: "roslaunch opac train_walker.launch seed:=0"
machine: "AMD EPYC, 2 cores"
date: 2026-12-18 11:29

seed: 872
threshold: 3000
reached: true
step: 275000
mean: 3046.9
launch_s: 535.8
trainer_s: 533.8
step_budget: 300000
code_version: f922172
command: "roslaunch opac train_walker.launch seed:=872"
machine: "AMD EPYC, 2 cores"
date: 2026-12-18 16:31

seed: 200
threshold: 3000
reached: true
step: 175000
mean: 3401.9
launch_s: 361.8
trainer_s: 360.1
step_budget: 300000
code_version: f922172
command: "roslaunch opac train_walker.launch seed:=200"
machine: "AMD EPYC, 2 cores"
date: 2026-12-18 16:22

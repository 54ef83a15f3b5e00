seed: 2359
algorithm: opac_sale
threshold: 3000
reached: true
step: 90000
mean: 3199.1
launch_s: 601.7
trainer_s: 599.8
step_budget: 300000
code_version: 206f80d-dirty
command: "roslaunch opac train_walker.launch seed:=2359 algorithm:=opac_sale"
machine: "AMD EPYC, 2 cores"
date: 2026-12-24 06:05

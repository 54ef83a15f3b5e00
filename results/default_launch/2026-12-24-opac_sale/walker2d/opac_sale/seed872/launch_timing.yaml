seed: 872
algorithm: opac_sale
threshold: 3000
reached: true
step: 115000
mean: 3573.2
launch_s: 797.5
trainer_s: 795.9
step_budget: 300000
code_version: 206f80d-dirty
command: "roslaunch opac train_walker.launch seed:=872 algorithm:=opac_sale"
machine: "AMD EPYC, 2 cores"
date: 2026-12-24 05:55

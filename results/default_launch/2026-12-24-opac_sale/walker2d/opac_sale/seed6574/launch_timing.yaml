seed: 6574
algorithm: opac_sale
threshold: 3000
reached: true
step: 110000
mean: 3454.2
launch_s: 758.7
trainer_s: 756.9
step_budget: 300000
code_version: 206f80d-dirty
command: "roslaunch opac train_walker.launch seed:=6574 algorithm:=opac_sale"
machine: "AMD EPYC, 2 cores"
date: 2026-12-24 06:18

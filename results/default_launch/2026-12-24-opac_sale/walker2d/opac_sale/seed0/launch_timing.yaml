seed: 0
algorithm: opac_sale
threshold: 3000
reached: true
step: 95000
mean: 3103.0
launch_s: 665.5
trainer_s: 663.8
step_budget: 300000
code_version: 206f80d-dirty
command: "roslaunch opac train_walker.launch seed:=0 algorithm:=opac_sale"
machine: "AMD EPYC, 2 cores"
date: 2026-12-24 05:29

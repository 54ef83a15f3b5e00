seed: 200
algorithm: opac_sale
threshold: 3000
reached: true
step: 115000
mean: 3582.0
launch_s: 792.9
trainer_s: 791.1
step_budget: 300000
code_version: 206f80d-dirty
command: "roslaunch opac train_walker.launch seed:=200 algorithm:=opac_sale"
machine: "AMD EPYC, 2 cores"
date: 2026-12-24 05:42

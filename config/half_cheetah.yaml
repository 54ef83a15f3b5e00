# Task settings for half_cheetah: the paper's training budget.
trainer:
  total_steps: 3000000

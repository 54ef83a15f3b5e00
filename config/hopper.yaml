# Task settings for hopper: the paper's training budget.
trainer:
  total_steps: 1000000

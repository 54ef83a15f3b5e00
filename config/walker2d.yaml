# Task settings for walker2d: the paper's training budget.
trainer:
  total_steps: 3000000

# Task settings for humanoid: the paper's training budget.
trainer:
  total_steps: 10000000

# Task settings for ant: the paper's training budget.
trainer:
  total_steps: 3000000

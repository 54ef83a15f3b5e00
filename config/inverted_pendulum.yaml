# Task settings for inverted_pendulum: the paper's training budget.
trainer:
  total_steps: 1000000

# opac run configuration
code_version: d2b8c74-dirty
trainer:
  task: walker2d
  total_steps: 300000
  random_steps: 10000
  updates_per_step: 1
  eval_interval: 5000
  eval_episodes: 20
  value_episodes: 5
  value_horizon: 300
  checkpoint_interval: 25000
  checkpoint_replay_buffer: true
  replay_capacity: 1000000
  seed: 0
  output_dir: "/work/main/results/runs/walker2d/opac_mean/seed0"
  progress_interval_s: 5
learner:
  preset: opac_mean
  obs_dim: 17
  act_dim: 6
  hidden: [256, 256]
  num_critics: 3
  target_rule: mean_of_smaller_two
  actor_kind: gaussian
  actor_target: true
  target_noise: 0.20000000000000001
  target_noise_clip: 0.5
  policy_delay: 2
  entropy: true
  policy_critics: first
  exploration_noise: 0.10000000000000001
  gamma: 0.98999999999999999
  tau: 0.0050000000000000001
  critic_lr: 0.00029999999999999997
  actor_lr: 0.00029999999999999997
  alpha_lr: 0.00029999999999999997
  adam_beta1: 0.90000000000000002
  adam_beta2: 0.999
  adam_epsilon: 1e-08
  batch_size: 256
  initial_log_alpha: 0
  target_entropy: -6
  log_std_min: -5
  log_std_max: 2
  seed: 0
  threads: 1

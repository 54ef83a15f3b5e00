# Hyperparameters shared by every algorithm (the paper's defaults), loaded
# into the opac_agent node's private namespace by the launch files. Each key
# is a field of opac::LearnerConfig (learner/) or opac::TrainerConfig
# (trainer/). The preset (~preset: opac_mean, opac_median, sac, td3) sets
# the fields that make the algorithm (critics, target rule, actor kind,
# actor target, smoothing noise, policy delay, entropy, policy critics);
# anything set here overrides the preset.
learner:
  hidden: [256, 256]
  gamma: 0.99
  tau: 0.005
  critic_lr: 0.0003
  actor_lr: 0.0003
  alpha_lr: 0.0003
  adam_beta1: 0.9
  adam_beta2: 0.999
  adam_epsilon: 1.0e-8
  batch_size: 256
  initial_log_alpha: 0.0
  log_std_min: -5.0
  log_std_max: 2.0
  exploration_noise: 0.1    # td3's data collection noise
  threads: 2                # threads of one gradient update (same rule; another count sums in another order)
  precision: fp32           # fp32, or bf16: every network product with bf16 inputs and float sums (needs AVX512-BF16)
trainer:
  random_steps: 10000       # uniform random actions before learning
  updates_per_step: 1
  eval_interval: 5000       # the paper's protocol: every 5000 steps ...
  eval_episodes: 20         # ... 20 deterministic episodes
  value_episodes: 5         # value-bias rollouts at each evaluation (values.csv; 0 = none)
  value_horizon: 300        # truncated rollouts: only states this many steps before the cut
  checkpoint_interval: 50000
  checkpoint_replay_buffer: false
  checkpoint_keep: 3        # checkpoint.bin and the generations before it, checkpoint.bin.1 and .2
  replay_capacity: 1000000
  progress_interval_s: 5.0

# Training progress of an opac_agent node, published on /opac/status.
std_msgs/Header header
string task
string preset
bool training                 # a /opac/train request is running
string state                  # idle, training, paused (by /opac/pause), finished (step = total_steps) or diverged
uint64 step                   # environment steps taken in training
uint64 total_steps            # the configured total_steps of the run (trainer/total_steps)
float64 percent               # 100 * step / total_steps
uint32 episode                # training episodes finished
float64 last_episode_return
uint32 last_episode_length
uint64 last_evaluation_step   # 0 if there was none yet
float64 last_evaluation_mean
float64 last_evaluation_std
# The policy to deploy: the best periodic evaluation so far and its
# checkpoint (best.bin in the log folder), written after that evaluation.
uint64 best_evaluation_step   # 0 if there was none yet
float64 best_evaluation_mean
string best_checkpoint        # its path; "" until one is written
# Value-bias diagnostics of the last periodic evaluation (values.csv's row):
# the critics' estimate at states of value_episodes rollouts of the policy
# they evaluate, against the discounted (soft) return collected from there.
uint64 last_value_step        # 0 if there was none yet
float64 last_value_estimate
float64 last_value_return
float64 last_value_bias       # estimate - return
float64 last_value_critic_std # mean spread across the critics
uint64 updates                # gradient updates done
uint64 rejected_observations  # observations refused by the checks (wrong publisher, size, NaN, sequence), both sims
uint64 train_sim_interruptions  # outages of the training sim (each drops the step in progress and its episode)
uint64 eval_sim_interruptions   # outages of the evaluation sim (each reruns the evaluation episode in progress)
float64 alpha                 # entropy temperature (0 for td3)
float64 critic_loss
float64 actor_loss
float64 env_steps_per_s
float64 updates_per_s
float64 eta_s                 # estimated seconds to total_steps

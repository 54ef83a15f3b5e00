# One observation of a mujoco_sim node: after a reset (step 0) or after a
# control step. header.stamp is the simulation time.
std_msgs/Header header
uint32 episode            # episodes started since the node came up, from 1
uint32 step               # control steps in this episode (0 right after reset)
float64[] observation     # the task's observation vector (obs_dim values)
float64 reward            # reward of the step that led here (0 after reset)
bool terminal             # the task reached a true terminal state
bool truncated            # the episode was cut at the episode limit
uint32 rejected_commands  # diagnostics: malformed or out-of-turn commands refused so far

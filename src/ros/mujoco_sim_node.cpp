// mujoco_sim: one MuJoCo task (opac::MujocoTask) as a ROS node.
//
// Parameters (private, ~name; every one optional): SimNodeConfig::settings()
// below describes each, once; docs/ros_api.md's table is generated from it.
//
// An invalid parameter (wrong type, unknown task or mode, a rate, factor or
// limit <= 0, a negative seed, an empty world_frame, a frame starting with
// '/') or a model that cannot be loaded is logged with ROS_FATAL and the node
// exits with status 1. Unknown private parameters are warned about.
//
// Topics (relative names: run sims in namespaces, e.g. train/ and eval/):
//
//   observation   opac/Observation, published (latched) after every reset and
//                 every control step: header.stamp = simulated time, episode
//                 (from 1), step (0 after a reset), observation, reward of the
//                 step that led here, terminal, truncated, rejected_commands.
//   joint_states  sensor_msgs/JointState of the hinge and slide joints: qpos,
//                 qvel, effort = qfrc_actuator (free and ball joints: see tf);
//                 in realtime at every control step, with tf.
//   markers       visualization_msgs/MarkerArray (latched), namespace "geoms",
//                 each geom frame-locked to its body frame; capsules are a
//                 cylinder and two spheres.
//   /tf           world_frame -> frame_prefix + body name, for every body but
//                 the world, from MuJoCo's xpos / xquat; and world_frame ->
//                 frame_prefix + target name for each target of the spec.
//   /clock        when publish_clock, at every reset and control step.
//   command       (subscribed, tcpNoDelay) std_msgs/Float64MultiArray, one
//                 value per actuator in [-1, 1] (values outside are clipped).
//   effort_command (subscribed) the same in the actuators' own units, as
//                 ros_control's JointGroupEffortController takes them and
//                 opac_policy sends them (clipped to the control ranges).
//
// Services: `reset` (opac/Reset: seed -> first observation, also published)
// and `get_task_info` (opac/GetTaskInfo: sizes, control ranges, joint and
// actuator names, dt, episode limit, mode; always succeeds).
//
// Time: stamps and /clock are the simulated time, kept cumulative over
// episodes (each new episode starts one control step after the previous one
// ended), so they never go back.
//
// Refused commands: a command of the wrong length or with a NaN or infinite
// value, and in lockstep any command after a terminal or truncated
// observation until `reset`, is refused with a throttled ROS_ERROR saying
// why; the simulation does not step, rejected_commands (counted since start)
// goes up, and the current observation is republished unchanged but for that
// counter, so a lockstep client waiting for its reply learns of the refusal at
// once.
#include "opac/ros/mujoco_sim_node.hpp"

#include <boost/bind/bind.hpp>
#include <boost/make_shared.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "opac/ros/config_params.hpp"
#include "opac/ros/inline_callback_queue.hpp"
#include "opac/ros/scene_messages.hpp"
#include "opac/ros/ros_task.hpp"
#include "opac/ros/task_messages.hpp"
#include "opac/sim/task_registry.hpp"

namespace opac {
namespace {

// Realtime: at most this many control steps per timer tick (then the sim
// falls behind the wall clock rather than spiralling), and the shortest tick.
constexpr int kMaxRealtimeStepsPerTick = 1000;
constexpr double kMinRealtimeTick = 0.001;

[[noreturn]] void bad_parameter(const std::string& name, const std::string& what) {
  throw std::invalid_argument("parameter ~" + name + " " + what);
}

}  // namespace

const char* to_string(SimMode mode) { return mode == SimMode::kLockstep ? "lockstep" : "realtime"; }

const SettingTable<SimNodeConfig>& SimNodeConfig::settings() {
  using C = SimNodeConfig;
  static const SettingTable<C> table(
      "mujoco_sim", 6,
      {
          text_setting("task", &C::task, false,
                       "a task's name (walker2d, hopper, half_cheetah, ant, humanoid, inverted_pendulum, or another "
                       "spec in config/tasks/) or the path of a task spec file"),
          text_setting("model_path", &C::model_path, true,
                       "MJCF or URDF file of the robot instead of the spec's model; \"\" = the spec's"),
          choice_setting("mode", &C::mode, {{"lockstep", SimMode::kLockstep}, {"realtime", SimMode::kRealtime}},
                         "lockstep: each valid command is exactly one control step, nothing moves without one "
                         "(training; deterministic per seed). realtime: a wall-clock timer steps the physics at "
                         "realtime_factor, holding the last command (zeros until the first one) (viewing)"),
          number_setting("realtime_factor", &C::realtime_factor, NumberRange::positive(),
                         "realtime: simulated seconds per wall second"),
          integer_setting("seed", &C::seed, 0, LLONG_MAX,
                          "seed of the first episode's reset noise; realtime auto-resets start episode k with "
                          "seed + k - 1"),
          integer_setting("episode_limit", &C::episode_limit, 0, LLONG_MAX,
                          "control steps before an episode is truncated; 0 = the task spec's"),
          bool_setting("publish_clock", &C::publish_clock,
                       "publish rosgraph_msgs/Clock on /clock: the simulated time, strictly increasing across "
                       "episodes (only one node of a graph may do this)"),
          bool_setting("publish_tf", &C::publish_tf, "publish one transform per body on /tf"),
          bool_setting("publish_markers", &C::publish_markers, "publish the geoms as a MarkerArray on `markers`"),
          number_setting("visual_rate", &C::visual_rate, NumberRange::positive(),
                         "Hz of simulated time: joint_states and tf at most this often, and always at a reset and "
                         "at the end of an episode"),
          number_setting("marker_rate", &C::marker_rate, NumberRange::positive(),
                         "Hz of simulated time: markers at most this often, and always at a reset"),
          text_setting("frame_prefix", &C::frame_prefix, true,
                       "prefix of the body frames (e.g. \"eval/\" for a second sim publishing tf)"),
          text_setting("world_frame", &C::world_frame, false,
                       "parent frame of every body transform; the frame of the world body's geoms"),
          bool_setting("auto_reset", &C::auto_reset,
                       "realtime: start the next episode (seed + k - 1) as soon as one ends; false: stay at the "
                       "end until `reset` is called. Ignored in lockstep"),
          bool_setting("randomize", &C::randomize,
                       "apply the task spec's randomize terms and observation noise (a training sim; train.launch "
                       "sets it for its training sim). false: the nominal task (evaluation, viewing)"),
      },
      "~");
  return table;
}

SimNodeConfig read_sim_node_config(const ros::NodeHandle& pnh) {
  SimNodeConfig c;
  apply_setting_params(pnh, SimNodeConfig::settings(), c);
  validate_sim_node_config(c);
  return c;
}

void validate_sim_node_config(const SimNodeConfig& c) {
  SimNodeConfig::settings().validate(c);
  const std::vector<std::string> tasks = task_names();
  if (!is_task_spec_path(c.task) && std::find(tasks.begin(), tasks.end(), c.task) == tasks.end()) {
    std::string known;
    for (const std::string& t : tasks) known += (known.empty() ? "" : ", ") + t;
    bad_parameter("task", "is '" + c.task + "'; known tasks: " + known);
  }
  check_frame_param("world_frame", c.world_frame);
  check_frame_param("frame_prefix", c.frame_prefix, /*may_be_empty=*/true);
}

MujocoSimNode::MujocoSimNode(ros::NodeHandle nh, ros::NodeHandle private_nh)
    : config_(read_sim_node_config(private_nh)), nh_(nh) {
  warn_unknown_params(private_nh, SimNodeConfig::settings().names(), "mujoco_sim");
  task_ = make_task_of_node(nh_, config_.task, config_.model_path, config_.episode_limit, config_.randomize);
  const EnvironmentInfo& info = task_->info();
  const mjModel* m = task_->model();

  visual_period_ = 1.0 / config_.visual_rate;
  marker_period_ = 1.0 / config_.marker_rate;

  obs_msg_.observation.assign(info.obs_dim, 0.0);
  scene::init_joint_state(m, joint_msg_);
  scene::init_body_transforms(m, config_.frame_prefix, config_.world_frame, tf_msg_.transforms, task_->base_body());
  // The spec's targets, after the bodies: frame_prefix + the target's name.
  for (const std::string& name : task_->target_names()) {
    geometry_msgs::TransformStamped t;
    t.header.frame_id = config_.world_frame;
    t.child_frame_id = config_.frame_prefix + name;
    t.transform.rotation.w = 1.0;
    tf_msg_.transforms.push_back(t);
  }
  marker_msg_ = scene::make_geom_markers(m, config_.frame_prefix, config_.world_frame, ros::Time());
  held_action_.assign(info.act_dim, 0.0);

  obs_pub_ = nh_.advertise<opac::Observation>("observation", 100, /*latch=*/true);
  joint_pub_ = nh_.advertise<sensor_msgs::JointState>("joint_states", 10);
  if (config_.publish_tf) tf_pub_ = nh_.advertise<tf2_msgs::TFMessage>("/tf", 100);
  if (config_.publish_markers) marker_pub_ = nh_.advertise<visualization_msgs::MarkerArray>("markers", 1, true);
  if (config_.publish_clock) clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 100);

  start_episode(config_.seed);

  // Commands are handled in the thread that delivers them (see
  // inline_callback_queue.hpp): in a nodelet manager the agent's publish()
  // runs the step; the services and the timer take mutex_ as on_command does.
  ros::SubscribeOptions command_options;
  command_options.init<std_msgs::Float64MultiArray>(
      "command", 100, boost::bind(&MujocoSimNode::on_command, this, boost::placeholders::_1));
  command_options.transport_hints = ros::TransportHints().tcpNoDelay();
  command_options.callback_queue = &InlineCallbackQueue::instance();
  command_sub_ = nh_.subscribe(command_options);
  effort_command_sub_ = nh_.subscribe("effort_command", 10, &MujocoSimNode::on_effort_command, this,
                                      ros::TransportHints().tcpNoDelay());
  reset_srv_ = nh_.advertiseService("reset", &MujocoSimNode::on_reset, this);
  info_srv_ = nh_.advertiseService("get_task_info", &MujocoSimNode::on_get_task_info, this);

  if (config_.mode == SimMode::kRealtime) {
    realtime_origin_ = ros::WallTime::now();
    realtime_steps_ = 0;
    const double tick = std::max(kMinRealtimeTick, info.dt / config_.realtime_factor);
    realtime_timer_ = nh_.createWallTimer(ros::WallDuration(tick), &MujocoSimNode::on_realtime_timer, this);
  }

  std::string mode = to_string(config_.mode);
  if (config_.mode == SimMode::kRealtime) {
    std::ostringstream s;
    s << " x" << config_.realtime_factor << (config_.auto_reset ? ", auto-reset" : ", no auto-reset");
    mode += s.str();
  }
  ROS_INFO("mujoco_sim: task %s (%s), %s, obs_dim %d, act_dim %d, dt %g s, episode limit %d, seed %llu; "
           "topics %s/{observation,joint_states,markers,command}%s%s",
           info.name.c_str(),
           (config_.model_path.empty() ? "spec " + info.spec_file : "spec " + info.spec_file + ", model " + config_.model_path).c_str(),
           mode.c_str(), info.obs_dim, info.act_dim, info.dt, info.episode_limit,
           static_cast<unsigned long long>(config_.seed), nh_.getNamespace().c_str(),
           config_.publish_tf ? ", /tf" : "", config_.publish_clock ? ", /clock" : "");
}

double MujocoSimNode::sim_time() const { return time_offset_ + task_->data()->time; }

void MujocoSimNode::start_episode(uint64_t seed) {
  // The new episode starts one control step after the last one ended.
  if (any_episode_) time_offset_ += task_->data()->time + task_->info().dt;
  any_episode_ = true;
  const std::vector<double>& obs = task_->reset(seed);

  const ros::Time stamp(sim_time());
  ++obs_msg_.episode;
  set_reset(obs_msg_, stamp, obs);

  publish_observation();
  publish_clock(stamp);
  publish_scene(stamp, /*force=*/true, /*force_markers=*/true);
}

void MujocoSimNode::step(const std::vector<double>& action) {
  StepResult r;
  try {
    r = task_->step(action);
  } catch (const std::exception& e) {  // not expected: the command was validated
    ROS_ERROR_THROTTLE(1.0, "mujoco_sim: refused command: %s", e.what());
    reject();
    return;
  }
  const ros::Time stamp(sim_time());
  set_step(obs_msg_, stamp, static_cast<uint32_t>(task_->steps()), r, task_->observation());

  publish_observation();  // first: a lockstep client is waiting for it
  publish_clock(stamp);
  // In realtime, joint states and tf of every step: what a controller of the
  // robot (opac_policy) reads, as from a real robot.
  publish_scene(stamp, /*force=*/r.done() || config_.mode == SimMode::kRealtime, /*force_markers=*/false);

  if (r.done() && config_.mode == SimMode::kRealtime && config_.auto_reset) {
    start_episode(config_.seed + obs_msg_.episode);
  }
}

void MujocoSimNode::reject() {
  ++obs_msg_.rejected_commands;
  publish_observation();
}

void MujocoSimNode::publish_observation() {
  // A fresh message each time, never changed once published: subscribers in
  // this process (nodelets) get this very object, without serialisation.
  obs_pub_.publish(boost::make_shared<opac::Observation>(obs_msg_));
}

void MujocoSimNode::publish_clock(const ros::Time& stamp) {
  if (!config_.publish_clock) return;
  clock_msg_.clock = stamp;
  clock_pub_.publish(clock_msg_);
}

void MujocoSimNode::publish_scene(const ros::Time& stamp, bool force, bool force_markers) {
  const double t = stamp.toSec();
  const mjModel* m = task_->model();
  const mjData* d = task_->data();
  if (force || t - last_visual_ >= visual_period_ * (1 - 1e-9)) {
    last_visual_ = t;
    if (joint_pub_.getNumSubscribers() > 0) {
      scene::fill_joint_state(m, d, stamp, joint_msg_);
      joint_pub_.publish(joint_msg_);
    }
    if (config_.publish_tf && tf_pub_.getNumSubscribers() > 0) {
      scene::fill_body_transforms(m, d, stamp, tf_msg_.transforms);
      const auto& targets = task_->targets();
      const size_t first = tf_msg_.transforms.size() - targets.size();
      for (size_t i = 0; i < targets.size(); ++i) {
        geometry_msgs::TransformStamped& t = tf_msg_.transforms[first + i];
        t.header.stamp = stamp;
        t.transform.translation.x = targets[i][0];
        t.transform.translation.y = targets[i][1];
        t.transform.translation.z = targets[i][2];
      }
      tf_pub_.publish(tf_msg_);
    }
  }
  if (config_.publish_markers && (force_markers || t - last_markers_ >= marker_period_ * (1 - 1e-9))) {
    last_markers_ = t;
    // Latched: a late subscriber gets the last array, so unforced updates
    // (only the stamps change) are skipped while nobody listens.
    if (force_markers || marker_pub_.getNumSubscribers() > 0) {
      scene::stamp_markers(stamp, marker_msg_);
      marker_pub_.publish(marker_msg_);
    }
  }
}

MujocoSimNode::~MujocoSimNode() {
  // First, while everything it uses is still there: shutdown() waits for a
  // command being handled in another thread.
  command_sub_.shutdown();
  effort_command_sub_.shutdown();
}

void MujocoSimNode::on_effort_command(const std_msgs::Float64MultiArray::ConstPtr& msg) {
  // Actuator units onto [-1, 1]: the inverse of the task's action mapping.
  const EnvironmentInfo& info = task_->info();
  std::vector<double> a = msg->data;
  if (a.size() == static_cast<size_t>(info.act_dim)) {
    for (size_t i = 0; i < a.size(); ++i) {
      const double span = info.ctrl_high[i] - info.ctrl_low[i];
      if (std::isfinite(a[i])) a[i] = std::min(1.0, std::max(-1.0, 2.0 * (a[i] - info.ctrl_low[i]) / span - 1.0));
    }
  }
  handle_command(a);
}

void MujocoSimNode::on_command(const std_msgs::Float64MultiArray::ConstPtr& msg) { handle_command(msg->data); }

void MujocoSimNode::handle_command(const std::vector<double>& a) {
  std::lock_guard<std::mutex> lock(mutex_);
  const EnvironmentInfo& info = task_->info();
  const std::string problem = action_problem(info, a);
  if (!problem.empty()) {
    ROS_ERROR_THROTTLE(1.0, "mujoco_sim: refused command for task %s: %s; %u refused so far", info.name.c_str(),
                       problem.c_str(), obs_msg_.rejected_commands + 1);
    reject();
    return;
  }
  bool outside = false;
  for (double v : a) outside = outside || v < -1.0 || v > 1.0;
  if (outside) ROS_WARN_THROTTLE(10.0, "mujoco_sim: command values outside [-1, 1] are clipped");

  if (config_.mode == SimMode::kRealtime) {
    std::copy(a.begin(), a.end(), held_action_.begin());
    return;
  }
  if (task_->episode_over()) {
    ROS_ERROR_THROTTLE(1.0,
                       "mujoco_sim: refused command: episode %u is over (%s at step %u); call the reset service "
                       "first; %u refused so far",
                       obs_msg_.episode, obs_msg_.terminal ? "terminal" : "truncated", obs_msg_.step,
                       obs_msg_.rejected_commands + 1);
    reject();
    return;
  }
  step(a);
}

void MujocoSimNode::on_realtime_timer(const ros::WallTimerEvent&) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double wall = (ros::WallTime::now() - realtime_origin_).toSec();
  const auto due = static_cast<int64_t>(wall * config_.realtime_factor / task_->info().dt);
  int taken = 0;
  while (realtime_steps_ < due && taken < kMaxRealtimeStepsPerTick) {
    if (task_->episode_over()) break;  // auto_reset false: wait for `reset`
    step(held_action_);
    ++realtime_steps_;
    ++taken;
  }
  if (realtime_steps_ < due) {
    if (!task_->episode_over()) {
      ROS_WARN_THROTTLE(5.0, "mujoco_sim: realtime at factor %g cannot keep up; simulated time falls behind",
                        config_.realtime_factor);
    }
    realtime_steps_ = due;  // do not catch up later in a burst
  }
}

bool MujocoSimNode::on_reset(opac::Reset::Request& req, opac::Reset::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  start_episode(req.seed);
  res.success = true;
  res.message = "episode " + std::to_string(obs_msg_.episode) + " started with seed " + std::to_string(req.seed);
  res.observation = obs_msg_;
  return true;
}

bool MujocoSimNode::on_get_task_info(opac::GetTaskInfo::Request&, opac::GetTaskInfo::Response& res) {
  res.success = true;
  res.message = "";
  to_message(task_->info(), res);
  res.mode = to_string(config_.mode);
  res.node = ros::this_node::getName();
  return true;
}

}  // namespace opac

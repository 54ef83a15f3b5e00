// Benchmark (not a test): control steps per second of the lockstep
// sim <-> agent loop over ROS (a sim driven through RosEnvironment, as the
// agent drives it) on a task with uniform random actions and no learning,
// beside the in-process task stepping the same actions, measured in the same
// run, for both ways of running the sim:
//
//   process  the mujoco_sim process bench/bench_ros.launch starts in
//            namespace bench/: every message is serialised and crosses a
//            TCP socket;
//   nodelet  opac/MujocoSimNodelet in namespace bench_nodelet/, loaded into
//            this process by a nodelet::Loader (what a manager runs, without
//            its ROS services) with the process sim's parameters: commands
//            and observations pass as pointers, as between the agent and
//            the sims in a manager.
//
// The measurement alternates in rounds, process, in-process, nodelet,
// in-process, so that the machine's other load falls on every figure alike;
// each mode's in-process figure comes from the chunks beside its own. Every
// environment resets (seed = episode) at each episode end, and each has an
// in-process twin that replays the same actions and seeds, so that both do
// the same physics and the same resets. Started by bench/bench_ros.launch
// (./opac bench ros).
//
// prints, per mode:
//   bench ros task=<name> mode=<process|nodelet> steps_per_s=<x> inprocess_steps_per_s=<y> overhead_us_per_step=<z>
#include <nodelet/loader.h>
#include <ros/ros.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/ros/ros_environment.hpp"
#include "opac/sim/task_registry.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using Actions = std::vector<std::vector<double>>;

Actions random_actions(int n, int dim, uint64_t seed) {
  opac::Random rng(seed);
  Actions actions(n, std::vector<double>(dim));
  for (auto& a : actions)
    for (auto& x : a) x = rng.uniform(-1, 1);
  return actions;
}

// An environment stepped chunk by chunk, its episodes going on across
// chunks; the time of the chunks adds up.
class Stepper {
 public:
  explicit Stepper(opac::Environment& env) : env_(env) { env_.reset(episode_); }

  void run(const Actions& actions) {
    const auto start = Clock::now();
    for (const auto& a : actions) {
      if (env_.step(a).done()) env_.reset(++episode_);
    }
    seconds_ += std::chrono::duration<double>(Clock::now() - start).count();
    steps_ += static_cast<int64_t>(actions.size());
  }
  double steps_per_s() const { return static_cast<double>(steps_) / seconds_; }
  void clear() { steps_ = 0, seconds_ = 0.0; }

 private:
  opac::Environment& env_;
  uint64_t episode_ = 0;
  int64_t steps_ = 0;
  double seconds_ = 0.0;
};

// An environment over ROS and its in-process twin.
struct Mode {
  std::string name;
  std::unique_ptr<opac::Environment> over_ros, in_process;
  std::unique_ptr<Stepper> ros_stepper, local_stepper;

  Mode(std::string mode_name, std::unique_ptr<opac::Environment> ros_env, const std::string& task)
      : name(std::move(mode_name)), over_ros(std::move(ros_env)), in_process(opac::make_task(task)) {
    ros_stepper = std::make_unique<Stepper>(*over_ros);
    local_stepper = std::make_unique<Stepper>(*in_process);
  }
  void run(const Actions& actions) {
    ros_stepper->run(actions);
    local_stepper->run(actions);
  }
  void clear() {
    ros_stepper->clear();
    local_stepper->clear();
  }
  void print(const std::string& task) const {
    const double ros_rate = ros_stepper->steps_per_s(), local_rate = local_stepper->steps_per_s();
    std::printf("bench ros task=%s mode=%s steps_per_s=%.0f inprocess_steps_per_s=%.0f overhead_us_per_step=%.1f\n",
                task.c_str(), name.c_str(), ros_rate, local_rate, 1e6 * (1.0 / ros_rate - 1.0 / local_rate));
  }
};

// Loads the sim nodelet into this process as `name`, with the parameters of
// the sim `like` (as `nodelet load` hands its own to the manager).
void load_sim_nodelet(nodelet::Loader& loader, const std::string& name, const std::string& like) {
  XmlRpc::XmlRpcValue params;
  if (!ros::param::get(like, params)) throw std::runtime_error("no parameters under " + like);
  ros::param::set(name, params);
  if (!loader.load(name, "opac/MujocoSimNodelet", ros::M_string(), std::vector<std::string>())) {
    throw std::runtime_error("cannot load opac/MujocoSimNodelet as " + name);
  }
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "bench_ros");
  ros::NodeHandle nh, pnh("~");
  const std::string task = pnh.param<std::string>("task", "walker2d");
  const int steps = pnh.param("steps", 20000);  // per mode
  const int rounds = pnh.param("rounds", 20);
  const std::string process_ns = pnh.param<std::string>("sim_namespace", "bench");
  const std::string nodelet_ns = pnh.param<std::string>("nodelet_namespace", "bench_nodelet");
  const std::string which = pnh.param<std::string>("modes", "process,nodelet");  // one alone: to profile it
  try {
    nodelet::Loader loader(false);
    std::vector<Mode> modes;
    if (which.find("process") != std::string::npos) {
      modes.emplace_back("process", std::make_unique<opac::RosEnvironment>(nh, process_ns, 30.0), task);
    }
    if (which.find("nodelet") != std::string::npos) {
      load_sim_nodelet(loader, "/" + nodelet_ns + "/sim", "/" + process_ns + "/sim");
      modes.emplace_back("nodelet", std::make_unique<opac::RosEnvironment>(nh, nodelet_ns, 30.0), task);
    }
    if (modes.empty()) throw std::invalid_argument("~modes names neither process nor nodelet: " + which);

    const int dim = modes[0].in_process->info().act_dim;
    for (Mode& m : modes) {
      m.run(random_actions(500, dim, 2));  // warm-up: connections, caches
      m.clear();
    }
    for (int r = 0; r < rounds; ++r) {
      const Actions chunk = random_actions(steps / rounds, dim, 100 + r);
      for (Mode& m : modes) m.run(chunk);
    }
    for (const Mode& m : modes) m.print(task);
    std::fflush(stdout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_ros: %s\n", e.what());
    return 1;
  }
  return 0;
}

// Benchmark (not a test): control steps per second of the lockstep
// sim <-> agent loop over ROS (a mujoco_sim node driven through
// RosEnvironment, as the agent drives it) on a task with uniform random
// actions and no learning, beside the in-process task stepping the same
// actions, measured in the same run. Started by bench/bench_ros.launch
// (./opac bench ros).
//
// prints: bench ros task=<name> steps_per_s=<x> inprocess_steps_per_s=<y> overhead_us_per_step=<z>
#include <ros/ros.h>

#include <chrono>
#include <cstdio>
#include <vector>

#include "opac/ros/ros_environment.hpp"
#include "opac/sim/task_registry.hpp"

namespace {

using Clock = std::chrono::steady_clock;

std::vector<std::vector<double>> random_actions(int n, int dim) {
  opac::Random rng(1);
  std::vector<std::vector<double>> actions(n, std::vector<double>(dim));
  for (auto& a : actions)
    for (auto& x : a) x = rng.uniform(-1, 1);
  return actions;
}

// Steps per second of `env` over `actions`, resetting (seed = episode) at
// every episode end.
double rate(opac::Environment& env, const std::vector<std::vector<double>>& actions) {
  uint64_t episode = 0;
  env.reset(episode);
  const auto start = Clock::now();
  for (const auto& a : actions) {
    if (env.step(a).done()) env.reset(++episode);
  }
  return actions.size() / std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "bench_ros");
  ros::NodeHandle nh, pnh("~");
  const std::string task = pnh.param<std::string>("task", "walker2d");
  const int steps = pnh.param("steps", 20000);
  try {
    opac::RosEnvironment over_ros(nh, pnh.param<std::string>("sim_namespace", "bench"), 30.0);
    auto in_process = opac::make_task(task);
    const auto actions = random_actions(steps, in_process->info().act_dim);
    rate(over_ros, random_actions(500, in_process->info().act_dim));  // warm-up: connections, caches
    const double ros_rate = rate(over_ros, actions);
    const double local_rate = rate(*in_process, actions);
    std::printf("bench ros task=%s steps_per_s=%.0f inprocess_steps_per_s=%.0f overhead_us_per_step=%.1f\n",
                task.c_str(), ros_rate, local_rate, 1e6 * (1.0 / ros_rate - 1.0 / local_rate));
    std::fflush(stdout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_ros: %s\n", e.what());
    return 1;
  }
  return 0;
}

// Test helper (not a test): the in-process task's trajectory for a seed and
// a sequence of actions, for test/test_sim_env.py to compare with SimEnv.
//
//   opac_print_trajectory TASK SEED EPISODE_LIMIT < actions
//
// reads one action a line (act_dim numbers) and prints, with 17 significant
// digits (exact for doubles):
//   reset OBS...                          after reset(SEED)
//   step REWARD TERMINAL TRUNCATED OBS... after each action, until the episode ends
// Exits 1 with a message on bad arguments or a bad action line.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "opac/sim/task_registry.hpp"

namespace {

void print_values(const std::vector<double>& values) {
  for (double v : values) std::printf(" %.17g", v);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: opac_print_trajectory TASK SEED EPISODE_LIMIT < actions\n");
    return 1;
  }
  try {
    auto task = opac::make_task(argv[1], "", std::stoi(argv[3]));
    const int act_dim = task->info().act_dim;
    std::printf("reset");
    print_values(task->reset(std::stoull(argv[2])));
    std::string line;
    while (std::getline(std::cin, line)) {
      std::istringstream in(line);
      std::vector<double> action;
      for (double x; in >> x;) action.push_back(x);
      if (static_cast<int>(action.size()) != act_dim) {
        std::fprintf(stderr, "opac_print_trajectory: an action line needs %d numbers: '%s'\n", act_dim, line.c_str());
        return 1;
      }
      const opac::StepResult r = task->step(action);
      std::printf("step %.17g %d %d", r.reward, r.terminal ? 1 : 0, r.truncated ? 1 : 0);
      print_values(task->observation());
      if (r.done()) break;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "opac_print_trajectory: %s\n", e.what());
    return 1;
  }
  return 0;
}

// The result of one evaluation of a policy (the paper's protocol: returns of
// deterministic episodes on seeds that are the same every time).
#pragma once

#include <cstdint>
#include <vector>

namespace opac {

struct EvaluationResult {
  int64_t step = 0;  // training step of the evaluated policy
  std::vector<double> returns;
  std::vector<int> lengths;
  double mean = 0, std = 0, min = 0, max = 0;
  double wall_s = 0;  // wall time of the run when the evaluation finished
};

// The result of episodes with these returns and lengths (at least one):
// their mean, population std (numpy's default), min and max; wall_s is 0.
EvaluationResult summarize_episodes(int64_t step, std::vector<double> returns, std::vector<int> lengths);

}  // namespace opac

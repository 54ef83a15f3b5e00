// How robust a trained policy is: the paper's evaluation protocol (the
// deterministic policy, the run's own evaluation seeds) on its task under
// each perturbation of a grid (sim/perturbed_spec.hpp). opac_robustness
// and ./opac robustness write it as a CSV and a figure.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "opac/training/evaluation.hpp"
#include "opac/learner/policy.hpp"
#include "opac/sim/perturbed_spec.hpp"
#include "opac/sim/task_spec.hpp"

namespace opac {

struct RobustnessRow {
  Perturbation perturbation;
  EvaluationResult result;
};

// Evaluates `policy` on `spec` under each perturbation: `episodes` episodes
// each, episode i from the run's evaluation seed i (so the nominal row is
// the run's own evaluation of this policy), on `threads` threads (each
// perturbation on the next free one). Throws std::runtime_error when a
// perturbed spec does not compile or the policy does not fit it.
std::vector<RobustnessRow> evaluate_robustness(const TaskSpec& spec, const Policy& policy, uint64_t run_seed,
                                               const std::vector<Perturbation>& grid, int episodes, int threads);

}  // namespace opac

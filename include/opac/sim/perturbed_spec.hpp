// A task spec under one fixed perturbation, for the robustness report
// (./opac robustness, docs/your_robot.md#before-the-real-robot): the spec's
// own randomisation and observation noise are taken out and the
// perturbation's put in, as randomize terms whose ranges are one value.
#pragma once

#include <string>
#include <vector>

#include "opac/sim/task_spec.hpp"

namespace opac {

struct Perturbation {
  // nominal; mass (every body's mass and inertia scaled); friction (every
  // geom's); latency (control periods); noise (the std of normal noise on
  // every observation term); push (a velocity impulse of up to `value` m/s
  // per world axis on the base body, every 2 s).
  std::string axis = "nominal";
  double value = 0;
};

// The axes, in the report's order.
const std::vector<std::string>& perturbation_axes();
// The value of `axis` that changes nothing (mass 1, latency 0, ...).
double nominal_value(const std::string& axis);

// The report's grid: nominal, then mass and friction 0.5 to 1.5 in steps of
// 0.125, latency 0 to 3 periods, noise 0.01 to 0.1, pushes 0.25 to 2 m/s
// (each axis without its nominal value, which is the nominal row).
std::vector<Perturbation> default_robustness_grid();

// `spec` with its randomize terms and noise replaced by `p`'s; `base_body`
// names the body pushes act on. Throws std::invalid_argument for an
// unknown axis or a value out of its range (negative scales, fractional
// latencies).
TaskSpec perturbed_spec(const TaskSpec& spec, const Perturbation& p, const std::string& base_body);

}  // namespace opac

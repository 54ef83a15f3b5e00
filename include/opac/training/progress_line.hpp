// The one-line training progress report shared by the headless trainer and
// the agent node:
//   step 12000/1000000 (1.2%) | 850 steps/s | 830 updates/s | ETA 5h12m |
//   last episode 123.4 | last eval 456.7 +- 12.3 @ 10000
#pragma once

#include <ostream>
#include <string>

#include "opac/training/trainer.hpp"

namespace opac {

std::string format_progress(const TrainerProgress& p);
std::string format_duration(double seconds);
std::string format_evaluation(const EvaluationResult& e);

// Writes progress to a stream: redrawn in place on a terminal, one line per
// report otherwise. Evaluation results always get a line of their own.
class ProgressLine {
 public:
  ProgressLine(std::ostream& out, bool terminal) : out_(out), terminal_(terminal) {}
  void show(const TrainerProgress& p);
  void evaluation(const EvaluationResult& e);
  void finish();

 private:
  std::ostream& out_;
  bool terminal_;
  bool open_ = false;  // a redrawn line is on screen
};

}  // namespace opac

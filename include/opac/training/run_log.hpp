// A run's files of record in its output folder: config.yaml (written when a
// session opens the log), and eval.csv, episodes.csv and values.csv, each
// appended to and flushed row by row, so that a resumed run continues them
// and a killed one loses no finished row. The CSVs print 10 significant
// digits (docs/trainer.md describes their columns).
#pragma once

#include <cstdint>
#include <fstream>
#include <string>

#include "opac/training/evaluation.hpp"
#include "opac/training/value_diagnostics.hpp"

namespace opac {

class RunLog {
 public:
  // Creates `dir`, writes config.yaml as `config_yaml` and opens the CSVs
  // for appending (a header on a new or empty file); values.csv only
  // `with_values`. Throws std::runtime_error naming a file that cannot be
  // opened.
  void open(const std::string& dir, const std::string& config_yaml, bool with_values);
  bool is_open() const { return eval_.is_open(); }

  // One row each; nothing when the log is not open.
  void episode(int64_t step, int64_t episode, double ret, int length, bool terminal, double wall_s);
  // With the machine's load per core now (a wall time's context).
  void evaluation(const EvaluationResult& result);
  void values(const ValueRow& row);

 private:
  std::ofstream eval_, episodes_, values_;
};

// The machine's 1-minute load average per online core (/proc/loadavg); NaN
// where it cannot be read.
double load_per_core();

}  // namespace opac

// The values of a task's `history` observation terms: for each, the last
// `length` frames, newest first, where a frame is the values of the
// observation terms it names (as the policy saw them: with their noise and
// offsets) and, if asked, the action taken after them. The simulation
// (MujocoTask) and a robot's controller (PolicyController) each keep one
// and feed it the same way:
//
//   reset(obs_0)            every frame := obs_0's values and a zero action
//   write(obs_t)            the history terms' slots of obs_t := the frames
//   push(obs_t, action_t)   after acting on obs_t: a new newest frame
//
// so that obs_t holds, for k = 1..length, the terms' values at step t - k
// and the action of step t - k (the reset's values before step 0).
#pragma once

#include <vector>

namespace opac {

// Where a history term's values come from in the observation vector.
struct HistorySpan {
  int offset = 0;
  int size = 0;
};

// One `history` term: its slot in the observation, how many frames, and
// what a frame holds.
struct HistoryTermLayout {
  int offset = 0;   // where its length x frame_size() values start in the observation
  int length = 1;
  std::vector<HistorySpan> sources;  // the named terms, in the order of `of`
  bool action = false;               // the action follows the terms in each frame
  int act_dim = 0;
  int frame_size() const;
  int size() const { return length * frame_size(); }
};

class ObservationHistory {
 public:
  ObservationHistory() = default;
  explicit ObservationHistory(std::vector<HistoryTermLayout> terms);

  bool empty() const { return terms_.empty(); }
  // Every frame of every term: obs's values of its terms and a zero action.
  void reset(const std::vector<double>& obs);
  // A new newest frame: obs's values of the terms and `action`.
  void push(const std::vector<double>& obs, const std::vector<double>& action);
  // The history terms' slots of obs (newest frame first).
  void write(std::vector<double>& obs) const;

 private:
  struct Term {
    HistoryTermLayout layout;
    std::vector<double> frames;  // length frames, newest first
  };
  void fill_frame(const Term& t, const std::vector<double>& obs, const std::vector<double>* action, double* frame) const;
  std::vector<Term> terms_;
};

}  // namespace opac

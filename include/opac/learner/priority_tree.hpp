// A sum tree of non-negative priorities over a fixed number of slots, for
// sampling a slot in proportion to its priority (LAP's replay, Fujimoto et
// al. 2020 and TD7): set a slot's priority and find the slot at a point of
// the running sum, each in O(log n).
//
// Every inner node is recomputed as the sum of its two children whenever a
// slot below it changes, never adjusted by a difference, so the tree is a
// function of its slots alone: rebuilding it from saved slot priorities
// gives the same sums, bit for bit, as the tree that was saved.
#pragma once

#include <cstddef>
#include <vector>

namespace opac {

class PriorityTree {
 public:
  explicit PriorityTree(size_t slots);

  size_t slots() const { return slots_; }
  // Sets slot i's priority; throws std::invalid_argument for i out of range
  // or a priority that is negative or not finite (changing nothing).
  void set(size_t i, double priority);
  double priority(size_t i) const { return nodes_[leaves_ + i]; }
  // The sum of every slot's priority.
  double total() const { return nodes_[1]; }
  // The largest slot priority (a scan of the slots: O(n)).
  double max() const;
  // The slot whose interval of the running sum holds `point`, for a point in
  // [0, total()): slot i covers [sum of slots before i, that + priority(i)).
  // Points at or beyond total() (rounding) give the last slot with a
  // priority above zero; throws std::logic_error when total() is 0.
  size_t find(double point) const;

  // Every slot's priority, in slot order (for a checkpoint), and the tree
  // rebuilt from them; set_all throws std::invalid_argument, changing
  // nothing, on another count or a bad priority.
  std::vector<double> all() const;
  void set_all(const std::vector<double>& priorities);

 private:
  void refresh_up(size_t node);

  size_t slots_;
  size_t leaves_;              // a power of two >= slots_: the index of slot 0's leaf
  std::vector<double> nodes_;  // 1-based heap: node k has children 2k and 2k + 1
};

}  // namespace opac

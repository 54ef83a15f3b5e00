#include "opac/learner/priority_tree.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace opac {
namespace {

void check_priority(double p) {
  if (!(p >= 0) || !std::isfinite(p)) {
    throw std::invalid_argument("priority tree: a priority must be finite and >= 0, got " + std::to_string(p));
  }
}

}  // namespace

PriorityTree::PriorityTree(size_t slots) : slots_(slots), leaves_(1) {
  if (slots == 0) throw std::invalid_argument("priority tree: needs at least one slot");
  while (leaves_ < slots) leaves_ *= 2;
  nodes_.assign(2 * leaves_, 0.0);
}

void PriorityTree::refresh_up(size_t node) {
  for (node /= 2; node >= 1; node /= 2) nodes_[node] = nodes_[2 * node] + nodes_[2 * node + 1];
}

void PriorityTree::set(size_t i, double priority) {
  if (i >= slots_) {
    throw std::invalid_argument("priority tree: slot " + std::to_string(i) + " of " + std::to_string(slots_));
  }
  check_priority(priority);
  nodes_[leaves_ + i] = priority;
  refresh_up(leaves_ + i);
}

double PriorityTree::max() const {
  return *std::max_element(nodes_.begin() + static_cast<std::ptrdiff_t>(leaves_),
                           nodes_.begin() + static_cast<std::ptrdiff_t>(leaves_ + slots_));
}

size_t PriorityTree::find(double point) const {
  if (!(total() > 0)) throw std::logic_error("priority tree: nothing to sample, every priority is 0");
  // Down from the root, into a child whose sum is above 0 only: the walk
  // ends at a slot with a priority, whatever rounding does to `point`.
  size_t node = 1;
  while (node < leaves_) {
    const size_t left = 2 * node;
    if ((point < nodes_[left] && nodes_[left] > 0) || !(nodes_[left + 1] > 0)) {
      node = left;
    } else {
      point -= nodes_[left];
      node = left + 1;
    }
  }
  return node - leaves_;
}

std::vector<double> PriorityTree::all() const {
  return std::vector<double>(nodes_.begin() + static_cast<std::ptrdiff_t>(leaves_),
                             nodes_.begin() + static_cast<std::ptrdiff_t>(leaves_ + slots_));
}

void PriorityTree::set_all(const std::vector<double>& priorities) {
  if (priorities.size() != slots_) {
    throw std::invalid_argument("priority tree: " + std::to_string(priorities.size()) + " priorities for " +
                                std::to_string(slots_) + " slots");
  }
  for (double p : priorities) check_priority(p);
  std::fill(nodes_.begin(), nodes_.end(), 0.0);
  std::copy(priorities.begin(), priorities.end(), nodes_.begin() + static_cast<std::ptrdiff_t>(leaves_));
  for (size_t node = leaves_ - 1; node >= 1; --node) nodes_[node] = nodes_[2 * node] + nodes_[2 * node + 1];
}

}  // namespace opac

#include "opac/sim/observation_history.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace opac {

int HistoryTermLayout::frame_size() const {
  int n = action ? act_dim : 0;
  for (const HistorySpan& s : sources) n += s.size;
  return n;
}

ObservationHistory::ObservationHistory(std::vector<HistoryTermLayout> terms) {
  for (HistoryTermLayout& layout : terms) {
    if (layout.length < 1) throw std::invalid_argument("a history term holds at least one frame");
    Term t;
    t.frames.assign(static_cast<size_t>(layout.size()), 0.0);
    t.layout = std::move(layout);
    terms_.push_back(std::move(t));
  }
}

void ObservationHistory::fill_frame(const Term& t, const std::vector<double>& obs, const std::vector<double>* action,
                                    double* frame) const {
  for (const HistorySpan& s : t.layout.sources) {
    if (static_cast<size_t>(s.offset + s.size) > obs.size()) {
      throw std::invalid_argument("history: the observation has " + std::to_string(obs.size()) + " values, a term needs " +
                                  std::to_string(s.offset + s.size));
    }
    frame = std::copy(obs.begin() + s.offset, obs.begin() + s.offset + s.size, frame);
  }
  if (!t.layout.action) return;
  if (action == nullptr) {
    std::fill(frame, frame + t.layout.act_dim, 0.0);
    return;
  }
  if (action->size() != static_cast<size_t>(t.layout.act_dim)) {
    throw std::invalid_argument("history: an action of " + std::to_string(action->size()) + " values, the task takes " +
                                std::to_string(t.layout.act_dim));
  }
  std::copy(action->begin(), action->end(), frame);
}

void ObservationHistory::reset(const std::vector<double>& obs) {
  for (Term& t : terms_) {
    const int n = t.layout.frame_size();
    fill_frame(t, obs, nullptr, t.frames.data());
    for (int k = 1; k < t.layout.length; ++k) std::copy(t.frames.begin(), t.frames.begin() + n, t.frames.begin() + k * n);
  }
}

void ObservationHistory::push(const std::vector<double>& obs, const std::vector<double>& action) {
  for (Term& t : terms_) {
    const int n = t.layout.frame_size();
    // The oldest frame drops out; the others move one place back.
    std::copy_backward(t.frames.begin(), t.frames.end() - n, t.frames.end());
    fill_frame(t, obs, &action, t.frames.data());
  }
}

void ObservationHistory::write(std::vector<double>& obs) const {
  for (const Term& t : terms_) {
    if (static_cast<size_t>(t.layout.offset) + t.frames.size() > obs.size()) {
      throw std::invalid_argument("history: the observation has " + std::to_string(obs.size()) + " values, a term needs " +
                                  std::to_string(t.layout.offset + t.frames.size()));
    }
    std::copy(t.frames.begin(), t.frames.end(), obs.begin() + t.layout.offset);
  }
}

}  // namespace opac

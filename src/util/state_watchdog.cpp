#include "opac/util/state_watchdog.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace opac {

const char* to_string(WatchdogState s) {
  switch (s) {
    case WatchdogState::kWaiting: return "waiting for the first joint state";
    case WatchdogState::kOk: return "running";
    case WatchdogState::kStale: return "joint states stale";
    case WatchdogState::kBadState: return "bad joint state";
  }
  return "?";
}

StateWatchdog::StateWatchdog(double period, double stale_periods) : period_(period), stale_after_(period * stale_periods) {
  if (!(period > 0) || !std::isfinite(period)) throw std::invalid_argument("the control period must be positive");
  if (!(stale_periods >= 1) || !std::isfinite(stale_periods)) {
    throw std::invalid_argument("stale_periods must be at least 1");
  }
}

void StateWatchdog::on_state(double now, bool good, const std::string& why) {
  last_ = now;
  seen_ = true;
  good_ = good;
  why_ = why;
}

WatchdogState StateWatchdog::check(double now) const {
  if (!seen_) return WatchdogState::kWaiting;
  if (now - last_ > stale_after_) return WatchdogState::kStale;
  return good_ ? WatchdogState::kOk : WatchdogState::kBadState;
}

std::string StateWatchdog::describe(double now) const {
  const WatchdogState s = check(now);
  char age[64];
  std::snprintf(age, sizeof(age), "%.3f s (%.1f periods)", now - last_, (now - last_) / period_);
  switch (s) {
    case WatchdogState::kWaiting: return "waiting for the first joint state; sending the safe command";
    case WatchdogState::kOk: return "running";
    case WatchdogState::kStale: return std::string("the last joint state is ") + age + " old; sending the safe command";
    case WatchdogState::kBadState: return "the last joint state is unusable (" + why_ + "); sending the safe command";
  }
  return "";
}

}  // namespace opac

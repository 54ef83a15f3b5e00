// The watchdog of a controller: states older than a number of control
// periods, or states with NaN, make the controller send its safe command
// until fresh, finite states return. Times are seconds of any one clock.
#pragma once

#include <string>

namespace opac {

enum class WatchdogState { kWaiting, kOk, kStale, kBadState };

const char* to_string(WatchdogState s);

class StateWatchdog {
 public:
  // Throws std::invalid_argument unless period > 0 and stale_periods >= 1.
  StateWatchdog(double period, double stale_periods);

  // A state arrived at `now`; `good` is false for NaN or a missing joint
  // (`why` says which).
  void on_state(double now, bool good, const std::string& why = "");
  // What the controller should do at `now`: kOk sends the policy's command,
  // anything else the safe command.
  WatchdogState check(double now) const;
  // Words for the diagnostics: the state and why.
  std::string describe(double now) const;
  double age(double now) const { return now - last_; }
  // Why the last state was bad ("" if it was good).
  const std::string& reason() const { return why_; }

 private:
  double period_, stale_after_;
  double last_ = 0;
  bool seen_ = false;
  bool good_ = false;
  std::string why_;
};

}  // namespace opac

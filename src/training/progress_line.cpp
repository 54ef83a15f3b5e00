#include "opac/training/progress_line.hpp"

#include <cmath>
#include <cstdio>

namespace opac {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof(buf), "%ldh%02ldm", s / 3600, (s / 60) % 60);
  } else if (s >= 60) {
    std::snprintf(buf, sizeof(buf), "%ldm%02lds", s / 60, s % 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%lds", s);
  }
  return buf;
}

std::string format_evaluation(const EvaluationResult& e) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "evaluation @ %lld: %.1f +- %.1f (min %.1f, max %.1f, %zu episodes)",
                static_cast<long long>(e.step), e.mean, e.std, e.min, e.max, e.returns.size());
  return buf;
}

std::string format_progress(const TrainerProgress& p) {
  const double percent = p.total_steps > 0 ? 100.0 * static_cast<double>(p.step) / static_cast<double>(p.total_steps) : 0;
  char buf[400];
  int n = std::snprintf(buf, sizeof(buf), "step %lld/%lld (%.1f%%) | %.0f steps/s | %.0f updates/s | ETA %s | last episode %.1f",
                        static_cast<long long>(p.step), static_cast<long long>(p.total_steps), percent,
                        p.env_steps_per_s, p.updates_per_s, p.training ? format_duration(p.eta_s).c_str() : "-",
                        p.last_episode_return);
  if (p.has_evaluation && n > 0 && static_cast<size_t>(n) < sizeof(buf)) {
    n += std::snprintf(buf + n, sizeof(buf) - n, " | last eval %.1f +- %.1f @ %lld", p.last_evaluation.mean,
                       p.last_evaluation.std, static_cast<long long>(p.last_evaluation.step));
  }
  if (p.has_value && n > 0 && static_cast<size_t>(n) < sizeof(buf)) {
    std::snprintf(buf + n, sizeof(buf) - n, " | value bias %+.1f (Q %.1f, return %.1f)", p.last_value.bias,
                  p.last_value.estimate, p.last_value.ret);
  }
  return buf;
}

void ProgressLine::show(const TrainerProgress& p) {
  if (terminal_) {
    out_ << "\r\033[K" << format_progress(p) << std::flush;
    open_ = true;
  } else {
    out_ << format_progress(p) << "\n" << std::flush;
  }
}

void ProgressLine::evaluation(const EvaluationResult& e) {
  if (open_) out_ << "\r\033[K";
  out_ << format_evaluation(e) << "\n" << std::flush;
  open_ = false;
}

void ProgressLine::finish() {
  if (open_) out_ << "\n" << std::flush;
  open_ = false;
}

}  // namespace opac

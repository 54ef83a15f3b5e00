#include "opac/training/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace opac {

EvaluationResult summarize_episodes(int64_t step, std::vector<double> returns, std::vector<int> lengths) {
  if (returns.empty() || returns.size() != lengths.size()) {
    throw std::invalid_argument("summarize_episodes: needs as many lengths as returns, at least one");
  }
  EvaluationResult r;
  r.step = step;
  const double n = static_cast<double>(returns.size());
  double sum = 0;
  for (double x : returns) sum += x;
  r.mean = sum / n;
  double sq = 0;
  for (double x : returns) sq += (x - r.mean) * (x - r.mean);
  r.std = std::sqrt(sq / n);  // population std over the episodes, as numpy's default
  r.min = *std::min_element(returns.begin(), returns.end());
  r.max = *std::max_element(returns.begin(), returns.end());
  r.returns = std::move(returns);
  r.lengths = std::move(lengths);
  return r;
}

}  // namespace opac

// Finiteness checks of stored values: what a checkpoint holds must be finite
// (a NaN or an infinity in a network, an optimiser moment or a transition is
// a damaged or diverged state, never one to resume from).
#pragma once

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace opac {

// Index of the first NaN or infinite value of values[0, n), or n if none.
template <typename T>
size_t first_non_finite(const T* values, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(values[i])) return i;
  }
  return n;
}

// "NaN", "+inf" or "-inf".
template <typename T>
std::string non_finite_name(T value) {
  if (std::isnan(value)) return "NaN";
  return value > 0 ? "+inf" : "-inf";
}

// Throws std::runtime_error "<what> holds NaN at index i" (or +inf, -inf)
// for the first non-finite value of values[0, n).
template <typename T>
void require_finite(const T* values, size_t n, const std::string& what) {
  const size_t i = first_non_finite(values, n);
  if (i < n) throw std::runtime_error(what + " holds " + non_finite_name(values[i]) + " at index " + std::to_string(i));
}

}  // namespace opac

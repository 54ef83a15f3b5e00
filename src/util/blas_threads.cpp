#include "opac/util/blas_threads.hpp"

#include <stdexcept>
#include <string>

extern "C" {
void openblas_set_num_threads(int num_threads);
int openblas_get_num_threads(void);
}

namespace opac {

int set_blas_threads(int n) {
  if (n < 1) throw std::invalid_argument("threads must be at least 1, got " + std::to_string(n));
  openblas_set_num_threads(n);
  return openblas_get_num_threads();
}

int blas_threads() { return openblas_get_num_threads(); }

}  // namespace opac

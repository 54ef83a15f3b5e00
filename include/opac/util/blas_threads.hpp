// The number of threads OpenBLAS uses for the matrix products.
#pragma once

namespace opac {

// Sets OpenBLAS's thread count (n >= 1); returns the count now in force.
int set_blas_threads(int n);
int blas_threads();

}  // namespace opac

#include "opac/util/line_buffered_stdio.hpp"

#include <cstdio>

namespace opac {

void line_buffer_stdio() {
  std::setvbuf(stdout, nullptr, _IOLBF, BUFSIZ);
  std::setvbuf(stderr, nullptr, _IOLBF, BUFSIZ);
}

}  // namespace opac

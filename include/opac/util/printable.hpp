// Text from outside (file contents, service requests) made safe to quote in
// a message: printable ASCII stays, backslash and every other byte become
// escapes (\\, \n, \t, \xff), and long text is cut with "...".
#pragma once

#include <cstddef>
#include <string>

namespace opac {

std::string printable(const std::string& text, size_t max_length = 200);

}  // namespace opac

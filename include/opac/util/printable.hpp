// Text read from a file, made safe to quote in a message: a damaged file's
// bytes never reach a terminal raw.
#pragma once

#include <string>

namespace opac {

// `text` with every byte outside printable ASCII written as \xNN (lower-case
// hex) and the backslash as \\; printable ASCII is kept as it is.
std::string printable(const std::string& text);

}  // namespace opac

#pragma once

namespace opac {

// Makes stdout and stderr line-buffered, so that a node's log lines reach a
// pipe or a file (`./opac train walker2d | tee train.log`) as they are
// written, not in blocks of several kilobytes. Call first thing in main(),
// before anything is printed.
void line_buffer_stdio();

}  // namespace opac

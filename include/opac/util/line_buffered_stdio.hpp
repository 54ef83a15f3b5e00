#pragma once

namespace opac {

// Makes stdout and stderr line-buffered, so that a node's log lines reach a
// pipe or a file (`./opac train walker2d | tee train.log`) as they are
// written, not in blocks of several kilobytes. Call first thing in main(),
// and in a nodelet's onInit(): a nodelet runs in a manager that is not ours
// (nodelet's own executable, in our launch files or in a user's), which
// leaves its stdout as it found it. glibc applies the change to a stream that
// has been written to already: what it holds goes out with the next line.
void line_buffer_stdio();

}  // namespace opac

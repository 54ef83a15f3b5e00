// The generations of a checkpoint: `path` is always the newest complete
// file; the ones before it are `path.1` (the one before), `path.2`, ...,
// `path.<keep-1>`. A write (write_checkpoint_file) first writes and flushes
// its temporary file, then makes room here (shifts path.k to path.k+1 and
// hard-links path as path.1), and only then renames the temporary file over
// path, so that at every instant path is a complete checkpoint.
#pragma once

#include <string>
#include <vector>

namespace opac {

// `path` for generation 0, `path.<generation>` otherwise.
std::string generation_path(const std::string& path, int generation);

// The generations of `path` that exist, newest first: path, then path.N in
// increasing N (whatever keep wrote them).
std::vector<std::string> existing_generations(const std::string& path);

// Makes room for a new newest file at `path`, keeping keep - 1 older ones:
// removes generations keep and above, shifts path.k to path.k+1 for k from
// keep - 2 down to 1, and hard-links path as path.1 (through a temporary
// name, so path.1 is replaced at once). path itself is not touched. Throws
// std::runtime_error naming the file and the cause; the files are complete
// whatever step failed.
void make_room_for_generation(const std::string& path, int keep);

}  // namespace opac

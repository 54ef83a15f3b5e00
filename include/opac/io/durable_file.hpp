// The pieces of a crash-safe file write shared by the checkpoint container
// and its generations: temporary names that carry the writer's pid, removal
// of the temporaries of writers that died, and flushing a folder's entries.
#pragma once

#include <string>

namespace opac {

// A name of its own for every temporary file next to `path`:
// <path>.tmp.<pid>.<n>, n counting up in this process.
std::string temporary_path_for(const std::string& path);

// Removes the temporary files next to `path` (<path>.tmp.<pid>.<n>) whose
// writer process no longer exists; those of live processes, this one
// included, stay. Returns how many it removed.
int remove_dead_writers_temporaries(const std::string& path);

// fsync()s the folder holding `path`, so that a rename or link into it
// survives a crash. Throws std::runtime_error naming the folder (a file
// system that cannot sync folders, EINVAL, counts as done).
void sync_folder_of(const std::string& path);

// "<what> '<path>': <strerror(errno)>".
std::string describe_errno(const std::string& what, const std::string& path);

}  // namespace opac

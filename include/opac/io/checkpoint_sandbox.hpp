// The checkpoint folder that service callers may read and write, and nothing
// outside it. ROS 1 has no authentication: anyone who reaches the master can
// call /opac/save_checkpoint and /opac/load_checkpoint, so the paths they
// name are resolved here before any file is opened.
//
//   - a relative path resolves inside the folder; an absolute one must lie
//     inside it;
//   - `..` that leaves the folder, and symlinks (in the folders on the way or
//     the file itself) that lead out of it, are refused;
//   - saving over an existing file that is not an opac checkpoint, or over a
//     folder, is refused;
//   - missing folders on the way of a save are created (inside the folder).
//
// Every refusal is a std::invalid_argument naming the path (escaped) and the
// reason. The checks resolve the path when they run; a local user who can
// swap folders for symlinks in between is outside what this guards against.
#pragma once

#include <string>

namespace opac {

class CheckpointSandbox {
 public:
  // `folder` is created if missing; throws std::runtime_error if it cannot be.
  explicit CheckpointSandbox(const std::string& folder);

  // The absolute path of the folder, with symlinks resolved.
  const std::string& folder() const { return root_; }

  // The resolved path to save to or load from, or std::invalid_argument.
  std::string resolve_for_save(const std::string& path) const;
  std::string resolve_for_load(const std::string& path) const;

 private:
  std::string resolve(const std::string& path) const;
  bool inside(const std::string& resolved) const;

  std::string root_;
};

}  // namespace opac

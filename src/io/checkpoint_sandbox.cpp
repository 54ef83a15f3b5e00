#include "opac/io/checkpoint_sandbox.hpp"

#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "opac/io/checkpoint_file.hpp"
#include "opac/util/printable.hpp"

namespace opac {
namespace fs = std::filesystem;

namespace {

[[noreturn]] void refuse(const std::string& path, const std::string& why) {
  throw std::invalid_argument("checkpoint path '" + printable(path) + "' " + why);
}

}  // namespace

CheckpointSandbox::CheckpointSandbox(const std::string& folder) {
  if (folder.empty()) throw std::runtime_error("the checkpoint folder is empty");
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw std::runtime_error("cannot create the checkpoint folder '" + printable(folder) + "': " + ec.message());
  const fs::path root = fs::canonical(folder, ec);
  if (ec || !fs::is_directory(root)) {
    throw std::runtime_error("the checkpoint folder '" + printable(folder) + "' is not a folder");
  }
  root_ = root.string();
}

bool CheckpointSandbox::inside(const std::string& resolved) const {
  return resolved.size() > root_.size() + 1 && resolved.compare(0, root_.size(), root_) == 0 &&
         resolved[root_.size()] == '/';
}

std::string CheckpointSandbox::resolve(const std::string& path) const {
  if (path.empty()) refuse(path, "is empty");
  if (path.find('\0') != std::string::npos) refuse(path, "holds a NUL byte");
  fs::path p(path);
  if (p.is_relative()) p = fs::path(root_) / p;
  // Symlinks in the existing part of the path (the file itself included)
  // are followed here, so a link that leads out is caught below.
  std::error_code ec;
  const fs::path resolved = fs::weakly_canonical(p.lexically_normal(), ec);
  if (ec) refuse(path, "cannot be resolved: " + ec.message());
  const std::string r = resolved.string();
  if (!inside(r)) {
    refuse(path, "is outside the checkpoint folder '" + printable(root_) +
                     "' (agent parameter ~checkpoint_dir); only paths inside it are served");
  }
  if (fs::is_directory(resolved, ec)) refuse(path, "is a folder, not a file");
  return r;
}

std::string CheckpointSandbox::resolve_for_save(const std::string& path) const {
  const std::string r = resolve(path);
  std::error_code ec;
  if (fs::exists(r, ec) && !has_checkpoint_magic(r)) {
    refuse(path, "names an existing file that is not an opac checkpoint; refusing to overwrite it");
  }
  fs::create_directories(fs::path(r).parent_path(), ec);
  if (ec) refuse(path, "has a folder that cannot be created: " + ec.message());
  return r;
}

std::string CheckpointSandbox::resolve_for_load(const std::string& path) const { return resolve(path); }

}  // namespace opac

#include "opac/io/durable_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace opac {
namespace {

namespace fs = std::filesystem;

// The pid of a temporary name "<base>.tmp.<pid>.<n>" for `base`, or 0 if
// `name` is not one.
pid_t writer_of(const std::string& name, const std::string& base) {
  const std::string prefix = base + ".tmp.";
  if (name.compare(0, prefix.size(), prefix) != 0) return 0;
  const std::string rest = name.substr(prefix.size());
  const auto dot = rest.find('.');
  if (dot == 0 || dot == std::string::npos || dot + 1 == rest.size()) return 0;
  if (rest.find_first_not_of("0123456789") != dot) return 0;
  if (rest.find_first_not_of("0123456789", dot + 1) != std::string::npos) return 0;
  const long pid = std::strtol(rest.substr(0, dot).c_str(), nullptr, 10);
  return pid > 0 ? static_cast<pid_t>(pid) : 0;
}

fs::path folder_of(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

}  // namespace

std::string describe_errno(const std::string& what, const std::string& path) {
  return what + " '" + path + "': " + std::strerror(errno);
}

std::string temporary_path_for(const std::string& path) {
  static std::atomic<uint64_t> counter{0};
  return path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1));
}

int remove_dead_writers_temporaries(const std::string& path) {
  const std::string base = fs::path(path).filename().string();
  std::error_code ec;
  fs::directory_iterator it(folder_of(path), ec);
  if (ec) return 0;  // the write that follows reports an unusable folder
  int removed = 0;
  for (const auto& entry : it) {
    const pid_t pid = writer_of(entry.path().filename().string(), base);
    if (pid == 0 || pid == ::getpid()) continue;
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
    if (fs::remove(entry.path(), ec)) ++removed;
  }
  return removed;
}

void sync_folder_of(const std::string& path) {
  const std::string folder = folder_of(path).string();
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(describe_errno("cannot open folder", folder));
  if (::fsync(fd) != 0 && errno != EINVAL) {
    const std::string message = describe_errno("cannot flush folder", folder);
    ::close(fd);
    throw std::runtime_error(message);
  }
  ::close(fd);
}

}  // namespace opac

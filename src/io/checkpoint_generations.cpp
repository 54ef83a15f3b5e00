#include "opac/io/checkpoint_generations.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <utility>

#include "opac/io/durable_file.hpp"

namespace opac {
namespace {

namespace fs = std::filesystem;

// The generation number N of a file name "<base>.N" (N >= 1), or 0.
int generation_of(const std::string& name, const std::string& base) {
  if (name.size() <= base.size() + 1 || name.compare(0, base.size(), base) != 0 || name[base.size()] != '.') return 0;
  const std::string digits = name.substr(base.size() + 1);
  if (digits.size() > 6 || digits.find_first_not_of("0123456789") != std::string::npos || digits[0] == '0') return 0;
  return std::stoi(digits);
}

// The existing older generations of `path` as (N, file), in increasing N.
std::vector<std::pair<int, std::string>> older_generations(const std::string& path) {
  const fs::path p(path);
  const std::string base = p.filename().string();
  const fs::path folder = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  std::vector<std::pair<int, std::string>> found;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const int n = generation_of(it->path().filename().string(), base);
    if (n > 0) found.emplace_back(n, generation_path(path, n));
  }
  std::sort(found.begin(), found.end());
  return found;
}

}  // namespace

std::string generation_path(const std::string& path, int generation) {
  return generation == 0 ? path : path + "." + std::to_string(generation);
}

std::vector<std::string> existing_generations(const std::string& path) {
  std::vector<std::string> found;
  std::error_code ec;
  if (fs::exists(path, ec)) found.push_back(path);
  for (const auto& [n, file] : older_generations(path)) found.push_back(file);
  return found;
}

void make_room_for_generation(const std::string& path, int keep) {
  if (keep < 1) throw std::invalid_argument("checkpoint generations: keep must be at least 1");
  const auto older = older_generations(path);
  for (const auto& [n, file] : older) {
    if (n >= keep && std::remove(file.c_str()) != 0 && errno != ENOENT) {
      throw std::runtime_error(describe_errno("cannot remove old checkpoint", file));
    }
  }
  if (keep == 1) return;
  // Oldest first, each onto the next number (replacing the one there, which
  // has moved on already or is one too many).
  for (auto it = older.rbegin(); it != older.rend(); ++it) {
    if (it->first > keep - 2) continue;
    const std::string to = generation_path(path, it->first + 1);
    if (std::rename(it->second.c_str(), to.c_str()) != 0 && errno != ENOENT) {
      throw std::runtime_error(describe_errno("cannot move old checkpoint to '" + to + "' from", it->second));
    }
  }
  const std::string link = temporary_path_for(path);
  if (::link(path.c_str(), link.c_str()) != 0) {
    if (errno == ENOENT) return;  // no checkpoint yet
    throw std::runtime_error(describe_errno("cannot keep the previous checkpoint (a hard link of it, " + link +
                                                "; set checkpoint_keep to 1 where links are impossible)",
                                            path));
  }
  const std::string previous = generation_path(path, 1);
  if (std::rename(link.c_str(), previous.c_str()) != 0) {
    const std::string message = describe_errno("cannot keep the previous checkpoint as", previous);
    ::unlink(link.c_str());
    throw std::runtime_error(message);
  }
}

}  // namespace opac

#include "opac/io/checkpoint_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <mutex>
#include <stdexcept>

#include "opac/io/byte_stream.hpp"
#include "opac/io/checkpoint_generations.hpp"
#include "opac/io/durable_file.hpp"

namespace opac {
namespace {

constexpr char kMagic[8] = {'O', 'P', 'A', 'C', 'C', 'K', 'P', 'T'};
constexpr size_t kHeader = sizeof(kMagic) + sizeof(uint32_t) + sizeof(uint64_t);

std::array<uint32_t, 256> make_crc_table() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

// The test hook (set_checkpoint_write_hook) and the commits of this process.
std::mutex hook_mutex;
CheckpointWriteHook write_hook;
size_t hook_chunk_bytes = 0;
std::mutex commit_mutex;

void notify(const CheckpointWriteHook& hook, const char* stage, size_t written, size_t total) {
  if (hook) hook(stage, written, total);
}

// Writes `bytes` to a new file `tmp` and fsyncs it; the errors name the
// checkpoint `path` and the cause.
void write_temporary(const std::string& tmp, const std::string& path, const std::vector<uint8_t>& bytes,
                     const CheckpointWriteHook& hook, size_t chunk_bytes) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(describe_errno("cannot create checkpoint", tmp));
  try {
    const size_t chunk = chunk_bytes > 0 ? chunk_bytes : bytes.size();
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd, bytes.data() + done, std::min(chunk, bytes.size() - done));
      if (n < 0) {
        if (errno == EINTR) continue;
        throw std::runtime_error(describe_errno("cannot write checkpoint", path));
      }
      done += static_cast<size_t>(n);
      notify(hook, "chunk", done, bytes.size());
    }
    if (::fsync(fd) != 0) throw std::runtime_error(describe_errno("cannot flush checkpoint", path));
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const std::string message = describe_errno("cannot close checkpoint", path);
    ::unlink(tmp.c_str());
    throw std::runtime_error(message);
  }
  notify(hook, "synced", bytes.size(), bytes.size());
}

}  // namespace

uint32_t crc32(const uint8_t* data, size_t size) {
  static const std::array<uint32_t, 256> table = make_crc_table();
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) c = table[(c ^ data[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::vector<uint8_t> seal_checkpoint(const std::vector<uint8_t>& payload) {
  ByteWriter out;
  out.put_bytes(kMagic, sizeof(kMagic));
  out.put<uint32_t>(kCheckpointVersion);
  out.put<uint64_t>(payload.size());
  out.put_bytes(payload.data(), payload.size());
  out.put<uint32_t>(crc32(out.bytes().data(), out.bytes().size()));
  return out.take();
}

std::vector<uint8_t> unseal_checkpoint(const std::vector<uint8_t>& bytes, const std::string& name) {
  if (bytes.size() < kHeader + sizeof(uint32_t) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw std::runtime_error("'" + name + "' is not an opac checkpoint");
  }
  ByteReader r(bytes);
  char magic[sizeof(kMagic)];
  r.get_bytes(magic, sizeof(magic));
  const auto version = r.get<uint32_t>();
  if (version != kCheckpointVersion) {
    throw std::runtime_error("checkpoint '" + name + "' has format version " + std::to_string(version) +
                             ", this build reads version " + std::to_string(kCheckpointVersion));
  }
  const auto size = r.get<uint64_t>();
  if (size != bytes.size() - kHeader - sizeof(uint32_t)) {
    throw std::runtime_error("checkpoint '" + name + "' is truncated or has trailing bytes");
  }
  uint32_t stored;
  std::memcpy(&stored, bytes.data() + bytes.size() - sizeof(uint32_t), sizeof(uint32_t));
  if (stored != crc32(bytes.data(), bytes.size() - sizeof(uint32_t))) {
    throw std::runtime_error("checkpoint '" + name + "' is corrupt (checksum mismatch)");
  }
  return std::vector<uint8_t>(bytes.begin() + kHeader, bytes.end() - sizeof(uint32_t));
}

void write_checkpoint_file(const std::string& path, const std::vector<uint8_t>& payload, int keep) {
  if (path.empty()) throw std::runtime_error("checkpoint path is empty");
  if (keep < 1) throw std::invalid_argument("write_checkpoint_file: keep must be at least 1");
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    throw std::runtime_error("cannot write checkpoint '" + path + "': it exists and is not a regular file");
  }
  CheckpointWriteHook hook;
  size_t chunk_bytes;
  {
    std::lock_guard<std::mutex> lock(hook_mutex);
    hook = write_hook;
    chunk_bytes = hook_chunk_bytes;
  }
  const std::vector<uint8_t> bytes = seal_checkpoint(payload);
  remove_dead_writers_temporaries(path);
  // A name of its own for every write, so that concurrent saves to one path
  // (service threads, periodic checkpoints) never share a temporary file.
  const std::string tmp = temporary_path_for(path);
  write_temporary(tmp, path, bytes, hook, chunk_bytes);
  // From here on the new checkpoint is complete on disk; commits to the
  // same path follow one another.
  std::lock_guard<std::mutex> lock(commit_mutex);
  try {
    make_room_for_generation(path, keep);
  } catch (...) {
    ::unlink(tmp.c_str());
    throw;
  }
  notify(hook, "rotated", bytes.size(), bytes.size());
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string message = describe_errno("cannot move checkpoint into place at", path);
    ::unlink(tmp.c_str());
    throw std::runtime_error(message);
  }
  sync_folder_of(path);
  notify(hook, "renamed", bytes.size(), bytes.size());
}

std::vector<uint8_t> read_checkpoint_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(describe_errno("cannot open checkpoint", path));
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw std::runtime_error(describe_errno("cannot read checkpoint", path));
  return unseal_checkpoint(bytes, path);
}

void set_checkpoint_write_hook(CheckpointWriteHook hook, size_t chunk_bytes) {
  std::lock_guard<std::mutex> lock(hook_mutex);
  write_hook = std::move(hook);
  hook_chunk_bytes = chunk_bytes;
}

bool has_checkpoint_magic(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[sizeof(kMagic)] = {};
  in.read(magic, sizeof(magic));
  return in.gcount() == static_cast<std::streamsize>(sizeof(magic)) && std::memcmp(magic, kMagic, sizeof(kMagic)) == 0;
}

}  // namespace opac

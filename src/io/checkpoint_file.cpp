#include "opac/io/checkpoint_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "opac/io/byte_stream.hpp"

namespace opac {
namespace {

constexpr char kMagic[8] = {'O', 'P', 'A', 'C', 'C', 'K', 'P', 'T'};

std::array<uint32_t, 256> make_crc_table() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

std::string system_error(const std::string& what, const std::string& path) {
  return what + " '" + path + "': " + std::strerror(errno);
}

void write_all(int fd, const uint8_t* data, size_t size, const std::string& path) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(system_error("cannot write checkpoint", path));
    }
    data += n;
    size -= static_cast<size_t>(n);
  }
}

}  // namespace

uint32_t crc32(const uint8_t* data, size_t size) {
  static const std::array<uint32_t, 256> table = make_crc_table();
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) c = table[(c ^ data[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

void write_checkpoint_file(const std::string& path, const std::vector<uint8_t>& payload) {
  if (path.empty()) throw std::runtime_error("checkpoint path is empty");
  ByteWriter out;
  out.put_bytes(kMagic, sizeof(kMagic));
  out.put<uint32_t>(kCheckpointVersion);
  out.put<uint64_t>(payload.size());
  out.put_bytes(payload.data(), payload.size());
  out.put<uint32_t>(crc32(out.bytes().data(), out.bytes().size()));
  const std::vector<uint8_t>& bytes = out.bytes();

  // A name of its own for every write, so that concurrent saves to one path
  // (service threads, periodic checkpoints) never share a temporary file.
  static std::atomic<uint64_t> counter{0};
  const std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(system_error("cannot create checkpoint", tmp));
  try {
    write_all(fd, bytes.data(), bytes.size(), tmp);
    if (::fsync(fd) != 0) throw std::runtime_error(system_error("cannot flush checkpoint", tmp));
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error(system_error("cannot close checkpoint", tmp));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string message = system_error("cannot move checkpoint into place at", path);
    ::unlink(tmp.c_str());
    throw std::runtime_error(message);
  }
}

std::vector<uint8_t> read_checkpoint_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(system_error("cannot open checkpoint", path));
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw std::runtime_error(system_error("cannot read checkpoint", path));
  const size_t header = sizeof(kMagic) + sizeof(uint32_t) + sizeof(uint64_t);
  if (bytes.size() < header + sizeof(uint32_t) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw std::runtime_error("'" + path + "' is not an opac checkpoint");
  }
  ByteReader r(bytes);
  char magic[sizeof(kMagic)];
  r.get_bytes(magic, sizeof(magic));
  const auto version = r.get<uint32_t>();
  if (version != kCheckpointVersion) {
    throw std::runtime_error("checkpoint '" + path + "' has format version " + std::to_string(version) +
                             ", this build reads version " + std::to_string(kCheckpointVersion));
  }
  const auto size = r.get<uint64_t>();
  if (size != bytes.size() - header - sizeof(uint32_t)) {
    throw std::runtime_error("checkpoint '" + path + "' is truncated or has trailing bytes");
  }
  uint32_t stored;
  std::memcpy(&stored, bytes.data() + bytes.size() - sizeof(uint32_t), sizeof(uint32_t));
  if (stored != crc32(bytes.data(), bytes.size() - sizeof(uint32_t))) {
    throw std::runtime_error("checkpoint '" + path + "' is corrupt (checksum mismatch)");
  }
  return std::vector<uint8_t>(bytes.begin() + header, bytes.end() - sizeof(uint32_t));
}

bool has_checkpoint_magic(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[sizeof(kMagic)] = {};
  in.read(magic, sizeof(magic));
  return in.gcount() == static_cast<std::streamsize>(sizeof(magic)) && std::memcmp(magic, kMagic, sizeof(kMagic)) == 0;
}

}  // namespace opac

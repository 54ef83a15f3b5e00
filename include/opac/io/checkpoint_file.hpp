// The checkpoint file: a self-describing, checksummed container, written
// atomically (to a temporary file in the same folder, flushed and fsync'ed,
// then renamed over the target), so a crash never leaves half a checkpoint.
//
// Layout (little-endian):
//   "OPACCKPT"            8 bytes magic
//   uint32 version        kCheckpointVersion
//   uint64 payload size
//   payload               the trainer's sections (see Trainer::save_checkpoint)
//   uint32 CRC-32         of everything before it
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace opac {

constexpr uint32_t kCheckpointVersion = 1;

uint32_t crc32(const uint8_t* data, size_t size);

// Writes `payload` inside the container to `path` atomically. Throws
// std::runtime_error naming the path and the reason; on failure the old file
// (if any) is untouched and no temporary file is left behind.
void write_checkpoint_file(const std::string& path, const std::vector<uint8_t>& payload);

// Reads and verifies a container; returns its payload. Throws
// std::runtime_error for a missing, unreadable, truncated, corrupt (checksum)
// or foreign file, saying which.
std::vector<uint8_t> read_checkpoint_file(const std::string& path);

// Whether the file at `path` starts with the checkpoint magic (says nothing
// about the rest of it); false for a missing or unreadable file.
bool has_checkpoint_magic(const std::string& path);

}  // namespace opac

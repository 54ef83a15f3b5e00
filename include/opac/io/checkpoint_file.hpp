// The checkpoint file: a self-describing, checksummed container, written
// atomically and durably (to a temporary file in the same folder, flushed
// and fsync'ed, renamed over the target, then the folder fsync'ed), so a
// crash never leaves half a checkpoint at the target.
//
// Layout (little-endian):
//   "OPACCKPT"            8 bytes magic
//   uint32 version        kCheckpointVersion
//   uint64 payload size
//   payload               the trainer's run state (see training/run_state.hpp)
//   uint32 CRC-32         of everything before it
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace opac {

constexpr uint32_t kCheckpointVersion = 1;

uint32_t crc32(const uint8_t* data, size_t size);

// The container around `payload`.
std::vector<uint8_t> seal_checkpoint(const std::vector<uint8_t>& payload);
// The payload of a container; throws std::runtime_error for a truncated,
// corrupt (checksum) or foreign one, naming it `name` in the message.
std::vector<uint8_t> unseal_checkpoint(const std::vector<uint8_t>& bytes, const std::string& name);

// Writes `payload` inside the container to `path`, keeping the keep - 1
// generations before it (checkpoint_generations.hpp; keep >= 1). First
// removes the temporary files of writers that died (path.tmp.<pid>.<n>
// whose process is gone). Throws std::runtime_error naming the path and the
// cause (for example "No space left on device"); on failure `path` holds the
// previous checkpoint, complete, and no temporary file is left behind.
void write_checkpoint_file(const std::string& path, const std::vector<uint8_t>& payload, int keep = 1);

// Reads and verifies a container; returns its payload. Throws
// std::runtime_error for a missing, unreadable, truncated, corrupt (checksum)
// or foreign file, saying which.
std::vector<uint8_t> read_checkpoint_file(const std::string& path);

// Whether the file at `path` starts with the checkpoint magic (says nothing
// about the rest of it); false for a missing or unreadable file.
bool has_checkpoint_magic(const std::string& path);

// For tests: called during every write_checkpoint_file of this process at
// each stage, "chunk" after each chunk of the temporary file (chunk_bytes
// each; 0 = all at once), "synced" after it is fsync'ed, "rotated" after the
// older generations are shifted, "renamed" after it replaced the target,
// with the bytes written and the total. A hook may block there, or the test
// may kill the process. An empty hook removes it.
using CheckpointWriteHook = std::function<void(const char* stage, size_t written, size_t total)>;
void set_checkpoint_write_hook(CheckpointWriteHook hook, size_t chunk_bytes = 0);

}  // namespace opac

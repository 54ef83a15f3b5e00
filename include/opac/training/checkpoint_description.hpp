// A checkpoint described as JSON: its container (format version, payload
// size, checked against its CRC-32) and the trainer's run state in it
// (task, preset, the learner's settings, the counters, every evaluation,
// whether and what replay buffer it holds). `opac_train --describe FILE`
// prints it; scripts read that instead of the byte layout.
#pragma once

#include <string>

namespace opac {

// Throws std::runtime_error for a missing, unreadable, truncated, corrupt or
// foreign file, saying which (as loading it would).
std::string describe_checkpoint_json(const std::string& path);

}  // namespace opac

// A generator's whole state (util/random.hpp) in the checkpoint byte
// format (byte_stream.hpp): four uint64 words, a uint8 flag of the cached
// normal, the cached normal as a double.
#pragma once

#include "opac/io/byte_stream.hpp"
#include "opac/util/random.hpp"

namespace opac {

void write_random(ByteWriter& out, const Random& rng);
// Throws std::runtime_error, changing nothing, for bytes no generator
// wrote: truncated, a flag other than 0 or 1, or a state Random refuses.
void read_random(ByteReader& in, Random& rng);

}  // namespace opac

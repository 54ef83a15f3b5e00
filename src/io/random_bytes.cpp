#include "opac/io/random_bytes.hpp"

#include <stdexcept>

namespace opac {

void write_random(ByteWriter& out, const Random& rng) {
  const Random::State s = rng.state();
  for (uint64_t word : s.words) out.put(word);
  out.put<uint8_t>(s.has_cached_normal ? 1 : 0);
  out.put(s.cached_normal);
}

void read_random(ByteReader& in, Random& rng) {
  Random::State s;
  for (auto& word : s.words) word = in.get<uint64_t>();
  const auto has_cached = in.get<uint8_t>();
  s.cached_normal = in.get<double>();
  if (has_cached > 1) throw std::runtime_error("serialised generator has a bad cached-normal flag");
  s.has_cached_normal = has_cached != 0;
  rng.set_state(s);
}

}  // namespace opac

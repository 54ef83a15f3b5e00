#include "opac/nn/precision.hpp"

namespace opac {

std::string to_string(Precision precision) { return precision == Precision::kBf16 ? "bf16" : "fp32"; }

}  // namespace opac

#include "opac/nn/precision.hpp"

#include <stdexcept>

namespace opac {

std::string to_string(Precision precision) { return precision == Precision::kBf16 ? "bf16" : "fp32"; }

Precision precision_from_string(const std::string& name) {
  if (name == "fp32") return Precision::kFp32;
  if (name == "bf16") return Precision::kBf16;
  throw std::invalid_argument("precision '" + name + "' is unknown (fp32, bf16)");
}

}  // namespace opac

// Little binary writer and bounds-checked reader used by every serialised
// piece of state (networks, optimisers, learner, replay buffer, checkpoints).
// Values are written in the machine's native byte order (little-endian on
// every platform we build for); the reader throws on any overrun.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace opac {

// The longest name (a task's, a preset's) a checkpoint holds, in bytes.
constexpr size_t kMaxNameBytes = 256;

class ByteWriter {
 public:
  template <typename T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable<T>::value, "put() takes plain values");
    put_bytes(&value, sizeof(T));
  }
  template <typename T>
  void put_array(const T* data, size_t count) {
    static_assert(std::is_trivially_copyable<T>::value, "put_array() takes plain values");
    put<uint64_t>(count);
    put_bytes(data, sizeof(T) * count);
  }
  void put_string(const std::string& s) { put_array(s.data(), s.size()); }
  void put_bytes(const void* data, size_t n) {
    const auto* p = static_cast<const uint8_t*>(data);
    bytes_.insert(bytes_.end(), p, p + n);
  }
  const std::vector<uint8_t>& bytes() const { return bytes_; }
  std::vector<uint8_t> take() { return std::move(bytes_); }

 private:
  std::vector<uint8_t> bytes_;
};

class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  explicit ByteReader(const std::vector<uint8_t>& bytes) : ByteReader(bytes.data(), bytes.size()) {}

  template <typename T>
  T get() {
    static_assert(std::is_trivially_copyable<T>::value, "get() takes plain values");
    T value;
    get_bytes(&value, sizeof(T));
    return value;
  }
  // Reads an array written by put_array into `data`, which must hold exactly
  // `expected_count` elements; `what` names the field in the error message.
  template <typename T>
  void get_array(T* data, size_t expected_count, const char* what) {
    const uint64_t count = get<uint64_t>();
    if (count != expected_count) {
      throw std::runtime_error(std::string("serialised ") + what + " has " + std::to_string(count) +
                               " elements, expected " + std::to_string(expected_count));
    }
    get_bytes(data, sizeof(T) * count);
  }
  std::string get_string(size_t max_size = 1 << 20) {
    const uint64_t n = get<uint64_t>();
    if (n > max_size || n > remaining()) throw std::runtime_error("serialised string is too long or truncated");
    std::string s(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n;
    return s;
  }
  void get_bytes(void* out, size_t n) {
    if (n > remaining()) {
      throw std::runtime_error("serialised data is truncated: wanted " + std::to_string(n) + " more bytes, " +
                               std::to_string(remaining()) + " left");
    }
    if (n == 0) return;  // `out` may be the null data() of an empty vector
    std::memcpy(out, data_ + pos_, n);
    pos_ += n;
  }
  size_t remaining() const { return size_ - pos_; }
  size_t position() const { return pos_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

}  // namespace opac

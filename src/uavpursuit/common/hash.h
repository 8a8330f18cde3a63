// FNV-1a 64-bit over raw bytes: the golden-hash tests hash raw state bytes after N steps.
#pragma once

#include <cstddef>
#include <cstdint>

namespace uavpursuit {

class Fnv1a64 {
 public:
  void Add(const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) {
      h_ ^= p[i];
      h_ *= 0x100000001B3ULL;
    }
  }
  template <typename T>
  void AddValue(const T& v) { Add(&v, sizeof(T)); }
  uint64_t digest() const { return h_; }

 private:
  uint64_t h_ = 0xCBF29CE484222325ULL;
};

}  // namespace uavpursuit

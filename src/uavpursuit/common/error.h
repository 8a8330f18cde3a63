// Error tiers (see docs/design.md "Errors"):
//  - InputError: something the user controls (file, flag, checkpoint) is wrong. Thrown with a one-line
//    message naming the file, the key and the broken rule; apps/ catch it and exit with code 2.
//  - UAVP_CHECK: an internal invariant; always on, prints both sides and aborts via std::logic_error.
//  - UAVP_DCHECK: hot-loop invariant; compiled (so it keeps building) but only evaluated in debug builds.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace uavpursuit {

/// `s` with control characters written as escapes ("\n", "\x03"), so that text quoted from a file (YAML
/// multi-line scalars, bytes a parser kept) cannot break a one-line message. Idempotent.
inline std::string OneLine(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c != 0x7F) {
      out += ch;
    } else if (c == '\n') {
      out += "\\n";
    } else {
      static const char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xF];
    }
  }
  return out;
}

/// A user-facing input error (bad file, key, value, flag, checkpoint). Exit code 2. Its message is one line
/// whatever a thrower quotes into it (OneLine; found by fuzz/fuzz_experiment_config.cc: an `extends:` path
/// holding bytes yaml-cpp turned into a newline).
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(OneLine(what)) {}
};

/// Exit code used by apps/ for every InputError.
inline constexpr int kExitBadInput = 2;

namespace internal {
[[noreturn]] inline void CheckFailed(const char* file, int line, const std::string& msg) {
  std::ostringstream os;
  os << "internal check failed at " << file << ":" << line << ": " << msg;
  throw std::logic_error(os.str());
}
}  // namespace internal

}  // namespace uavpursuit

#define UAVP_CHECK(cond)                                                       \
  do {                                                                         \
    if (!(cond)) ::uavpursuit::internal::CheckFailed(__FILE__, __LINE__, #cond); \
  } while (0)

#define UAVP_CHECK_EQ(a, b)                                                     \
  do {                                                                          \
    const auto& uavp_a_ = (a);                                                  \
    const auto& uavp_b_ = (b);                                                  \
    if (!(uavp_a_ == uavp_b_)) {                                                \
      std::ostringstream uavp_os_;                                              \
      uavp_os_ << #a " == " #b " (" << uavp_a_ << " vs " << uavp_b_ << ")";     \
      ::uavpursuit::internal::CheckFailed(__FILE__, __LINE__, uavp_os_.str());  \
    }                                                                           \
  } while (0)

#ifdef NDEBUG
#define UAVP_DCHECK(cond) \
  do {                    \
    if (false) (void)(cond); \
  } while (0)
#else
#define UAVP_DCHECK(cond) UAVP_CHECK(cond)
#endif

// Error tiers (see docs/design.md "Errors"):
//  - InputError: something the user controls (file, flag, checkpoint) is wrong. Thrown with a one-line
//    message naming the file, the key and the broken rule; apps/ catch it and exit with code 2.
//  - UAVP_CHECK: an internal invariant; always on, prints both sides and aborts via std::logic_error.
//  - UAVP_DCHECK: hot-loop invariant; compiled (so it keeps building) but only evaluated in debug builds.
#pragma once

#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

namespace uavpursuit {

/// The length of the well-formed UTF-8 sequence at s[i] (RFC 3629: no overlong forms, no surrogates, at most
/// U+10FFFF), 0 if there is none.
inline size_t Utf8SequenceAt(const std::string& s, size_t i) {
  const auto at = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = at(i);
  if (c < 0x80) return 1;
  size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // the second byte's range
  if (c >= 0xC2 && c <= 0xDF) n = 2;
  else if (c == 0xE0) n = 3, lo = 0xA0;
  else if ((c >= 0xE1 && c <= 0xEC) || c == 0xEE || c == 0xEF) n = 3;
  else if (c == 0xED) n = 3, hi = 0x9F;
  else if (c == 0xF0) n = 4, lo = 0x90;
  else if (c >= 0xF1 && c <= 0xF3) n = 4;
  else if (c == 0xF4) n = 4, hi = 0x8F;
  if (n == 0 || i + n > s.size() || at(i + 1) < lo || at(i + 1) > hi) return 0;
  for (size_t k = 2; k < n; ++k)
    if (at(i + k) < 0x80 || at(i + k) > 0xBF) return 0;
  return n;
}

/// `s` with control characters and bytes that are not UTF-8 written as escapes ("\n", "\x03", "\xff"), so
/// that text quoted from a file (YAML multi-line scalars, bytes a parser kept, a binary file read as text)
/// cannot break a one-line message or a terminal, and a Python exception can decode it. Idempotent.
inline std::string OneLine(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  static const char kHex[] = "0123456789abcdef";
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    const size_t n = Utf8SequenceAt(s, i);
    // Characters that end a line or reorder a terminal's text are escaped too: NEL (U+0085), the line and
    // paragraph separators (U+2028/9) and the bidi controls (U+202A-E, U+2066-9), as \u{XXXX}.
    uint32_t cp = 0;
    if (n == 2) cp = (c & 0x1Fu) << 6 | (static_cast<unsigned char>(s[i + 1]) & 0x3Fu);
    if (n == 3)
      cp = (c & 0x0Fu) << 12 | (static_cast<unsigned char>(s[i + 1]) & 0x3Fu) << 6 |
           (static_cast<unsigned char>(s[i + 2]) & 0x3Fu);
    if (cp == 0x85 || cp == 0x2028 || cp == 0x2029 || (cp >= 0x202A && cp <= 0x202E) || (cp >= 0x2066 && cp <= 0x2069)) {
      static const char kHexU[] = "0123456789ABCDEF";
      out += "\\u{";
      for (int sh = 12; sh >= 0; sh -= 4) out += kHexU[(cp >> sh) & 0xF];
      out += "}";
      i += n;
      continue;
    }
    if (n > 1 || (n == 1 && c >= 0x20 && c != 0x7F)) {
      out.append(s, i, n);
      i += n;
      continue;
    }
    if (c == '\n') {
      out += "\\n";
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xF];
    }
    ++i;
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

#include "uavpursuit/common/names.h"

#include <cstdint>

namespace uavpursuit {

std::string NameProblem(const std::string& name, bool spaces) {
  if (name.empty()) return "must not be empty";
  if (name == "." || name == "..") return "must not be '.' or '..' (it names files and directories)";
  if (name.front() == ' ' || name.back() == ' ') return "must not begin or end with a space";
  for (size_t i = 0; i < name.size();) {
    const auto c = static_cast<unsigned char>(name[i]);
    // UTF-8: the sequence's length from its lead byte, then continuation bytes 10xxxxxx; no overlong forms,
    // surrogates or code points above U+10FFFF.
    int len = c < 0x80 ? 1 : (c >= 0xC2 && c <= 0xDF) ? 2 : (c >= 0xE0 && c <= 0xEF) ? 3 : (c >= 0xF0 && c <= 0xF4) ? 4 : 0;
    if (len == 0 || i + len > name.size()) return "must be UTF-8 text";
    for (int k = 1; k < len; ++k)
      if ((static_cast<unsigned char>(name[i + k]) & 0xC0) != 0x80) return "must be UTF-8 text";
    const auto c1 = len > 1 ? static_cast<unsigned char>(name[i + 1]) : 0;
    if ((c == 0xE0 && c1 < 0xA0) || (c == 0xED && c1 >= 0xA0) || (c == 0xF0 && c1 < 0x90) || (c == 0xF4 && c1 >= 0x90))
      return "must be UTF-8 text";
    // The code point, for the controls beyond ASCII: C1 (U+0080-U+009F, NEL a line break to some readers),
    // the line and paragraph separators, and the bidirectional marks that display a name other than it is.
    uint32_t cp = len == 1 ? c : c & (0xFF >> (len + 1));
    for (int k = 1; k < len; ++k) cp = (cp << 6) | (static_cast<unsigned char>(name[i + k]) & 0x3F);
    if (c < 0x20 || c == 0x7F || (cp >= 0x80 && cp <= 0x9F) || cp == 0x2028 || cp == 0x2029)
      return "must not hold control characters or line breaks";
    if (cp == 0x200E || cp == 0x200F || (cp >= 0x202A && cp <= 0x202E) || (cp >= 0x2066 && cp <= 0x2069))
      return "must not hold bidirectional text controls";
    if (c == ' ' && !spaces) return "must not hold spaces";
    if (c == '/' || c == '\\' || c == ',' || c == '"')
      return "must not hold '/', '\\', ',' or '\"' (it names files and fills CSV columns)";
    i += static_cast<size_t>(len);
  }
  return "";
}

}  // namespace uavpursuit

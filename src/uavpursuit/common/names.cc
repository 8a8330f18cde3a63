#include "uavpursuit/common/names.h"

namespace uavpursuit {

std::string NameProblem(const std::string& name, bool spaces) {
  if (name.empty()) return "must not be empty";
  if (name == "." || name == "..") return "must not be '.' or '..' (it names files and directories)";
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
    if (c < 0x20 || c == 0x7F) return "must not hold control characters";
    if (c == ' ' && !spaces) return "must not hold spaces";
    if (c == '/' || c == '\\' || c == ',' || c == '"')
      return "must not hold '/', '\\', ',' or '\"' (it names files and fills CSV columns)";
    i += static_cast<size_t>(len);
  }
  return "";
}

}  // namespace uavpursuit

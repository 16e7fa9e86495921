// Small string helpers shared by the modules.
#pragma once

#include <cctype>
#include <string>

namespace sv {

// `s` with ASCII letters lower-cased (file extensions, format names); other bytes unchanged.
inline std::string AsciiLower(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace sv

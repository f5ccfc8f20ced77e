# cmake -DIN=file.bvh -DOUT=file.cpp -P embed_text.cmake: the GENEA skeleton as a C++ string.
file(READ ${IN} text)
string(REPLACE "\r" "" text "${text}")
string(FIND "${text}" ")GENEA_BVH\"" bad)
if(NOT bad EQUAL -1)
  message(FATAL_ERROR "${IN} contains the raw-string delimiter")
endif()
file(WRITE ${OUT}.tmp "// Generated at build time from ${IN}; do not edit.\n"
  "#include \"motion/genea.hpp\"\n\nnamespace transgesture {\n\n"
  "const std::string& genea2022_skeleton_bvh() {\n"
  "  static const std::string text = R\"GENEA_BVH(${text})GENEA_BVH\";\n"
  "  return text;\n}\n\n}  // namespace transgesture\n")
file(RENAME ${OUT}.tmp ${OUT})

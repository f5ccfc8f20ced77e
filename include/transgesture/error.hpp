// Errors: every failure in the library is a transgesture::Error whose message names the
// file, line or field at fault. The library never calls exit(); the CLI prints what() on
// one line and returns non-zero.
#pragma once
#include <stdexcept>
#include <string>

namespace transgesture {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws Error("<where>: <what>") — the usual shape of our messages.
[[noreturn]] inline void fail(const std::string& where, const std::string& what) {
  throw Error(where + ": " + what);
}

}  // namespace transgesture

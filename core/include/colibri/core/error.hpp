// The one exception type for bad user input: it carries where the problem is (file, line, key).
#pragma once

#include <stdexcept>
#include <string>

namespace colibri {

/// Thrown for invalid input (a malformed log, parameter file, flag value). Command-line programs
/// map it to exit status 2 and print what() as one line. Programming errors use other types.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace colibri

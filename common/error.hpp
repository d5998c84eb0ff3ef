#pragma once
// One exception type for every bad input: the message already names the file, the field and what
// was expected, so a caller only has to print it.
#include <stdexcept>
#include <string>

namespace empc {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace empc

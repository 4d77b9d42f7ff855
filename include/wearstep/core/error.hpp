#pragma once
// The library reports problems by throwing wearstep::Error with a message meant for the user;
// only the command line decides how to show it and which exit code to use.
#include <stdexcept>
#include <string>

namespace wearstep {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A checkpoint that cannot be trusted (truncated, foreign, corrupted, wrong version).
class CheckpointError : public Error {
 public:
  using Error::Error;
};

// A case file or override that is refused (unknown key, missing key, value out of range).
class CaseError : public Error {
 public:
  using Error::Error;
};

}  // namespace wearstep

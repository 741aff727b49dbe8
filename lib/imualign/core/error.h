#pragma once
// The two exception types of imualign. Broken inputs (files, YAML, sizes, preconditions) throw;
// numerical outcomes (no motion, not identifiable, not converged) are result fields and never throw.
#include <stdexcept>
#include <string>

namespace imualign {

/// An input that cannot be used: a file, a YAML node, a CSV cell, a violated precondition.
/// what() is "<file>:<line>: <message>" when a location is known, else "<message>".
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message);
  InputError(std::string file, long line, const std::string& message);

  const std::string& file() const { return file_; }
  long line() const { return line_; }  ///< 1-based; 0 when unknown
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  long line_ = 0;
  std::string message_;
};

/// A failure while running a valid input (an output that cannot be written, an internal invariant).
class RuntimeFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws InputError(message) when condition is false: for argument preconditions of library functions.
void require(bool condition, const std::string& message);
/// The same for a literal message: no std::string is built unless the condition fails (a check inside a per-sample
/// loop would otherwise allocate on every call).
void require(bool condition, const char* message);

}  // namespace imualign

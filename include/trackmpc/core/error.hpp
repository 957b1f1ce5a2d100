#pragma once
// Errors of misuse. Set-up code throws these; real-time code never does (it returns a Status).
#include <stdexcept>
#include <string>

namespace trackmpc {

/// Base of every exception thrown by trackmpc.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An argument is wrong: its message starts with the argument's name and says what was
/// expected and what was given, e.g. "A: expected a 2x2 matrix, got 2x3".
class InvalidArgument : public Error {
 public:
  InvalidArgument(const std::string& argument, const std::string& what)
      : Error(argument + ": " + what), argument_(argument) {}
  const std::string& argument() const noexcept { return argument_; }

 private:
  std::string argument_;
};

/// Wrong matrix or vector dimensions (a kind of InvalidArgument).
class DimensionError : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

/// A set-up computation failed numerically (Riccati did not converge, an LP failed, an
/// invariant set is not finitely determined within the iteration cap, ...).
class NumericalError : public Error {
 public:
  using Error::Error;
};

/// A set-up problem has no solution (an empty constraint set, an unreachable requirement).
class InfeasibleError : public Error {
 public:
  using Error::Error;
};

/// A file could not be read or parsed; the message names the file, line, column and key.
class ParseError : public Error {
 public:
  ParseError(const std::string& file, int line, int column, const std::string& what)
      : Error(file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + what),
        file_(file),
        line_(line),
        column_(column) {}
  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }
  int column() const noexcept { return column_; }

 private:
  std::string file_;
  int line_;
  int column_;
};

}  // namespace trackmpc

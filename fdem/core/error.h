#pragma once
/// Error types of fdem and the process exit codes they map to.
///
/// Every message is one line that names the file, key or element and the
/// offending value, so that a user can fix the input without a debugger.

#include <stdexcept>
#include <string>

namespace fdem
{

/// Process exit codes of the `fdem` program (documented in docs/cli.md).
enum class ExitCode : int
{
  success = 0,
  runtime_error = 1, ///< I/O failure or internal error
  input_error = 2,   ///< malformed or inconsistent input
  diverged = 3,      ///< the run blew up (NaN or energy growth)
  interrupted = 4,   ///< stopped by SIGINT/SIGTERM, results finalised
  out_of_memory = 5  ///< an allocation failed (std::bad_alloc): the machine, not the input
};

/// Bad input: model file, mesh, material library or command line.
class InputError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// A run that diverged (non-finite state or energy blow-up).
class DivergenceError : public std::runtime_error
{
public:
  DivergenceError(const std::string& what, long step) : std::runtime_error(what), step_(step) {}
  long step() const { return step_; }

private:
  long step_;
};

} // namespace fdem

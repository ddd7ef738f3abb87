#pragma once
// The one error type of the project. Every failure that reaches a user is an effort::Error: it
// says what went wrong and where (file, field, line), and maps to an exit code or gRPC status.
#include <stdexcept>
#include <string>

namespace effort {

/// Error categories; they decide the CLI exit code and, later, the gRPC status code.
enum class ErrorCode {
  kInvalidArgument,    // bad user input: a value, a shape, a malformed file
  kConfig,             // an experiment/config error (CLI exits 2)
  kNotFound,           // a missing file, folder, plugin or key
  kIo,                 // a read/write failure of the operating system
  kInternal,           // a bug: an invariant that should never break
  kCancelled,          // the client gave up
  kDeadlineExceeded,   // the request's deadline passed before it was done
  kResourceExhausted,  // over a limit of concurrent work: retry later
  kUnauthenticated,    // a missing or wrong credential
  kUnavailable,        // the service is starting or shutting down
  kPermissionDenied,   // a request from where the server does not take them (a foreign Host or Origin)
};

/// The project's error: a message, optionally prefixed by a location ("file:line:col" or a path).
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, ErrorCode code = ErrorCode::kInvalidArgument)
      : std::runtime_error(message), code_(code) {}
  Error(ErrorCode code, const std::string& where, const std::string& message)
      : std::runtime_error(where.empty() ? message : where + ": " + message), code_(code) {}

  ErrorCode code() const { return code_; }
  int exit_code() const { return code_ == ErrorCode::kConfig ? 2 : 1; }

 private:
  ErrorCode code_;
};

}  // namespace effort

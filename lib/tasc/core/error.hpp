#pragma once
// Typed errors. Bad input (files, flags, model replies) throws one of these; the CLI turns it into
// one readable line on stderr and the documented exit code. Broken invariants are bugs: assert.
#include <stdexcept>
#include <string>

namespace tasc {

// Process exit codes, documented in the README.
enum class ExitCode : int {
  kSuccess = 0,
  kFailure = 1,   // anything else: I/O failure writing output, internal error
  kUsage = 2,     // bad command line: unknown flag, malformed number in an argument
  kBadInput = 3,  // bad input data: a file or a field in it is missing, corrupt or out of range
};

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, ExitCode code = ExitCode::kFailure)
      : std::runtime_error(message), code_(code) {}
  ExitCode exit_code() const { return code_; }

 private:
  ExitCode code_;
};

// A command-line argument is malformed. `argument` is the flag, e.g. "--q".
class UsageError : public Error {
 public:
  UsageError(const std::string& argument, const std::string& problem)
      : Error(argument + ": " + problem, ExitCode::kUsage) {}
};

// Input data is wrong. `source` is the file (or stream) it came from, `field` the key, column or
// line within it, `problem` what was expected. what() = "<source>: <field>: <problem>".
class InputError : public Error {
 public:
  InputError(std::string source, std::string field, std::string problem)
      : Error(compose(source, field, problem), ExitCode::kBadInput),
        source_(std::move(source)),
        field_(std::move(field)),
        problem_(std::move(problem)) {}
  const std::string& source() const { return source_; }
  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }

 private:
  static std::string compose(const std::string& s, const std::string& f, const std::string& p) {
    return f.empty() ? s + ": " + p : s + ": " + f + ": " + p;
  }
  std::string source_, field_, problem_;
};

// An output could not be written (folder not creatable, disk full). Exit code 1.
class OutputError : public Error {
 public:
  OutputError(const std::string& path, const std::string& problem)
      : Error(path + ": " + problem, ExitCode::kFailure) {}
};

}  // namespace tasc

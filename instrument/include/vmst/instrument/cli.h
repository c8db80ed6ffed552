// The `vmst` command line: a table of subcommands and a small option parser they share.
// Exit status: 0 success, 1 a run failed (a physics fault, a refused command), 2 a usage error or
// a protocol with problems, 3 a path that is not a readable session, 4 a write failed (full disk).
#pragma once

#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace vmst::cli {

inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitNotASession = 3;
inline constexpr int kExitWriteFailed = 4;

// A wrong command line: unknown subcommand or option, missing or malformed value.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parses `--name value`, `--name=value` and `--flag` options and positional arguments of one
// subcommand. Each option is declared where it is read; finish() then rejects anything
// undeclared and, for --help, prints the collected usage and reports that nothing should run.
class Options {
 public:
  Options(std::string command, std::string summary, std::span<const std::string> args);

  bool flag(std::string_view name, std::string_view help);
  std::optional<std::string> value(std::string_view name, std::string_view help);
  std::string value_or(std::string_view name, std::string_view fallback, std::string_view help);
  long integer_or(std::string_view name, long fallback, std::string_view help);
  double number_or(std::string_view name, double fallback, std::string_view help);
  // A comma-separated list of finite numbers, `--name 0.3,1,3`; an empty item, a malformed or
  // non-finite one is a UsageError naming the option and the item.
  std::vector<double> numbers_or(std::string_view name, std::span<const double> fallback, std::string_view help);
  // Positional arguments, between `min` and `max` of them.
  std::vector<std::string> positionals(std::string_view usage, std::size_t min, std::size_t max);

  // True when the command should run; false after --help was answered.
  bool finish();

 private:
  struct Arg {
    std::string text;
    bool used = false;
  };
  std::optional<std::string> take(std::string_view name, bool wants_value);

  std::string command_;
  std::string summary_;
  std::vector<Arg> args_;
  std::vector<std::string> help_lines_;
  std::string positional_usage_;
  bool wants_help_ = false;
};

struct Command {
  std::string_view name;
  std::string_view summary;
  int (*run)(std::span<const std::string> args);
};

// The subcommands of `vmst`, in the order --help lists them.
std::span<const Command> commands();

// The whole program: parses argv, dispatches, turns exceptions into messages and exit codes.
int run(int argc, const char* const* argv);

}  // namespace vmst::cli

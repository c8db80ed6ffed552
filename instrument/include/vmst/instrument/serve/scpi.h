// The SCPI / IEEE 488.2 program message parser of `vmst serve`: pure text in, commands out,
// no I/O and no state beyond one message. A message is one line; `;` separates its commands
// and a header without a leading `:` continues the previous command's path (SCPI-99 vol. 1,
// 6.2.4: `LOAD:STR 500;RATE 10` is LOAD:STR then LOAD:RATE). Common commands (`*IDN?`) leave
// the path alone. Parsing stops at the first error; the commands before it still run.
//
// Departure from SCPI: unit suffixes are case-sensitive and written as in protocol files
// (`kPa`, `deg/s`, `um`), because SCPI's case-insensitive `MPA` would be milli-pascal.
#pragma once

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "vmst/instrument/units.h"

namespace vmst::instrument::serve {

// Standard error codes of SCPI-99 vol. 2, 21.8 (negative) and the instrument's own (positive).
namespace error_code {
inline constexpr int kCommandError = -100;
inline constexpr int kInvalidCharacter = -101;
inline constexpr int kSyntaxError = -102;
inline constexpr int kDataTypeError = -104;
inline constexpr int kParameterNotAllowed = -108;
inline constexpr int kMissingParameter = -109;
inline constexpr int kHeaderSeparatorError = -111;
inline constexpr int kMnemonicTooLong = -112;
inline constexpr int kUndefinedHeader = -113;
inline constexpr int kNumericDataError = -120;
inline constexpr int kInvalidCharacterInNumber = -121;
inline constexpr int kInvalidSuffix = -131;
inline constexpr int kSuffixNotAllowed = -138;
inline constexpr int kIllegalCharacterData = -141;
inline constexpr int kStringDataError = -150;
inline constexpr int kExecutionError = -200;
inline constexpr int kSettingsConflict = -221;
inline constexpr int kDataOutOfRange = -222;
inline constexpr int kIllegalParameterValue = -224;
inline constexpr int kDataStale = -230;
inline constexpr int kHardwareError = -240;
inline constexpr int kSystemError = -310;
inline constexpr int kQueueOverflow = -350;
inline constexpr int kInputBufferOverrun = -363;
inline constexpr int kQueryInterrupted = -410;
// Instrument-specific (positive): faults the instrument reports of itself.
inline constexpr int kLoadNotReached = 101;
inline constexpr int kDriveStall = 105;
inline constexpr int kInstrumentFault = 110;
}  // namespace error_code

// The standard text of a code ("Undefined header"); "Device-specific error" for unknown ones.
std::string_view error_text(int code);

// An error as the queue holds it; `detail` is appended after ';' (SCPI-99 21.8.1).
struct ScpiError {
  int code = 0;
  std::string detail;
  std::string to_string() const;  // -113,"Undefined header;FOO:BAR"
};

// Thrown by command handlers and the parameter readers below; the dispatcher queues it.
class ScpiException : public std::runtime_error {
 public:
  ScpiException(int code, std::string detail);
  const ScpiError& error() const { return error_; }

 private:
  ScpiError error_;
};

inline constexpr std::size_t kMaxMessageLength = 1024;  // bytes of one line, terminator excluded
inline constexpr std::size_t kMaxMnemonicLength = 12;   // SCPI-99 6.2.1
inline constexpr std::size_t kMaxParameters = 16;

struct ParsedCommand {
  bool is_common = false;              // *IDN, *RST, ...: path holds one name without '*'
  bool is_query = false;               // ends in '?'
  std::vector<std::string> path;       // mnemonics from the root, as sent
  std::vector<std::string> parameters; // program data, trimmed; strings keep their quotes
  std::string header() const;          // "LOAD:STR?" or "*IDN?", for messages
};

struct ParsedMessage {
  std::vector<ParsedCommand> commands;  // in order, up to the first error
  std::optional<ScpiError> error;       // the error that stopped the parse
};

// Parses one line (without its terminator; a trailing '\r' is dropped).
ParsedMessage parse_message(std::string_view line);

// A header pattern: "SHEar:ANGLe[:TARGet]" or "*IDN". Upper case is the short form; the long
// form is the whole mnemonic; `[...]` is an optional node.
class HeaderPattern {
 public:
  explicit HeaderPattern(std::string_view pattern);
  bool matches(const ParsedCommand& command) const;
  const std::string& text() const { return text_; }

 private:
  struct Node {
    std::string short_form, long_form;  // upper case
    bool is_optional = false;
  };
  bool match_from(const std::vector<std::string>& path, std::size_t i, std::size_t node) const;

  std::string text_;
  bool is_common_ = false;
  std::vector<Node> nodes_;
};

// True when `word` is the short or the long form of `mnemonic` ("STRess"), case-insensitively.
bool matches_mnemonic(std::string_view word, std::string_view mnemonic);

// Parameter readers: each throws ScpiException with the standard code.
// A decimal number with an optional unit suffix in `dimension`; without a suffix the value is
// in `default_unit` (e.g. "deg"; empty: SI). Returns SI.
double number_parameter(const std::string& text, Dimension dimension, std::string_view default_unit);
// A whole number (decimal, or #H hex, #Q octal, #B binary as IEEE 488.2 allows).
long long integer_parameter(const std::string& text);
// Character data: the index of the matching choice ("STRess", "STRain").
std::size_t choice_parameter(const std::string& text, const std::vector<std::string_view>& choices);
// ON|OFF|1|0.
bool boolean_parameter(const std::string& text);
// A quoted string ("..." or '...', doubled quotes inside), returned unquoted.
std::string string_parameter(const std::string& text);
// A string quoted for a response: "...", with '"' doubled.
std::string quoted_string(std::string_view text);

}  // namespace vmst::instrument::serve

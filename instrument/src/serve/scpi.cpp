#include "vmst/instrument/serve/scpi.h"

#include <cctype>
#include <charconv>
#include <cmath>

namespace vmst::instrument::serve {
namespace {

using namespace error_code;

bool is_space(char c) { return c == ' ' || c == '\t'; }
bool is_alpha(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
char upper(char c) { return static_cast<char>(std::toupper(static_cast<unsigned char>(c))); }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

bool equals_upper(std::string_view word, std::string_view upper_form) {
  if (word.size() != upper_form.size()) return false;
  for (std::size_t i = 0; i < word.size(); ++i)
    if (upper(word[i]) != upper_form[i]) return false;
  return true;
}

// Splits at `separator` outside quoted strings. Returns false on an unterminated string.
bool split_outside_quotes(std::string_view text, char separator, std::vector<std::string_view>& parts) {
  std::size_t start = 0;
  char quote = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quote) {
      if (c == quote) {
        if (i + 1 < text.size() && text[i + 1] == quote)
          ++i;  // a doubled quote stands for one
        else
          quote = 0;
      }
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == separator) {
      parts.push_back(text.substr(start, i - start));
      start = i + 1;
    }
  }
  parts.push_back(text.substr(start));
  return quote == 0;
}

// One command of a message; `prefix` is the path the compound rule continues from.
std::optional<ScpiError> parse_command(std::string_view unit, std::vector<std::string>& prefix,
                                       ParsedCommand& command) {
  std::string_view s = trim(unit);
  std::size_t i = 0;
  if (s.empty()) return ScpiError{kSyntaxError, "empty command"};
  if (s[0] == '*') {
    command.is_common = true;
    i = 1;
    const std::size_t begin = i;
    while (i < s.size() && is_alpha(s[i])) ++i;
    if (i == begin) return ScpiError{kSyntaxError, "'*' without a name"};
    if (i - begin > kMaxMnemonicLength) return ScpiError{kMnemonicTooLong, std::string(s.substr(0, i))};
    command.path.emplace_back(s.substr(begin, i - begin));
  } else {
    const bool is_absolute = s[0] == ':';
    if (is_absolute) i = 1;
    std::vector<std::string> path = is_absolute ? std::vector<std::string>{} : prefix;
    while (true) {
      const std::size_t begin = i;
      if (i >= s.size() || !is_alpha(s[i]))
        return ScpiError{kSyntaxError, "expected a mnemonic at '" + std::string(s.substr(0, i + 1)) + "'"};
      while (i < s.size() && (is_alpha(s[i]) || is_digit(s[i]) || s[i] == '_')) ++i;
      if (i - begin > kMaxMnemonicLength) return ScpiError{kMnemonicTooLong, std::string(s.substr(begin, i - begin))};
      path.emplace_back(s.substr(begin, i - begin));
      if (i < s.size() && s[i] == ':') {
        ++i;
        continue;
      }
      break;
    }
    command.path = std::move(path);
    prefix.assign(command.path.begin(), command.path.end() - 1);
  }
  if (i < s.size() && s[i] == '?') {
    command.is_query = true;
    ++i;
  }
  if (i < s.size() && !is_space(s[i]))
    return ScpiError{kHeaderSeparatorError, "unexpected '" + std::string(1, s[i]) + "' after " + command.header()};
  const std::string_view data = trim(s.substr(i));
  if (data.empty()) return std::nullopt;
  std::vector<std::string_view> parts;
  if (!split_outside_quotes(data, ',', parts)) return ScpiError{kStringDataError, "unterminated string"};
  if (parts.size() > kMaxParameters) return ScpiError{kParameterNotAllowed, "more than 16 parameters"};
  for (std::string_view part : parts) {
    const std::string_view p = trim(part);
    if (p.empty()) return ScpiError{kMissingParameter, "empty parameter in " + command.header()};
    command.parameters.emplace_back(p);
  }
  return std::nullopt;
}

// Strict IEEE 488.2 decimal numeric program data: [+-] (digits [. digits] | . digits)
// [E [+-] digits]. Returns the length of the number, 0 when there is none.
std::size_t scan_decimal(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t mantissa = 0;
  while (i < s.size() && is_digit(s[i])) ++i, ++mantissa;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && is_digit(s[i])) ++i, ++mantissa;
  }
  if (mantissa == 0) return 0;
  // An exponent only when digits follow: "5 e" is not one (and "E" is no unit we know).
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    std::size_t j = i + 1;
    while (j < s.size() && is_space(s[j])) ++j;
    if (j < s.size() && (s[j] == '+' || s[j] == '-')) ++j;
    if (j < s.size() && is_digit(s[j])) {
      while (j < s.size() && is_digit(s[j])) ++j;
      i = j;
    }
  }
  return i;
}

double to_double(std::string_view digits) {
  std::string text;
  for (char c : digits)
    if (!is_space(c) && c != '+') text.push_back(c);  // from_chars takes neither
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error == std::errc::result_out_of_range || (error == std::errc() && !std::isfinite(value)))
    throw ScpiException(kNumericDataError, "'" + std::string(digits) + "' is too large");
  if (error != std::errc() || end != text.data() + text.size())
    throw ScpiException(kInvalidCharacterInNumber, "'" + std::string(digits) + "'");
  return value;
}

}  // namespace

std::string_view error_text(int code) {
  switch (code) {
    case 0: return "No error";
    case kCommandError: return "Command error";
    case kInvalidCharacter: return "Invalid character";
    case kSyntaxError: return "Syntax error";
    case kDataTypeError: return "Data type error";
    case kParameterNotAllowed: return "Parameter not allowed";
    case kMissingParameter: return "Missing parameter";
    case kHeaderSeparatorError: return "Header separator error";
    case kMnemonicTooLong: return "Program mnemonic too long";
    case kUndefinedHeader: return "Undefined header";
    case kNumericDataError: return "Numeric data error";
    case kInvalidCharacterInNumber: return "Invalid character in number";
    case kInvalidSuffix: return "Invalid suffix";
    case kSuffixNotAllowed: return "Suffix not allowed";
    case kIllegalCharacterData: return "Invalid character data";
    case kStringDataError: return "String data error";
    case kExecutionError: return "Execution error";
    case kSettingsConflict: return "Settings conflict";
    case kDataOutOfRange: return "Data out of range";
    case kIllegalParameterValue: return "Illegal parameter value";
    case kDataStale: return "Data corrupt or stale";
    case kHardwareError: return "Hardware error";
    case kSystemError: return "System error";
    case kQueueOverflow: return "Queue overflow";
    case kInputBufferOverrun: return "Input buffer overrun";
    case kQueryInterrupted: return "Query INTERRUPTED";
    case kLoadNotReached: return "Normal load not reached";
    case kDriveStall: return "Drive stall";
    case kInstrumentFault: return "Instrument fault";
    default: return "Device-specific error";
  }
}

std::string ScpiError::to_string() const {
  std::string text(error_text(code));
  if (!detail.empty()) text += ";" + detail;
  return std::to_string(code) + "," + quoted_string(text);
}

ScpiException::ScpiException(int code, std::string detail)
    : std::runtime_error(std::to_string(code) + " " + detail), error_{code, std::move(detail)} {}

std::string ParsedCommand::header() const {
  std::string text = is_common ? "*" : "";
  for (std::size_t i = 0; i < path.size(); ++i) text += (i ? ":" : "") + path[i];
  return is_query ? text + "?" : text;
}

ParsedMessage parse_message(std::string_view line) {
  ParsedMessage message;
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.size() > kMaxMessageLength) {
    message.error = ScpiError{kInputBufferOverrun, "message longer than " + std::to_string(kMaxMessageLength) + " bytes"};
    return message;
  }
  for (char c : line) {
    const auto u = static_cast<unsigned char>(c);
    if ((u < 0x20 && c != '\t') || u >= 0x7f) {
      message.error = ScpiError{kInvalidCharacter, "byte " + std::to_string(u) + " in the message"};
      return message;
    }
  }
  if (trim(line).empty()) return message;
  std::vector<std::string_view> units;
  if (!split_outside_quotes(line, ';', units)) {
    message.error = ScpiError{kStringDataError, "unterminated string"};
    return message;
  }
  if (units.size() > 1 && trim(units.back()).empty()) units.pop_back();  // "CMD;" is CMD
  std::vector<std::string> prefix;
  for (std::string_view unit : units) {
    ParsedCommand command;
    if (auto error = parse_command(unit, prefix, command)) {
      message.error = std::move(error);
      return message;
    }
    message.commands.push_back(std::move(command));
  }
  return message;
}

bool matches_mnemonic(std::string_view word, std::string_view mnemonic) {
  std::string short_form, long_form;
  for (char c : mnemonic) {
    long_form.push_back(upper(c));
    if (!std::islower(static_cast<unsigned char>(c))) short_form.push_back(c);
  }
  return equals_upper(word, short_form) || equals_upper(word, long_form);
}

HeaderPattern::HeaderPattern(std::string_view pattern) : text_(pattern) {
  std::string_view s = pattern;
  if (!s.empty() && s[0] == '*') {
    is_common_ = true;
    s.remove_prefix(1);
  }
  while (!s.empty()) {
    Node node;
    if (s.starts_with("[:")) {
      node.is_optional = true;
      s.remove_prefix(2);
    } else if (s.starts_with(":")) {
      s.remove_prefix(1);
    }
    std::size_t n = 0;
    while (n < s.size() && (is_alpha(s[n]) || is_digit(s[n]))) {
      node.long_form.push_back(upper(s[n]));
      if (!std::islower(static_cast<unsigned char>(s[n]))) node.short_form.push_back(s[n]);
      ++n;
    }
    s.remove_prefix(n);
    if (node.is_optional && s.starts_with("]")) s.remove_prefix(1);
    nodes_.push_back(std::move(node));
  }
}

bool HeaderPattern::matches(const ParsedCommand& command) const {
  if (command.is_common != is_common_) return false;
  return match_from(command.path, 0, 0);
}

bool HeaderPattern::match_from(const std::vector<std::string>& path, std::size_t i, std::size_t node) const {
  if (node == nodes_.size()) return i == path.size();
  const Node& n = nodes_[node];
  if (i < path.size() && (equals_upper(path[i], n.short_form) || equals_upper(path[i], n.long_form)) &&
      match_from(path, i + 1, node + 1))
    return true;
  return n.is_optional && match_from(path, i, node + 1);
}

double number_parameter(const std::string& text, Dimension dimension, std::string_view default_unit) {
  const std::string_view s = trim(text);
  if (!s.empty() && (s[0] == '"' || s[0] == '\'')) throw ScpiException(kDataTypeError, "a string where a number is expected");
  const std::size_t n = scan_decimal(s);
  if (n == 0) {
    if (!s.empty() && (is_alpha(s[0]) || s[0] == '#')) throw ScpiException(kDataTypeError, "'" + std::string(s) + "' is not a number");
    throw ScpiException(kInvalidCharacterInNumber, "'" + std::string(s) + "'");
  }
  const double number = to_double(s.substr(0, n));
  const std::string_view suffix = trim(s.substr(n));
  std::string unit(suffix.empty() ? default_unit : suffix);
  if (unit.empty()) return number;
  if (dimension == Dimension::dimensionless)
    throw ScpiException(kSuffixNotAllowed, "'" + std::string(suffix) + "'");
  try {
    return number * parse_quantity("1 " + unit, dimension);
  } catch (const UnitError& error) {
    throw ScpiException(kInvalidSuffix, error.what());
  }
}

long long integer_parameter(const std::string& text) {
  const std::string_view s = trim(text);
  if (s.size() >= 2 && s[0] == '#') {
    const char base_char = upper(s[1]);
    const int base = base_char == 'H' ? 16 : base_char == 'Q' ? 8 : base_char == 'B' ? 2 : 0;
    if (base == 0 || s.size() == 2) throw ScpiException(kNumericDataError, "'" + std::string(s) + "'");
    long long value = 0;
    const auto [end, error] = std::from_chars(s.data() + 2, s.data() + s.size(), value, base);
    if (error != std::errc() || end != s.data() + s.size())
      throw ScpiException(kInvalidCharacterInNumber, "'" + std::string(s) + "'");
    return value;
  }
  const double value = number_parameter(text, Dimension::dimensionless, "");
  if (value != std::round(value) || std::fabs(value) > 9.0e15)
    throw ScpiException(kDataOutOfRange, "'" + std::string(s) + "' is not a whole number");
  return static_cast<long long>(value);
}

std::size_t choice_parameter(const std::string& text, const std::vector<std::string_view>& choices) {
  const std::string_view s = trim(text);
  if (s.empty() || !is_alpha(s[0])) throw ScpiException(kDataTypeError, "'" + std::string(s) + "' is not a name");
  for (std::size_t i = 0; i < choices.size(); ++i)
    if (matches_mnemonic(s, choices[i])) return i;
  std::string known;
  for (std::string_view c : choices) {
    if (!known.empty()) known += '|';
    known += c;
  }
  throw ScpiException(kIllegalParameterValue, "'" + std::string(s) + "'; expected " + known);
}

bool boolean_parameter(const std::string& text) {
  const std::string_view s = trim(text);
  if (s == "1") return true;
  if (s == "0") return false;
  return choice_parameter(text, {"OFF", "ON"}) == 1;
}

std::string string_parameter(const std::string& text) {
  const std::string_view s = trim(text);
  if (s.size() < 2 || (s[0] != '"' && s[0] != '\'') || s.back() != s[0])
    throw ScpiException(kDataTypeError, "expected a quoted string");
  std::string out;
  for (std::size_t i = 1; i + 1 < s.size(); ++i) {
    out.push_back(s[i]);
    if (s[i] == s[0]) ++i;  // doubled quote
  }
  return out;
}

std::string quoted_string(std::string_view text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out.push_back('"');
    out.push_back(c);
  }
  return out + "\"";
}

}  // namespace vmst::instrument::serve

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "vmst/instrument/cli.h"

namespace vmst::cli {

Options::Options(std::string command, std::string summary, std::span<const std::string> args)
    : command_(std::move(command)), summary_(std::move(summary)) {
  // -o is every command's short form of --output.
  for (const auto& arg : args) args_.push_back({arg == "-o" ? "--output" : arg});
  for (auto& arg : args_) {
    if (arg.text == "--help" || arg.text == "-h") {
      wants_help_ = true;
      arg.used = true;
    }
  }
}

std::optional<std::string> Options::take(std::string_view name, bool wants_value) {
  const std::string option = "--" + std::string(name);
  for (std::size_t i = 0; i < args_.size(); ++i) {
    Arg& arg = args_[i];
    if (arg.used) continue;
    if (arg.text == option) {
      arg.used = true;
      if (!wants_value) return std::string();
      if (i + 1 >= args_.size() || args_[i + 1].used)
        throw UsageError(command_ + ": option " + option + " needs a value");
      args_[i + 1].used = true;
      return args_[i + 1].text;
    }
    if (wants_value && arg.text.starts_with(option + "=")) {
      arg.used = true;
      return arg.text.substr(option.size() + 1);
    }
    if (!wants_value && arg.text.starts_with(option + "="))
      throw UsageError(command_ + ": option " + option + " takes no value");
  }
  return std::nullopt;
}

bool Options::flag(std::string_view name, std::string_view help) {
  help_lines_.push_back("  --" + std::string(name) + "\n      " + std::string(help));
  return take(name, false).has_value();
}

std::optional<std::string> Options::value(std::string_view name, std::string_view help) {
  help_lines_.push_back("  --" + std::string(name) + " VALUE\n      " + std::string(help));
  return take(name, true);
}

std::string Options::value_or(std::string_view name, std::string_view fallback, std::string_view help) {
  help_lines_.push_back("  --" + std::string(name) + " VALUE\n      " + std::string(help) + " (default " +
                        std::string(fallback) + ")");
  return take(name, true).value_or(std::string(fallback));
}

long Options::integer_or(std::string_view name, long fallback, std::string_view help) {
  help_lines_.push_back("  --" + std::string(name) + " N\n      " + std::string(help) + " (default " +
                        std::to_string(fallback) + ")");
  auto text = take(name, true);
  if (!text) return fallback;
  long result = 0;
  auto [end, error] = std::from_chars(text->data(), text->data() + text->size(), result);
  if (error != std::errc() || end != text->data() + text->size())
    throw UsageError(command_ + ": --" + std::string(name) + " wants a whole number, got '" + *text + "'");
  return result;
}

double Options::number_or(std::string_view name, double fallback, std::string_view help) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", fallback);
  help_lines_.push_back("  --" + std::string(name) + " X\n      " + std::string(help) + " (default " + buffer + ")");
  auto text = take(name, true);
  if (!text) return fallback;
  double result = 0;
  auto [end, error] = std::from_chars(text->data(), text->data() + text->size(), result);
  if (error != std::errc() || end != text->data() + text->size())
    throw UsageError(command_ + ": --" + std::string(name) + " wants a number, got '" + *text + "'");
  return result;
}

std::vector<double> Options::numbers_or(std::string_view name, std::span<const double> fallback, std::string_view help) {
  std::string shown;
  for (const double x : fallback) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%s%g", shown.empty() ? "" : ",", x);
    shown += buffer;
  }
  help_lines_.push_back("  --" + std::string(name) + " X,Y,...\n      " + std::string(help) + " (default " + shown + ")");
  auto text = take(name, true);
  if (!text) return {fallback.begin(), fallback.end()};
  const std::string option = command_ + ": --" + std::string(name);
  if (text->empty()) throw UsageError(option + " wants a comma-separated list of numbers, got nothing");
  std::vector<double> result;
  std::size_t begin = 0;
  for (std::size_t index = 1;; ++index) {
    const std::size_t end = std::min(text->find(',', begin), text->size());
    const std::string_view item(text->data() + begin, end - begin);
    double x = 0;
    auto [stop, error] = std::from_chars(item.data(), item.data() + item.size(), x);
    if (item.empty())
      throw UsageError(option + ": item " + std::to_string(index) + " of '" + *text + "' is empty");
    if (error != std::errc() || stop != item.data() + item.size() || !std::isfinite(x))
      throw UsageError(option + ": item " + std::to_string(index) + " '" + std::string(item) + "' of '" + *text +
                       "' is not a finite number");
    result.push_back(x);
    if (end == text->size()) break;
    begin = end + 1;
  }
  return result;
}

std::vector<std::string> Options::positionals(std::string_view usage, std::size_t min, std::size_t max) {
  positional_usage_ = std::string(usage);
  std::vector<std::string> result;
  for (auto& arg : args_) {
    if (arg.used || (arg.text.starts_with("-") && arg.text.size() > 1)) continue;
    arg.used = true;
    result.push_back(arg.text);
  }
  if (wants_help_) return result;
  if (result.size() < min || result.size() > max)
    throw UsageError(command_ + ": expected " + (min == max ? std::to_string(min) : std::to_string(min) + " to " +
                                                                                       std::to_string(max)) +
                     " argument(s): " + positional_usage_);
  return result;
}

bool Options::finish() {
  if (wants_help_) {
    std::printf("usage: vmst %s [options] %s\n\n%s\n", command_.c_str(), positional_usage_.c_str(), summary_.c_str());
    if (!help_lines_.empty()) std::printf("\noptions:\n");
    for (const auto& line : help_lines_) std::printf("%s\n", line.c_str());
    return false;
  }
  for (const auto& arg : args_)
    if (!arg.used) throw UsageError(command_ + ": unknown option or argument '" + arg.text + "' (see --help)");
  return true;
}

}  // namespace vmst::cli

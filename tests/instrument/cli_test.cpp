#include "vmst/instrument/cli.h"

#include <gtest/gtest.h>

#include <initializer_list>
#include <string>
#include <vector>

namespace vmst::cli {
namespace {

int run_with(std::initializer_list<const char*> words) {
  std::vector<const char*> argv{"vmst"};
  argv.insert(argv.end(), words);
  return run(static_cast<int>(argv.size()), argv.data());
}

TEST(Cli, HelpAndVersionSucceed) {
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_with({"--help"}), 0);
  const std::string help = testing::internal::GetCapturedStdout();
  for (const auto& command : commands()) EXPECT_NE(help.find(command.name), std::string::npos) << command.name;

  testing::internal::CaptureStdout();
  EXPECT_EQ(run_with({"--version"}), 0);
  EXPECT_NE(testing::internal::GetCapturedStdout().find("build"), std::string::npos);
}

TEST(Cli, UnknownCommandOrOptionIsAUsageError) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_with({"no-such-command"}), kExitUsage);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("unknown command 'no-such-command'"), std::string::npos);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_with({"--frobnicate"}), kExitUsage);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("unknown option '--frobnicate'"), std::string::npos);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_with({"version", "--frobnicate"}), kExitUsage);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("'--frobnicate'"), std::string::npos);
}

TEST(Cli, OptionsParseValuesAndRejectMalformedNumbers) {
  std::vector<std::string> args{"--particles", "500", "--rate=0.25", "--json", "session.h5"};
  Options options("test", "a test command", args);
  EXPECT_EQ(options.integer_or("particles", 1, "count"), 500);
  EXPECT_DOUBLE_EQ(options.number_or("rate", 1.0, "rate"), 0.25);
  EXPECT_TRUE(options.flag("json", "json"));
  EXPECT_FALSE(options.flag("quiet", "quiet"));
  EXPECT_EQ(options.positionals("SESSION", 1, 1), std::vector<std::string>{"session.h5"});
  EXPECT_TRUE(options.finish());

  std::vector<std::string> bad{"--particles", "5x"};
  Options strict("test", "a test command", bad);
  EXPECT_THROW(strict.integer_or("particles", 1, "count"), UsageError);
}

// The message a UsageError carries, or "" when parsing the list succeeded.
std::string list_error(const std::string& value) {
  std::vector<std::string> args{"--rate-times", value};
  Options options("caking", "a test command", args);
  constexpr double kFallback[] = {1.0};
  try {
    options.numbers_or("rate-times", kFallback, "list");
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(Cli, ListOptionsParseCommaSeparatedNumbers) {
  std::vector<std::string> args{"--heights", "6,12.5,-3e-1", "--bracket=0.05,1"};
  Options options("test", "a test command", args);
  constexpr double kFallback[] = {0.25, 0.5};
  EXPECT_EQ(options.numbers_or("heights", kFallback, "heights"), (std::vector<double>{6, 12.5, -0.3}));
  EXPECT_EQ(options.numbers_or("bracket", kFallback, "bracket"), (std::vector<double>{0.05, 1}));
  EXPECT_EQ(options.numbers_or("fractions", kFallback, "fractions"), (std::vector<double>{0.25, 0.5}));
  EXPECT_TRUE(options.finish());
}

TEST(Cli, ListOptionErrorsNameTheOptionAndTheBadItem) {
  EXPECT_EQ(list_error("0.3,1,3"), "");
  EXPECT_EQ(list_error("0.3,x1,3"), "caking: --rate-times: item 2 'x1' of '0.3,x1,3' is not a finite number");
  EXPECT_EQ(list_error("0.3,,3"), "caking: --rate-times: item 2 of '0.3,,3' is empty");
  EXPECT_EQ(list_error("0.3,"), "caking: --rate-times: item 2 of '0.3,' is empty");
  EXPECT_EQ(list_error(" 1"), "caking: --rate-times: item 1 ' 1' of ' 1' is not a finite number");
  EXPECT_EQ(list_error("1,inf"), "caking: --rate-times: item 2 'inf' of '1,inf' is not a finite number");
  EXPECT_EQ(list_error("2kPa"), "caking: --rate-times: item 1 '2kPa' of '2kPa' is not a finite number");
  EXPECT_EQ(list_error(""), "caking: --rate-times wants a comma-separated list of numbers, got nothing");
}

TEST(Cli, ListOptionsReachTheSubcommands) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_with({"caking", "--heights", "6,twelve"}), kExitUsage);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--heights: item 2 'twelve'"), std::string::npos);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_with({"caking", "--seeds", "1,2.5"}), kExitUsage);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--seeds: '2.5' is not a whole number >= 0"), std::string::npos);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_with({"caking", "--seeds", "4,4"}), kExitUsage);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("seeds: 4 twice"), std::string::npos);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_with({"calibrate", "yield-locus", "--failure-fractions", "0.25,,0.75"}), kExitUsage);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--failure-fractions: item 2 of '0.25,,0.75' is empty"),
            std::string::npos);
}

}  // namespace
}  // namespace vmst::cli

#include "vmst/instrument/cli.h"

#include <gtest/gtest.h>

#include <initializer_list>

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

}  // namespace
}  // namespace vmst::cli

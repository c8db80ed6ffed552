// The plan and info subcommands as a user meets them: exit statuses and messages.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <initializer_list>

#include "vmst/instrument/cli.h"
#include "vmst/instrument/session.h"

namespace vmst::cli {
namespace {

namespace fs = std::filesystem;
const std::string kProtocols = std::string(VMST_SOURCE_DIR) + "/protocols/";

int run_with(std::initializer_list<std::string> words) {
  std::vector<std::string> storage(words);
  std::vector<const char*> argv{"vmst"};
  for (const auto& word : storage) argv.push_back(word.c_str());
  return run(static_cast<int>(argv.size()), argv.data());
}

TEST(CliPlan, ReferenceProtocolPlansTwentySixScans) {
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_with({"plan", kProtocols + "reference.yaml", "--json"}), 0);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("\"scans\":26"), std::string::npos) << out.substr(0, 400);
  EXPECT_NE(out.find("\"preset\":\"quick\""), std::string::npos);
  EXPECT_NE(out.find("\"final_angle_deg\":39.5"), std::string::npos);
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_with({"plan", kProtocols + "short.yaml", "--preset", "standard"}), 0);
  EXPECT_NE(testing::internal::GetCapturedStdout().find("6 scans"), std::string::npos);
}

TEST(CliPlan, BadProtocolIsStatusTwoWithEveryProblemAndNothingWritten) {
  const fs::path dir = fs::temp_directory_path() / ("vmst_cli_plan_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "bad.yaml";
  std::ofstream(file) << "sample:\n  material: glass_beads\nsteps:\n  - set_load: {target: 45 kPa}\n"
                         "  - shear: {by: 1 deg, velocity: 0.1 kPa}\n";
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_with({"plan", file.string()}), kExitUsage);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  EXPECT_NE(err.find(file.string() + ":5: steps[1].shear.velocity: '0.1 kPa' is a stress"), std::string::npos)
      << err;
  EXPECT_NE(err.find(file.string() + ":4: set_load.target: 45 kPa is outside"), std::string::npos) << err;
  EXPECT_NE(err.find("2 problems in"), std::string::npos) << err;
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);  // only bad.yaml
  fs::remove_all(dir);
}

TEST(CliPlan, FullPresetNeedsAnExplicitOption) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_with({"plan", kProtocols + "short.yaml", "--preset", "full"}), kExitUsage);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--allow-full"), std::string::npos);
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_with({"plan", kProtocols + "short.yaml", "--preset", "full", "--allow-full"}), 0);
  EXPECT_NE(testing::internal::GetCapturedStdout().find("preset     full"), std::string::npos);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_with({"plan", kProtocols + "short.yaml", "--preset", "huge"}), kExitUsage);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("unknown preset 'huge'"), std::string::npos);
}

TEST(CliInfo, SessionIsDescribedAndANonSessionIsStatusOne) {
  const fs::path dir = fs::temp_directory_path() / ("vmst_cli_info_" + std::to_string(getpid()));
  fs::remove_all(dir);
  {
    instrument::SessionMetadata m;
    m.name = "short";
    m.preset = "quick";
    m.seed = 7;
    auto writer = instrument::SessionWriter::create((dir / "s").string(), m);
    instrument::StepRecord step;
    step.action = "scan";
    step.tomogram = instrument::Volume{std::vector<float>(24, 1.0f), {2, 3, 4}, 2.2e-6, "1/m"};
    writer.write_step(step, {});
  }
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_with({"info", (dir / "s").string(), "--json"}), 0);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("\"completed_steps\":1"), std::string::npos) << out;
  EXPECT_NE(out.find("\"tomogram\":[2,3,4]"), std::string::npos) << out;

  std::ofstream(dir / "notes.txt") << "hello\n";
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_with({"info", (dir / "notes.txt").string()}), kExitNotASession);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("is not a vmst session"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vmst::cli

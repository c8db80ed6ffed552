#include "vmst/instrument/session.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "vmst/core/h5.h"

namespace vmst::instrument {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("vmst_session_test_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  return dir;
}

SessionMetadata metadata() {
  SessionMetadata m;
  m.name = "short";
  m.protocol_file = "protocols/short.yaml";
  m.protocol_text = "name: short\nsteps: []\n";
  m.protocol_expanded = "0 set_load\n1 scan\n";
  m.preset = "quick";
  m.vmst_version = "0.1.0";
  m.seed = 0xFFFFFFFFFFFFull;
  m.parameters = "servo.gain = 50\n";
  m.time_compression = 2049.9;
  return m;
}

// A step whose every value is a known function of its index, so a reader can check it.
StepRecord patterned_step(std::int64_t index, std::uint64_t edge) {
  StepRecord step;
  step.action = index % 2 ? "scan" : "shear";
  step.instrument_start = 100.0 * index;
  step.instrument_end = 100.0 * index + 50;
  step.simulated_time = 1e-3 * index;
  step.angle = 0.5 * index;
  step.stress_setpoint = 500;
  for (int k = 0; k < kSensorCount; ++k)
    for (int i = 0; i < 20; ++i) {
      step.sensors[k].time.push_back(step.instrument_start + 0.1 * i);
      step.sensors[k].value.push_back(index * 1000.0 + k * 100.0 + i);
    }
  if (edge > 0) {
    Volume volume;
    volume.dims = {edge, edge, edge};
    volume.voxel_size = 2.2e-6;
    for (std::uint64_t i = 0; i < edge * edge * edge; ++i)
      volume.data.push_back(static_cast<float>(index) + static_cast<float>(i % 977) * 1e-3f);
    step.tomogram = std::move(volume);
  }
  return step;
}

StepTruth patterned_truth(std::int64_t index, bool checkpoint) {
  StepTruth truth;
  for (int i = 0; i < 50; ++i) {
    truth.particles.id.push_back(i);
    truth.particles.x.push_back(1e-6 * i + index);
    truth.particles.y.push_back(2e-6 * i);
    truth.particles.z.push_back(3e-6 * i);
    truth.particles.radius.push_back(15e-6);
    truth.particles.material.push_back(0);
  }
  if (checkpoint) truth.checkpoint.assign(1000, static_cast<std::uint8_t>(index));
  return truth;
}

bool step_matches(const StepRecord& read, std::int64_t index, std::uint64_t edge) {
  const StepRecord expected = patterned_step(index, edge);
  if (read.action != expected.action || read.instrument_end != expected.instrument_end ||
      read.angle != expected.angle)
    return false;
  for (int k = 0; k < kSensorCount; ++k)
    if (read.sensors[k].value != expected.sensors[k].value ||
        read.sensors[k].time != expected.sensors[k].time)
      return false;
  return read.tomogram.has_value() == expected.tomogram.has_value() &&
         (!read.tomogram ||
          (read.tomogram->data == expected.tomogram->data && read.tomogram->dims == expected.tomogram->dims));
}

TEST(Session, WriteReadRoundTrip) {
  const fs::path dir = fresh_dir("roundtrip");
  {
    SessionWriter writer = SessionWriter::create(dir.string(), metadata());
    writer.write_step(patterned_step(0, 0), patterned_truth(0, false));
    StepRecord with_projections = patterned_step(1, 12);
    ProjectionStack stack;
    stack.dims = {3, 4, 5};
    stack.data.assign(60, 7.5f);
    stack.rotation_angle = {0, 3.14159265358979323846, 0};
    stack.image_key = {0, 0, 1};
    stack.pixel_size = 2.2e-6;
    with_projections.projections = stack;
    writer.write_step(with_projections, patterned_truth(1, true));
    writer.write_step(patterned_step(2, 8), patterned_truth(2, false));
    EXPECT_EQ(writer.completed_steps(), 3);
  }
  const SessionInfo info = read_session_info(dir.string());
  const SessionMetadata m = metadata();
  EXPECT_EQ(info.metadata.protocol_text, m.protocol_text);
  EXPECT_EQ(info.metadata.protocol_expanded, m.protocol_expanded);
  EXPECT_EQ(info.metadata.seed, m.seed);
  EXPECT_EQ(info.metadata.preset, "quick");
  EXPECT_EQ(info.metadata.parameters, m.parameters);
  EXPECT_DOUBLE_EQ(info.metadata.time_compression, m.time_compression);
  ASSERT_EQ(info.steps.size(), 3u);
  EXPECT_EQ(info.last_checkpoint, 1);
  EXPECT_EQ(info.steps[1].tomogram_dims, (std::vector<std::uint64_t>{12, 12, 12}));
  EXPECT_EQ(info.steps[1].projection_frames, 3u);
  EXPECT_EQ(info.steps[0].sensor_samples, 5u * 20);
  for (std::int64_t i = 0; i < 3; ++i)
    EXPECT_TRUE(step_matches(read_step(dir.string(), i), i, i == 0 ? 0 : (i == 1 ? 12 : 8))) << i;
  const StepRecord one = read_step((dir / "session.h5").string(), 1);
  ASSERT_TRUE(one.projections);
  EXPECT_EQ(one.projections->image_key, (std::vector<std::int32_t>{0, 0, 1}));
  EXPECT_NEAR(one.projections->rotation_angle[1], 3.14159265358979323846, 1e-12);
  EXPECT_TRUE(one.has_checkpoint);
  const StepTruth truth = read_truth(dir.string(), 1);
  EXPECT_EQ(truth.particles.x, patterned_truth(1, true).particles.x);
  EXPECT_EQ(truth.checkpoint, patterned_truth(1, true).checkpoint);
  EXPECT_THROW(read_step(dir.string(), 3), SessionError);

  // Every dataset of the measured side carries units where it has a dimension, and the
  // tomogram is chunked and compressed.
  h5::File step_file((dir / "steps" / "step_0001.h5").string(), h5::Mode::read_only);
  EXPECT_EQ(step_file.dataset("step/data/tomogram").attribute_string("units"), "1/m");
  EXPECT_EQ(step_file.dataset("step/instrument/sensors/normal_force/value").attribute_string("units"), "N");
  EXPECT_EQ(step_file.dataset("step/instrument/sensors/torque/value").attribute_string("units"), "N m");
  EXPECT_EQ(step_file.dataset("step/tomo/sample/rotation_angle").attribute_string("units"), "deg");
  {
    const hid_t plist = H5Dget_create_plist(step_file.dataset("step/data/tomogram").id());
    EXPECT_EQ(H5Pget_layout(plist), H5D_CHUNKED);
    EXPECT_GT(H5Pget_nfilters(plist), 0);
    H5Pclose(plist);
  }
  fs::remove_all(dir);
}

// Every object path reachable from session.h5, following its external links.
void walk(const h5::Object& group, const std::string& prefix, std::vector<std::string>& paths) {
  for (const std::string& name : group.children()) {
    const std::string path = prefix + "/" + name;
    paths.push_back(path);
    H5O_info_t object{};
    if (H5Oget_info_by_name2(group.id(), name.c_str(), &object, H5O_INFO_BASIC, H5P_DEFAULT) >= 0 &&
        object.type == H5O_TYPE_GROUP)
      walk(group.group(name), path, paths);
  }
}

TEST(Session, GroundTruthIsNotReachableFromTheSessionFile) {
  const fs::path dir = fresh_dir("truth_apart");
  {
    SessionWriter writer = SessionWriter::create(dir.string(), metadata());
    writer.write_step(patterned_step(0, 4), patterned_truth(0, true));
  }
  h5::File master((dir / "session.h5").string(), h5::Mode::read_only);
  std::vector<std::string> paths;
  walk(master, "", paths);
  EXPECT_NE(std::find(paths.begin(), paths.end(), "/entry/steps/step_0000/data/tomogram"), paths.end());
  for (const std::string& path : paths) {
    EXPECT_EQ(path.find("truth"), std::string::npos) << path;
    EXPECT_EQ(path.find("particles"), std::string::npos) << path;
    EXPECT_EQ(path.find("checkpoint/"), std::string::npos) << path;
  }
  fs::remove_all(dir);
}

TEST(Session, ThingsThatAreNotSessionsGetAClearError) {
  const fs::path dir = fresh_dir("not_sessions");
  fs::create_directories(dir / "empty");
  std::ofstream(dir / "notes.txt") << "not a session\n";
  { h5::File other((dir / "other.h5").string(), h5::Mode::create_truncate); }
  fs::create_directories(dir / "fake");
  std::ofstream(dir / "fake" / "session.h5") << "garbage";
  fs::create_directories(dir / "foreign");
  { h5::File foreign((dir / "foreign" / "session.h5").string(), h5::Mode::create_truncate); }
  auto message = [](const fs::path& path) {
    try {
      read_session_info(path.string());
    } catch (const SessionError& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(dir / "missing").find("no such file or directory"), std::string::npos);
  EXPECT_NE(message(dir / "empty").find("is not a vmst session: it has no session.h5"), std::string::npos);
  EXPECT_NE(message(dir / "notes.txt").find("is not a vmst session"), std::string::npos);
  EXPECT_NE(message(dir / "other.h5").find("(this is some other HDF5 file)"), std::string::npos);
  EXPECT_NE(message(dir / "fake").find("is not an HDF5 file"), std::string::npos);
  EXPECT_NE(message(dir / "foreign").find("but not a vmst session"), std::string::npos);
  EXPECT_THROW(SessionWriter::resume((dir / "empty").string()), SessionError);
  // create refuses to overwrite.
  SessionWriter::create((dir / "made").string(), metadata());
  EXPECT_THROW(SessionWriter::create((dir / "made").string(), metadata()), SessionError);
  fs::remove_all(dir);
}

// Writes patterned steps until killed, one byte to `report` after each commit; never returns.
[[noreturn]] void write_forever(const std::string& dir, std::uint64_t edge, int report) {
  try {
    SessionWriter writer = SessionWriter::create(dir, metadata());
    for (std::int64_t i = 0; i < 100000; ++i) {
      writer.write_step(patterned_step(i, edge), patterned_truth(i, i % 3 == 0));
      const char done = 1;
      if (write(report, &done, 1) != 1) _exit(5);
    }
  } catch (...) {
    _exit(3);
  }
  _exit(0);
}

TEST(Session, AKillAtAnyMomentLeavesEveryCompletedStepReadable) {
  constexpr std::uint64_t kEdge = 48;  // 440 kB per tomogram
  constexpr int kTrials = 12;
  int total_steps = 0, killed_mid_write = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const fs::path dir = fresh_dir("kill_" + std::to_string(trial));
    int pipe_fds[2];
    ASSERT_EQ(pipe(pipe_fds), 0);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      close(pipe_fds[0]);
      write_forever(dir.string(), kEdge, pipe_fds[1]);
    }
    close(pipe_fds[1]);
    // Time two commits, then kill at trial/kTrials of a step after the next one: the kills
    // sweep the whole write cycle (step file, truth file, session.h5, renames).
    char byte;
    ASSERT_EQ(read(pipe_fds[0], &byte, 1), 1);
    const auto first = std::chrono::steady_clock::now();
    ASSERT_EQ(read(pipe_fds[0], &byte, 1), 1);
    const auto period = std::chrono::steady_clock::now() - first;
    ASSERT_EQ(read(pipe_fds[0], &byte, 1), 1);
    std::this_thread::sleep_for(period * trial / kTrials);
    ASSERT_EQ(kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    close(pipe_fds[0]);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the writer ended before it was killed; status " << status;
    const SessionInfo info = read_session_info(dir.string());
    ASSERT_GE(info.steps.size(), 3u);
    for (const StepSummary& step : info.steps)
      EXPECT_TRUE(step_matches(read_step(dir.string(), step.index), step.index, kEdge))
          << trial << ":" << step.index;
    for (const StepSummary& step : info.steps)
      EXPECT_EQ(read_truth(dir.string(), step.index).particles.x,
                patterned_truth(step.index, false).particles.x);
    total_steps += static_cast<int>(info.steps.size());
    for (const auto& entry : fs::recursive_directory_iterator(dir))
      if (entry.path().filename().string().ends_with(".tmp")) {
        ++killed_mid_write;
        break;
      }
    // Resume: leftovers of the interrupted step go, the next step continues the numbering.
    SessionWriter writer = SessionWriter::resume(dir.string());
    EXPECT_EQ(writer.completed_steps(), static_cast<std::int64_t>(info.steps.size()));
    for (const auto& entry : fs::recursive_directory_iterator(dir))
      EXPECT_FALSE(entry.path().filename().string().ends_with(".tmp")) << entry.path();
    const std::int64_t next = writer.completed_steps();
    writer.write_step(patterned_step(next, kEdge), patterned_truth(next, false));
    EXPECT_TRUE(step_matches(read_step(dir.string(), next), next, kEdge));
    EXPECT_EQ(read_session_info(dir.string()).steps.size(), static_cast<std::size_t>(next + 1));
    fs::remove_all(dir);
  }
  // A step is mostly writing, so most kills must land in the middle of a file.
  EXPECT_GE(killed_mid_write, kTrials / 3) << "few kills landed mid-write; the kill test proved little";
  std::printf("kill test: %d steps survived in %d trials, %d kills landed mid-write\n", total_steps, kTrials,
              killed_mid_write);
}

TEST(Session, AFullDiskGivesAClearErrorAndKeepsTheStepsBefore) {
  const fs::path dir = fresh_dir("full_disk");
  const fs::path message_file = fs::temp_directory_path() / ("vmst_full_disk_" + std::to_string(getpid()));
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // A 1 MB file size limit; without SIGXFSZ ignored the kernel would kill the writer instead.
    signal(SIGXFSZ, SIG_IGN);
    rlimit limit{1 << 20, 1 << 20};
    setrlimit(RLIMIT_FSIZE, &limit);
    try {
      SessionWriter writer = SessionWriter::create(dir.string(), metadata());
      writer.write_step(patterned_step(0, 8), patterned_truth(0, false));
      StepRecord big = patterned_step(1, 0);
      Volume noise;  // 2 MB of incompressible floats
      noise.dims = {32, 128, 128};
      std::uint64_t state = 1;
      for (std::uint64_t i = 0; i < 32 * 128 * 128; ++i) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        noise.data.push_back(static_cast<float>(state >> 40));
      }
      big.tomogram = std::move(noise);
      writer.write_step(big, patterned_truth(1, false));
      _exit(3);  // no error: wrong
    } catch (const SessionError& error) {
      std::ofstream(message_file) << error.what();
      _exit(0);
    } catch (...) {
      _exit(4);
    }
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << "3: the write did not fail; 4: it failed with another exception";
  std::ifstream in(message_file);
  const std::string message((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(message.find("cannot write step_0001"), std::string::npos) << message;
  EXPECT_NE(message.find("file size limit"), std::string::npos) << message;
  EXPECT_NE(message.find("the steps before it are intact"), std::string::npos) << message;
  const SessionInfo info = read_session_info(dir.string());
  ASSERT_EQ(info.steps.size(), 1u);
  EXPECT_TRUE(step_matches(read_step(dir.string(), 0), 0, 8));
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    EXPECT_FALSE(entry.path().filename().string().ends_with(".tmp")) << entry.path();
  fs::remove_all(dir);
  fs::remove(message_file);
}

}  // namespace
}  // namespace vmst::instrument

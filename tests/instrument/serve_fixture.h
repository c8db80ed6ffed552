// A served instrument on the spring model sample (model_plant.h), for the tests of vmst serve
// that need no DEM: the cell, a fingerprint scanner, a session in a fresh directory, the
// status model, the instrument and its two channels.
#pragma once

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

#include "model_plant.h"
#include "vmst/instrument/serve/commands.h"

namespace vmst::instrument::testing {

// The spring sample with a few particles that turn with the upper piston, saved bit for bit.
class ServeModelCell : public SpringModel<Cell> {
 public:
  analysis::ParticleTable particles() const override {
    analysis::ParticleTable table;
    for (int i = 0; i < 8; ++i) {
      const double r = 0.2e-3 + 0.1e-3 * i, phi = 0.7 * i + upper * (i + 1) / 8.0;
      table.id.push_back(i);
      table.x.push_back(r * std::cos(phi));
      table.y.push_back(r * std::sin(phi));
      table.z.push_back(0.2e-3 * i);
      table.radius.push_back(15e-6);
      table.material.push_back(0);
    }
    return table;
  }
  std::vector<std::uint8_t> save() const override {
    const double values[] = {gap, upper, lower, aged};
    std::vector<std::uint8_t> bytes(sizeof values);
    std::memcpy(bytes.data(), values, sizeof values);
    return bytes;
  }
  void restore(std::span<const std::uint8_t> bytes) override {
    double values[4];
    std::memcpy(values, bytes.data(), sizeof values);
    gap = values[0], upper = values[1], lower = values[2], aged = values[3];
  }
};

// A "tomogram" that fingerprints the particles and the scan settings.
class ServeModelScanner : public Scanner {
 public:
  Volume scan(const analysis::ParticleTable& p, const ScanSettings& settings, std::int64_t projections, const ImagingErrors&) override {
    Volume volume;
    volume.dims = {1, 2, 2};
    volume.voxel_size = settings.voxel_size;
    for (std::size_t i = 0; i < 4; ++i) {
      double v = static_cast<double>(projections) + settings.exposure;
      for (std::size_t k = 0; k < p.size(); ++k) v += (i % 2 ? p.x[k] : p.y[k]) * 1e3 * static_cast<double>(k + i);
      volume.data.push_back(static_cast<float>(v));
    }
    return volume;
  }
};

inline const char* kServeModelProtocol = R"(name: served_model
seed: 11
sample:
  material: glass_beads
  size: {x10: 20 um, x50: 30 um, x90: 40 um}
  cell_diameter: 2 mm
  fill_height: 2.1 mm
scan: {projections: 100, exposure: 0.5 s}
envelope: {lowest_stress: 0.5 kPa, highest_stress: 1 kPa, fastest_rotation: 1 deg/s}
steps:
  - set_load: {mode: stress, target: 0.5 kPa}
)";

inline RunConfig serve_model_config() {
  RunConfig c;
  c.time_compression = 2000;
  c.projections = 40;
  for (SensorParams* p : {&c.sensors.normal_force, &c.sensors.torque, &c.sensors.axial_position,
                          &c.sensors.upper_angle, &c.sensors.lower_angle})
    p->sample_rate = 0.5;
  return c;
}

inline std::filesystem::path fresh_directory(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("vmst_serve_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

struct ServedModel {
  explicit ServedModel(const std::string& name, const std::string& protocol_text = kServeModelProtocol)
      : directory(fresh_directory(name)),
        session(SessionWriter::create(directory.string(), {})) {
    setup.protocol = parse_protocol(protocol_text, name + ".yaml").protocol;
    setup.config = serve_model_config();
    setup.session_directory = directory.string();
    instrument = std::make_unique<serve::Instrument>(setup, cell, scanner, session, status);
    channel = std::make_unique<serve::InstrumentChannel>(*instrument, status, setup);
    control = std::make_unique<serve::ControlChannel>(*instrument);
  }
  ~ServedModel() {
    control.reset();
    channel.reset();
    instrument.reset();
    std::filesystem::remove_all(directory);
  }
  std::string send(const std::string& line) { return channel->execute(line); }
  std::string backdoor(const std::string& line) { return control->execute(line); }
  // The oldest queued error's code (0 for none).
  int error() { return status.pop_error().code; }

  std::filesystem::path directory;
  ServeModelCell cell;
  ServeModelScanner scanner;
  SessionWriter session;
  serve::StatusModel status;
  serve::InstrumentSetup setup;
  std::unique_ptr<serve::Instrument> instrument;
  std::unique_ptr<serve::InstrumentChannel> channel;
  std::unique_ptr<serve::ControlChannel> control;
};

}  // namespace vmst::instrument::testing

#include "vmst/instrument/session.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "vmst/core/h5.h"

namespace vmst::instrument {
namespace {

namespace fs = std::filesystem;
constexpr const char* kFormat = "vmst-session/1";
constexpr const char* kMaster = "session.h5";

h5::WriteOptions in_units(std::string units) {
  h5::WriteOptions options;
  options.units = std::move(units);
  return options;
}

std::string step_name(std::int64_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "step_%04lld", static_cast<long long>(index));
  return name;
}

std::string step_file(const std::string& directory, const char* kind, std::int64_t index) {
  return (fs::path(directory) / kind / (step_name(index) + ".h5")).string();
}

// Names under which files are written before they are renamed into place.
std::string temporary(const std::string& file) {
  const fs::path path(file);
  std::string name(1, '.');  // appended, not "." + string: GCC 12 warns falsely on that
  name.append(path.filename().string()).append(".tmp");
  return (path.parent_path() / name).string();
}

void sync_path(const std::string& path, bool is_directory) {
  const int fd = ::open(path.c_str(), is_directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) throw SessionWriteError("cannot open " + path + " to sync it: " + std::strerror(errno));
  const int status = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (status != 0) throw SessionWriteError("cannot sync " + path + ": " + std::strerror(error));
}

// Renames a finished temporary file into place, durably.
void commit_file(const std::string& tmp, const std::string& file) {
  sync_path(tmp, false);
  fs::rename(tmp, file);
  sync_path(fs::path(file).parent_path().string(), true);
}

// Why a write may have failed, for the message: the disk, or a file size limit.
std::string write_hint(const std::string& directory) {
  std::error_code ignored;
  const fs::space_info space = fs::space(directory, ignored);
  if (!ignored && space.available < (1u << 20)) return " (the disk is full)";
  rlimit limit{};
  if (getrlimit(RLIMIT_FSIZE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY)
    return " (a file size limit of " + std::to_string(limit.rlim_cur) + " bytes is set: ulimit -f)";
  return " (is the disk full?)";
}

void write_series(const h5::Object& sensors, const std::array<SensorSeries, kSensorCount>& series) {
  for (int i = 0; i < kSensorCount; ++i) {
    const auto id = static_cast<SensorId>(i);
    h5::Object log = sensors.create_group(sensor_name(id));
    log.set_attribute("NX_class", "NXlog");
    log.write("time", series[i].time, in_units("s"));
    log.write("value", series[i].value, in_units(sensor_units(id)));
  }
}

void write_volume(const h5::Object& data, const Volume& volume) {
  data.set_attribute("NX_class", "NXdata");
  data.set_attribute("signal", "tomogram");
  const auto& d = volume.dims;
  // Chunked (slabs of slices, as viewers read them) and compressed whatever the size.
  data.write<float>("tomogram", volume.data, {d[0], d[1], d[2]},
                    {.units = volume.units, .chunk = {std::min<std::uint64_t>(d[0], 16), d[1], d[2]}});
  data.write_scalar<double>("voxel_size", volume.voxel_size, "m");
}

void write_projections(const h5::Object& tomo, const ProjectionStack& stack) {
  tomo.set_attribute("NX_class", "NXsubentry");
  tomo.write_string("definition", "NXtomo");
  const auto& d = stack.dims;
  h5::Object detector = tomo.create_group("instrument/detector");
  tomo.group("instrument").set_attribute("NX_class", "NXinstrument");
  detector.set_attribute("NX_class", "NXdetector");
  detector.write<float>("data", stack.data, {d[0], d[1], d[2]},
                        {.units = "counts", .chunk = {1, d[1], d[2]}});
  detector.write("image_key", stack.image_key);
  detector.write_scalar<double>("x_pixel_size", stack.pixel_size, "m");
  detector.write_scalar<double>("y_pixel_size", stack.pixel_size, "m");
  h5::Object sample = tomo.create_group("sample");
  sample.set_attribute("NX_class", "NXsample");
  std::vector<double> degrees;
  for (double angle : stack.rotation_angle) degrees.push_back(angle * 180 / 3.14159265358979323846);
  sample.write("rotation_angle", degrees, in_units("deg"));  // NXtomo's convention
}

template <typename Write>
void write_file_atomically(const std::string& file, Write&& write) {
  const std::string tmp = temporary(file);
  {
    h5::File out(tmp, h5::Mode::create_truncate);
    write(out);
    out.close();
  }
  commit_file(tmp, file);
}

SessionMetadata read_metadata(const h5::Object& vmst) {
  SessionMetadata m;
  m.name = vmst.read_string("name");
  m.protocol_file = vmst.read_string("protocol_file");
  m.protocol_text = vmst.read_string("protocol");
  m.protocol_expanded = vmst.read_string("protocol_expanded");
  m.preset = vmst.read_string("preset");
  m.vmst_version = vmst.read_string("vmst_version");
  m.seed = vmst.read_scalar<std::uint64_t>("seed");
  m.parameters = vmst.read_string("parameters");
  m.time_compression = vmst.read_scalar<double>("time_compression");
  return m;
}

// The session directory of `path` (the directory or its session.h5), checked to be one.
std::string session_directory(const std::string& path) {
  std::error_code error;
  if (!fs::exists(path, error)) throw SessionError(path + ": no such file or directory");
  fs::path directory = fs::is_directory(path) ? fs::path(path) : fs::path(path).parent_path();
  if (!fs::is_directory(path) && fs::path(path).filename() != kMaster) {
    throw SessionError(path + " is not a vmst session: a session is a directory with a " + kMaster +
                       (h5::is_hdf5(path) ? " (this is some other HDF5 file)" : ""));
  }
  if (directory.empty()) directory = ".";
  const std::string master = (directory / kMaster).string();
  if (!fs::exists(master)) throw SessionError(path + " is not a vmst session: it has no " + kMaster);
  if (!h5::is_hdf5(master)) throw SessionError(master + " is not an HDF5 file, so not a vmst session");
  return directory.string();
}

h5::File open_master(const std::string& directory) {
  const std::string master = (fs::path(directory) / kMaster).string();
  h5::File file(master, h5::Mode::read_only);
  if (!file.exists("entry/vmst/format") || file.read_string("entry/vmst/format") != kFormat)
    throw SessionError(master +
                       " is an HDF5 file but not a vmst session (no /entry/vmst/format = " + kFormat + ")");
  return file;
}

// The scalars every step file starts with, into a StepSummary or a StepRecord alike.
template <typename Step>
void read_header(const h5::Object& step, std::int64_t index, Step& out) {
  out.index = index;
  out.action = step.attribute_string("action");
  out.instrument_start = step.read_scalar<double>("instrument_start");
  out.instrument_end = step.read_scalar<double>("instrument_end");
  out.simulated_time = step.read_scalar<double>("simulated_time");
  out.angle = step.read_scalar<double>("angle");
  out.stress_setpoint = step.read_scalar<double>("stress_setpoint");
  out.has_checkpoint = step.read_scalar<std::int8_t>("has_checkpoint") != 0;
}

// The master of a session, checked to list step `index`.
h5::File open_master_for_step(const std::string& directory, const std::string& path, std::int64_t index) {
  h5::File master = open_master(directory);
  if (index < 0 || index >= master.read_scalar<std::int64_t>("entry/vmst/completed_steps"))
    throw SessionError(path + ": no completed step " + std::to_string(index));
  return master;
}

void remove_leftovers(const std::string& directory) {
  for (const char* sub : {"", "steps", "truth"}) {
    const fs::path dir = fs::path(directory) / sub;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (name.starts_with(".") && name.ends_with(".tmp")) fs::remove(entry.path());
    }
  }
}

}  // namespace

SessionWriter SessionWriter::create(const std::string& directory, const SessionMetadata& metadata) {
  std::error_code error;
  if (fs::exists(directory, error) && !(fs::is_directory(directory) && fs::is_empty(directory)))
    throw SessionError(directory + " already exists; give another name, or --resume to continue it");
  try {
    fs::create_directories(fs::path(directory) / "steps");
    fs::create_directories(fs::path(directory) / "truth");
    SessionWriter writer(directory, metadata, 0);
    writer.write_master(0);
    return writer;
  } catch (const SessionError&) {
    throw;
  } catch (const std::exception& failure) {
    remove_leftovers(directory);
    throw SessionWriteError("cannot create session " + directory + ": " + failure.what() + write_hint(directory));
  }
}

SessionWriter SessionWriter::resume(const std::string& path, std::int64_t keep_steps) {
  const std::string directory = session_directory(path);
  SessionMetadata metadata;
  std::int64_t completed = 0;
  try {
    h5::File master = open_master(directory);
    h5::Object vmst = master.group("entry/vmst");
    metadata = read_metadata(vmst);
    completed = vmst.read_scalar<std::int64_t>("completed_steps");
  } catch (const h5::Error& failure) {
    throw SessionError(path + ": cannot read the session: " + failure.what());
  }
  remove_leftovers(directory);
  SessionWriter writer(directory, std::move(metadata), completed);
  if (keep_steps >= 0 && keep_steps < completed) {
    try {
      writer.write_master(keep_steps);
    } catch (const std::exception& failure) {
      throw SessionWriteError("cannot rewind session " + directory + ": " + failure.what() +
                         write_hint(directory));
    }
    writer.completed_ = keep_steps;
  }
  return writer;
}

void SessionWriter::write_master(std::int64_t steps) const {
  write_file_atomically((fs::path(directory_) / kMaster).string(), [&](const h5::File& file) {
    file.set_attribute("default", "entry");
    file.set_attribute("creator", "vmst " + metadata_.vmst_version);
    h5::Object entry = file.create_group("entry");
    entry.set_attribute("NX_class", "NXentry");
    entry.write_string("title", metadata_.name);
    entry.write_string("program_name", "vmst");
    h5::Object vmst = entry.create_group("vmst");
    vmst.set_attribute("NX_class", "NXcollection");
    vmst.write_string("format", kFormat);
    vmst.write_string("name", metadata_.name);
    vmst.write_string("protocol_file", metadata_.protocol_file);
    vmst.write_string("protocol", metadata_.protocol_text);
    vmst.write_string("protocol_expanded", metadata_.protocol_expanded);
    vmst.write_string("preset", metadata_.preset);
    vmst.write_string("vmst_version", metadata_.vmst_version);
    vmst.write_scalar<std::uint64_t>("seed", metadata_.seed);
    vmst.write_string("parameters", metadata_.parameters);
    vmst.write_scalar<double>("time_compression", metadata_.time_compression);
    vmst.write_scalar<std::int64_t>("completed_steps", steps);
    h5::Object list = entry.create_group("steps");
    list.set_attribute("NX_class", "NXcollection");
    for (std::int64_t i = 0; i < steps; ++i)
      list.link_external(step_name(i), "steps/" + step_name(i) + ".h5", "/step");
  });
}

void SessionWriter::write_step(StepRecord step, const StepTruth& truth) {
  step.index = completed_;
  step.has_checkpoint = !truth.checkpoint.empty();
  const std::string measured = step_file(directory_, "steps", step.index);
  const std::string hidden = step_file(directory_, "truth", step.index);
  try {
    write_file_atomically(measured, [&](const h5::File& file) {
      h5::Object group = file.create_group("step");
      group.set_attribute("NX_class", "NXentry");
      group.set_attribute("index", step.index);
      group.set_attribute("action", step.action);
      group.write_scalar<double>("instrument_start", step.instrument_start, "s");
      group.write_scalar<double>("instrument_end", step.instrument_end, "s");
      group.write_scalar<double>("simulated_time", step.simulated_time, "s");
      group.write_scalar<double>("angle", step.angle, "rad");
      group.write_scalar<double>("stress_setpoint", step.stress_setpoint, "Pa");
      group.write_scalar<std::int8_t>("has_checkpoint", step.has_checkpoint ? 1 : 0);
      h5::Object instrument = group.create_group("instrument");
      instrument.set_attribute("NX_class", "NXinstrument");
      write_series(instrument.create_group("sensors"), step.sensors);
      if (step.tomogram) write_volume(group.create_group("data"), *step.tomogram);
      if (step.projections) write_projections(group.create_group("tomo"), *step.projections);
    });
    write_file_atomically(hidden, [&](const h5::File& file) {
      h5::Object group = file.create_group("truth");
      group.set_attribute("NX_class", "NXcollection");
      group.set_attribute("note", "ground truth of the simulation; an analysis must not read it");
      const analysis::ParticleTable& p = truth.particles;
      h5::Object particles = group.create_group("particles");
      particles.write("id", p.id);
      particles.write("x", p.x, in_units("m"));
      particles.write("y", p.y, in_units("m"));
      particles.write("z", p.z, in_units("m"));
      particles.write("radius", p.radius, in_units("m"));
      particles.write("material", p.material);
      group.write("checkpoint", truth.checkpoint);
    });
    write_master(completed_ + 1);
  } catch (const std::exception& failure) {
    // Nothing of this step is listed in session.h5; drop what reached the disk of it.
    std::error_code ignored;
    fs::remove(temporary(measured), ignored);
    fs::remove(temporary(hidden), ignored);
    fs::remove(temporary((fs::path(directory_) / kMaster).string()), ignored);
    throw SessionWriteError("cannot write " + step_name(step.index) + " of session " + directory_ + ": " +
                       failure.what() + write_hint(directory_) + "; the steps before it are intact");
  }
  ++completed_;
}

void SessionWriter::update_metadata(SessionMetadata metadata) {
  std::swap(metadata_, metadata);
  try {
    write_master(completed_);
  } catch (const std::exception& failure) {
    std::swap(metadata_, metadata);
    std::error_code ignored;
    fs::remove(temporary((fs::path(directory_) / kMaster).string()), ignored);
    throw SessionWriteError("cannot update the metadata of session " + directory_ + ": " + failure.what() +
                            write_hint(directory_));
  }
}

SessionInfo read_session_info(const std::string& path) {
  SessionInfo info;
  info.directory = session_directory(path);
  try {
    h5::File master = open_master(info.directory);
    h5::Object vmst = master.group("entry/vmst");
    info.metadata = read_metadata(vmst);
    const auto completed = vmst.read_scalar<std::int64_t>("completed_steps");
    h5::Object steps = master.group("entry/steps");
    for (std::int64_t i = 0; i < completed; ++i) {
      h5::Object step = steps.group(step_name(i));
      StepSummary s;
      read_header(step, i, s);
      if (step.exists("data/tomogram")) {
        const auto dims = step.dims("data/tomogram");
        s.tomogram_dims.assign(dims.begin(), dims.end());
      }
      if (step.exists("tomo/instrument/detector/data"))
        s.projection_frames = step.dims("tomo/instrument/detector/data")[0];
      for (int k = 0; k < kSensorCount; ++k)
        s.sensor_samples += step.dims(std::string("instrument/sensors/") +
                                      sensor_name(static_cast<SensorId>(k)) + "/time")[0];
      if (s.has_checkpoint) info.last_checkpoint = i;
      info.steps.push_back(std::move(s));
    }
  } catch (const h5::Error& failure) {
    throw SessionError(path + ": a damaged session: " + failure.what());
  }
  return info;
}

StepRecord read_step(const std::string& path, std::int64_t index) {
  const std::string directory = session_directory(path);
  try {
    h5::File master = open_master_for_step(directory, path, index);
    h5::Object step = master.group("entry/steps/" + step_name(index));
    StepRecord r;
    read_header(step, index, r);
    for (int k = 0; k < kSensorCount; ++k) {
      h5::Object log = step.group(std::string("instrument/sensors/") + sensor_name(static_cast<SensorId>(k)));
      r.sensors[k].time = log.read<double>("time").data;
      r.sensors[k].value = log.read<double>("value").data;
    }
    if (step.exists("data/tomogram")) {
      h5::Array<float> data = step.read<float>("data/tomogram");
      Volume volume;
      volume.data = std::move(data.data);
      for (int k = 0; k < 3; ++k) volume.dims[k] = data.dims.at(k);
      volume.voxel_size = step.read_scalar<double>("data/voxel_size");
      volume.units = step.dataset("data/tomogram").attribute_string("units");
      r.tomogram = std::move(volume);
    }
    if (step.exists("tomo/instrument/detector/data")) {
      h5::Array<float> data = step.read<float>("tomo/instrument/detector/data");
      ProjectionStack stack;
      stack.data = std::move(data.data);
      for (int k = 0; k < 3; ++k) stack.dims[k] = data.dims.at(k);
      stack.image_key = step.read<std::int32_t>("tomo/instrument/detector/image_key").data;
      stack.pixel_size = step.read_scalar<double>("tomo/instrument/detector/x_pixel_size");
      for (double degrees : step.read<double>("tomo/sample/rotation_angle").data)
        stack.rotation_angle.push_back(degrees * 3.14159265358979323846 / 180);
      r.projections = std::move(stack);
    }
    return r;
  } catch (const h5::Error& failure) {
    throw SessionError(path + ": a damaged session: " + failure.what());
  }
}

StepTruth read_truth(const std::string& path, std::int64_t index) {
  const std::string directory = session_directory(path);
  try {
    open_master_for_step(directory, path, index);
    h5::File file(step_file(directory, "truth", index), h5::Mode::read_only);
    StepTruth truth;
    h5::Object p = file.group("truth/particles");
    truth.particles.id = p.read<std::int64_t>("id").data;
    truth.particles.x = p.read<double>("x").data;
    truth.particles.y = p.read<double>("y").data;
    truth.particles.z = p.read<double>("z").data;
    truth.particles.radius = p.read<double>("radius").data;
    truth.particles.material = p.read<std::int32_t>("material").data;
    truth.checkpoint = file.read<std::uint8_t>("truth/checkpoint").data;
    return truth;
  } catch (const h5::Error& failure) {
    throw SessionError(path + ": a damaged session: " + failure.what());
  }
}

std::optional<double> SessionMetadata::parameter(std::string_view key) const {
  std::size_t at = 0;
  while (at < parameters.size()) {
    std::size_t end = parameters.find('\n', at);
    if (end == std::string::npos) end = parameters.size();
    const std::string_view line = std::string_view(parameters).substr(at, end - at);
    if (line.size() > key.size() + 3 && line.starts_with(key) && line.substr(key.size(), 3) == " = ") {
      const std::string number(line.substr(key.size() + 3));
      char* stop = nullptr;
      const double value = std::strtod(number.c_str(), &stop);
      if (stop != number.c_str()) return value;
    }
    at = end + 1;
  }
  return std::nullopt;
}

double SessionMetadata::required_parameter(std::string_view key, const std::string& session) const {
  if (const std::optional<double> value = parameter(key)) return *value;
  throw SessionError(session + ": parameter '" + std::string(key) + "' missing (not a session of vmst run)");
}

}  // namespace vmst::instrument

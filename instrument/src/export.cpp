#include "vmst/instrument/export.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <tuple>
#include <unordered_map>

#include "vmst/core/h5.h"
#include "vmst/instrument/session.h"
#include "vmst/xray/io.h"

namespace vmst::instrument {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string numbered(const char* prefix, std::int64_t index) {
  char name[48];
  std::snprintf(name, sizeof name, "%s%04lld", prefix, static_cast<long long>(index));
  return name;
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

// A text file written with checked closing: a full disk is an error, not a short file.
class TextFile {
 public:
  explicit TextFile(std::string path) : path_(std::move(path)), file_(std::fopen(path_.c_str(), "w")) {
    if (!file_) throw SessionWriteError("cannot create " + path_);
  }
  std::FILE* get() const { return file_.get(); }
  void close() {
    const bool failed = std::ferror(file_.get()) != 0;
    if (std::fclose(file_.release()) != 0 || failed) throw SessionWriteError("cannot write " + path_);
  }

 private:
  std::string path_;
  std::unique_ptr<std::FILE, FileCloser> file_;
};

// Particles of one scan as the export holds them: positions, radius, id and displacement.
struct Points {
  std::vector<std::int64_t> id;
  std::vector<double> position, displacement;  // N x 3, row-major
  std::vector<double> radius;
  std::vector<std::int32_t> material;
  std::size_t size() const { return id.size(); }
};

// Displacement since `first` by id; NaN for particles `first` does not have.
void add_displacement(Points& points, const Points* first) {
  points.displacement.assign(3 * points.size(), first ? kNaN : 0.0);
  if (!first) return;
  std::unordered_map<std::int64_t, std::size_t> row;
  for (std::size_t j = 0; j < first->size(); ++j) row[first->id[j]] = j;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto it = row.find(points.id[i]);
    if (it == row.end()) continue;
    for (int k = 0; k < 3; ++k)
      points.displacement[3 * i + k] = points.position[3 * i + k] - first->position[3 * it->second + k];
  }
}

Points from_truth(const analysis::ParticleTable& t) {
  Points p;
  p.id = t.id;
  p.radius = t.radius;
  p.material = t.material;
  for (std::size_t i = 0; i < t.size(); ++i) p.position.insert(p.position.end(), {t.x[i], t.y[i], t.z[i]});
  return p;
}

// The particles of an analysis CSV (columns particle, x, y, z, diameter, as `vmst analyze`
// writes them); the file itself is copied as it is.
Points read_found_csv(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line)) throw SessionError(file.string() + ": empty");
  std::unordered_map<std::string, int> column;
  {
    std::istringstream header(line);
    std::string name;
    for (int k = 0; std::getline(header, name, ','); ++k) column[name] = k;
  }
  for (const char* needed : {"particle", "x", "y", "z", "diameter"})
    if (!column.count(needed)) throw SessionError(file.string() + ": no column '" + needed + "'");
  Points p;
  std::vector<double> row;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    row.clear();
    std::istringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) row.push_back(std::strtod(field.c_str(), nullptr));
    if (row.size() < column.size())
      throw SessionError(file.string() + ":" + std::to_string(number) + ": " + std::to_string(row.size()) +
                         " fields, the header has " + std::to_string(column.size()));
    p.id.push_back(static_cast<std::int64_t>(row[column["particle"]]));
    p.position.insert(p.position.end(), {row[column["x"]], row[column["y"]], row[column["z"]]});
    p.radius.push_back(0.5 * row[column["diameter"]]);
    p.material.push_back(0);
  }
  return p;
}

// The tracks `vmst analyze` wrote (frame, particle, x, y, z, detection): for every detection
// its track id and its displacement since the track began.
struct FoundTracks {
  std::map<std::pair<std::int64_t, std::int64_t>, std::pair<std::int64_t, std::array<double, 3>>> by_detection;

  void apply(Points& p, std::int64_t frame) const {
    p.displacement.assign(3 * p.size(), kNaN);
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto it = by_detection.find({frame, static_cast<std::int64_t>(i)});
      if (it == by_detection.end()) continue;
      p.id[i] = it->second.first;
      for (int k = 0; k < 3; ++k) p.displacement[3 * i + k] = it->second.second[k];
    }
  }
};

FoundTracks read_found_tracks(const fs::path& file) {
  FoundTracks tracks;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  if (line.rfind("frame,particle,x,y,z,detection", 0) != 0)
    throw SessionError(file.string() + ": not a tracks table of vmst analyze");
  std::map<std::int64_t, std::array<double, 3>> start;
  while (std::getline(in, line)) {
    double v[6] = {};
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5]) != 6) continue;
    const auto track = static_cast<std::int64_t>(v[1]);
    const std::array<double, 3> at{v[2], v[3], v[4]};
    const auto& origin = start.try_emplace(track, at).first->second;
    tracks.by_detection[{static_cast<std::int64_t>(v[0]), static_cast<std::int64_t>(v[5])}] = {
        track, {at[0] - origin[0], at[1] - origin[1], at[2] - origin[2]}};
  }
  return tracks;
}

void write_true_csv(const std::string& path, int frame, const Points& p) {
  TextFile f(path);
  std::fprintf(f.get(), "frame,particle,x,y,z,radius,material,dx,dy,dz\n");
  // %.17g: the numbers read back to the same doubles.
  for (std::size_t i = 0; i < p.size(); ++i)
    std::fprintf(f.get(), "%d,%lld,%.17g,%.17g,%.17g,%.17g,%d,%.17g,%.17g,%.17g\n", frame,
                 static_cast<long long>(p.id[i]), p.position[3 * i], p.position[3 * i + 1], p.position[3 * i + 2],
                 p.radius[i], p.material[i], p.displacement[3 * i], p.displacement[3 * i + 1],
                 p.displacement[3 * i + 2]);
  f.close();
}

void write_points(const h5::Object& group, const Points& p) {
  const auto n = static_cast<std::uint64_t>(p.size());
  h5::WriteOptions metres;
  metres.units = "m";
  group.write<double>("position", p.position, {n, 3}, metres);
  group.write<double>("displacement", p.displacement, {n, 3}, metres);
  group.write<double>("radius", p.radius, {n}, metres);
  group.write<std::int64_t>("id", p.id, {n});
}

// One scan in the export: where its data lie and how big they are.
struct Frame {
  std::int64_t step = 0;
  double angle = 0;  // [rad]
  std::array<std::uint64_t, 3> dims{};  // z, y, x
  double voxel_size = 0;
  std::string step_file;  // relative to the export directory
  std::size_t true_count = 0, found_count = 0;
  bool has_true = false, has_found = false;
};

// XDMF 3 (https://www.xdmf.org/index.php/XDMF_Model_and_Format): a grid per scan in temporal
// collections; heavy data stay in HDF5 and are referenced as file:/path.
void write_xdmf(const std::string& path, const std::vector<Frame>& frames, double centre_z) {
  TextFile f(path);
  std::FILE* out = f.get();
  std::fprintf(out, "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n");
  auto time = [&](const Frame& frame) {
    std::fprintf(out, "        <Time Value=\"%lld\"/>\n", static_cast<long long>(frame.step));
    std::fprintf(out, "        <Information Name=\"angle_deg\" Value=\"%.9g\"/>\n", frame.angle * 180 / M_PI);
  };
  std::fprintf(out, "    <Grid Name=\"tomograms\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
  for (const Frame& frame : frames) {
    const auto [nz, ny, nx] = frame.dims;
    const double h = frame.voxel_size;
    std::fprintf(out, "      <Grid Name=\"tomogram_%04lld\" GridType=\"Uniform\">\n", static_cast<long long>(frame.step));
    time(frame);
    std::fprintf(out, "        <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"%llu %llu %llu\"/>\n",
                 static_cast<unsigned long long>(nz), static_cast<unsigned long long>(ny),
                 static_cast<unsigned long long>(nx));
    // Voxel centres in the cell's frame: x, y about the axis, z about the grid's centre.
    std::fprintf(out, "        <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n");
    std::fprintf(out, "          <DataItem Format=\"XML\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\">%.17g %.17g %.17g</DataItem>\n",
                 centre_z - 0.5 * static_cast<double>(nz - 1) * h, -0.5 * static_cast<double>(ny - 1) * h,
                 -0.5 * static_cast<double>(nx - 1) * h);
    std::fprintf(out, "          <DataItem Format=\"XML\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\">%.17g %.17g %.17g</DataItem>\n",
                 h, h, h);
    std::fprintf(out, "        </Geometry>\n");
    std::fprintf(out, "        <Attribute Name=\"attenuation_per_m\" AttributeType=\"Scalar\" Center=\"Node\">\n");
    std::fprintf(out, "          <DataItem Format=\"HDF\" NumberType=\"Float\" Precision=\"4\" Dimensions=\"%llu %llu %llu\">%s:/step/data/tomogram</DataItem>\n",
                 static_cast<unsigned long long>(nz), static_cast<unsigned long long>(ny),
                 static_cast<unsigned long long>(nx), frame.step_file.c_str());
    std::fprintf(out, "        </Attribute>\n      </Grid>\n");
  }
  std::fprintf(out, "    </Grid>\n");
  auto particles = [&](const char* name, const char* group, bool Frame::*has, std::size_t Frame::*count) {
    std::fprintf(out, "    <Grid Name=\"%s\" GridType=\"Collection\" CollectionType=\"Temporal\">\n", name);
    for (const Frame& frame : frames) {
      if (!(frame.*has)) continue;
      const auto n = static_cast<unsigned long long>(frame.*count);
      const std::string at = "particles.h5:/" + std::string(group) + "/" + numbered("step_", frame.step);
      std::fprintf(out, "      <Grid Name=\"%s_%04lld\" GridType=\"Uniform\">\n", group, static_cast<long long>(frame.step));
      time(frame);
      std::fprintf(out, "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%llu\" NodesPerElement=\"1\"/>\n", n);
      std::fprintf(out, "        <Geometry GeometryType=\"XYZ\">\n");
      std::fprintf(out, "          <DataItem Format=\"HDF\" NumberType=\"Float\" Precision=\"8\" Dimensions=\"%llu 3\">%s/position</DataItem>\n", n, at.c_str());
      std::fprintf(out, "        </Geometry>\n");
      // Node attributes of the points: (name, XDMF type, number type, columns).
      for (const auto& [field, type, number, columns] :
           {std::tuple{"radius", "Scalar", "Float", ""}, std::tuple{"id", "Scalar", "Int", ""},
            std::tuple{"displacement", "Vector", "Float", " 3"}}) {
        std::fprintf(out, "        <Attribute Name=\"%s\" AttributeType=\"%s\" Center=\"Node\">\n", field, type);
        std::fprintf(out, "          <DataItem Format=\"HDF\" NumberType=\"%s\" Precision=\"8\" Dimensions=\"%llu%s\">%s/%s</DataItem>\n",
                     number, n, columns, at.c_str(), field);
        std::fprintf(out, "        </Attribute>\n");
      }
      std::fprintf(out, "      </Grid>\n");
    }
    std::fprintf(out, "    </Grid>\n");
  };
  particles("true particles", "true", &Frame::has_true, &Frame::true_count);
  particles("found particles", "found", &Frame::has_found, &Frame::found_count);
  std::fprintf(out, "  </Domain>\n</Xdmf>\n");
  f.close();
}

void write_tracks(const std::string& path, const std::vector<std::pair<int, Points>>& frames) {
  TextFile f(path);
  std::fprintf(f.get(), "frame,particle,x,y,z\n");
  for (const auto& [frame, p] : frames)
    for (std::size_t i = 0; i < p.size(); ++i)
      std::fprintf(f.get(), "%d,%lld,%.17g,%.17g,%.17g\n", frame, static_cast<long long>(p.id[i]),
                   p.position[3 * i], p.position[3 * i + 1], p.position[3 * i + 2]);
  f.close();
}

}  // namespace

ExportReport export_session(const std::string& session, const ExportOptions& options) {
  const SessionInfo info = read_session_info(session);
  ExportReport report;
  report.directory = options.directory.empty() ? (fs::path(info.directory) / "export").string() : options.directory;
  const fs::path out(report.directory);
  const fs::path analysis_dir = fs::path(info.directory) / "analysis";
  // The centre height of the tomogram grid; sessions not written by `vmst run` centre it at 0.
  const double centre_z = info.metadata.parameter("tomogram.centre_z").value_or(0.0);

  std::vector<Frame> frames;
  std::vector<std::pair<int, Points>> true_tracks;
  std::unique_ptr<Points> first_true;
  const fs::path found_tracks_file = analysis_dir / "tracks.csv";
  const FoundTracks found_tracks = fs::exists(found_tracks_file) ? read_found_tracks(found_tracks_file) : FoundTracks{};
  try {
    fs::create_directories(out / "particles");
    h5::File points_file((out / "particles.h5").string(), h5::Mode::create_truncate);
    points_file.set_attribute("note", "particles exported by vmst export; 'true' is the simulation's ground truth");
    for (const StepSummary& s : info.steps) {
      if (s.tomogram_dims.empty()) continue;
      const int frame_index = static_cast<int>(frames.size());
      Frame frame;
      frame.step = s.index;
      frame.angle = s.angle;
      const StepRecord record = read_step(session, s.index);
      frame.dims = record.tomogram->dims;
      frame.voxel_size = record.tomogram->voxel_size;
      const fs::path step_file = fs::path(info.directory) / "steps" / (numbered("step_", s.index) + ".h5");
      frame.step_file = fs::relative(fs::absolute(step_file), fs::absolute(out)).string();
      if (options.with_tiff) {
        xray::VolumeGeometry g;
        g.nz = static_cast<int>(frame.dims[0]), g.ny = static_cast<int>(frame.dims[1]);
        g.nx = static_cast<int>(frame.dims[2]);
        g.voxel_size = frame.voxel_size;
        try {
          report.tiff_slices += xray::write_tiff_stack((out / "tomograms" / numbered("step_", s.index)).string(),
                                                       "tomogram", record.tomogram->data, g);
        } catch (const std::runtime_error& failure) {
          throw SessionWriteError(failure.what());
        }
      }
      if (options.with_truth) {
        Points p = from_truth(read_truth(session, s.index).particles);
        add_displacement(p, first_true.get());
        write_true_csv((out / "particles" / ("true_" + numbered("", s.index) + ".csv")).string(), frame_index, p);
        write_points(points_file.create_group("true/" + numbered("step_", s.index)), p);
        frame.has_true = true;
        frame.true_count = p.size();
        report.true_particles += static_cast<std::int64_t>(p.size());
        ++report.true_tables;
        if (!first_true) first_true = std::make_unique<Points>(p);
        true_tracks.emplace_back(frame_index, std::move(p));
      }
      const fs::path found = analysis_dir / ("particles_" + numbered("", s.index) + ".csv");
      if (fs::exists(found)) {
        Points p = read_found_csv(found);
        found_tracks.apply(p, frame_index);  // ids become track ids, displacements since the track began
        fs::copy_file(found, out / "particles" / ("found_" + numbered("", s.index) + ".csv"),
                      fs::copy_options::overwrite_existing);
        write_points(points_file.create_group("found/" + numbered("step_", s.index)), p);
        frame.has_found = true;
        frame.found_count = p.size();
        report.found_particles += static_cast<std::int64_t>(p.size());
        ++report.found_tables;
      }
      frames.push_back(std::move(frame));
      ++report.tomograms;
    }
    points_file.close();
    if (options.with_truth && !true_tracks.empty()) {
      fs::create_directories(out / "tracks");
      write_tracks((out / "tracks" / "true.csv").string(), true_tracks);
    }
    if (fs::exists(found_tracks_file)) {
      fs::create_directories(out / "tracks");
      fs::copy_file(found_tracks_file, out / "tracks" / "found.csv", fs::copy_options::overwrite_existing);
    }
    report.xdmf = (out / "session.xdmf").string();
    write_xdmf(report.xdmf, frames, centre_z);
  } catch (const h5::Error& failure) {
    throw SessionWriteError("cannot write the export in " + report.directory + ": " + failure.what());
  } catch (const fs::filesystem_error& failure) {
    throw SessionWriteError("cannot write the export in " + report.directory + ": " + failure.what());
  }
  return report;
}

}  // namespace vmst::instrument

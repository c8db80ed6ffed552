// vmst export: every file it writes parses back to what the session holds.
#include "vmst/instrument/export.h"

#include <gtest/gtest.h>
#include <libxml/parser.h>
#include <libxml/tree.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "vmst/core/h5.h"
#include "vmst/instrument/cli.h"
#include "vmst/instrument/session.h"

namespace vmst::instrument {
namespace {

namespace fs = std::filesystem;

fs::path fresh(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("vmst_export_test_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  return dir;
}

analysis::ParticleTable particles(int n, double shift) {
  analysis::ParticleTable t;
  for (int i = 0; i < n; ++i) {
    t.id.push_back(100 + i);
    t.x.push_back(1e-5 * i + shift);
    t.y.push_back(-2e-5 * i + 1.0 / 3.0 * 1e-6);
    t.z.push_back(3e-5 * i + 2 * shift);
    t.radius.push_back(1.5e-5 + 1e-7 * i);
    t.material.push_back(i % 2);
  }
  return t;
}

Volume volume(std::uint64_t seed) {
  Volume v;
  v.dims = {3, 4, 5};  // z, y, x: all different, so a transposition shows
  v.voxel_size = 2.2e-6;
  for (std::uint64_t i = 0; i < 60; ++i) v.data.push_back(static_cast<float>(std::sin(0.37 * i + seed) * 1e3 + 0.1));
  return v;
}

// A session of three steps: a scan, a checkpoint (no tomogram), a scan with the particles moved
// and one of them gone; analyze's outputs for both scans.
fs::path make_session(const std::string& name) {
  const fs::path dir = fresh(name);
  SessionMetadata m;
  m.name = "export";
  m.parameters = "tomogram.centre_z = 0.000125 m\n";
  SessionWriter writer = SessionWriter::create(dir.string(), m);
  StepRecord scan;
  scan.action = "scan";
  scan.tomogram = volume(1);
  writer.write_step(scan, {particles(4, 0), {}});
  StepRecord checkpoint;
  checkpoint.action = "checkpoint";
  writer.write_step(checkpoint, {particles(4, 0), {1, 2, 3}});
  scan.tomogram = volume(2);
  scan.angle = 0.5 * M_PI / 180;
  analysis::ParticleTable moved = particles(4, 1e-6);
  for (auto* column : {&moved.x, &moved.y, &moved.z, &moved.radius}) column->erase(column->begin() + 1);
  moved.id.erase(moved.id.begin() + 1);
  moved.material.erase(moved.material.begin() + 1);
  writer.write_step(scan, {moved, {}});
  fs::create_directories(dir / "analysis");
  std::ofstream(dir / "analysis" / "particles_0000.csv") << "frame,particle,x,y,z,diameter,volume\n"
                                                             "0,0,1e-5,2e-5,3e-5,3e-5,1e-14\n"
                                                             "0,1,4e-5,5e-5,6e-5,2e-5,1e-14\n";
  std::ofstream(dir / "analysis" / "particles_0002.csv") << "frame,particle,x,y,z,diameter,volume\n"
                                                             "1,0,4.5e-5,5e-5,6e-5,2e-5,1e-14\n";
  std::ofstream(dir / "analysis" / "tracks.csv") << "frame,particle,x,y,z,detection\n"
                                                     "0,0,1e-5,2e-5,3e-5,0\n0,1,4e-5,5e-5,6e-5,1\n"
                                                     "1,1,4.5e-5,5e-5,6e-5,0\n";
  return dir;
}

std::vector<std::vector<std::string>> read_csv(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> row;
    std::istringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) row.push_back(field);
    rows.push_back(row);
  }
  return rows;
}

std::string prop(xmlNode* node, const char* name) {
  xmlChar* value = xmlGetProp(node, reinterpret_cast<const xmlChar*>(name));
  std::string text = value ? reinterpret_cast<const char*>(value) : "";
  xmlFree(value);
  return text;
}

void collect(xmlNode* node, const std::string& name, std::vector<xmlNode*>& out) {
  for (xmlNode* n = node; n; n = n->next) {
    if (n->type == XML_ELEMENT_NODE && name == reinterpret_cast<const char*>(n->name)) out.push_back(n);
    collect(n->children, name, out);
  }
}

std::vector<std::uint64_t> numbers(const std::string& text) {
  std::vector<std::uint64_t> out;
  std::istringstream in(text);
  for (std::uint64_t v; in >> v;) out.push_back(v);
  return out;
}

TEST(Export, TiffSlicesReadBackEqualToTheTomogram) {
  const fs::path dir = make_session("tiff");
  const ExportReport r = export_session(dir.string(), {});
  EXPECT_EQ(r.directory, (dir / "export").string());
  EXPECT_EQ(r.tomograms, 2);
  EXPECT_EQ(r.tiff_slices, 6);
  for (auto [step, seed] : {std::pair{0, 1}, std::pair{2, 2}}) {
    const Volume v = volume(static_cast<std::uint64_t>(seed));
    for (int z = 0; z < 3; ++z) {
      char name[64];
      std::snprintf(name, sizeof name, "export/tomograms/step_%04d/tomogram_%04d.tif", step, z);
      const cv::Mat image = cv::imread((dir / name).string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(image.empty()) << name;
      ASSERT_EQ(image.type(), CV_32F);
      ASSERT_EQ(image.rows, 4);
      ASSERT_EQ(image.cols, 5);
      for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 5; ++x) EXPECT_EQ(image.at<float>(y, x), v.data[(z * 4 + y) * 5 + x]) << name;
    }
  }
  fs::remove_all(dir);
}

TEST(Export, ParticleTablesReadBackToTheTruthWithDisplacementsById) {
  const fs::path dir = make_session("csv");
  const ExportReport r = export_session(dir.string(), {});
  EXPECT_EQ(r.true_tables, 2);
  EXPECT_EQ(r.true_particles, 7);
  EXPECT_EQ(r.found_tables, 2);
  EXPECT_EQ(r.found_particles, 3);
  const auto first = read_csv(dir / "export/particles/true_0000.csv");
  const auto second = read_csv(dir / "export/particles/true_0002.csv");
  ASSERT_EQ(first.size(), 5u);
  ASSERT_EQ(second.size(), 4u);
  EXPECT_EQ(first[0], (std::vector<std::string>{"frame", "particle", "x", "y", "z", "radius", "material", "dx", "dy", "dz"}));
  const analysis::ParticleTable a = particles(4, 0);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(std::stoll(first[i + 1][1]), a.id[i]);
    EXPECT_EQ(std::stod(first[i + 1][2]), a.x[i]);  // %.17g: exact
    EXPECT_EQ(std::stod(first[i + 1][3]), a.y[i]);
    EXPECT_EQ(std::stod(first[i + 1][4]), a.z[i]);
    EXPECT_EQ(std::stod(first[i + 1][5]), a.radius[i]);
    EXPECT_EQ(std::stoi(first[i + 1][6]), a.material[i]);
    EXPECT_EQ(std::stod(first[i + 1][7]), 0.0);
  }
  // Frame 1: ids 100, 102, 103 moved by (1, 0, 2) um.
  for (std::size_t row = 1; row < 4; ++row) {
    EXPECT_EQ(second[row][0], "1");
    EXPECT_NEAR(std::stod(second[row][7]), 1e-6, 1e-18);
    EXPECT_NEAR(std::stod(second[row][8]), 0, 1e-18);
    EXPECT_NEAR(std::stod(second[row][9]), 2e-6, 1e-18);
  }
  EXPECT_EQ(second[2][1], "102");
  const auto tracks = read_csv(dir / "export/tracks/true.csv");
  EXPECT_EQ(tracks.size(), 8u);  // header + 4 + 3
  EXPECT_EQ(read_csv(dir / "export/tracks/found.csv").size(), 4u);
  EXPECT_EQ(read_csv(dir / "export/particles/found_0002.csv").size(), 2u);
  // Found particles in particles.h5: track ids and displacement since the track began.
  h5::File points((dir / "export/particles.h5").string(), h5::Mode::read_only);
  EXPECT_EQ(points.read<std::int64_t>("found/step_0002/id").data, std::vector<std::int64_t>{1});
  const auto moved = points.read<double>("found/step_0002/displacement").data;
  ASSERT_EQ(moved.size(), 3u);
  EXPECT_NEAR(moved[0], 0.5e-5, 1e-18);
  EXPECT_EQ(points.read<double>("found/step_0000/radius").data, (std::vector<double>{1.5e-5, 1e-5}));
  fs::remove_all(dir);
}

TEST(Export, XdmfIsWellFormedAndEveryHdf5ReferenceExistsWithItsDimensions) {
  const fs::path dir = make_session("xdmf");
  const fs::path out = fresh("xdmf_elsewhere");  // -o outside the session: relative paths still resolve
  ExportOptions options;
  options.directory = out.string();
  options.with_tiff = false;
  const ExportReport r = export_session(dir.string(), options);
  EXPECT_EQ(r.tiff_slices, 0);
  EXPECT_FALSE(fs::exists(out / "tomograms"));
  xmlDoc* doc = xmlReadFile(r.xdmf.c_str(), nullptr, XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING);
  ASSERT_NE(doc, nullptr) << "not well-formed XML";
  xmlNode* root = xmlDocGetRootElement(doc);
  EXPECT_STREQ(reinterpret_cast<const char*>(root->name), "Xdmf");
  std::vector<xmlNode*> items, grids, topologies;
  collect(root, "DataItem", items);
  collect(root, "Grid", grids);
  collect(root, "Topology", topologies);
  EXPECT_EQ(grids.size(), 3u + 2 + 2 + 2);  // three collections, two scans in each
  int hdf = 0;
  for (xmlNode* item : items) {
    if (prop(item, "Format") != "HDF") continue;
    ++hdf;
    xmlChar* content = xmlNodeGetContent(item);
    const std::string reference = reinterpret_cast<const char*>(content);
    xmlFree(content);
    const auto colon = reference.find(":/");
    ASSERT_NE(colon, std::string::npos) << reference;
    const fs::path file = out / reference.substr(0, colon);
    const std::string dataset = reference.substr(colon + 2);
    ASSERT_TRUE(fs::exists(file)) << reference;
    h5::File h5file(file.string(), h5::Mode::read_only);
    ASSERT_TRUE(h5file.exists(dataset)) << reference;
    const auto dims = h5file.dims(dataset);
    EXPECT_EQ(std::vector<std::uint64_t>(dims.begin(), dims.end()), numbers(prop(item, "Dimensions"))) << reference;
  }
  EXPECT_EQ(hdf, 2 + 2 * 4 + 2 * 4);  // a tomogram per scan; position, radius, id, displacement per table
  for (xmlNode* topology : topologies) {
    if (prop(topology, "TopologyType") != "3DCoRectMesh") continue;
    EXPECT_EQ(numbers(prop(topology, "Dimensions")), (std::vector<std::uint64_t>{3, 4, 5}));
  }
  xmlFreeDoc(doc);
  fs::remove_all(dir);
  fs::remove_all(out);
}

TEST(Export, NotASessionIsStatusThreeAndWritesNothing) {
  const fs::path dir = fresh("not_a_session");
  fs::create_directories(dir / "empty");
  std::ofstream(dir / "random.bin") << "\x89HDF but not really";
  for (const fs::path& path : {dir / "empty", dir / "random.bin", dir / "missing"}) {
    const std::string arg = path.string();
    const char* argv[] = {"vmst", "export", arg.c_str()};
    testing::internal::CaptureStderr();
    EXPECT_EQ(cli::run(3, argv), cli::kExitNotASession) << arg;
    EXPECT_NE(testing::internal::GetCapturedStderr().find(arg), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(dir / "empty" / "export"));
  fs::remove_all(dir);
}

// info, analyze and export on what is not a (complete) session: a message naming the path and
// status 3, never a crash, for a random file, an empty directory, a truncated step file and a
// truncated session.h5.
TEST(Export, DamagedOrForeignSessionsAreStatusThreeForEveryReader) {
  const fs::path dir = fresh("damaged");
  fs::create_directories(dir / "empty");
  std::ofstream(dir / "random.bin") << "not a session at all";
  const fs::path step_cut = make_session("damaged_step"), master_cut = make_session("damaged_master");
  fs::resize_file(step_cut / "steps" / "step_0002.h5", fs::file_size(step_cut / "steps" / "step_0002.h5") / 2);
  fs::resize_file(master_cut / "session.h5", fs::file_size(master_cut / "session.h5") / 2);
  for (const char* command : {"info", "analyze", "export"}) {
    for (const fs::path& path : {dir / "random.bin", dir / "empty", step_cut, master_cut}) {
      const std::string arg = path.string();
      const char* argv[] = {"vmst", command, arg.c_str()};
      testing::internal::CaptureStderr();
      testing::internal::CaptureStdout();
      const int status = cli::run(3, argv);
      const std::string err = testing::internal::GetCapturedStderr();
      testing::internal::GetCapturedStdout();
      EXPECT_EQ(status, cli::kExitNotASession) << command << " " << arg << ": " << err;
      EXPECT_NE(err.find(arg), std::string::npos) << command << ": " << err;
    }
  }
  fs::remove_all(dir);
  fs::remove_all(step_cut);
  fs::remove_all(master_cut);
}

// A full disk during an export (a 4 kB file size limit in a child, SIGXFSZ ignored so that the
// write fails instead of killing it): status 4 with a message, and the session untouched.
TEST(Export, AFullDiskIsStatusFourAndLeavesTheSessionIntact) {
  const fs::path dir = make_session("full_disk");
  const SessionInfo before = read_session_info(dir.string());
  const std::string arg = dir.string(), out = (dir / "export").string();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    signal(SIGXFSZ, SIG_IGN);
    rlimit limit{4096, 4096};
    setrlimit(RLIMIT_FSIZE, &limit);
    std::freopen("/dev/null", "w", stdout);
    std::freopen((out + ".stderr").c_str(), "w", stderr);  // created before the limit bites: tiny
    const char* argv[] = {"vmst", "export", arg.c_str()};
    const int code = cli::run(3, argv);
    std::fflush(stderr);  // _exit flushes nothing
    _exit(code);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), cli::kExitWriteFailed);
  std::ifstream in(out + ".stderr");
  const std::string message((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(message.find("vmst: cannot write"), std::string::npos) << message;
  EXPECT_NE(message.find(out), std::string::npos) << message;
  const SessionInfo after = read_session_info(dir.string());
  EXPECT_EQ(after.steps.size(), before.steps.size());
  EXPECT_EQ(read_step(dir.string(), 2).tomogram->data, volume(2).data);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vmst::instrument

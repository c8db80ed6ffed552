// vmst hide (issue 9): a tiny run with effects hidden in it. Every string and every small number
// of the session's files (session.h5 and the step files, attributes and datasets, h5dump-like)
// is scanned: none names a hidden effect or holds a hidden value; the sealed file does; the
// measurement shows the effects were on.
#include "vmst/instrument/hide.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "vmst/instrument/session.h"

namespace vmst::instrument {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180;

const char* kProtocol = R"(name: hidden
seed: 5
sample:
  material: glass_beads
  size: {x10: 27 um, x50: 30 um, x90: 32 um}
  cell_diameter: 2 mm
  fill_height: 2.1 mm
scan:
  projections: 2000
  voxel: 2.2 um
  exposure: 5 s
steps:
  - set_load: {mode: stress, target: 0.5 kPa, rate: 0.5 kPa/s, tolerance: 0.05 kPa, settle: 5 s}
  - shear: {by: 0.5 deg, velocity: 0.1 deg/s}
  - scan
)";

// Every string, and every number of datasets and attributes up to 4096 values, in one file.
struct Contents {
  std::vector<std::string> strings;
  std::vector<double> numbers;
};

void read_value(hid_t object, hid_t type, hid_t space, bool is_attribute, Contents& out) {
  const hssize_t count = H5Sget_simple_extent_npoints(space);
  if (H5Tget_class(type) == H5T_STRING) {
    if (H5Tis_variable_str(type) > 0) {
      std::vector<char*> text(static_cast<std::size_t>(count));
      const hid_t mem = H5Tcopy(H5T_C_S1);
      H5Tset_size(mem, H5T_VARIABLE);
      const herr_t status = is_attribute ? H5Aread(object, mem, text.data())
                                         : H5Dread(object, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data());
      if (status >= 0)
        for (char* t : text) out.strings.emplace_back(t ? t : "");
      if (status >= 0) H5Dvlen_reclaim(mem, space, H5P_DEFAULT, text.data());
      H5Tclose(mem);
    } else {
      const std::size_t size = H5Tget_size(type);
      std::string text(size * static_cast<std::size_t>(count), '\0');
      if ((is_attribute ? H5Aread(object, type, text.data())
                        : H5Dread(object, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data())) >= 0)
        out.strings.push_back(text);
    }
  } else if ((H5Tget_class(type) == H5T_FLOAT || H5Tget_class(type) == H5T_INTEGER) && count <= 4096) {
    std::vector<double> values(static_cast<std::size_t>(count));
    if ((is_attribute ? H5Aread(object, H5T_NATIVE_DOUBLE, values.data())
                      : H5Dread(object, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data())) >= 0)
      out.numbers.insert(out.numbers.end(), values.begin(), values.end());
  }
}

herr_t visit_attribute(hid_t location, const char* name, const H5A_info_t*, void* data) {
  auto& out = *static_cast<Contents*>(data);
  out.strings.emplace_back(name);
  const hid_t attribute = H5Aopen(location, name, H5P_DEFAULT);
  const hid_t type = H5Aget_type(attribute), space = H5Aget_space(attribute);
  read_value(attribute, type, space, true, out);
  H5Sclose(space), H5Tclose(type), H5Aclose(attribute);
  return 0;
}

herr_t visit_object(hid_t file, const char* name, const H5O_info_t* info, void* data) {
  auto& out = *static_cast<Contents*>(data);
  out.strings.emplace_back(name);
  const hid_t object = H5Oopen(file, name, H5P_DEFAULT);
  if (object < 0) return 0;
  H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_NATIVE, nullptr, visit_attribute, data);
  if (info->type == H5O_TYPE_DATASET) {
    const hid_t type = H5Dget_type(object), space = H5Dget_space(object);
    read_value(object, type, space, false, out);
    H5Sclose(space), H5Tclose(type);
  }
  H5Oclose(object);
  return 0;
}

// `word` in `text` as a name of its own, not a part of one ("cohesion" in "cohesion_number" is not).
bool has_name(const std::string& text, const std::string& word) {
  const auto is_name_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  for (auto at = text.find(word); at != std::string::npos; at = text.find(word, at + 1)) {
    const bool starts = at == 0 || !is_name_char(text[at - 1]);
    const bool ends = at + word.size() == text.size() || !is_name_char(text[at + word.size()]);
    if (starts && ends) return true;
  }
  return false;
}

Contents scan_file(const std::string& path) {
  Contents out;
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(file, 0) << path;
  if (file < 0) return out;
  H5Ovisit(file, H5_INDEX_NAME, H5_ITER_NATIVE, visit_object, &out);
  H5Fclose(file);
  return out;
}

TEST(Hide, TheSessionRevealsNoHiddenEffectAndTheSealedFileHoldsThem) {
  const fs::path dir = fs::temp_directory_path() / ("vmst-hide-test-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ProtocolResult parsed = parse_protocol(kProtocol, "hidden.yaml");
  ASSERT_TRUE(parsed.is_valid()) << parsed.problems.front().to_string();
  // Values with digits that appear nowhere by chance; one instrument, one model, one imaging effect.
  const std::vector<EffectSetting> hidden = {
      parse_effect_option("lower_piston_drag:fraction=0.3141"),
      parse_effect_option("cohesion:factor=2.718"),
      parse_effect_option("detector_blur:sigma=1.234 um"),
  };
  EXPECT_NEAR(hidden[2].values[0], 1.234e-6, 1e-18);
  const HiddenSession result = hide_effects(parsed.protocol, *find_preset("tiny"), hidden, (dir / "s").string());
  ASSERT_EQ(result.failure, "");
  EXPECT_EQ(result.sealed, (dir / "s.sealed.json").string());

  // Every file of the session directory, walked like h5dump would.
  std::vector<std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir / "s"))
    if (entry.is_regular_file()) files.push_back(entry.path().string());
  ASSERT_GE(files.size(), 4u);  // session.h5 and a step file per action
  const std::vector<std::string> names = {"lower_piston_drag", "cohesion", "detector_blur", "effects", "fraction",
                                          "factor", "sigma"};
  const std::vector<std::string> texts = {"0.3141", "2.718", "1.234e-06", "1.234 um"};
  std::size_t strings = 0;
  for (const std::string& file : files) {
    ASSERT_EQ(fs::path(file).extension(), ".h5") << file << ": only HDF5 files in the session";
    const Contents contents = scan_file(file);
    strings += contents.strings.size();
    for (const std::string& s : contents.strings) {
      for (const std::string& n : names) EXPECT_FALSE(has_name(s, n)) << file << ": " << n << " in " << s;
      for (const std::string& t : texts) EXPECT_EQ(s.find(t), std::string::npos) << file << ": " << t;
    }
    for (double v : contents.numbers)
      for (const EffectSetting& setting : hidden)
        for (double h : setting.values) EXPECT_FALSE(v == h || std::abs(v - h) <= 1e-9 * std::abs(h)) << file;
  }
  EXPECT_GT(strings, 50u);  // the scan read the metadata (protocol text, parameters, units)
  EXPECT_FALSE(fs::exists(dir / "s" / "truth"));
  EXPECT_TRUE(fs::exists(result.truth));

  // The sealed file says what was hidden.
  std::ifstream in(result.sealed);
  std::stringstream sealed;
  sealed << in.rdbuf();
  for (const char* s : {"lower_piston_drag", "cohesion:factor=2.718", "detector_blur", "0.3141"})
    EXPECT_NE(sealed.str().find(s), std::string::npos) << s;

  // The effects were on: the lower piston followed 0.3141 of the 0.5 deg step, as its angle sensor shows.
  const SessionInfo info = read_session_info((dir / "s").string());
  ASSERT_EQ(info.steps.size(), 3u);
  const StepRecord shear = read_step((dir / "s").string(), 1);
  const SensorSeries& lower = shear.sensors[static_cast<int>(SensorId::lower_angle)];
  ASSERT_FALSE(lower.value.empty());
  EXPECT_NEAR(lower.value.back(), 0.3141 * 0.5 * kDeg, 0.02 * kDeg);
  fs::remove_all(dir);
}

TEST(Hide, BadEffectOptionsAreRefusedWithTheReason) {
  EXPECT_THROW(parse_effect_option("no_such:x=1"), std::invalid_argument);
  EXPECT_THROW(parse_effect_option("cohesion"), std::invalid_argument);
  EXPECT_THROW(parse_effect_option("cohesion:strength=2"), std::invalid_argument);
  EXPECT_THROW(parse_effect_option("cohesion:factor=20"), std::invalid_argument);       // range 0-10
  EXPECT_THROW(parse_effect_option("detector_blur:sigma=2"), std::invalid_argument);    // no unit
  const EffectSetting s = parse_effect_option("rotation_axis_misalignment:offset_x=10 um,tilt=0.5 deg");
  EXPECT_DOUBLE_EQ(s.values[0], 10e-6);
  EXPECT_DOUBLE_EQ(s.values[1], 0.0);
  EXPECT_DOUBLE_EQ(s.values[2], 0.5 * kDeg);
  const EffectSetting back = parse_effect_option(effect_option_text(s));
  ASSERT_EQ(back.values.size(), s.values.size());
  for (std::size_t i = 0; i < s.values.size(); ++i) EXPECT_NEAR(back.values[i], s.values[i], 1e-6 * std::abs(s.values[i]));
}

}  // namespace
}  // namespace vmst::instrument

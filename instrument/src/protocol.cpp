#include "vmst/instrument/protocol.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <optional>
#include <sstream>

#include "vmst/instrument/plan.h"

namespace vmst::instrument {

std::string Problem::to_string() const {
  std::string text = file + ":";
  if (line > 0) text += std::to_string(line) + ":";
  text += " ";
  if (!field.empty()) text += field + ": ";
  return text + message;
}

Material material_defaults(MaterialKind kind) {
  Material material;
  material.kind = kind;
  if (kind == MaterialKind::kcl) {
    material.density = 1980;
    material.youngs_modulus = 0;
    material.contact_stiffness = 9.8e3;
    material.caking_time = 15 * 60.0;
    material.cohesion_number = 1.0;  // very cohesive (ffc 1.5-3); to be calibrated by plane shear
  }
  return material;
}

const char* material_name(MaterialKind kind) {
  return kind == MaterialKind::kcl ? "kcl" : "glass_beads";
}

double ScanSettings::duration() const {
  // Projections plus 10 % for flats, darks and stage moves.
  return 1.1 * static_cast<double>(projections) * exposure;
}

namespace {

constexpr double kDeg = std::numbers::pi / 180;

std::string join(std::initializer_list<std::string_view> words) {
  std::string text;
  for (auto word : words) {
    if (!text.empty()) text += ", ";
    text += word;
  }
  return text;
}

// Reads YAML nodes into protocol structs, collecting problems instead of stopping.
class Reader {
 public:
  Reader(std::string file, std::vector<Problem>& problems) : file_(std::move(file)), problems_(problems) {}

  void problem(const YAML::Node& at, const std::string& field, const std::string& message) {
    problems_.push_back({file_, at.IsDefined() ? at.Mark().line + 1 : 0, field, message});
  }

  bool is_map(const YAML::Node& node, const std::string& field) {
    if (node.IsMap()) return true;
    problem(node, field, "expected a map of fields");
    return false;
  }

  // Reports every key of `node` not in `allowed`.
  void only_keys(const YAML::Node& node, const std::string& field,
                 std::initializer_list<std::string_view> allowed) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.Scalar();
      bool known = false;
      for (auto name : allowed) known = known || key == name;
      if (!known) problem(it->first, sub(field, key), "unknown field; expected one of: " + join(allowed));
    }
  }

  static std::string sub(const std::string& field, std::string_view key) {
    return field.empty() ? std::string(key) : field + "." + std::string(key);
  }

  std::optional<std::string> scalar(const YAML::Node& map, std::string_view key, const std::string& field) {
    YAML::Node node = map[std::string(key)];
    if (!node.IsDefined() || node.IsNull()) return std::nullopt;
    if (!node.IsScalar()) {
      problem(node, sub(field, key), "expected a single value");
      return std::nullopt;
    }
    return node.Scalar();
  }

  // The value of one node as a quantity, checked against [min, max] when given.
  std::optional<double> value(const YAML::Node& node, const std::string& name, Dimension dimension,
                              std::optional<double> min = {}, std::optional<double> max = {}) {
    if (!node.IsScalar()) {
      problem(node, name, "expected " + std::string(dimension_name(dimension)));
      return std::nullopt;
    }
    double result = 0;
    try {
      result = parse_quantity(node.Scalar(), dimension);
    } catch (const UnitError& error) {
      problem(node, name, error.what());
      return std::nullopt;
    }
    if ((min && result < *min) || (max && result > *max)) {
      std::string range = min && max ? "between " + format_quantity(*min, dimension) + " and " +
                                           format_quantity(*max, dimension)
                          : min ? "at least " + format_quantity(*min, dimension)
                                : "at most " + format_quantity(*max, dimension);
      problem(node, name, node.Scalar() + " is out of range; must be " + range);
      return std::nullopt;
    }
    return result;
  }

  // The quantity `map[key]`; nullopt if absent (reported when required) or invalid.
  std::optional<double> quantity(const YAML::Node& map, std::string_view key, const std::string& field,
                                 Dimension dimension, std::optional<double> min = {},
                                 std::optional<double> max = {}, bool required = false) {
    YAML::Node node = map[std::string(key)];
    if (!node.IsDefined() || node.IsNull()) {
      if (required)
        problem(node.IsDefined() ? node : map, sub(field, key),
                "missing; expected " + std::string(dimension_name(dimension)));
      return std::nullopt;
    }
    return value(node, sub(field, key), dimension, min, max);
  }

  void read_quantity(double& target, const YAML::Node& map, std::string_view key, const std::string& field,
                     Dimension dimension, std::optional<double> min = {}, std::optional<double> max = {},
                     bool required = false) {
    if (auto value = quantity(map, key, field, dimension, min, max, required)) target = *value;
  }

  std::optional<std::int64_t> integer(const YAML::Node& map, std::string_view key, const std::string& field,
                                      std::int64_t min, std::int64_t max) {
    auto value = quantity(map, key, field, Dimension::dimensionless);
    if (!value) return std::nullopt;
    if (*value != std::floor(*value) || *value < static_cast<double>(min) ||
        *value > static_cast<double>(max)) {
      problem(map[std::string(key)], sub(field, key),
              "expected a whole number from " + std::to_string(min) + " to " + std::to_string(max));
      return std::nullopt;
    }
    return static_cast<std::int64_t>(*value);
  }

  std::optional<bool> boolean(const YAML::Node& map, std::string_view key, const std::string& field) {
    auto text = scalar(map, key, field);
    if (!text) return std::nullopt;
    if (*text == "true" || *text == "yes") return true;
    if (*text == "false" || *text == "no") return false;
    problem(map[std::string(key)], sub(field, key), "expected true or false, got '" + *text + "'");
    return std::nullopt;
  }

  // One of a fixed set of words; returns its index.
  std::optional<int> choice(const YAML::Node& map, std::string_view key, const std::string& field,
                            std::initializer_list<std::string_view> words) {
    auto text = scalar(map, key, field);
    if (!text) return std::nullopt;
    int index = 0;
    for (auto word : words) {
      if (*text == word) return index;
      ++index;
    }
    problem(map[std::string(key)], sub(field, key), "'" + *text + "' is not one of: " + join(words));
    return std::nullopt;
  }

  void material(const YAML::Node& node, Material& material, const std::string& field) {
    if (node.IsScalar()) {
      if (node.Scalar() == "glass_beads" || node.Scalar() == "kcl")
        material = material_defaults(node.Scalar() == "kcl" ? MaterialKind::kcl : MaterialKind::glass_beads);
      else
        problem(node, field, "'" + node.Scalar() + "' is not one of: glass_beads, kcl");
      return;
    }
    if (!is_map(node, field)) return;
    only_keys(node, field,
              {"kind", "density", "youngs_modulus", "contact_stiffness", "caking_time", "friction",
               "cohesion_number"});
    auto kind = choice(node, "kind", field, {"glass_beads", "kcl"});
    if (!kind && !node["kind"].IsDefined())
      problem(node, sub(field, "kind"), "missing; expected glass_beads or kcl");
    if (kind) material = material_defaults(static_cast<MaterialKind>(*kind));
    read_quantity(material.density, node, "density", field, Dimension::density, 100.0, 20000.0);
    read_quantity(material.youngs_modulus, node, "youngs_modulus", field, Dimension::stress, 1e6, 1e12);
    read_quantity(material.contact_stiffness, node, "contact_stiffness", field, Dimension::stiffness, 1.0,
                  1e9);
    read_quantity(material.caking_time, node, "caking_time", field, Dimension::time, 0.0, 1e6);
    read_quantity(material.friction, node, "friction", field, Dimension::dimensionless, 0.0, 2.0);
    read_quantity(material.cohesion_number, node, "cohesion_number", field, Dimension::dimensionless, 0.0,
                  100.0);
  }

  void size(const YAML::Node& node, SizeDistribution& size, const std::string& field) {
    if (!is_map(node, field)) return;
    only_keys(node, field, {"x10", "x50", "x90", "uniform"});
    if (node["uniform"].IsDefined()) {
      YAML::Node range = node["uniform"];
      if (node["x10"].IsDefined() || node["x50"].IsDefined() || node["x90"].IsDefined())
        problem(node, field, "give either uniform or x10/x50/x90, not both");
      if (!range.IsSequence() || range.size() != 2) {
        problem(range, sub(field, "uniform"), "expected [min, max], e.g. [27 um, 32 um]");
        return;
      }
      auto low = value(range[0], sub(field, "uniform") + "[0]", Dimension::length, 0.1e-6, 1e-3);
      auto high = value(range[1], sub(field, "uniform") + "[1]", Dimension::length, 0.1e-6, 1e-3);
      if (low && high && *low >= *high) problem(range, sub(field, "uniform"), "min must be below max");
      if (low && high) size = {true, 0, 0, 0, *low, *high};
      return;
    }
    read_quantity(size.x10, node, "x10", field, Dimension::length, 0.1e-6, 1e-3, true);
    read_quantity(size.x50, node, "x50", field, Dimension::length, 0.1e-6, 1e-3, true);
    read_quantity(size.x90, node, "x90", field, Dimension::length, 0.1e-6, 1e-3, true);
    if (!(size.x10 < size.x50 && size.x50 < size.x90)) problem(node, field, "needs x10 < x50 < x90");
  }

  void sample(const YAML::Node& node, Sample& sample) {
    const std::string field = "sample";
    if (!is_map(node, field)) return;
    only_keys(node, field, {"material", "size", "cell_diameter", "fill_height", "preparation"});
    if (node["material"].IsDefined())
      material(node["material"], sample.material, "sample.material");
    else
      problem(node, "sample.material", "missing; expected glass_beads or kcl");
    if (node["size"].IsDefined()) size(node["size"], sample.size, "sample.size");
    read_quantity(sample.cell_diameter, node, "cell_diameter", field, Dimension::length, 0.5e-3, 5e-3);
    read_quantity(sample.fill_height, node, "fill_height", field, Dimension::length, 0.1e-3, 10e-3);
    if (auto prep = choice(node, "preparation", field, {"sieving", "pouring"}))
      sample.preparation = static_cast<Preparation>(*prep);
    const double across = sample.cell_diameter / sample.size.largest();
    if (across < 8)
      problem(node, "sample.cell_diameter",
              "the cell is only " + std::to_string(static_cast<int>(across)) +
                  " large particles wide (need >= 8)");
  }

  // `is_step`: a scan step, which may also say when it was aborted (Scan::aborted_after).
  void scan_settings(const YAML::Node& node, ScanSettings& scan, const std::string& field, bool is_step = false) {
    if (node.IsNull()) return;  // `scan:` alone takes the defaults
    if (!is_map(node, field)) return;
    only_keys(node, field,
              {"projections", "photons", "binning", "voxel", "arc", "exposure", "geometry", "source_distance",
               "detector_distance", "keep_projections", "aborted_after"});
    if (!is_step && node["aborted_after"].IsDefined())
      problem(node["aborted_after"], sub(field, "aborted_after"), "only a scan step can have been aborted");
    if (auto n = integer(node, "projections", field, 1, 100000)) scan.projections = *n;
    read_quantity(scan.photons, node, "photons", field, Dimension::dimensionless, 1.0, 1e9);
    if (auto b = integer(node, "binning", field, 1, 8)) {
      if (*b == 1 || *b == 2 || *b == 4 || *b == 8)
        scan.binning = *b;
      else
        problem(node["binning"], sub(field, "binning"), "expected 1, 2, 4 or 8");
    }
    read_quantity(scan.voxel_size, node, "voxel", field, Dimension::length, 0.1e-6, 100e-6);
    read_quantity(scan.arc, node, "arc", field, Dimension::angle, 1 * kDeg, 360 * kDeg);
    read_quantity(scan.exposure, node, "exposure", field, Dimension::time, 1e-3, 600.0);
    if (auto geometry = choice(node, "geometry", field, {"parallel", "cone"}))
      scan.is_cone_beam = *geometry == 1;
    read_quantity(scan.source_distance, node, "source_distance", field, Dimension::length, 1e-3, 10.0);
    read_quantity(scan.detector_distance, node, "detector_distance", field, Dimension::length, 1e-3, 10.0);
    if (auto keep = boolean(node, "keep_projections", field)) scan.keep_projections = *keep;
    if (scan.is_cone_beam && (scan.source_distance <= 0 || scan.detector_distance <= 0))
      problem(node, field, "a cone-beam scan needs source_distance and detector_distance");
  }

  // `effects: {name: {param: value, ...} | off, ...}`
  // `is_step`: an effects step, which switches effects from then on; those acting on the DEM
  // model or the pour can only be set from the start.
  std::vector<EffectSetting> effects(const YAML::Node& node, const std::string& field, bool is_step) {
    std::vector<EffectSetting> settings;
    if (!is_map(node, field)) return settings;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string name = it->first.Scalar();
      const std::string effect_field = sub(field, name);
      const EffectType* type = find_effect_type(name);
      if (!type) {
        std::string known;
        for (const auto& t : effect_types()) known += (known.empty() ? "" : ", ") + std::string(t.name);
        problem(it->first, effect_field, "unknown effect; known: " + known);
        continue;
      }
      if (is_step && (type->stage == EffectStage::model || type->stage == EffectStage::preparation)) {
        problem(it->first, effect_field,
                "acts on the sample's model before the pour: set it in the protocol's top-level effects");
        continue;
      }
      EffectSetting setting{name, {}};
      for (const auto& parameter : type->parameters) setting.values.push_back(parameter.off);
      const YAML::Node values = it->second;
      if (values.IsScalar() && values.Scalar() == "off") {
        settings.push_back(setting);
        continue;
      }
      if (!values.IsMap()) {
        problem(values, effect_field, "expected a map of parameters, or off");
        continue;
      }
      for (auto p = values.begin(); p != values.end(); ++p) {
        const std::string key = p->first.Scalar();
        bool known = false;
        for (std::size_t i = 0; i < type->parameters.size(); ++i) {
          const EffectParameter& parameter = type->parameters[i];
          if (parameter.name != key) continue;
          known = true;
          if (auto value =
                  quantity(values, key, effect_field, parameter.dimension, parameter.min, parameter.max))
            setting.values[i] = *value;
        }
        if (!known) {
          std::string names;
          for (const auto& parameter : type->parameters)
            names += (names.empty() ? "" : ", ") + std::string(parameter.name);
          problem(p->first, sub(effect_field, key), "unknown parameter; expected one of: " + names);
        }
      }
      settings.push_back(setting);
    }
    return settings;
  }

  std::vector<Step> steps(const YAML::Node& node, const std::string& field, const ScanSettings& scan_defaults,
                          int depth) {
    std::vector<Step> result;
    if (!node.IsSequence()) {
      problem(node, field, "expected a list of steps");
      return result;
    }
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::string step_field = field + "[" + std::to_string(i) + "]";
      const std::size_t before = problems_.size();
      if (auto step = this->step(node[i], step_field, scan_defaults, depth)) {
        step->is_valid = problems_.size() == before;
        result.push_back(std::move(*step));
      }
    }
    return result;
  }

  std::optional<Step> step(const YAML::Node& node, const std::string& field,
                           const ScanSettings& scan_defaults, int depth) {
    // A step is `op` alone or a one-entry map `op: {fields}`.
    std::string op;
    YAML::Node body;
    if (node.IsScalar()) {
      op = node.Scalar();
    } else if (node.IsMap() && node.size() == 1) {
      op = node.begin()->first.Scalar();
      body = node.begin()->second;
    } else {
      problem(node, field, "expected one operation, e.g. `- scan: {projections: 2000}`");
      return std::nullopt;
    }
    const std::string f = field + "." + op;
    const int line = node.Mark().line + 1;
    const bool has_body = body.IsDefined() && !body.IsNull();
    if (has_body && !body.IsMap()) {
      problem(body, f, "expected a map of fields");
      return std::nullopt;
    }
    YAML::Node fields = has_body ? body : YAML::Node(YAML::NodeType::Map);
    auto make = [&](StepAction action) { return Step{std::move(action), line}; };

    if (op == "set_load") {
      only_keys(fields, f, {"mode", "target", "rate", "tolerance", "settle"});
      SetLoad load;
      if (auto mode = choice(fields, "mode", f, {"stress", "strain"}))
        load.mode = static_cast<LoadMode>(*mode);
      if (load.mode == LoadMode::stress) {
        // The range against the limits is checked by the expansion (the limits may be overridden).
        read_quantity(load.target, fields, "target", f, Dimension::stress, 0.0, {}, true);
        read_quantity(load.rate, fields, "rate", f, Dimension::stress_rate, 1e-3, 1e6);
        load.tolerance = 0.02 * load.target;
        read_quantity(load.tolerance, fields, "tolerance", f, Dimension::stress, 1e-3);
        read_quantity(load.settle_time, fields, "settle", f, Dimension::time, 0.0, 3600.0);
        if (load.target > 0 && load.tolerance >= load.target)
          problem(fields["tolerance"], f + ".tolerance", "must be smaller than the target");
      } else {
        for (const char* key : {"target", "rate", "tolerance", "settle"})
          if (fields[key].IsDefined())
            problem(fields[key], f + "." + key, "not used in strain mode (the piston holds its position)");
      }
      return make(load);
    }
    if (op == "hold") {
      only_keys(fields, f, {"duration"});
      Hold hold;
      read_quantity(hold.duration, fields, "duration", f, Dimension::time, 1e-3, 1e7, true);
      return make(hold);
    }
    if (op == "shear") {
      only_keys(fields, f, {"by", "to", "velocity"});
      Shear shear;
      const bool has_by = fields["by"].IsDefined(), has_to = fields["to"].IsDefined();
      if (has_by == has_to) problem(fields, f, "give exactly one of by (relative) or to (absolute angle)");
      shear.is_relative = has_by || !has_to;
      const auto angle =
          quantity(fields, shear.is_relative ? "by" : "to", f, Dimension::angle, -3600 * kDeg, 3600 * kDeg);
      if (angle) shear.angle = *angle;
      read_quantity(shear.angular_velocity, fields, "velocity", f, Dimension::angular_velocity, 1e-4 * kDeg,
                    10 * kDeg, true);
      if (shear.is_relative && angle && *angle == 0)
        problem(fields["by"], f + ".by", "a shear by 0 does nothing");
      return make(shear);
    }
    if (op == "torsion_series") {
      only_keys(fields, f, {"velocity", "segments", "after_each"});
      TorsionSeries series;
      read_quantity(series.angular_velocity, fields, "velocity", f, Dimension::angular_velocity, 1e-4 * kDeg,
                    10 * kDeg, true);
      YAML::Node segments = fields["segments"];
      if (!segments.IsDefined() || !segments.IsSequence() || segments.size() == 0) {
        problem(segments.IsDefined() ? segments : fields, f + ".segments",
                "expected a list like [{step: 0.5 deg, to: 9.5 deg}, ...]");
      } else {
        for (std::size_t i = 0; i < segments.size(); ++i) {
          const std::string sf = f + ".segments[" + std::to_string(i) + "]";
          if (!is_map(segments[i], sf)) continue;
          only_keys(segments[i], sf, {"step", "to"});
          TorsionSegment segment;
          read_quantity(segment.step, segments[i], "step", sf, Dimension::angle, 1e-3 * kDeg, 360 * kDeg,
                        true);
          read_quantity(segment.to, segments[i], "to", sf, Dimension::angle, -3600 * kDeg, 3600 * kDeg, true);
          series.segments.push_back(segment);
        }
      }
      if (fields["after_each"].IsDefined()) {
        if (depth > 4)
          problem(fields["after_each"], f + ".after_each", "nested too deeply");
        else
          series.after_each = steps(fields["after_each"], f + ".after_each", scan_defaults, depth + 1);
      }
      return make(std::move(series));
    }
    if (op == "scan") {
      Scan scan{scan_defaults};
      scan_settings(fields, scan.settings, f, true);
      if (fields.IsMap() && fields["aborted_after"].IsDefined()) {
        read_quantity(scan.aborted_after, fields, "aborted_after", f, Dimension::time, 0.0);
        if (scan.aborted_after > scan.settings.duration())
          problem(fields["aborted_after"], f + ".aborted_after",
                  "longer than the scan (" + format_quantity(scan.settings.duration(), Dimension::time) + ")");
      }
      return make(scan);
    }
    if (op == "checkpoint") {
      only_keys(fields, f, {});
      return make(Checkpoint{});
    }
    if (op == "reset") {
      only_keys(fields, f, {});
      return make(Reset{});
    }
    if (op == "effects") {
      return make(ChangeEffects{effects(fields, f, true)});
    }
    if (op == "repeat") {
      only_keys(fields, f, {"count", "steps"});
      Repeat repeat;
      if (auto count = integer(fields, "count", f, 1, 10000)) repeat.count = *count;
      if (!fields["count"].IsDefined()) problem(fields, f + ".count", "missing; expected a whole number");
      if (depth > 4)
        problem(fields, f, "nested too deeply");
      else if (fields["steps"].IsDefined())
        repeat.steps = steps(fields["steps"], f + ".steps", scan_defaults, depth + 1);
      else
        problem(fields, f + ".steps", "missing; expected a list of steps");
      return make(std::move(repeat));
    }
    problem(node, field,
            "unknown operation '" + op +
                "'; expected one of: set_load, hold, shear, torsion_series, scan, checkpoint, effects, "
                "repeat, reset");
    return std::nullopt;
  }

  void protocol(const YAML::Node& root, Protocol& protocol) {
    if (!root.IsMap()) {
      problem(root, "", "a protocol is a map with sample and steps");
      return;
    }
    only_keys(root, "", {"name", "description", "seed", "sample", "limits", "envelope", "scan", "effects", "steps"});
    if (auto name = scalar(root, "name", "")) protocol.name = *name;
    if (auto text = scalar(root, "description", "")) protocol.description = *text;
    if (auto seed = integer(root, "seed", "", 0, std::int64_t{1} << 53))
      protocol.seed = static_cast<std::uint64_t>(*seed);
    if (root["sample"].IsDefined())
      sample(root["sample"], protocol.sample);
    else
      problem(root, "sample", "missing; a protocol describes its sample");
    if (YAML::Node limits = root["limits"]; limits.IsDefined() && is_map(limits, "limits")) {
      only_keys(limits, "limits", {"min_stress", "max_stress"});
      read_quantity(protocol.limits.min_stress, limits, "min_stress", "limits", Dimension::stress, 1.0, 1e6);
      read_quantity(protocol.limits.max_stress, limits, "max_stress", "limits", Dimension::stress, 1.0, 1e6);
      if (protocol.limits.min_stress >= protocol.limits.max_stress)
        problem(limits, "limits", "min_stress must be below max_stress");
    }
    if (YAML::Node envelope = root["envelope"]; envelope.IsDefined() && is_map(envelope, "envelope")) {
      Envelope& e = protocol.envelope;
      only_keys(envelope, "envelope", {"lowest_stress", "highest_stress", "fastest_rotation"});
      read_quantity(e.lowest_stress, envelope, "lowest_stress", "envelope", Dimension::stress, 1.0, 1e6);
      read_quantity(e.highest_stress, envelope, "highest_stress", "envelope", Dimension::stress, 1.0, 1e6);
      read_quantity(e.fastest_rotation, envelope, "fastest_rotation", "envelope", Dimension::angular_velocity,
                    1e-4 * kDeg, 10 * kDeg);
      if (e.lowest_stress > 0 && e.highest_stress > 0 && e.lowest_stress > e.highest_stress)
        problem(envelope, "envelope", "lowest_stress must not exceed highest_stress");
    }
    if (root["scan"].IsDefined()) scan_settings(root["scan"], protocol.scan_defaults, "scan");
    if (root["effects"].IsDefined()) protocol.effects = effects(root["effects"], "effects", false);
    if (root["steps"].IsDefined())
      protocol.steps = steps(root["steps"], "steps", protocol.scan_defaults, 0);
    else
      problem(root, "steps", "missing; a protocol needs at least one step");
  }

 private:
  std::string file_;
  std::vector<Problem>& problems_;
};

}  // namespace

ProtocolResult parse_protocol(const std::string& text, const std::string& file_name) {
  ProtocolResult result;
  result.protocol.file = file_name;
  result.protocol.text = text;
  Reader reader(file_name, result.problems);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& error) {
    result.problems.push_back({file_name, error.mark.line + 1, "", "YAML syntax: " + error.msg});
    return result;
  }
  try {
    reader.protocol(root, result.protocol);
  } catch (const YAML::Exception& error) {
    // A shape yaml-cpp refuses to read (e.g. an alias cycle); report it, never crash.
    result.problems.push_back({file_name, error.mark.line + 1, "", "cannot read: " + error.msg});
    return result;
  }
  // The timeline checks (limits, whole steps, load before shear) run up to the first step with
  // a bad field, so that every problem is reported and none is a consequence of another.
  expand(result.protocol, result.problems);
  std::stable_sort(result.problems.begin(), result.problems.end(),
                   [](const Problem& a, const Problem& b) { return a.line < b.line; });
  return result;
}

ProtocolResult load_protocol(const std::string& file_name) {
  std::ifstream in(file_name, std::ios::binary);
  if (!in) {
    ProtocolResult result;
    result.protocol.file = file_name;
    result.problems.push_back({file_name, 0, "", "cannot read the protocol file"});
    return result;
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_protocol(text.str(), file_name);
}

}  // namespace vmst::instrument

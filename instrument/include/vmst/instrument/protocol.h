// Protocol files (YAML): the sample and the steps of a virtual experiment, validated as a
// whole before anything runs. Every problem is reported as `file:line: field: what is wrong`.
// Quantities carry units in the file (units.h) and are SI here. The protocol is what the
// experimenter asks for; presets (preset.h) scale the cell and the scan, never the protocol.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "vmst/instrument/effects.h"

namespace vmst::instrument {

struct Problem {
  std::string file;
  int line = 0;  // 1-based; 0 when the problem concerns the whole file
  std::string field;
  std::string message;
  std::string to_string() const;  // "file:line: field: message"
};

enum class MaterialKind { glass_beads, kcl };

// Material of the sample, defaults from DESIGN.md section 3.
struct Material {
  MaterialKind kind = MaterialKind::glass_beads;
  double density = 2500;           // [kg/m^3] (glass 2230-2500; KCl 1980)
  double youngs_modulus = 14.8e9;  // [Pa] Hertz fit of nanoindentation (glass)
  double contact_stiffness = 0;    // [N/m] measured contact stiffness (KCl: 9.8 kN/m); 0: from E
  double caking_time = 0;          // [s] t_c of age-dependent adhesion (KCl ~15 min); 0: none
  double friction = 0.5;           // sliding friction coefficient mu
  double cohesion_number = 0.2;    // eta = F_c / (sigma x50^2) at 0.5 kPa
};
Material material_defaults(MaterialKind kind);
const char* material_name(MaterialKind kind);

// Particle sizes: the quantiles x10/x50/x90 of the volume distribution, or uniform in
// [min, max] (a sieve cut). Diameters [m].
struct SizeDistribution {
  bool is_uniform = false;
  double x10 = 20e-6, x50 = 30e-6, x90 = 40e-6;
  double min = 0, max = 0;
  double median() const { return is_uniform ? 0.5 * (min + max) : x50; }
  double largest() const { return is_uniform ? max : x90; }
};

enum class Preparation { sieving, pouring };

struct Sample {
  Material material;
  SizeDistribution size;
  double cell_diameter = 2e-3;  // capillary inner diameter [m]
  double fill_height = 2.1e-3;  // initial sample height [m]
  Preparation preparation = Preparation::sieving;
};

// Allowed normal stress; the instrument's range unless the protocol overrides it.
struct Limits {
  double min_stress = 500;   // [Pa]
  double max_stress = 30e3;  // [Pa]
};

// What a run is prepared for: the contact stiffness is softened for the highest stress, the
// time compression chosen for the fastest rotation at the lowest stress (plan_summary.h). By
// default (0) these are the extremes of the steps; `envelope:` pins them, so that a protocol
// written by vmst serve is prepared as the served session was, whatever its steps reach.
struct Envelope {
  double lowest_stress = 0;     // [Pa]
  double highest_stress = 0;    // [Pa]
  double fastest_rotation = 0;  // [rad/s]
};

enum class LoadMode { stress, strain };

struct SetLoad {
  LoadMode mode = LoadMode::stress;
  double target = 0;        // normal stress [Pa] (stress mode)
  double rate = 100;        // ramp of the setpoint [Pa/s]
  double tolerance = 0;     // settled when |sigma - target| < tolerance [Pa]; default 2 % of target
  double settle_time = 30;  // ... for this long [s]
};

struct Hold {
  double duration = 0;  // rest at constant load [s]
};

struct Shear {
  bool is_relative = true;      // `by` (relative) or `to` (absolute)
  double angle = 0;             // [rad]
  double angular_velocity = 0;  // [rad/s], > 0
};

struct ScanSettings {
  std::int64_t projections = 2000;  // over the arc, as on the real instrument
  double photons = 2e4;             // flat-field photons per detector pixel and projection
  std::int64_t binning = 2;         // detector binning (2x2 gives 2.2 um voxels)
  double voxel_size = 2.2e-6;       // [m]
  double arc = 6.283185307179586;   // [rad], 360 deg
  double exposure = 5;              // per projection [s]: sets the instrument time of a scan
  bool is_cone_beam = false;        // parallel beam unless geometry: cone
  double source_distance = 0;       // source to axis [m] (cone beam)
  double detector_distance = 0;     // axis to detector [m] (cone beam)
  bool keep_projections = false;    // store the radiographs (NXtomo) in the session
  double duration() const;          // instrument time of one scan [s]
};

struct Scan {
  ScanSettings settings;
  // Instrument time [s] the scan ran before SCAN:ABORt ended it, as vmst serve writes it: no
  // radiographs are taken, the sample rests this long at the held load and the step is recorded
  // as `scan_aborted`. < 0: the scan runs its course.
  double aborted_after = -1;
  bool is_aborted() const { return aborted_after >= 0; }
};

struct Checkpoint {};

// What *RST does on the instrument, as vmst serve writes it: the load drops and a fault is
// cleared; the instrument is idle and a shear needs a new load. A step that fails ends a run
// unless a reset follows it (after checkpoints and effect changes only, all an instrument in
// fault accepts): the run then goes on as the served session did.
struct Reset {};

struct ChangeEffects {
  std::vector<EffectSetting> settings;  // each replaces that effect's setting
};

struct Step;

struct TorsionSegment {
  double step = 0;  // angle increment [rad]
  double to = 0;    // absolute end angle [rad]
};

// Steps of a torsion series, each followed by the `after_each` steps (scans, holds, ...).
struct TorsionSeries {
  double angular_velocity = 0;  // [rad/s]
  std::vector<TorsionSegment> segments;
  std::vector<Step> after_each;
};

struct Repeat {
  std::int64_t count = 1;
  std::vector<Step> steps;
};

using StepAction = std::variant<SetLoad, Hold, Shear, TorsionSeries, Scan, Checkpoint, ChangeEffects, Repeat, Reset>;

struct Step {
  StepAction action;
  int line = 0;          // where it is written, for messages
  bool is_valid = true;  // false: a field of it was reported; the expansion stops there
};

struct Protocol {
  std::string file;  // as given on the command line
  std::string text;  // the file as given, stored in the session
  std::string name;
  std::string description;
  std::uint64_t seed = 1;
  Sample sample;
  Limits limits;
  Envelope envelope;
  ScanSettings scan_defaults;
  std::vector<EffectSetting> effects;  // active from the start
  std::vector<Step> steps;
};

struct ProtocolResult {
  Protocol protocol;
  std::vector<Problem> problems;  // empty: the protocol is valid and may run
  bool is_valid() const { return problems.empty(); }
};

// Reads and validates a protocol, including its expansion (angles reached in whole steps,
// loads within limits, effects known and in range). Never throws for a bad file.
ProtocolResult load_protocol(const std::string& file_name);
ProtocolResult parse_protocol(const std::string& text, const std::string& file_name);

}  // namespace vmst::instrument

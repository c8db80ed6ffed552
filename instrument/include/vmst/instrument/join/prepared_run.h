// A run prepared as `vmst run` and `vmst serve` both prepare it: the protocol expanded for the
// preset, its plan, the DEM cell poured (or started from a measured packing), the tomogram grid
// and the virtual CT, the run configuration and every parameter the session records.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "vmst/instrument/join/ct_scanner.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/join/initial_packing.h"
#include "vmst/instrument/plan_summary.h"
#include "vmst/instrument/run.h"

namespace vmst::instrument::join {

struct PrepareOptions {
  int threads = 0;  // DEM threads; 0: dem's choice
  // A session whose first tomogram gives the initial packing (segmented; the pour is skipped).
  std::optional<std::string> initial_packing;
  InitialPackingParams packing;
};

struct PreparedRun {
  Timeline timeline;  // the protocol expanded for the preset
  PlanSummary plan;
  DemCellParams cell_params;
  std::unique_ptr<DemCell> cell;  // held by pointer: the scanner and a ProtocolRun refer to it
  TomogramGrid grid;
  std::unique_ptr<CtScanner> scanner;
  RunConfig config;          // the plan's, with the controller cycle from the DEM's own dt
  SessionMetadata metadata;  // session_metadata() plus the DEM cell's and the tomogram grid's figures
  std::optional<InitialPacking> packing;  // when started from a session
};

// Throws std::invalid_argument (bad parameters), std::runtime_error (the DEM failed) and
// SessionError (the initial-packing session is not readable or holds no tomogram).
PreparedRun prepare_run(const Protocol& protocol, const Preset& preset, const PrepareOptions& options);

// The session parameters of a DEM cell and its tomogram grid (dem.*, tomogram.*), as prepare_run
// records them.
void add_cell_parameters(SessionMetadata& metadata, const Protocol& protocol, const DemCellFigures& figures,
                         const TomogramGrid& grid);

}  // namespace vmst::instrument::join

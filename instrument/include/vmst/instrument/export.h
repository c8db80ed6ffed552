// `vmst export`: a session's data in formats other tools open without vmst.
//
// Into one directory (default SESSION/export):
//   tomograms/step_NNNN/tomogram_ZZZZ.tif  one 32-bit float TIFF per slice (slice 0 at the bottom),
//                                          values as stored: attenuation in 1/m, no scaling (Fiji)
//   particles/true_NNNN.csv                the true particles at each scan: frame, particle (id),
//                                          x, y, z, radius, material, dx, dy, dz [m]; displacement
//                                          since the first scan, by id (NaN for a newcomer)
//   particles/found_NNNN.csv               the particles `vmst analyze` found (copied, if it ran)
//   tracks/true.csv, tracks/found.csv      trajectories, trackpy columns (frame, particle, x, y, z)
//   particles.h5                           positions (N x 3), radius, id, displacement per scan,
//                                          what the XDMF points at; found particles carry their
//                                          track id and displacement since the track began when
//                                          analyze wrote tracks (NaN: not on a track)
//   session.xdmf                           XDMF 3 for ParaView: temporal collections of the
//                                          tomograms (pointing into the session's step files) and
//                                          of the true and found particles (points with radius,
//                                          id, displacement), all in one frame in metres
// Ground truth is exported because it is asked for (--no-truth leaves it out); the files say
// "true" in their names so that nobody mistakes it for a measurement.
#pragma once

#include <cstdint>
#include <string>

namespace vmst::instrument {

struct ExportOptions {
  std::string directory;   // empty: SESSION/export
  bool with_truth = true;  // true particles and tracks
  bool with_tiff = true;   // the TIFF stacks (the XDMF reads the HDF5 files either way)
};

struct ExportReport {
  std::string directory;
  std::string xdmf;                  // path of session.xdmf
  std::int64_t tomograms = 0;        // scans exported
  std::int64_t tiff_slices = 0;      // TIFF files written
  std::int64_t true_tables = 0;      // particles/true_NNNN.csv
  std::int64_t found_tables = 0;     // particles/found_NNNN.csv (0 when analyze has not run)
  std::int64_t true_particles = 0;   // rows over all true tables
  std::int64_t found_particles = 0;  // rows over all found tables
};

// Throws SessionError when `session` is not a readable session, SessionWriteError when the
// export cannot be written (what was written is then incomplete; nothing in the session changes).
ExportReport export_session(const std::string& session, const ExportOptions& options);

}  // namespace vmst::instrument

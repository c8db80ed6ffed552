// Checkpoint and restart of the full State to HDF5 (through vmst/core/h5.h): particles,
// the contact list in its exact order with every history, walls, time and step. A run
// restarted from a checkpoint continues bitwise as the uninterrupted one (same thread count).
// Layout (one group, e.g. /entry/dem/checkpoint): particles/*, contacts/*, walls/*, and
// the scalars time [s] and step.
#pragma once

#include "vmst/core/h5.h"
#include "vmst/dem/state.h"

namespace vmst::dem {

void write_checkpoint(const h5::Object& group, const State& state);
State read_checkpoint(const h5::Object& group);

}  // namespace vmst::dem

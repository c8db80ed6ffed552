// Must compile: instrument/ may include every module (the control for the rules above).
#include "vmst/analysis/particles.h"
#include "vmst/dem/state.h"
#include "vmst/xray/scene.h"

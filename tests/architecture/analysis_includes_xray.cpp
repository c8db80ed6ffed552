// Must not compile: see tests/CMakeLists.txt (architecture rules).
#include "vmst/xray/scene.h"

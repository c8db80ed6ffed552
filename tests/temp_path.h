#pragma once
// A scratch path per test process: two checkouts (or two ctest runs) testing at the same time
// on one machine must not write into each other's files.

#include <filesystem>
#include <string>

#include <unistd.h>

namespace vmst::test_support {

inline std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("vmst_" + name + "_" + std::to_string(::getpid()));
}

}  // namespace vmst::test_support

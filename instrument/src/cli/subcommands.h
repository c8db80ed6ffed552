// Entry points of the subcommands listed in commands.cpp; each takes the arguments after
// its name and returns the process exit status.
#pragma once

#include <span>
#include <string>

namespace vmst::cli {

int run_version(std::span<const std::string> args);
int run_bench(std::span<const std::string> args);
int run_plan(std::span<const std::string> args);
int run_run(std::span<const std::string> args);
int run_serve(std::span<const std::string> args);
int run_analyze(std::span<const std::string> args);
int run_report(std::span<const std::string> args);
int run_info(std::span<const std::string> args);
int run_export(std::span<const std::string> args);
int run_effects(std::span<const std::string> args);
int run_hide(std::span<const std::string> args);
int run_bench_dem(std::span<const std::string> args);
int run_bench_xray(std::span<const std::string> args);
int run_bench_analysis(std::span<const std::string> args);
int run_caking(std::span<const std::string> args);
int run_calibrate(std::span<const std::string> args);
int run_diagnose(std::span<const std::string> args);

}  // namespace vmst::cli

// libFuzzer target for vmst serve's SCPI parser (instrument/src/serve/scpi.cpp): any bytes, as
// one message, must parse to commands or one error, and every parameter reader must convert or
// throw ScpiException, without a crash, a leak or undefined behaviour. Built and run by
// scripts/fuzz-serve.sh (clang++ -fsanitize=fuzzer,address,undefined).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "vmst/instrument/serve/scpi.h"
#include "vmst/instrument/serve/status.h"

using namespace vmst::instrument;
using namespace vmst::instrument::serve;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  const ParsedMessage message = parse_message(line);
  static const HeaderPattern patterns[] = {HeaderPattern("LOAD:STRess[:SETPoint]"), HeaderPattern("*IDN"),
                                           HeaderPattern("SYSTem:ERRor[:NEXT]"), HeaderPattern("MEASure:ANGLe[:UPPer]")};
  StatusModel status;
  if (message.error) {
    if (message.error->code >= 0) std::abort();  // a parse error is always a standard (negative) code
    status.push_error(*message.error);
  }
  for (const ParsedCommand& command : message.commands) {
    if (command.path.empty()) std::abort();
    for (const HeaderPattern& pattern : patterns) (void)pattern.matches(command);
    (void)command.header();
    for (const std::string& p : command.parameters) {
      try {
        (void)number_parameter(p, Dimension::stress, "Pa");
      } catch (const ScpiException& e) {
        status.push_error(e.error());
      }
      try {
        (void)number_parameter(p, Dimension::angular_velocity, "");
      } catch (const ScpiException& e) {
        status.push_error(e.error());
      }
      try {
        (void)integer_parameter(p);
      } catch (const ScpiException& e) {
        status.push_error(e.error());
      }
      try {
        (void)boolean_parameter(p);
      } catch (const ScpiException& e) {
        status.push_error(e.error());
      }
      try {
        (void)string_parameter(p);
      } catch (const ScpiException& e) {
        status.push_error(e.error());
      }
    }
  }
  while (status.pop_error().code != 0) {
  }
  return 0;
}

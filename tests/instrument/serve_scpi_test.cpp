// The SCPI parser and parameter readers of vmst serve (serve/scpi.h), and a deterministic
// random-input robustness test: any bytes give commands or one error, never a crash.
#include "vmst/instrument/serve/scpi.h"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

namespace vmst::instrument::serve {
namespace {

using namespace error_code;
constexpr double kDeg = std::numbers::pi / 180;

TEST(ScpiParser, SplitsCompoundMessagesAndContinuesThePath) {
  const ParsedMessage m = parse_message("LOAD:STR 500;RATE 10;:SHE:VEL?;*OPC?;STEP 0.5 deg");
  ASSERT_FALSE(m.error) << m.error->to_string();
  ASSERT_EQ(m.commands.size(), 5u);
  EXPECT_EQ(m.commands[0].header(), "LOAD:STR");
  EXPECT_EQ(m.commands[0].parameters, std::vector<std::string>{"500"});
  EXPECT_EQ(m.commands[1].header(), "LOAD:RATE");  // relative to LOAD
  EXPECT_EQ(m.commands[2].header(), "SHE:VEL?");   // ':' starts again at the root
  EXPECT_TRUE(m.commands[2].is_query);
  EXPECT_TRUE(m.commands[3].is_common);
  EXPECT_EQ(m.commands[3].header(), "*OPC?");
  EXPECT_EQ(m.commands[4].header(), "SHE:STEP");  // a common command leaves the path alone
  EXPECT_EQ(m.commands[4].parameters, std::vector<std::string>{"0.5 deg"});
}

TEST(ScpiParser, ParametersAreSplitOutsideStringsAndTrimmed) {
  const ParsedMessage m = parse_message("FAUL:DROP  FORC , ON ;SYST:ERR?\r");
  ASSERT_FALSE(m.error);
  ASSERT_EQ(m.commands.size(), 2u);
  EXPECT_EQ(m.commands[0].parameters, (std::vector<std::string>{"FORC", "ON"}));
  const ParsedMessage s = parse_message("X \"a;b,\"\"c\"\"\",'d'");
  ASSERT_FALSE(s.error);
  ASSERT_EQ(s.commands.size(), 1u);
  ASSERT_EQ(s.commands[0].parameters.size(), 2u);
  EXPECT_EQ(string_parameter(s.commands[0].parameters[0]), "a;b,\"c\"");
  EXPECT_EQ(string_parameter(s.commands[0].parameters[1]), "d");
}

TEST(ScpiParser, ReportsTheStandardErrorsAndKeepsTheCommandsBeforeThem) {
  struct Case {
    const char* line;
    int code;
    std::size_t commands_before;
  };
  const Case cases[] = {
      {"*IDN?;LOAD:STR 5 00 0", 0, 2},  // a bad number is the handler's business, not the parser's
      {"*RST;:", kSyntaxError, 1},
      {"LOAD::STR 5", kSyntaxError, 0},
      {"*", kSyntaxError, 0},
      {"LOAD:STR#5", kHeaderSeparatorError, 0},
      {"*IDN;;*RST", kSyntaxError, 1},
      {"X \"open", kStringDataError, 0},
      {"X 1,,2", kMissingParameter, 0},
      {"ABCDEFGHIJKLMN?", kMnemonicTooLong, 0},
      {"X 1\x01", kInvalidCharacter, 0},
      {"X \xc3\xa9", kInvalidCharacter, 0},
      {"X 1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17", kParameterNotAllowed, 0},
  };
  for (const Case& c : cases) {
    const ParsedMessage m = parse_message(c.line);
    EXPECT_EQ(m.error ? m.error->code : 0, c.code) << c.line;
    EXPECT_EQ(m.commands.size(), c.commands_before) << c.line;
  }
  EXPECT_EQ(parse_message(std::string(kMaxMessageLength + 1, 'A')).error->code, kInputBufferOverrun);
  EXPECT_FALSE(parse_message(std::string(kMaxMessageLength - 4, ' ') + "*RST").error);
  EXPECT_TRUE(parse_message("").commands.empty());
  EXPECT_TRUE(parse_message("   ").commands.empty());
  EXPECT_EQ(parse_message("*RST;").commands.size(), 1u);  // a trailing separator is harmless
}

TEST(ScpiPattern, MatchesShortAndLongFormsAndOptionalNodes) {
  const HeaderPattern p("LOAD:STRess[:SETPoint]");
  auto cmd = [](const char* line) { return parse_message(line).commands.at(0); };
  for (const char* ok : {"LOAD:STR 1", "load:stress 1", "LOAD:STRESS:SETP 1", "Load:Str:Setpoint 1", "LOAD:STR?"})
    EXPECT_TRUE(p.matches(cmd(ok))) << ok;
  for (const char* bad : {"LOAD:STRE 1", "LOA:STR 1", "LOAD 1", "LOAD:STR:SET 1", "LOAD:STR:SETP:X 1", "*LOAD"})
    EXPECT_FALSE(p.matches(cmd(bad))) << bad;
  EXPECT_TRUE(HeaderPattern("*IDN").matches(cmd("*idn?")));
  EXPECT_FALSE(HeaderPattern("*IDN").matches(cmd("IDN?")));
  EXPECT_TRUE(HeaderPattern("SYSTem:ERRor[:NEXT]").matches(cmd("SYST:ERR:NEXT?")));
  EXPECT_TRUE(matches_mnemonic("pos", "POSition"));
  EXPECT_FALSE(matches_mnemonic("posi", "POSition"));
}

TEST(ScpiNumbers, UnitsAndSiPrefixesAreConvertedToSi) {
  EXPECT_DOUBLE_EQ(number_parameter("500", Dimension::stress, "Pa"), 500);
  EXPECT_DOUBLE_EQ(number_parameter("0.5 kPa", Dimension::stress, "Pa"), 500);
  EXPECT_DOUBLE_EQ(number_parameter("0.5kPa", Dimension::stress, "Pa"), 500);
  EXPECT_DOUBLE_EQ(number_parameter("+5E-1 kPa", Dimension::stress, "Pa"), 500);
  EXPECT_DOUBLE_EQ(number_parameter("1.5e+3", Dimension::stress, "Pa"), 1500);
  EXPECT_DOUBLE_EQ(number_parameter(".5", Dimension::angle, "deg"), 0.5 * kDeg);
  EXPECT_DOUBLE_EQ(number_parameter("2 mrad", Dimension::angle, "deg"), 2e-3);
  EXPECT_DOUBLE_EQ(number_parameter("6 deg/min", Dimension::angular_velocity, "deg/s"), 0.1 * kDeg);
  EXPECT_DOUBLE_EQ(number_parameter("2 min", Dimension::time, "s"), 120);
  EXPECT_DOUBLE_EQ(number_parameter("3 uN m", Dimension::torque, "N m"), 3e-6);
  EXPECT_DOUBLE_EQ(number_parameter("-7", Dimension::dimensionless, ""), -7);
  struct Bad {
    const char* text;
    Dimension dimension;
    int code;
  };
  const Bad bad[] = {
      {"0.5 kPa/s", Dimension::stress, kInvalidSuffix},  // a rate is not a stress
      {"0.5 furlong", Dimension::length, kInvalidSuffix},
      {"3 s", Dimension::dimensionless, kSuffixNotAllowed},
      {"\"5\"", Dimension::stress, kDataTypeError},
      {"MAXimum", Dimension::stress, kDataTypeError},
      {"1e999", Dimension::stress, kNumericDataError},
      {"--5", Dimension::stress, kInvalidCharacterInNumber},
      {".", Dimension::stress, kInvalidCharacterInNumber},
      {"5 00", Dimension::stress, kInvalidSuffix},
  };
  for (const Bad& b : bad) {
    try {
      number_parameter(b.text, b.dimension, "Pa");
      ADD_FAILURE() << b.text << " was accepted";
    } catch (const ScpiException& e) {
      EXPECT_EQ(e.error().code, b.code) << b.text << ": " << e.what();
    }
  }
}

TEST(ScpiNumbers, IntegersBooleansAndChoices) {
  EXPECT_EQ(integer_parameter("42"), 42);
  EXPECT_EQ(integer_parameter("#HFF"), 255);
  EXPECT_EQ(integer_parameter("#B101"), 5);
  EXPECT_EQ(integer_parameter("#Q17"), 15);
  EXPECT_EQ(integer_parameter("1e2"), 100);
  for (const char* bad : {"1.5", "#H", "#HXY", "#Z1", "x"}) EXPECT_THROW(integer_parameter(bad), ScpiException) << bad;
  EXPECT_TRUE(boolean_parameter("ON"));
  EXPECT_TRUE(boolean_parameter("1"));
  EXPECT_FALSE(boolean_parameter("off"));
  EXPECT_THROW(boolean_parameter("2"), ScpiException);
  EXPECT_EQ(choice_parameter("pos", {"STRess", "POSition"}), 1u);
  EXPECT_EQ(choice_parameter("STRESS", {"STRess", "POSition"}), 0u);
  try {
    choice_parameter("STRAIN", {"STRess", "POSition"});
    ADD_FAILURE();
  } catch (const ScpiException& e) {
    EXPECT_EQ(e.error().code, kIllegalParameterValue);
  }
}

TEST(ScpiError, FormatsAsTheErrorQueueAnswers) {
  EXPECT_EQ((ScpiError{kUndefinedHeader, "FOO"}).to_string(), "-113,\"Undefined header;FOO\"");
  EXPECT_EQ((ScpiError{0, ""}).to_string(), "0,\"No error\"");
  EXPECT_EQ((ScpiError{kDataOutOfRange, "say \"x\""}).to_string(), "-222,\"Data out of range;say \"\"x\"\"\"");
}

// Random messages built from SCPI-ish pieces and raw bytes, with a fixed seed: each parses to
// commands whose headers and parameters are well formed, or to one error with a known code.
TEST(ScpiParser, RandomInputNeverCrashesAndAlwaysAnswers) {
  std::mt19937_64 random(20161);
  const std::vector<std::string> pieces = {"LOAD", ":", "STR", "?", " ", ";", ",", "\"", "'", "*IDN", "*", "500",
                                           "kPa", "1e3", "#H1F", "\t", "SHE", "STEP", "-", "..", "\r", "[", "]",
                                           "ABCDEFGHIJKLMNOP", "\x01", "\xff", "0.5 deg/s"};
  const std::vector<int> known = {kSyntaxError, kHeaderSeparatorError, kMnemonicTooLong, kStringDataError,
                                  kMissingParameter, kInvalidCharacter, kParameterNotAllowed,
                                  kInputBufferOverrun};
  for (int trial = 0; trial < 20000; ++trial) {
    std::string line;
    const int parts = static_cast<int>(random() % 24);
    for (int k = 0; k < parts; ++k) {
      if (random() % 5 == 0)
        line.push_back(static_cast<char>(random() % 256));
      else
        line += pieces[random() % pieces.size()];
    }
    if (trial % 1000 == 0) line = std::string(kMaxMessageLength + trial % 7, 'X');
    const ParsedMessage m = parse_message(line);
    if (m.error) {
      EXPECT_NE(std::find(known.begin(), known.end(), m.error->code), known.end()) << m.error->to_string();
    }
    for (const ParsedCommand& c : m.commands) {
      ASSERT_FALSE(c.path.empty());
      for (const std::string& mnemonic : c.path) {
        ASSERT_FALSE(mnemonic.empty());
        ASSERT_LE(mnemonic.size(), kMaxMnemonicLength);
      }
      ASSERT_LE(c.parameters.size(), kMaxParameters);
      for (const std::string& p : c.parameters) {
        ASSERT_FALSE(p.empty());
        // The readers either convert or throw the standard exception, nothing else.
        try {
          number_parameter(p, Dimension::stress, "Pa");
        } catch (const ScpiException&) {
        }
        try {
          integer_parameter(p);
        } catch (const ScpiException&) {
        }
      }
    }
  }
}

}  // namespace
}  // namespace vmst::instrument::serve

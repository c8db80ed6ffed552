// The IEEE 488.2 status model of vmst serve (serve/status.h).
#include "vmst/instrument/serve/status.h"

#include <gtest/gtest.h>

namespace vmst::instrument::serve {
namespace {

using namespace error_code;

TEST(ServeStatus, PowerOnSetsPonAndTheQueueIsEmpty) {
  StatusModel s;
  EXPECT_EQ(s.esr(), esr::kPowerOn);
  EXPECT_EQ(s.pop_error().code, 0);
  EXPECT_EQ(s.status_byte(), 0);
}

TEST(ServeStatus, EachErrorClassSetsItsEsrBitAndTheQueueIsFifo) {
  StatusModel s;
  s.read_and_clear_esr();
  s.push_error({kUndefinedHeader, "A"});
  EXPECT_EQ(s.esr(), esr::kCommandError);
  s.push_error({kDataOutOfRange, "B"});
  EXPECT_EQ(s.esr(), esr::kCommandError | esr::kExecutionError);
  s.push_error({kQueueOverflow, ""});
  s.push_error({kDriveStall, ""});
  EXPECT_EQ(s.esr(), esr::kCommandError | esr::kExecutionError | esr::kDeviceError);
  s.push_error({kQueryInterrupted, ""});
  EXPECT_EQ(s.read_and_clear_esr(), esr::kCommandError | esr::kExecutionError | esr::kDeviceError | esr::kQueryError);
  EXPECT_EQ(s.esr(), 0);  // read clears
  EXPECT_EQ(s.error_count(), 5u);
  EXPECT_EQ(s.status_byte() & stb::kErrorQueue, stb::kErrorQueue);
  EXPECT_EQ(s.pop_error().detail, "A");
  EXPECT_EQ(s.pop_error().detail, "B");
  EXPECT_EQ(s.pop_error().code, kQueueOverflow);
  EXPECT_EQ(s.pop_error().code, kDriveStall);
  EXPECT_EQ(s.pop_error().code, kQueryInterrupted);
  EXPECT_EQ(s.pop_error().code, 0);
  EXPECT_EQ(s.status_byte() & stb::kErrorQueue, 0);
}

TEST(ServeStatus, AFullQueueEndsInQueueOverflowAndKeepsTheOldest) {
  StatusModel s;
  for (int i = 0; i < 40; ++i) s.push_error({kDataOutOfRange, std::to_string(i)});
  ASSERT_EQ(s.error_count(), kErrorQueueDepth);
  for (std::size_t i = 0; i + 1 < kErrorQueueDepth; ++i) EXPECT_EQ(s.pop_error().detail, std::to_string(i));
  EXPECT_EQ(s.pop_error().code, kQueueOverflow);
  EXPECT_EQ(s.pop_error().code, 0);
  // Exactly full is not an overflow.
  for (std::size_t i = 0; i < kErrorQueueDepth; ++i) s.push_error({kDataOutOfRange, ""});
  for (std::size_t i = 0; i < kErrorQueueDepth; ++i) EXPECT_EQ(s.pop_error().code, kDataOutOfRange);
}

TEST(ServeStatus, SummaryBitsFollowTheEnableRegisters) {
  StatusModel s;
  s.read_and_clear_esr();
  s.push_error({kDataOutOfRange, ""});
  EXPECT_EQ(s.status_byte() & stb::kEventSummary, 0);  // ESE is 0
  s.set_ese(esr::kExecutionError);
  EXPECT_EQ(s.status_byte() & stb::kEventSummary, stb::kEventSummary);
  EXPECT_EQ(s.status_byte() & stb::kMasterSummary, 0);  // SRE is 0
  s.set_sre(stb::kEventSummary | stb::kMasterSummary);
  EXPECT_EQ(s.sre(), stb::kEventSummary);  // bit 6 cannot be enabled
  EXPECT_EQ(s.status_byte() & stb::kMasterSummary, stb::kMasterSummary);

  s.set_operation(operation::kSweeping);
  s.set_operation(0);  // the move ended: the event stays latched
  EXPECT_EQ(s.operation().condition, 0);
  EXPECT_EQ(s.status_byte() & stb::kOperation, 0);
  s.set_operation_enable(operation::kSweeping);
  EXPECT_EQ(s.status_byte() & stb::kOperation, stb::kOperation);
  EXPECT_EQ(s.read_and_clear_operation_event(), operation::kSweeping);
  EXPECT_EQ(s.status_byte() & stb::kOperation, 0);

  s.set_questionable(questionable::kFault);
  s.set_questionable_enable(questionable::kFault);
  EXPECT_EQ(s.status_byte() & stb::kQuestionable, stb::kQuestionable);
  s.preset();
  EXPECT_EQ(s.status_byte() & stb::kQuestionable, 0);

  s.clear();
  EXPECT_EQ(s.error_count(), 0u);
  EXPECT_EQ(s.esr(), 0);
  EXPECT_EQ(s.questionable().event, 0);
  EXPECT_EQ(s.questionable().condition, questionable::kFault);  // *CLS leaves conditions
}

TEST(ServeStatus, OpcIsSetWhenTheInstrumentIsDone) {
  StatusModel s;
  s.read_and_clear_esr();
  s.operations_complete();
  EXPECT_EQ(s.esr(), 0);  // no *OPC pending
  s.request_opc(false);
  EXPECT_EQ(s.esr(), 0);
  s.operations_complete();
  EXPECT_EQ(s.esr(), esr::kOperationComplete);
  s.read_and_clear_esr();
  s.request_opc(true);
  EXPECT_EQ(s.esr(), esr::kOperationComplete);
  s.read_and_clear_esr();
  s.request_opc(false);
  s.clear();  // *CLS cancels a pending *OPC
  s.operations_complete();
  EXPECT_EQ(s.esr(), 0);
}

}  // namespace
}  // namespace vmst::instrument::serve

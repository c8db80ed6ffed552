#include "vmst/instrument/serve/status.h"

namespace vmst::instrument::serve {

StatusModel::StatusModel() : esr_(esr::kPowerOn) {}

void StatusModel::push_error(const ScpiError& error) {
  std::lock_guard lock(mutex_);
  if (error.code <= -100 && error.code > -200)
    esr_ |= esr::kCommandError;
  else if (error.code <= -200 && error.code > -300)
    esr_ |= esr::kExecutionError;
  else if (error.code <= -400 && error.code > -500)
    esr_ |= esr::kQueryError;
  else
    esr_ |= esr::kDeviceError;
  if (errors_.size() < kErrorQueueDepth)
    errors_.push_back(error);
  else
    errors_.back() = {error_code::kQueueOverflow, ""};
}

ScpiError StatusModel::pop_error() {
  std::lock_guard lock(mutex_);
  if (errors_.empty()) return {0, ""};
  ScpiError error = std::move(errors_.front());
  errors_.pop_front();
  return error;
}

std::size_t StatusModel::error_count() const {
  std::lock_guard lock(mutex_);
  return errors_.size();
}

std::uint8_t StatusModel::read_and_clear_esr() {
  std::lock_guard lock(mutex_);
  const std::uint8_t value = esr_;
  esr_ = 0;
  return value;
}

std::uint8_t StatusModel::esr() const {
  std::lock_guard lock(mutex_);
  return esr_;
}

void StatusModel::set_ese(std::uint8_t mask) {
  std::lock_guard lock(mutex_);
  ese_ = mask;
}

std::uint8_t StatusModel::ese() const {
  std::lock_guard lock(mutex_);
  return ese_;
}

void StatusModel::set_sre(std::uint8_t mask) {
  std::lock_guard lock(mutex_);
  sre_ = static_cast<std::uint8_t>(mask & ~stb::kMasterSummary);  // bit 6 cannot be enabled
}

std::uint8_t StatusModel::sre() const {
  std::lock_guard lock(mutex_);
  return sre_;
}

std::uint8_t StatusModel::status_byte_locked() const {
  std::uint8_t value = 0;
  if (!errors_.empty()) value |= stb::kErrorQueue;
  if (questionable_.event & questionable_.enable) value |= stb::kQuestionable;
  if (message_available_) value |= stb::kMessageAvailable;
  if (esr_ & ese_) value |= stb::kEventSummary;
  if (operation_.event & operation_.enable) value |= stb::kOperation;
  if (value & sre_) value |= stb::kMasterSummary;
  return value;
}

void StatusModel::set_message_available(bool is_queued) {
  std::lock_guard lock(mutex_);
  message_available_ = is_queued;
}

std::uint8_t StatusModel::status_byte() const {
  std::lock_guard lock(mutex_);
  return status_byte_locked();
}

void StatusModel::request_opc(bool is_done_now) {
  std::lock_guard lock(mutex_);
  if (is_done_now) {
    esr_ |= esr::kOperationComplete;
    opc_pending_ = false;
  } else {
    opc_pending_ = true;
  }
}

void StatusModel::operations_complete() {
  std::lock_guard lock(mutex_);
  if (opc_pending_) esr_ |= esr::kOperationComplete;
  opc_pending_ = false;
}

void StatusModel::set_operation(std::uint16_t condition) {
  std::lock_guard lock(mutex_);
  operation_.set_condition(condition);
}

void StatusModel::set_questionable(std::uint16_t condition) {
  std::lock_guard lock(mutex_);
  questionable_.set_condition(condition);
}

StatusRegister StatusModel::operation() const {
  std::lock_guard lock(mutex_);
  return operation_;
}

StatusRegister StatusModel::questionable() const {
  std::lock_guard lock(mutex_);
  return questionable_;
}

std::uint16_t StatusModel::read_and_clear_operation_event() {
  std::lock_guard lock(mutex_);
  const std::uint16_t value = operation_.event;
  operation_.event = 0;
  return value;
}

std::uint16_t StatusModel::read_and_clear_questionable_event() {
  std::lock_guard lock(mutex_);
  const std::uint16_t value = questionable_.event;
  questionable_.event = 0;
  return value;
}

void StatusModel::set_operation_enable(std::uint16_t mask) {
  std::lock_guard lock(mutex_);
  operation_.enable = mask;
}

void StatusModel::set_questionable_enable(std::uint16_t mask) {
  std::lock_guard lock(mutex_);
  questionable_.enable = mask;
}

void StatusModel::clear() {
  std::lock_guard lock(mutex_);
  errors_.clear();
  esr_ = 0;
  opc_pending_ = false;
  operation_.event = 0;
  questionable_.event = 0;
}

void StatusModel::preset() {
  std::lock_guard lock(mutex_);
  operation_.enable = 0;
  questionable_.enable = 0;
}

}  // namespace vmst::instrument::serve

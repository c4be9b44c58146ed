#include "server/core/generate_call_state.h"

#include "absl/strings/str_cat.h"

namespace mugl::server {

using State = GenerateCallState::State;

absl::string_view GenerateCallState::StateName(State state) {
  switch (state) {
    case State::kStreaming:
      return "kStreaming";
    case State::kWriting:
      return "kWriting";
    case State::kCancelling:
      return "kCancelling";
    case State::kCancellingWriting:
      return "kCancellingWriting";
    case State::kCancelledWriting:
      return "kCancelledWriting";
    case State::kCancelled:
      return "kCancelled";
    case State::kFinished:
      return "kFinished";
  }
  return "unknown";
}

// The one table of legal transitions (see the header's diagram).
bool GenerateCallState::IsLegalTransition(State from, State to) {
  switch (from) {
    case State::kStreaming:
      return to == State::kWriting || to == State::kFinished ||
             to == State::kCancelled || to == State::kCancelling;
    case State::kWriting:
      return to == State::kStreaming || to == State::kCancelled ||
             to == State::kCancelledWriting || to == State::kCancellingWriting;
    case State::kCancelling:
      return to == State::kCancelled;
    case State::kCancellingWriting:
      return to == State::kCancelling || to == State::kCancelledWriting;
    case State::kCancelledWriting:
      return to == State::kCancelled;
    case State::kCancelled:
      return to == State::kFinished;
    case State::kFinished:
      return false;
  }
  return false;
}

absl::Status GenerateCallState::TransitionTo(State to) {
  if (!IsLegalTransition(state_, to)) {
    return absl::FailedPreconditionError(
        absl::StrCat("illegal Generate call transition from ",
                     StateName(state_), " to ", StateName(to)));
  }
  state_ = to;
  return absl::OkStatus();
}

bool GenerateCallState::AcceptsMotions() const {
  return state_ == State::kStreaming || state_ == State::kWriting;
}

void GenerateCallState::RecordFinalCode(absl::StatusCode code) {
  if (!final_code_.has_value()) final_code_ = code;
}

GenerateCallState::Step GenerateCallState::NextStep(bool motion_ready) {
  Step step;
  if (state_ == State::kCancelled) {
    step.action = Step::Action::kFinish;
    step.status =
        absl::Status(final_code_.value_or(absl::StatusCode::kCancelled),
                     "the call was cancelled");
  } else if (state_ == State::kStreaming && motion_ready) {
    step.action = Step::Action::kWrite;
    step.first_motion = sent_ == 0;
    step.last_motion = sent_ + 1 == motion_count_;
    if (step.last_motion) step.status = absl::OkStatus();
  } else if (state_ == State::kStreaming && failure_.has_value()) {
    step.action = Step::Action::kFinish;
    step.status = *failure_;
  } else {
    return Step();  // kWait
  }
  // The last motion goes with StartWriteAndFinish, so it finishes the call.
  const bool finishes =
      step.action == Step::Action::kFinish || step.last_motion;
  // Legal by construction (both are moves of the table from the states
  // above); checked all the same, as every move is.
  if (!TransitionTo(finishes ? State::kFinished : State::kWriting).ok()) {
    return Step();
  }
  if (step.action == Step::Action::kWrite) ++sent_;
  if (finishes) RecordFinalCode(step.status.code());
  return step;
}

absl::Status GenerateCallState::Refuse(absl::StatusCode code) {
  // kCancelled -> kFinished is legal too, but that is NextStep's Finish.
  if (state_ != State::kStreaming) {
    return absl::FailedPreconditionError(absl::StrCat(
        "a Generate call can be refused only in kStreaming, not in ",
        StateName(state_)));
  }
  absl::Status moved = TransitionTo(State::kFinished);
  if (moved.ok()) RecordFinalCode(code);
  return moved;
}

absl::Status GenerateCallState::RecordFailure(const absl::Status& status) {
  if (!AcceptsMotions() || failure_.has_value()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "a generation failure is not recorded in ", StateName(state_),
        failure_.has_value() ? " with a failure pending" : ""));
  }
  failure_ = status;
  return absl::OkStatus();
}

absl::Status GenerateCallState::WriteDone(bool ok) {
  switch (state_) {
    case State::kWriting:
      return TransitionTo(ok ? State::kStreaming : State::kCancelled);
    case State::kCancellingWriting:
      return TransitionTo(State::kCancelling);
    case State::kCancelledWriting:
      return TransitionTo(State::kCancelled);
    default:
      return absl::FailedPreconditionError(
          absl::StrCat("no write is in flight in ", StateName(state_)));
  }
}

void GenerateCallState::ClientCancelled(absl::StatusCode code) {
  RecordFinalCode(code);
  if (state_ == State::kStreaming) {
    TransitionTo(State::kCancelled).IgnoreError();  // legal from kStreaming
  } else if (state_ == State::kWriting) {
    TransitionTo(State::kCancelledWriting).IgnoreError();  // legal, kWriting
  }
}

absl::Status GenerateCallState::StartCancelling(absl::StatusCode code) {
  if (!AcceptsMotions()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "a Generate call cannot start cancelling in ", StateName(state_)));
  }
  absl::Status moved =
      TransitionTo(state_ == State::kStreaming ? State::kCancelling
                                               : State::kCancellingWriting);
  if (moved.ok()) RecordFinalCode(code);
  return moved;
}

absl::Status GenerateCallState::TryCancelReturned() {
  switch (state_) {
    case State::kCancelling:
      return TransitionTo(State::kCancelled);
    case State::kCancellingWriting:
      return TransitionTo(State::kCancelledWriting);
    default:
      return absl::FailedPreconditionError(
          absl::StrCat("TryCancel is not running in ", StateName(state_)));
  }
}

}  // namespace mugl::server

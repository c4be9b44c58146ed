#include "server/core/generate_call_state.h"

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"

namespace mugl::server {
namespace {

using State = GenerateCallState::State;
using Action = GenerateCallState::Step::Action;

const std::vector<State>& AllStates() {
  static const auto* const states = new std::vector<State>{
      State::kStreaming,         State::kWriting,          State::kCancelling,
      State::kCancellingWriting, State::kCancelledWriting, State::kCancelled,
      State::kFinished};
  return *states;
}

// The legal moves, as the header's table lists them.
const std::set<std::pair<State, State>>& LegalMoves() {
  static const auto* const moves = new std::set<std::pair<State, State>>{
      {State::kStreaming, State::kWriting},
      {State::kStreaming, State::kFinished},
      {State::kStreaming, State::kCancelled},
      {State::kStreaming, State::kCancelling},
      {State::kWriting, State::kStreaming},
      {State::kWriting, State::kCancelled},
      {State::kWriting, State::kCancelledWriting},
      {State::kWriting, State::kCancellingWriting},
      {State::kCancelling, State::kCancelled},
      {State::kCancellingWriting, State::kCancelling},
      {State::kCancellingWriting, State::kCancelledWriting},
      {State::kCancelledWriting, State::kCancelled},
      {State::kCancelled, State::kFinished},
  };
  return *moves;
}

// A call of `motion_count` motions brought to `state` through its events.
GenerateCallState CallIn(State state, int motion_count = 3) {
  GenerateCallState call;
  call.set_motion_count(motion_count);
  const bool writing = state == State::kWriting ||
                       state == State::kCancellingWriting ||
                       state == State::kCancelledWriting;
  if (writing) {
    EXPECT_EQ(call.NextStep(true).action, Action::kWrite);
  }
  switch (state) {
    case State::kStreaming:
    case State::kWriting:
      break;
    case State::kCancelling:
    case State::kCancellingWriting:
      EXPECT_TRUE(
          call.StartCancelling(absl::StatusCode::kResourceExhausted).ok());
      break;
    case State::kCancelledWriting:
    case State::kCancelled:
      call.ClientCancelled(absl::StatusCode::kCancelled);
      break;
    case State::kFinished:
      EXPECT_TRUE(call.Refuse(absl::StatusCode::kUnavailable).ok());
      break;
  }
  EXPECT_EQ(call.state(), state) << GenerateCallState::StateName(state);
  return call;
}

TEST(GenerateCallStateTest, EveryStateHasItsOwnName) {
  std::set<std::string> names;
  for (State state : AllStates()) {
    const std::string name(GenerateCallState::StateName(state));
    EXPECT_EQ(name.rfind("k", 0), 0u) << name;
    names.insert(name);
  }
  EXPECT_EQ(names.size(), AllStates().size());
}

TEST(GenerateCallStateTest, TheTableHoldsExactlyTheLegalMoves) {
  for (State from : AllStates()) {
    for (State to : AllStates()) {
      EXPECT_EQ(GenerateCallState::IsLegalTransition(from, to),
                LegalMoves().count({from, to}) == 1)
          << GenerateCallState::StateName(from) << " -> "
          << GenerateCallState::StateName(to);
    }
  }
}

TEST(GenerateCallStateTest, TransitionToMakesLegalMovesAndRefusesTheRest) {
  for (State from : AllStates()) {
    for (State to : AllStates()) {
      GenerateCallState call = CallIn(from);
      const absl::Status moved = call.TransitionTo(to);
      const std::string move =
          absl::StrCat(GenerateCallState::StateName(from), " -> ",
                       GenerateCallState::StateName(to));
      if (LegalMoves().count({from, to}) == 1) {
        EXPECT_TRUE(moved.ok()) << move << ": " << moved;
        EXPECT_EQ(call.state(), to) << move;
      } else {
        EXPECT_EQ(moved.code(), absl::StatusCode::kFailedPrecondition) << move;
        EXPECT_NE(moved.message().find(GenerateCallState::StateName(from)),
                  absl::string_view::npos)
            << moved;
        EXPECT_EQ(call.state(), from) << move;
      }
    }
  }
}

TEST(GenerateCallStateTest, OnlyStreamingAndWritingAcceptMotions) {
  for (State state : AllStates()) {
    EXPECT_EQ(CallIn(state).AcceptsMotions(),
              state == State::kStreaming || state == State::kWriting)
        << GenerateCallState::StateName(state);
  }
}

TEST(GenerateCallStateTest, WritesOneMotionAtATimeAndFinishesWithTheLast) {
  GenerateCallState call;
  call.set_motion_count(3);
  EXPECT_EQ(call.NextStep(false).action, Action::kWait);
  EXPECT_EQ(call.state(), State::kStreaming);

  GenerateCallState::Step step = call.NextStep(true);
  EXPECT_EQ(step.action, Action::kWrite);
  EXPECT_TRUE(step.first_motion);
  EXPECT_FALSE(step.last_motion);
  EXPECT_EQ(call.state(), State::kWriting);
  // One write in flight: the next motion waits for WriteDone.
  EXPECT_EQ(call.NextStep(true).action, Action::kWait);
  ASSERT_TRUE(call.WriteDone(true).ok());
  EXPECT_EQ(call.state(), State::kStreaming);

  step = call.NextStep(true);
  EXPECT_EQ(step.action, Action::kWrite);
  EXPECT_FALSE(step.first_motion);
  EXPECT_FALSE(step.last_motion);
  ASSERT_TRUE(call.WriteDone(true).ok());

  step = call.NextStep(true);
  EXPECT_EQ(step.action, Action::kWrite);
  EXPECT_TRUE(step.last_motion);
  EXPECT_TRUE(step.status.ok());
  EXPECT_EQ(call.state(), State::kFinished);
  EXPECT_EQ(call.final_code(), absl::StatusCode::kOk);
  EXPECT_EQ(call.NextStep(true).action, Action::kWait);
}

TEST(GenerateCallStateTest, AOneMotionCallFinishesWithItsFirstWrite) {
  GenerateCallState call;
  call.set_motion_count(1);
  const GenerateCallState::Step step = call.NextStep(true);
  EXPECT_EQ(step.action, Action::kWrite);
  EXPECT_TRUE(step.first_motion);
  EXPECT_TRUE(step.last_motion);
  EXPECT_EQ(call.state(), State::kFinished);
}

TEST(GenerateCallStateTest, AFailureFinishesAfterTheDeliveredMotions) {
  GenerateCallState call = CallIn(State::kWriting, 5);
  ASSERT_TRUE(call.RecordFailure(absl::InternalError("model broke")).ok());
  EXPECT_TRUE(call.has_pending_failure());
  EXPECT_EQ(call.RecordFailure(absl::UnavailableError("again")).code(),
            absl::StatusCode::kFailedPrecondition);
  // Motions delivered before the failure are still written.
  EXPECT_TRUE(call.AcceptsMotions());
  EXPECT_EQ(call.NextStep(true).action, Action::kWait);
  ASSERT_TRUE(call.WriteDone(true).ok());
  EXPECT_EQ(call.NextStep(true).action, Action::kWrite);
  ASSERT_TRUE(call.WriteDone(true).ok());

  const GenerateCallState::Step step = call.NextStep(false);
  EXPECT_EQ(step.action, Action::kFinish);
  EXPECT_EQ(step.status.code(), absl::StatusCode::kInternal);
  EXPECT_EQ(step.status.message(), "model broke");
  EXPECT_EQ(call.state(), State::kFinished);
  EXPECT_EQ(call.final_code(), absl::StatusCode::kInternal);
}

TEST(GenerateCallStateTest, AFailureIsRefusedOnceCancelledOrFinished) {
  for (State state : AllStates()) {
    GenerateCallState call = CallIn(state);
    const absl::Status recorded =
        call.RecordFailure(absl::InternalError("late"));
    if (state == State::kStreaming || state == State::kWriting) {
      EXPECT_TRUE(recorded.ok()) << recorded;
    } else {
      EXPECT_EQ(recorded.code(), absl::StatusCode::kFailedPrecondition)
          << GenerateCallState::StateName(state);
      EXPECT_FALSE(call.has_pending_failure());
    }
    EXPECT_EQ(call.state(), state);
  }
}

TEST(GenerateCallStateTest, ACancellationWinsOverAPendingFailure) {
  GenerateCallState call = CallIn(State::kStreaming);
  ASSERT_TRUE(call.RecordFailure(absl::InternalError("model broke")).ok());
  call.ClientCancelled(absl::StatusCode::kCancelled);
  const GenerateCallState::Step step = call.NextStep(false);
  EXPECT_EQ(step.action, Action::kFinish);
  EXPECT_EQ(step.status.code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(call.final_code(), absl::StatusCode::kCancelled);
}

TEST(GenerateCallStateTest, ACancelWhileStreamingFinishesAtOnce) {
  GenerateCallState call = CallIn(State::kStreaming);
  call.ClientCancelled(absl::StatusCode::kDeadlineExceeded);
  EXPECT_EQ(call.state(), State::kCancelled);
  EXPECT_FALSE(call.AcceptsMotions());

  const GenerateCallState::Step step = call.NextStep(true);
  EXPECT_EQ(step.action, Action::kFinish);
  EXPECT_EQ(step.status.code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_EQ(step.status.message(), "the call was cancelled");
  EXPECT_EQ(call.state(), State::kFinished);
  EXPECT_EQ(call.final_code(), absl::StatusCode::kDeadlineExceeded);
}

TEST(GenerateCallStateTest, ACancelWhileWritingFinishesAfterTheWrite) {
  GenerateCallState call = CallIn(State::kWriting);
  call.ClientCancelled(absl::StatusCode::kCancelled);
  EXPECT_EQ(call.state(), State::kCancelledWriting);
  EXPECT_EQ(call.NextStep(true).action, Action::kWait);
  ASSERT_TRUE(call.WriteDone(true).ok());
  EXPECT_EQ(call.state(), State::kCancelled);

  const GenerateCallState::Step step = call.NextStep(true);
  EXPECT_EQ(step.action, Action::kFinish);
  EXPECT_EQ(step.status.code(), absl::StatusCode::kCancelled);
}

TEST(GenerateCallStateTest, AFailedWriteCancelsTheCall) {
  GenerateCallState call = CallIn(State::kWriting);
  ASSERT_TRUE(call.WriteDone(false).ok());
  EXPECT_EQ(call.state(), State::kCancelled);
  const GenerateCallState::Step step = call.NextStep(true);
  EXPECT_EQ(step.action, Action::kFinish);
  EXPECT_EQ(step.status.code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(call.final_code(), absl::StatusCode::kCancelled);
}

TEST(GenerateCallStateTest, OnCancelAfterAFailedWriteGivesTheCode) {
  GenerateCallState call = CallIn(State::kWriting);
  ASSERT_TRUE(call.WriteDone(false).ok());
  call.ClientCancelled(absl::StatusCode::kDeadlineExceeded);
  EXPECT_EQ(call.state(), State::kCancelled);
  EXPECT_EQ(call.NextStep(false).status.code(),
            absl::StatusCode::kDeadlineExceeded);
  EXPECT_EQ(call.final_code(), absl::StatusCode::kDeadlineExceeded);
}

TEST(GenerateCallStateTest, OnCancelAfterFinishKeepsTheFinalCode) {
  GenerateCallState call;
  call.set_motion_count(1);
  ASSERT_EQ(call.NextStep(true).action, Action::kWrite);
  call.ClientCancelled(absl::StatusCode::kCancelled);
  EXPECT_EQ(call.state(), State::kFinished);
  EXPECT_EQ(call.final_code(), absl::StatusCode::kOk);
}

TEST(GenerateCallStateTest, AStallWhileWritingWaitsForTryCancelAndTheWrite) {
  GenerateCallState call = CallIn(State::kWriting);
  ASSERT_TRUE(call.StartCancelling(absl::StatusCode::kResourceExhausted).ok());
  EXPECT_EQ(call.state(), State::kCancellingWriting);
  EXPECT_FALSE(call.AcceptsMotions());
  // The OnCancel that TryCancel causes keeps the stall's code.
  call.ClientCancelled(absl::StatusCode::kCancelled);
  EXPECT_EQ(call.state(), State::kCancellingWriting);
  EXPECT_EQ(call.NextStep(true).action, Action::kWait);

  ASSERT_TRUE(call.WriteDone(false).ok());
  EXPECT_EQ(call.state(), State::kCancelling);
  // Finish waits until TryCancel returns.
  EXPECT_EQ(call.NextStep(true).action, Action::kWait);
  ASSERT_TRUE(call.TryCancelReturned().ok());
  EXPECT_EQ(call.state(), State::kCancelled);

  const GenerateCallState::Step step = call.NextStep(true);
  EXPECT_EQ(step.action, Action::kFinish);
  EXPECT_EQ(step.status.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(call.final_code(), absl::StatusCode::kResourceExhausted);
}

TEST(GenerateCallStateTest, TryCancelCanReturnBeforeTheWriteIsDone) {
  GenerateCallState call = CallIn(State::kCancellingWriting);
  ASSERT_TRUE(call.TryCancelReturned().ok());
  EXPECT_EQ(call.state(), State::kCancelledWriting);
  EXPECT_EQ(call.NextStep(true).action, Action::kWait);
  ASSERT_TRUE(call.WriteDone(false).ok());
  EXPECT_EQ(call.NextStep(true).status.code(),
            absl::StatusCode::kResourceExhausted);
}

TEST(GenerateCallStateTest, AStallWhileStreamingFinishesOnceTryCancelReturns) {
  GenerateCallState call = CallIn(State::kStreaming);
  ASSERT_TRUE(call.StartCancelling(absl::StatusCode::kResourceExhausted).ok());
  EXPECT_EQ(call.state(), State::kCancelling);
  EXPECT_EQ(call.NextStep(true).action, Action::kWait);
  ASSERT_TRUE(call.TryCancelReturned().ok());
  const GenerateCallState::Step step = call.NextStep(false);
  EXPECT_EQ(step.action, Action::kFinish);
  EXPECT_EQ(step.status.code(), absl::StatusCode::kResourceExhausted);
}

TEST(GenerateCallStateTest, AStallIsRefusedOnceCancelledOrFinished) {
  for (State state : AllStates()) {
    if (state == State::kStreaming || state == State::kWriting) continue;
    GenerateCallState call = CallIn(state);
    const absl::StatusCode code_before = call.final_code();
    EXPECT_EQ(call.StartCancelling(absl::StatusCode::kResourceExhausted).code(),
              absl::StatusCode::kFailedPrecondition)
        << GenerateCallState::StateName(state);
    EXPECT_EQ(call.state(), state);
    EXPECT_EQ(call.final_code(), code_before);
  }
}

TEST(GenerateCallStateTest, TryCancelReturnedIsRefusedOutsideCancelling) {
  for (State state : AllStates()) {
    if (state == State::kCancelling || state == State::kCancellingWriting) {
      continue;
    }
    GenerateCallState call = CallIn(state);
    EXPECT_EQ(call.TryCancelReturned().code(),
              absl::StatusCode::kFailedPrecondition)
        << GenerateCallState::StateName(state);
    EXPECT_EQ(call.state(), state);
  }
}

TEST(GenerateCallStateTest, WriteDoneIsRefusedWithNoWriteInFlight) {
  for (State state : {State::kStreaming, State::kCancelling, State::kCancelled,
                      State::kFinished}) {
    GenerateCallState call = CallIn(state);
    EXPECT_EQ(call.WriteDone(true).code(),
              absl::StatusCode::kFailedPrecondition)
        << GenerateCallState::StateName(state);
    EXPECT_EQ(call.WriteDone(false).code(),
              absl::StatusCode::kFailedPrecondition);
    EXPECT_EQ(call.state(), state);
  }
}

TEST(GenerateCallStateTest, ARefusalFinishesWithItsCode) {
  GenerateCallState call;
  ASSERT_TRUE(call.Refuse(absl::StatusCode::kInvalidArgument).ok());
  EXPECT_EQ(call.state(), State::kFinished);
  EXPECT_EQ(call.final_code(), absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(call.AcceptsMotions());
  EXPECT_EQ(call.NextStep(true).action, Action::kWait);
}

TEST(GenerateCallStateTest, ARefusalIsRefusedOutsideStreaming) {
  for (State state : AllStates()) {
    if (state == State::kStreaming) continue;
    GenerateCallState call = CallIn(state);
    const absl::StatusCode code_before = call.final_code();
    EXPECT_EQ(call.Refuse(absl::StatusCode::kUnavailable).code(),
              absl::StatusCode::kFailedPrecondition)
        << GenerateCallState::StateName(state);
    EXPECT_EQ(call.state(), state);
    EXPECT_EQ(call.final_code(), code_before);
  }
}

TEST(GenerateCallStateTest, TheFinalCodeIsOkUntilOneIsRecorded) {
  EXPECT_EQ(GenerateCallState().final_code(), absl::StatusCode::kOk);
  EXPECT_EQ(CallIn(State::kWriting).final_code(), absl::StatusCode::kOk);
}

}  // namespace
}  // namespace mugl::server

// The state of one Generate call, as a single explicit state machine: where
// the call is (streaming, writing, cancelling, cancelled, finished), which
// moves between those are legal (written once, in IsLegalTransition), the
// status code the call ends with, and a generation failure waiting to be
// sent. It knows no transport: GenerateCall (generate_call.h) reports each
// event of either edge to it and does what NextStep says, outside its lock,
// through the edge's CallTransport (gRPC's reactor, HTTP's stream). In the
// table, "a write" is CallTransport::StartWrite, "cancel" the transport's
// Cancel (gRPC's TryCancel, closing the HTTP connection).
//
//   State               Meaning
//     -> legal next states
//   kStreaming          queued; no write in flight
//     -> kWriting, kFinished, kCancelled, kCancelling
//   kWriting            one write in flight
//     -> kStreaming, kCancelled, kCancelledWriting, kCancellingWriting
//   kCancelling         a stall is cancelling the transport: Finish waits
//                       until it returns
//     -> kCancelled
//   kCancellingWriting  kCancelling, with a write in flight
//     -> kCancelling, kCancelledWriting
//   kCancelledWriting   cancelled; Finish waits for the write in flight
//                       (WriteDone)
//     -> kCancelled
//   kCancelled          cancelled; nothing in flight: the next step is Finish
//     -> kFinished
//   kFinished           Finish, or the last motion's write (which finishes),
//                       issued; the final code
//                       is fixed
//     -> (none)
//
//   Event                    Moves
//   NextStep (Pump)          kStreaming -> kWriting (a motion, not the last)
//                            kStreaming -> kFinished (the last motion, or the
//                              failure once nothing is left to write)
//                            kCancelled -> kFinished
//   WriteDone(ok)            kWriting -> kStreaming (ok) / kCancelled (!ok)
//                            kCancellingWriting -> kCancelling
//                            kCancelledWriting -> kCancelled
//   ClientCancelled          kStreaming -> kCancelled
//                            kWriting -> kCancelledWriting (others: stay)
//   StartCancelling          kStreaming -> kCancelling
//                            kWriting -> kCancellingWriting
//   TryCancelReturned        kCancelling -> kCancelled
//                            kCancellingWriting -> kCancelledWriting
//   Refuse                   kStreaming -> kFinished
//
// The final code is the first one recorded: Refuse's, a stall's (so the
// cancellation its transport Cancel causes does not overwrite RESOURCE_EXHAUSTED), the
// client's cancellation (DEADLINE_EXCEEDED or CANCELLED), or the one NextStep
// finishes with (OK after the last motion, the failure's, CANCELLED).
//
// Who may call it: GenerateCall, and tests. Not thread-safe and with no
// lock of its own: the call's mu_ guards it. An event that does not apply
// in the current state is refused with FailedPrecondition (or false), and
// changes nothing; it never crashes or throws.
#ifndef MUGL_SERVER_CORE_GENERATE_CALL_STATE_H_
#define MUGL_SERVER_CORE_GENERATE_CALL_STATE_H_

#include <optional>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace mugl::server {

class GenerateCallState {
 public:
  enum class State {
    kStreaming,
    kWriting,
    kCancelling,
    kCancellingWriting,
    kCancelledWriting,
    kCancelled,
    kFinished,
  };

  // What the call does next, outside its lock.
  struct Step {
    enum class Action {
      kWait,    // nothing now: a write, a cancel or motions are awaited
      kWrite,   // write the next delivered motion
      kFinish,  // Finish(status)
    };
    Action action = Action::kWait;
    // kWrite: the call's first motion (time to first motion), and its last
    // (whose write also finishes the call).
    bool first_motion = false;
    bool last_motion = false;
    // kFinish, and the last motion's kWrite: the status the call ends with.
    absl::Status status;
  };

  // The state's name, e.g. "kWriting", for messages and logs.
  static absl::string_view StateName(State state);
  // Whether a call may move from `from` to `to`; false for from == to.
  static bool IsLegalTransition(State from, State to);

  GenerateCallState() = default;

  State state() const { return state_; }
  // The code the call ends with; OK until one is recorded.
  absl::StatusCode final_code() const {
    return final_code_.value_or(absl::StatusCode::kOk);
  }
  bool has_pending_failure() const { return failure_.has_value(); }

  // The call's number of motions (the request's count), set before any is
  // written; the motion that reaches it is the last.
  void set_motion_count(int count) { motion_count_ = count; }

  // Moves to `to`: FailedPrecondition, naming both states, if that is not
  // a legal transition from the current state (which then stays).
  absl::Status TransitionTo(State to);

  // Whether delivered motions are still wanted (kStreaming or kWriting).
  bool AcceptsMotions() const;

  // What Pump does next, given whether a delivered motion waits to be sent,
  // with the move it implies already made: kStreaming writes a waiting
  // motion, or finishes with the pending failure once none waits; kCancelled
  // finishes with the recorded code (CANCELLED if none); any other state
  // waits.
  Step NextStep(bool motion_ready);

  // The request was refused before anything was queued: kStreaming ->
  // kFinished with `code`.
  absl::Status Refuse(absl::StatusCode code);

  // The scheduler gave up on the job (OnGenerationFailed): kept, and sent
  // by NextStep once the motions already delivered are written. Refused once
  // cancelled or finished, or if a failure is already pending.
  absl::Status RecordFailure(const absl::Status& status);

  // A write Pump started completed; !ok means the client is
  // gone. Refused in a state with no write in flight.
  absl::Status WriteDone(bool ok);

  // The transport reported the call cancelled (the client left, or its
  // deadline passed) with `code`
  // (DEADLINE_EXCEEDED or CANCELLED), recorded unless a code already is.
  // Legal in every state; only kStreaming and kWriting move.
  void ClientCancelled(absl::StatusCode code);

  // The client stalled (OnStalled): the call is about to cancel its transport,
  // and the call ends with `code`. Refused once cancelled or finished.
  absl::Status StartCancelling(absl::StatusCode code);
  // The transport's Cancel returned: Finish may go ahead. Refused outside kCancelling and
  // kCancellingWriting.
  absl::Status TryCancelReturned();

 private:
  // Records the final code unless one already is.
  void RecordFinalCode(absl::StatusCode code);

  State state_ = State::kStreaming;
  std::optional<absl::StatusCode> final_code_;
  std::optional<absl::Status> failure_;
  int motion_count_ = 0;
  int sent_ = 0;  // motions handed to the transport
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_GENERATE_CALL_STATE_H_

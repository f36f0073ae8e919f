// state.h — OLDEX's whole state as a message (oldex.v1.OldexState, proto/oldex/v1/
// oldex_state.proto), so that a server can checkpoint a session and, on restart, continue
// from the checkpoint instead of replaying its whole log.
//
//   v1::OldexState saved = SaveState(oldex);
//   absl::StatusOr<Delimiter> back = RestoreState(options, saved);
//   // back behaves exactly as oldex would: the same events and trees for any continuation.
//
// Context models are saved as their schema and instances and rebuilt in batch: ITI's tree is
// a function of the instances present whatever the order or chunking (inducer.h), so the
// rebuilt tree is the one the incremental history grew.  Closed contexts keep their final trees.
// `options` must be those the saved delimiter ran with (the session's configuration holds them).
#pragma once

#include "absl/status/statusor.h"
#include "common/context/delimiter.h"
#include "oldex/v1/context.pb.h"
#include "oldex/v1/oldex_state.pb.h"

namespace oldex::context {

v1::OldexState SaveState(const Delimiter& delimiter);

// RestoreState checks everything a corrupt message could get wrong (context ids, references,
// value counts, trees) and answers INVALID_ARGUMENT naming the part.
absl::StatusOr<Delimiter> RestoreState(const DelimiterOptions& options,
                                       const v1::OldexState& state);

v1::EventKind ToProto(EventKind kind);
absl::StatusOr<EventKind> FromProto(v1::EventKind kind);
v1::ContextEvent ToProto(const ContextEvent& event);
v1::ErrorCount ToProto(const IterationErrors& errors);
absl::StatusOr<ContextEvent> FromProto(const v1::ContextEvent& event);

}  // namespace oldex::context

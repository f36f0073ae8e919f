// sequence_proto.h — the API's JointSequence message (proto/oldex/v1/sequence.proto) and the
// library's behavior::JointSequence, both ways.  Shared by the server and robotd so that a
// sequence means the same on both ends of the wire.
#pragma once

#include <string_view>

#include "absl/status/statusor.h"
#include "common/behavior/joint_sequence.h"
#include "oldex/v1/sequence.pb.h"

namespace oldex::api {

// FromProto checks the message's shape and converts it: every frame has one position per
// joint, missing_joints indices are in range, present positions are finite (missing ones
// become NaN).  Errors are INVALID_ARGUMENT prefixed with `where` ("sequences[3]: frames[7]
// has 1 positions for 2 joints").  It does not check names, frame counts or labels against a
// session: callers that need that do it (server/sessions/convert.h).
absl::StatusOr<behavior::JointSequence> FromProto(const v1::JointSequence& s,
                                                  std::string_view where);

// ToProto writes a library sequence as the API's (NaN angles listed as missing).
v1::JointSequence ToProto(const behavior::JointSequence& s);

}  // namespace oldex::api

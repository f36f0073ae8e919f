// tree_proto.h — Tree <-> oldex.v1.Tree (proto/oldex/v1/tree.proto), the canonical form.
//
//   oldex::v1::Tree msg = ToProto(tree);
//   absl::StatusOr<Tree> back = FromProto(msg);   // back == tree
//
// FromProto checks everything a hostile or corrupt message could get wrong (indices, preorder
// shape, count lengths, attribute and symbol references) and answers INVALID_ARGUMENT.
#pragma once

#include "absl/status/statusor.h"
#include "common/iti/tree.h"
#include "oldex/v1/tree.pb.h"

namespace oldex::iti {

oldex::v1::Tree ToProto(const Tree& tree);
absl::StatusOr<Tree> FromProto(const oldex::v1::Tree& message);

oldex::v1::Attribute ToProto(const Attribute& attribute);
absl::StatusOr<Attribute> FromProto(const oldex::v1::Attribute& message);

}  // namespace oldex::iti

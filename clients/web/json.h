// json.h — how oldex-web writes what it answers: API messages in protobuf's JSON mapping, as
// `oldexctl -o json` prints them (proto field names, every field present).
#pragma once

#include <google/protobuf/message.h>

#include <string>

#include "clients/common/proto_json.h"
#include "common/net/call.h"
#include "common/util/version.h"

namespace oldex::web {

inline const std::string kVersion = std::string("oldex-web ") + util::kVersion;

inline std::string ToJson(const google::protobuf::Message& m) { return client::ProtoJsonLine(m); }

using net::CodeName;

}  // namespace oldex::web

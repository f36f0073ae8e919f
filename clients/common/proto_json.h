// proto_json.h — how the clients (oldexctl, oldex-web) print API messages as JSON: protobuf's JSON
// mapping with the proto field names and every field present (a stable shape for scripts).  Events,
// trees and listings have this one schema wherever they are printed.
#pragma once

#include <google/protobuf/message.h>
#include <google/protobuf/util/json_util.h>

#include <string>

namespace oldex::client {

// ProtoJson: `m` as indented JSON (a whole answer, `-o json`).
inline std::string ProtoJson(const google::protobuf::Message& m, bool indent = true) {
  std::string out;
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = indent;
  o.preserve_proto_field_names = true;
  o.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(m, &out, o);
  return out;
}

// ProtoJsonLine: `m` as one line of JSON (a stream of records, one per line).
inline std::string ProtoJsonLine(const google::protobuf::Message& m) { return ProtoJson(m, false); }

}  // namespace oldex::client

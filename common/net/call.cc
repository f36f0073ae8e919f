#include "common/net/call.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include "absl/status/status.h"

namespace oldex::net {

std::string CodeName(grpc::StatusCode code) {
  return absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
}

std::optional<std::string> RedirectIn(const grpc::ClientContext& context,
                                      const grpc::Status& status) {
  if (status.error_code() != grpc::StatusCode::FAILED_PRECONDITION) return std::nullopt;
  const auto& metadata = context.GetServerTrailingMetadata();
  const auto it = metadata.find(kOwnerMetadata);
  if (it == metadata.end()) return std::nullopt;
  return std::string(it->second.data(), it->second.size());
}

std::string SessionOf(const google::protobuf::Message& request) {
  const auto* field = request.GetDescriptor()->FindFieldByName("session");
  if (!field || field->type() != google::protobuf::FieldDescriptor::TYPE_STRING ||
      field->is_repeated()) {
    return "";
  }
  return request.GetReflection()->GetString(request, field);
}

}  // namespace oldex::net

#include "clients/oldexctl/server_call.h"

#include <cstdio>

#include "absl/strings/ascii.h"
#include "absl/strings/strip.h"
#include "clients/common/proto_json.h"
#include "common/net/tls.h"
#include "common/util/exit_codes.h"

namespace oldex::oldexctl {

std::string ServerAddress(const Connection& c) { return c.Address(); }

net::ClientSecurity Security(const Connection& c) {
  auto s = c.Security();
  if (!s.ok()) throw CommandError{std::string(s.status().message()), 2};
  return *std::move(s);
}

std::shared_ptr<grpc::Channel> Channel(const Connection& c, const std::string& target) {
  auto channel = c.Open(target);
  if (!channel.ok()) throw CommandError{std::string(channel.status().message()), 2};
  return *channel;
}

net::ChannelOpener Opener(const Connection& c) {
  return [&c](const std::string& target) -> absl::StatusOr<std::shared_ptr<grpc::Channel>> {
    return Channel(c, target);
  };
}

CommandError Unreachable(const Connection& c, const grpc::Status& st) {
  const std::string why = net::ExplainFailure(ServerAddress(c), Security(c), st);
  if (why != st.error_message()) {  // a TLS problem, named
    return CommandError{
        absl::StrFormat("cannot reach oldex-server at %s: %s", ServerAddress(c), why), 3};
  }
  return CommandError{absl::StrFormat("cannot reach oldex-server at %s (%s); is it running? Set "
                                      "--server or OLDEX_SERVER",
                                      ServerAddress(c), why),
                      3};
}

std::string EnumName(const std::string& full, absl::string_view prefix) {
  return absl::AsciiStrToLower(absl::StripPrefix(full, prefix));
}

void AddConnectionFlags(CLI::App* cmd, Connection& c, bool output) {
  client::AddConnectionFlags(cmd, c);
  if (output) {
    cmd->add_option("-o,--output", c.output, "table or json")
        ->check(CLI::IsMember({"table", "json"}))
        ->capture_default_str();
  }
}

Command NewCommand(CLI::App& parent, const char* name, const char* help, bool with_session,
                   bool output) {
  Command k{parent.add_subcommand(name, help)};
  k.app->footer(util::kExitCodesHelp);
  if (with_session) k.app->add_option("SESSION", *k.session, "session name")->required();
  AddConnectionFlags(k.app, *k.c, output);
  return k;
}

bool PrintedJson(const Connection& c, const google::protobuf::Message& m) {
  if (c.output != "json") return false;
  std::printf("%s", client::ProtoJson(m).c_str());
  return true;
}

}  // namespace oldex::oldexctl

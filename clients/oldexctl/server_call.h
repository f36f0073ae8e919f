// server_call.h — what oldexctl's server commands share: the connection flags, one call with
// its errors turned into CommandError (exit 1 refused, 2 usage, 3 unreachable), the stubs, and
// a subcommand with its SESSION argument.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <string>

#include "CLI/CLI.hpp"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"
#include "clients/common/connection.h"
#include "clients/oldexctl/command_error.h"
#include "common/net/call.h"
#include "common/net/channel.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"

namespace oldex::oldexctl {

// Connection: the server and how to reach it (shared with every client), and how to print.
struct Connection : client::ServerConnection {
  std::string output = "table";
};

std::string ServerAddress(const Connection& c);

// Security: the connection's TLS files and token; a token file that cannot be read is a usage
// error.
net::ClientSecurity Security(const Connection& c);

// Channel: a channel to `target` with the connection's security; bad files are usage errors.
std::shared_ptr<grpc::Channel> Channel(const Connection& c, const std::string& target);

// Opener: the connection's way to open a channel to the server a redirect names.
net::ChannelOpener Opener(const Connection& c);

// Unreachable: the CommandError for a call that failed with UNAVAILABLE, saying why when it
// is TLS.
CommandError Unreachable(const Connection& c, const grpc::Status& st);

// Call runs one RPC, following a redirect to the server that serves the session (once); a
// failure becomes a CommandError with the status and what to do.
template <typename Stub, typename Request, typename Response>
Response Call(const Connection& c, Stub& stub,
              grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&, Response*),
              const Request& request) {
  const auto deadline = std::chrono::system_clock::now() +
                        std::chrono::milliseconds(static_cast<int>(c.timeout * 1000));
  Response response;
  const grpc::Status st = net::UnaryCall(Opener(c), stub, method, request, &response, deadline);
  if (st.error_code() == grpc::StatusCode::UNAVAILABLE) throw Unreachable(c, st);
  if (st.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
    throw CommandError{absl::StrFormat("oldex-server at %s did not answer within %g s; raise "
                                       "--timeout for large sessions",
                                       ServerAddress(c), c.timeout),
                       3};
  }
  if (!st.ok()) throw CommandError{st.error_message()};
  return response;
}

// Stubs: the Admin and Learner stubs on one channel to the connection's server.
struct Stubs {
  explicit Stubs(const Connection& c)
      : channel(Channel(c, ServerAddress(c))),
        admin(v1::Admin::NewStub(channel)),
        learner(v1::Learner::NewStub(channel)) {}
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::Admin::Stub> admin;
  std::unique_ptr<v1::Learner::Stub> learner;
};

// EnumName: a proto enum value's name without its type prefix, in lower case
// (EVENT_KIND_DRIFT -> drift).
std::string EnumName(const std::string& full, absl::string_view prefix);

// AddConnectionFlags: the server, TLS and token flags, and with `output` also -o table|json.
void AddConnectionFlags(CLI::App* cmd, Connection& c, bool output = true);

// Command is a subcommand with the connection flags and, for most, a SESSION argument.
struct Command {
  CLI::App* app;
  std::shared_ptr<Connection> c = std::make_shared<Connection>();
  std::shared_ptr<std::string> session = std::make_shared<std::string>();
};

// NewCommand adds subcommand `name` to `parent`, with a required SESSION if `with_session`.
Command NewCommand(CLI::App& parent, const char* name, const char* help, bool with_session,
                   bool output = true);

// OnRun makes `body(stubs)` the command's action, connected to the server and with
// CommandError turned into the message and exit code.
template <typename Body>
void OnRun(CLI::App* cmd, std::shared_ptr<Connection> c, Body body) {
  cmd->callback([c, body] {
    RunCommand([&] {
      Stubs s(*c);
      body(s);
    });
  });
}

// PrintedJson prints `m` as JSON when -o json was asked for.
bool PrintedJson(const Connection& c, const google::protobuf::Message& m);

}  // namespace oldex::oldexctl

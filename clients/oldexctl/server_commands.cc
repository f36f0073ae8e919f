#include "clients/oldexctl/server_commands.h"

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "clients/oldexctl/command_error.h"
#include "clients/oldexctl/output_file.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"

namespace oldex::oldexctl {
namespace {

struct Connection {
  std::string server;
  std::string output = "table";
  double timeout = 10;  // seconds per call
};

std::string ServerAddress(const Connection& c) {
  if (!c.server.empty()) return c.server;
  if (const char* env = std::getenv("OLDEX_SERVER"); env && *env) return env;
  return "127.0.0.1:50051";
}

// Call runs one RPC; a failure becomes a CommandError with the status and what to do.
template <typename Stub, typename Request, typename Response>
Response Call(const Connection& c, Stub& stub,
              grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&, Response*),
              const Request& request) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() +
                   std::chrono::milliseconds(static_cast<int>(c.timeout * 1000)));
  Response response;
  const grpc::Status st = (stub.*method)(&ctx, request, &response);
  if (st.error_code() == grpc::StatusCode::UNAVAILABLE ||
      st.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
    throw CommandError{absl::StrFormat("cannot reach oldex-server at %s (%s); is it running? "
                                       "Set --server or OLDEX_SERVER",
                                       ServerAddress(c), st.error_message()),
                       3};
  }
  if (!st.ok()) throw CommandError{st.error_message()};
  return response;
}

struct Stubs {
  explicit Stubs(const Connection& c)
      : channel(grpc::CreateCustomChannel(ServerAddress(c), grpc::InsecureChannelCredentials(),
                                          Arguments())),
        admin(v1::Admin::NewStub(channel)) {}
  // Exports and trees can be large; the server's --max-message-bytes is the limit that holds.
  static grpc::ChannelArguments Arguments() {
    grpc::ChannelArguments a;
    a.SetMaxReceiveMessageSize(1 << 30);
    return a;
  }
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::Admin::Stub> admin;
};

std::string Json(const google::protobuf::Message& m) {
  std::string out;
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = true;
  o.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(m, &out, o);
  return out;
}

std::string KindName(v1::EventKind k) {
  switch (k) {
    case v1::EVENT_KIND_START:
      return "start";
    case v1::EVENT_KIND_DRIFT:
      return "drift";
    case v1::EVENT_KIND_CONFIGURATION:
      return "configuration";
    case v1::EVENT_KIND_RECURRENCE:
      return "recurrence";
    default:
      return "?";
  }
}

std::string Spans(const v1::ContextInfo& c) {
  std::vector<std::string> s;
  for (const auto& span : c.spans()) {
    s.push_back(absl::StrFormat("%d-%d", span.first_iteration(), span.last_iteration()));
  }
  return absl::StrJoin(s, ",");
}

void PrintEvent(const v1::ContextEvent& e) {
  std::string what;
  if (e.removed_attributes_size()) what += " removed " + absl::StrJoin(e.removed_attributes(), ",");
  if (e.added_attributes_size() && e.kind() != v1::EVENT_KIND_START) {
    what += " added " + absl::StrJoin(e.added_attributes(), ",");
  }
  if (e.kind() == v1::EVENT_KIND_DRIFT) {
    what += " tests {" + absl::StrJoin(e.old_tests(), ",") + "} -> {" +
            absl::StrJoin(e.new_tests(), ",") + "}";
  }
  std::printf("iteration %d  %-13s context %d -> %d%s\n", e.iteration(), KindName(e.kind()).c_str(),
              e.from_context(), e.to_context(), what.c_str());
}

void AddConnectionFlags(CLI::App* cmd, Connection& c, bool output = true) {
  cmd->add_option("--server", c.server, "HOST:PORT (default $OLDEX_SERVER or 127.0.0.1:50051)");
  cmd->add_option("--timeout", c.timeout, "seconds per call")->capture_default_str();
  if (output) {
    cmd->add_option("-o,--output", c.output, "table or json")
        ->check(CLI::IsMember({"table", "json"}))
        ->capture_default_str();
  }
}

constexpr const char* kExits =
    "Exit codes: 0 done, 1 the server refused (message printed), 2 bad usage, 3 server not "
    "reachable.";

// Command is a subcommand with the connection flags and, for most, a SESSION argument.
struct Command {
  CLI::App* app;
  std::shared_ptr<Connection> c = std::make_shared<Connection>();
  std::shared_ptr<std::string> session = std::make_shared<std::string>();
};

Command NewCommand(CLI::App& parent, const char* name, const char* help, bool with_session,
                   bool output = true) {
  Command k{parent.add_subcommand(name, help)};
  k.app->footer(kExits);
  if (with_session) k.app->add_option("SESSION", *k.session, "session name")->required();
  AddConnectionFlags(k.app, *k.c, output);
  return k;
}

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
bool PrintedJson(const Connection& c, const google::protobuf::Message& m) {
  if (c.output != "json") return false;
  std::printf("%s", Json(m).c_str());
  return true;
}

}  // namespace

void AddServerCommands(CLI::App& app) {
  {
    Command k = NewCommand(app, "sessions", "List the server's sessions.", false);
    auto c = k.c;
    CLI::App* cmd = k.app;
    OnRun(cmd, c, [c](Stubs& s) {
      const auto r = Call(*c, *s.admin, &v1::Admin::Stub::ListSessions, v1::ListSessionsRequest{});
      if (PrintedJson(*c, r)) return;
      std::printf("%-24s %10s %10s %8s %8s\n", "SESSION", "ITERATIONS", "SEQUENCES", "CONTEXTS",
                  "CURRENT");
      for (const auto& x : r.sessions()) {
        std::printf("%-24s %10d %10llu %8u %8d\n", x.name().c_str(), x.iterations_ended(),
                    static_cast<unsigned long long>(x.sequences()), x.contexts(),
                    x.current_context());
      }
    });
  }
  {
    Command k = NewCommand(app, "session", "Show one session and its configuration.", true);
    auto c = k.c;
    auto name = k.session;
    CLI::App* cmd = k.app;
    OnRun(cmd, c, [c, name](Stubs& s) {
      v1::GetSessionRequest req;
      req.set_session(*name);
      const auto r = Call(*c, *s.admin, &v1::Admin::Stub::GetSession, req);
      if (PrintedJson(*c, r)) return;
      const auto& o = r.config().oldex();
      std::printf(
          "session %s\n  iterations ended %d, sequences %llu, contexts %u, current %d\n"
          "  frames per sequence %u, joints %s\n  OLDEX: compare %s, depth %d, warm-up %d, "
          "missing patience %d\n",
          r.name().c_str(), r.iterations_ended(), static_cast<unsigned long long>(r.sequences()),
          r.contexts(), r.current_context(), r.config().frames_per_sequence(),
          r.config().joint_names().empty() ? "any"
                                           : absl::StrJoin(r.config().joint_names(), ",").c_str(),
          o.compare() == v1::COMPARE_MODE_BY_POSITION ? "by position" : "attribute set",
          o.compare_depth(), o.warmup_iterations(), o.missing_patience());
    });
  }
  {
    Command k = NewCommand(
        app, "contexts", "List a session's contexts: configuration, iteration spans, size, reason.",
        true);
    auto c = k.c;
    auto name = k.session;
    CLI::App* cmd = k.app;
    OnRun(cmd, c, [c, name](Stubs& s) {
      v1::ListContextsRequest req;
      req.set_session(*name);
      const auto r = Call(*c, *s.admin, &v1::Admin::Stub::ListContexts, req);
      if (PrintedJson(*c, r)) return;
      std::printf("%-4s %-14s %-8s %-22s %-16s %9s %5s\n", "ID", "REASON", "FROM", "CONFIGURATION",
                  "ITERATIONS", "INSTANCES", "TESTS");
      for (const auto& x : r.contexts()) {
        std::printf("%-4d %-14s %-8s %-22s %-16s %9llu %5u%s\n", x.id(),
                    KindName(x.reason()).c_str(),
                    x.derived_from() < 0 ? "-" : std::to_string(x.derived_from()).c_str(),
                    absl::StrJoin(x.configuration(), ",").c_str(), Spans(x).c_str(),
                    static_cast<unsigned long long>(x.instances()), x.tests(),
                    x.current() ? "  (current)" : "");
      }
    });
  }
  {
    Command k = NewCommand(app, "tree", "Print a context's tree (text, DOT or JSON).", true, false);
    auto c = k.c;
    auto name = k.session;
    CLI::App* cmd = k.app;
    auto context = std::make_shared<int>(-1);
    auto format = std::make_shared<std::string>("text");
    auto out = std::make_shared<std::string>("-");
    cmd->footer(std::string(kExits) +
                "\nExample:\n  oldexctl tree arm 1 --format dot --out arm1.dot");
    cmd->add_option("CONTEXT", *context, "context id (default: the current one)");
    cmd->add_option("--format", *format, "text (the ITI golden format), dot or json")
        ->check(CLI::IsMember({"text", "dot", "json"}))
        ->capture_default_str();
    cmd->add_option("--out", *out, "file; '-' for stdout")->capture_default_str();
    OnRun(cmd, c, [c, name, context, format, out](Stubs& s) {
      v1::GetTreeRequest req;
      req.set_session(*name);
      if (*context >= 0) req.set_context(*context);
      req.set_format(*format == "dot"    ? v1::TREE_FORMAT_DOT
                     : *format == "text" ? v1::TREE_FORMAT_TEXT
                                         : v1::TREE_FORMAT_PROTO);
      const auto r = Call(*c, *s.admin, &v1::Admin::Stub::GetTree, req);
      OutputFile file(*out);
      file.stream() << (*format == "json" ? Json(r.tree()) : r.text());
      file.Finish();
    });
  }
  {
    Command k = NewCommand(
        app, "diff",
        "Which attributes two contexts' trees test differently (cf. paper Figs. 11, 12).", true);
    auto c = k.c;
    auto name = k.session;
    CLI::App* cmd = k.app;
    auto a = std::make_shared<int>(0), b = std::make_shared<int>(0);
    cmd->add_option("A", *a, "context id")->required();
    cmd->add_option("B", *b, "context id")->required();
    OnRun(cmd, c, [c, name, a, b](Stubs& s) {
      v1::DiffContextsRequest req;
      req.set_session(*name);
      req.set_a(*a);
      req.set_b(*b);
      const auto r = Call(*c, *s.admin, &v1::Admin::Stub::DiffContexts, req);
      if (PrintedJson(*c, r)) return;
      auto list = [](const auto& names) {
        return names.empty() ? std::string("none") : absl::StrJoin(names, ", ");
      };
      std::printf("only in %d: %s\nonly in %d: %s\nin both:   %s\n", *a,
                  list(r.only_in_a()).c_str(), *b, list(r.only_in_b()).c_str(),
                  list(r.in_both()).c_str());
    });
  }
  {
    Command k = NewCommand(app, "events", "Print a session's context events.", true);
    auto c = k.c;
    auto name = k.session;
    CLI::App* cmd = k.app;
    auto follow = std::make_shared<bool>(false);
    cmd->add_flag("-f,--follow", *follow, "keep printing new events until interrupted");
    OnRun(cmd, c, [c, name, follow](Stubs& s) {
      grpc::ClientContext ctx;
      if (!*follow) {
        // Past events only: stop once the stream has been quiet briefly.
        ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(500));
      }
      v1::WatchEventsRequest req;
      req.set_session(*name);
      auto reader = s.admin->WatchEvents(&ctx, req);
      v1::ContextEvent e;
      while (reader->Read(&e)) {
        if (c->output == "json") {
          google::protobuf::util::JsonPrintOptions o;
          o.preserve_proto_field_names = true;
          std::string line;
          (void)google::protobuf::util::MessageToJsonString(e, &line, o);
          std::printf("%s\n", line.c_str());
        } else {
          PrintEvent(e);
        }
        std::fflush(stdout);
      }
      const grpc::Status st = reader->Finish();
      if (st.ok() || (!*follow && st.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED)) return;
      if (st.error_code() == grpc::StatusCode::UNAVAILABLE) {
        throw CommandError{
            "cannot reach oldex-server at " + ServerAddress(*c) + " (" + st.error_message() + ")",
            3};
      }
      throw CommandError{st.error_message()};
    });
  }
  {
    Command k =
        NewCommand(app, "export", "Write a session (configuration and observation log) to a file.",
                   true, false);
    auto c = k.c;
    auto name = k.session;
    CLI::App* cmd = k.app;
    auto file = std::make_shared<std::string>();
    cmd->add_option("FILE", *file, "output file (binary oldex.v1.SessionExport)")->required();
    OnRun(cmd, c, [c, name, file](Stubs& s) {
      v1::ExportSessionRequest req;
      req.set_session(*name);
      const auto r = Call(*c, *s.admin, &v1::Admin::Stub::ExportSession, req);
      std::ofstream out(*file, std::ios::binary | std::ios::trunc);
      if (!out || !r.SerializeToOstream(&out) || !out.flush()) {
        throw CommandError{"cannot write " + *file};
      }
      std::printf("exported %s: %d log entries to %s\n", name->c_str(), r.log_size(),
                  file->c_str());
    });
  }
  {
    Command k = NewCommand(app, "import",
                           "Create a session from an exported file; it rebuilds the same trees.",
                           false, false);
    auto c = k.c;
    CLI::App* cmd = k.app;
    auto file = std::make_shared<std::string>();
    auto rename = std::make_shared<std::string>();
    cmd->add_option("FILE", *file, "a file written by `oldexctl export`")
        ->required()
        ->check(CLI::ExistingFile);
    cmd->add_option("--as", *rename, "name for the imported session (default: the exported name)");
    cmd->callback([c, file, rename] {
      RunCommand([&] {
        v1::ImportSessionRequest req;
        std::ifstream in(*file, std::ios::binary);
        if (!req.mutable_export_()->ParseFromIstream(&in)) {
          throw CommandError{*file + " is not an oldex session export"};
        }
        req.set_rename_to(*rename);
        Stubs s(*c);
        const auto r = Call(*c, *s.admin, &v1::Admin::Stub::ImportSession, req);
        std::printf("imported %s: %d iterations, %llu sequences, %u contexts\n", r.name().c_str(),
                    r.iterations_ended(), static_cast<unsigned long long>(r.sequences()),
                    r.contexts());
      });
    });
  }
  {
    Command k = NewCommand(app, "delete", "Delete a session and its stored log.", true, false);
    auto c = k.c;
    auto name = k.session;
    CLI::App* cmd = k.app;
    OnRun(cmd, c, [c, name](Stubs& s) {
      v1::DeleteSessionRequest req;
      req.set_session(*name);
      Call(*c, *s.admin, &v1::Admin::Stub::DeleteSession, req);
      std::printf("deleted %s\n", name->c_str());
    });
  }
}

}  // namespace oldex::oldexctl

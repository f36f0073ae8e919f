#include "clients/oldexctl/server_commands.h"

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/strip.h"
#include "clients/common/connection.h"
#include "clients/common/proto_json.h"
#include "clients/oldexctl/command_error.h"
#include "clients/oldexctl/output_file.h"
#include "clients/oldexctl/tree_output.h"
#include "common/api/queries.h"
#include "common/iti/tree_proto.h"
#include "common/net/call.h"
#include "common/net/channel.h"
#include "common/net/tls.h"
#include "common/util/exit_codes.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"

namespace oldex::oldexctl {

using client::ProtoJson;
using client::ProtoJsonLine;
namespace {

// Connection: the server and how to reach it (shared with every client), and how to print.
struct Connection : client::ServerConnection {
  std::string output = "table";
};

std::string ServerAddress(const Connection& c) { return c.Address(); }

// Security: the connection's TLS files and token; a token file that cannot be read is a usage
// error.
net::ClientSecurity Security(const Connection& c) {
  auto s = c.Security();
  if (!s.ok()) throw CommandError{std::string(s.status().message()), 2};
  return *std::move(s);
}

// Channel: a channel to `target` with the connection's security; bad files are usage errors.
std::shared_ptr<grpc::Channel> Channel(const Connection& c, const std::string& target) {
  auto channel = c.Open(target);
  if (!channel.ok()) throw CommandError{std::string(channel.status().message()), 2};
  return *channel;
}

// Opener: the connection's way to open a channel to the server a redirect names.
net::ChannelOpener Opener(const Connection& c) {
  return [&c](const std::string& target) -> absl::StatusOr<std::shared_ptr<grpc::Channel>> {
    return Channel(c, target);
  };
}

// Unreachable: the CommandError for a call that failed with UNAVAILABLE, saying why when it
// is TLS.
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
std::string EnumName(const std::string& full, absl::string_view prefix) {
  return absl::AsciiStrToLower(absl::StripPrefix(full, prefix));
}

std::string KindName(v1::EventKind k) { return EnumName(v1::EventKind_Name(k), "EVENT_KIND_"); }

std::string StateName(v1::ChainState s) { return EnumName(v1::ChainState_Name(s), "CHAIN_STATE_"); }

std::string Spans(const v1::ContextInfo& c) {
  std::vector<std::string> s;
  for (const auto& span : c.spans()) {
    s.push_back(absl::StrFormat("%d-%d", span.first_iteration(), span.last_iteration()));
  }
  return absl::StrJoin(s, ",");
}

std::string Percent(const v1::ErrorCount& e) {
  return e.examples() ? absl::StrFormat("%.1f %% of %u",
                                        100.0 * static_cast<double>(e.errors()) /
                                            static_cast<double>(e.examples()),
                                        e.examples())
                      : "-";
}

// EvidenceInWords says why the evidence rule declared a drift (and chose a stored context).
std::string EvidenceInWords(const v1::ContextEvent& e) {
  const v1::DriftEvidence& v = e.evidence();
  std::string out = absl::StrFormat(
      "\n    the model's error rose from %s before to %s over the last %d iteration%s "
      "(p = %.2g <= %.2g)",
      Percent(v.before()), Percent(v.after()), v.iterations_after(),
      v.iterations_after() == 1 ? "" : "s", v.p_value(), v.threshold());
  if (e.kind() == v1::EVENT_KIND_RECURRENCE) {
    out += absl::StrFormat(
        "\n    context %d fits this iteration: %s wrong now, %s when it was current",
        e.to_context(), Percent(v.reused_now()), Percent(v.reused_settled()));
  }
  return out;
}

void PrintEvent(const v1::ContextEvent& e) {
  std::string what;
  if (e.removed_attributes_size()) what += " removed " + absl::StrJoin(e.removed_attributes(), ",");
  if (e.added_attributes_size() && e.kind() != v1::EVENT_KIND_START) {
    what += " added " + absl::StrJoin(e.added_attributes(), ",");
  }
  if (e.kind() == v1::EVENT_KIND_DRIFT || e.has_evidence()) {
    what += " tests {" + absl::StrJoin(e.old_tests(), ",") + "} -> {" +
            absl::StrJoin(e.new_tests(), ",") + "}";
  }
  if (e.has_evidence()) what += EvidenceInWords(e);
  std::printf("iteration %d  %-13s context %d -> %d%s\n", e.iteration(), KindName(e.kind()).c_str(),
              e.from_context(), e.to_context(), what.c_str());
}

// ReadQueries reads FILE as api::ParseQueries says; what it cannot read is a usage error.
std::vector<api::Query> ReadQueries(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CommandError{"cannot read " + path, 2};
  std::stringstream all;
  all << in.rdbuf();
  auto queries = api::ParseQueries(all.str(), path);
  if (!queries.ok()) throw UsageError(std::string(queries.status().message()));
  return *std::move(queries);
}

bool ChainEnded(v1::ChainState s) {
  return s == v1::CHAIN_STATE_DONE || s == v1::CHAIN_STATE_STOPPED || s == v1::CHAIN_STATE_FAILED;
}

// PrintChainProgress prints one line per chain update worth a line: state changes and
// finished repetitions (the per-behaviour updates are for -o json and GetChain).
void PrintChainProgress(const v1::Chain& c) {
  if (c.state() == v1::CHAIN_STATE_RUNNING && !absl::EndsWith(c.message(), " done")) return;
  std::string extra;
  if (!c.done().empty() && absl::EndsWith(c.message(), " done")) {
    const v1::RepetitionSummary& d = c.done(c.done_size() - 1);
    extra = absl::StrFormat("  (%s -> %s, joints %s, error vs catalog mean %.2f max %.2f deg)",
                            d.teacher(), d.student(), absl::StrJoin(d.joint_names(), ","),
                            d.mean_abs_error_deg(), d.max_abs_error_deg());
  }
  std::printf("chain %-8s %s%s\n", StateName(c.state()).c_str(), c.message().c_str(),
              extra.c_str());
}

void PrintChain(const v1::Chain& c) {
  std::printf("chain on %s: %s — %s\n  robots %s, behaviours %d, repetition %d of %d\n",
              c.session().c_str(), StateName(c.state()).c_str(), c.message().c_str(),
              absl::StrJoin(c.spec().robots(), ",").c_str(), c.spec().behaviors_size(),
              c.repetition(), c.spec().repetitions());
  if (c.done().empty()) return;
  std::printf("  %-10s %-10s %-10s %-14s %10s %10s\n", "REPETITION", "TEACHER", "STUDENT", "JOINTS",
              "MEAN ERR", "MAX ERR");
  for (const v1::RepetitionSummary& d : c.done()) {
    std::printf("  %-10d %-10s %-10s %-14s %10.2f %10.2f\n", d.repetition(), d.teacher().c_str(),
                d.student().c_str(), absl::StrJoin(d.joint_names(), ",").c_str(),
                d.mean_abs_error_deg(), d.max_abs_error_deg());
  }
}

void AddConnectionFlags(CLI::App* cmd, Connection& c, bool output = true) {
  client::AddConnectionFlags(cmd, c);
  if (output) {
    cmd->add_option("-o,--output", c.output, "table or json")
        ->check(CLI::IsMember({"table", "json"}))
        ->capture_default_str();
  }
}

// Command is a subcommand with the connection flags and, for most, a SESSION argument.
struct Command {
  CLI::App* app;
  std::shared_ptr<Connection> c = std::make_shared<Connection>();
  std::shared_ptr<std::string> session = std::make_shared<std::string>();
};

Command NewCommand(CLI::App& parent, const char* name, const char* help, bool with_session,
                   bool output = true) {
  Command k{parent.add_subcommand(name, help)};
  k.app->footer(util::kExitCodesHelp);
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
  std::printf("%s", ProtoJson(m).c_str());
  return true;
}

// AddChainQuery adds `chain NAME SESSION`: one Admin call taking the session, answered with
// the chain.
template <typename Request>
void AddChainQuery(CLI::App& chain, const char* name, const char* help,
                   grpc::Status (v1::Admin::Stub::*method)(grpc::ClientContext*, const Request&,
                                                           v1::Chain*)) {
  Command k = NewCommand(chain, name, help, true);
  auto c = k.c;
  auto session = k.session;
  OnRun(k.app, c, [c, session, method](Stubs& s) {
    Request req;
    req.set_session(*session);
    const auto r = Call(*c, *s.admin, method, req);
    if (PrintedJson(*c, r)) return;
    PrintChain(r);
  });
}

}  // namespace

namespace {

std::string RoleName(v1::TokenRole r) { return EnumName(v1::TokenRole_Name(r), "TOKEN_ROLE_"); }

std::string When(std::int64_t unix_ms) {
  if (unix_ms == 0) return "-";
  const std::time_t t = static_cast<std::time_t>(unix_ms / 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%SZ", &tm);
  return text;
}

void PrintToken(const v1::TokenInfo& t) {
  std::printf("%-17s %-7s %-10s %-20s %-21s %-21s %s\n", t.id().c_str(), RoleName(t.role()).c_str(),
              t.robot().empty() ? "-" : t.robot().c_str(),
              t.sessions().empty() ? "-" : absl::StrJoin(t.sessions(), ",").c_str(),
              When(t.created_unix_ms()).c_str(), When(t.revoked_unix_ms()).c_str(),
              t.description().c_str());
}

// AddTokenCommands adds `token create|list|revoke` (docs/security.md).
void AddTokenCommands(CLI::App& app) {
  CLI::App* token = app.add_subcommand(
      "token",
      "Access tokens (admin token needed): create one for an admin, a robot or a dashboard "
      "(reader), list them, revoke one.  The server keeps only a hash of each secret.");
  token->require_subcommand(1);
  token->footer(util::kExitCodesHelp);
  {
    Command k =
        NewCommand(*token, "create",
                   "Create a token and print it (once: the server cannot show it again).", false);
    auto c = k.c;
    auto role = std::make_shared<std::string>();
    auto robot = std::make_shared<std::string>();
    auto sessions = std::make_shared<std::vector<std::string>>();
    auto description = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    k.app->add_option("--role", *role, "admin, robot or reader")
        ->required()
        ->check(CLI::IsMember({"admin", "robot", "reader"}));
    k.app->add_option("--robot", *robot, "robot tokens: the robot id it authenticates");
    k.app->add_option("--sessions", *sessions, "robot tokens: the sessions it may write to")
        ->delimiter(',');
    k.app->add_option("--description", *description, "who or what holds it");
    k.app->add_option("--out", *out, "write the token to this file (mode 0600) instead of stdout");
    k.app->footer(std::string(util::kExitCodesHelp) +
                  "\nExample:\n  oldexctl token create --role robot --robot r1 --sessions demo "
                  "--out r1.token");
    OnRun(k.app, c, [c, role, robot, sessions, description, out](Stubs& s) {
      v1::CreateTokenRequest req;
      v1::TokenRole r = v1::TOKEN_ROLE_UNSPECIFIED;
      v1::TokenRole_Parse("TOKEN_ROLE_" + absl::AsciiStrToUpper(*role), &r);
      req.set_role(r);
      req.set_robot(*robot);
      for (const auto& x : *sessions) req.add_sessions(x);
      req.set_description(*description);
      const auto made = Call(*c, *s.admin, &v1::Admin::Stub::CreateToken, req);
      if (!out->empty()) {
        if (auto w = net::WriteSecretFile(*out, made.token() + "\n"); !w.ok()) {
          throw CommandError{absl::StrCat(w.message(), "; the token ", made.info().id(),
                                          " was created: revoke it")};
        }
        std::fprintf(stderr, "token %s (%s) written to %s\n", made.info().id().c_str(),
                     role->c_str(), out->c_str());
        if (c->output == "json") std::printf("%s", ProtoJson(made.info()).c_str());
        return;
      }
      if (PrintedJson(*c, made)) return;
      std::printf("%s\n", made.token().c_str());
      std::fprintf(stderr,
                   "token %s (%s): shown once; send it as \"authorization: Bearer "
                   "TOKEN\" (oldexctl/robotd: --token-file or OLDEX_TOKEN)\n",
                   made.info().id().c_str(), role->c_str());
    });
  }
  {
    Command k =
        NewCommand(*token, "list", "List the tokens (ids, roles, robots, sessions).", false);
    auto c = k.c;
    OnRun(k.app, c, [c](Stubs& s) {
      const auto r = Call(*c, *s.admin, &v1::Admin::Stub::ListTokens, v1::ListTokensRequest());
      if (PrintedJson(*c, r)) return;
      std::printf("%-17s %-7s %-10s %-20s %-21s %-21s %s\n", "ID", "ROLE", "ROBOT", "SESSIONS",
                  "CREATED", "REVOKED", "DESCRIPTION");
      for (const auto& t : r.tokens()) PrintToken(t);
    });
  }
  {
    Command k =
        NewCommand(*token, "revoke", "Revoke a token: calls with it are refused at once.", false);
    auto c = k.c;
    auto id = std::make_shared<std::string>();
    k.app->add_option("ID", *id, "the token's id (oldexctl token list)")->required();
    OnRun(k.app, c, [c, id](Stubs& s) {
      v1::RevokeTokenRequest req;
      req.set_id(*id);
      const auto r = Call(*c, *s.admin, &v1::Admin::Stub::RevokeToken, req);
      if (PrintedJson(*c, r)) return;
      std::printf("revoked %s (%s) at %s\n", r.id().c_str(), RoleName(r.role()).c_str(),
                  When(r.revoked_unix_ms()).c_str());
    });
  }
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
        std::printf("%-24s %10d %10llu %8u %8s\n", x.name().c_str(), x.iterations_ended(),
                    static_cast<unsigned long long>(x.sequences()), x.contexts(),
                    x.current_context() < 0 ? "-" : std::to_string(x.current_context()).c_str());
      }
    });
  }
  {
    Command k =
        NewCommand(app, "create",
                   "Create a session: frames per sequence, the joints it accepts, OLDEX's defaults "
                   "(docs/oldex.md).",
                   true);
    auto c = k.c;
    auto name = k.session;
    auto frames = std::make_shared<unsigned>(15);
    auto joints = std::make_shared<std::vector<std::string>>();
    k.app->add_option("--frames", *frames, "frames per sequence")
        ->check(CLI::Range(2, 1000))
        ->capture_default_str();
    k.app->add_option("--joints", *joints, "the joints sequences may carry (default: any)")
        ->delimiter(',');
    auto rule = std::make_shared<std::string>("evidence");
    auto confidence = std::make_shared<double>(0);
    k.app
        ->add_option("--rule", *rule,
                     "what a drift is — evidence: the context's error rose significantly; "
                     "paper: the tested attributes changed (docs/oldex.md)")
        ->check(CLI::IsMember({"evidence", "paper"}))
        ->capture_default_str();
    k.app->add_option("--confidence", *confidence,
                      "evidence: the error test's confidence, in (0.5, 1) (default 0.99)");
    OnRun(k.app, c, [c, name, frames, joints, rule, confidence](Stubs& s) {
      v1::CreateSessionRequest req;
      req.set_name(*name);
      v1::OldexOptions& o = *req.mutable_config()->mutable_oldex();
      o.set_rule(*rule == "paper" ? v1::RULE_PAPER : v1::RULE_EVIDENCE);
      if (*confidence != 0) o.set_confidence(*confidence);  // the server checks the range
      req.mutable_config()->set_frames_per_sequence(*frames);
      for (const auto& j : *joints) req.mutable_config()->add_joint_names(j);
      const auto r = Call(*c, *s.learner, &v1::Learner::Stub::CreateSession, req);
      if (PrintedJson(*c, r)) return;
      std::printf("created %s: %u frames per sequence, joints %s\n", r.name().c_str(),
                  r.config().frames_per_sequence(),
                  r.config().joint_names().empty()
                      ? "any"
                      : absl::StrJoin(r.config().joint_names(), ",").c_str());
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
      const std::string current =
          r.current_context() < 0 ? "none yet" : std::to_string(r.current_context());
      const std::string depth =
          o.compare_depth() < 0 ? "all levels" : std::to_string(o.compare_depth());
      std::printf(
          "session %s\n  iterations ended %d, sequences %llu, contexts %u, current context %s\n"
          "  frames per sequence %u, joints %s\n  OLDEX: rule %s (confidence %g, %d models per "
          "configuration); paper rule: compare %s, depth %s, warm-up %d; missing patience %d\n",
          r.name().c_str(), r.iterations_ended(), static_cast<unsigned long long>(r.sequences()),
          r.contexts(), current.c_str(), r.config().frames_per_sequence(),
          r.config().joint_names().empty() ? "any"
                                           : absl::StrJoin(r.config().joint_names(), ",").c_str(),
          o.rule() == v1::RULE_PAPER ? "paper" : "evidence", o.confidence(), o.library_size(),
          o.compare() == v1::COMPARE_MODE_BY_POSITION ? "by position" : "attribute set",
          depth.c_str(), o.warmup_iterations(), o.missing_patience());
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
      std::printf("%-4s %-14s %-8s %-22s %-16s %9s %5s %8s %9s\n", "ID", "REASON", "FROM",
                  "CONFIGURATION", "ITERATIONS", "INSTANCES", "TESTS", "ERROR", "TOLERANCE");
      for (const auto& x : r.contexts()) {
        // The error it settled at and the largest rise it absorbed (the evidence rule's).
        const auto& e = x.settled_errors();
        auto percent = [](double v) { return absl::StrFormat("%.1f%%", 100 * v); };
        const std::string error =
            e.examples()
                ? percent(static_cast<double>(e.errors()) / static_cast<double>(e.examples()))
                : "-";
        const std::string tolerance = e.examples() ? percent(x.tolerance()) : "-";
        std::printf("%-4d %-14s %-8s %-22s %-16s %9llu %5u %8s %9s%s\n", x.id(),
                    KindName(x.reason()).c_str(),
                    x.derived_from() < 0 ? "-" : std::to_string(x.derived_from()).c_str(),
                    absl::StrJoin(x.configuration(), ",").c_str(), Spans(x).c_str(),
                    static_cast<unsigned long long>(x.instances()), x.tests(), error.c_str(),
                    tolerance.c_str(), x.current() ? "  (current)" : "");
      }
    });
  }
  {
    Command k =
        NewCommand(app, "tree", "Print a context's tree: text, JSON, DOT, or a picture (SVG, PNG).",
                   true, false);
    auto c = k.c;
    auto name = k.session;
    CLI::App* cmd = k.app;
    auto context = std::make_shared<int>(-1);
    auto format = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>("-");
    cmd->footer(std::string(util::kExitCodesHelp) +
                "\nThe text format (docs/tree_text_format.md) starts with a line naming the "
                "classes in the order of each node's counts.\nExamples:\n  oldexctl tree arm 1 "
                "--format dot --out arm1.dot\n  oldexctl tree arm 1 --out arm1.svg");
    cmd->add_option("CONTEXT", *context, "context id (default: the current one)");
    cmd->add_option("--format", *format,
                    "text (the ITI text format), json (oldex.v1.Tree), dot, svg or png (svg and "
                    "png need Graphviz and --out; default: from --out's extension, else text)")
        ->check(CLI::IsMember(kTreeFormats));
    cmd->add_option("--out", *out, "file; '-' for stdout")->capture_default_str();
    OnRun(cmd, c, [c, name, context, format, out](Stubs& s) {
      v1::GetTreeRequest req;
      req.set_session(*name);
      if (*context >= 0) req.set_context(*context);
      req.set_format(v1::TREE_FORMAT_PROTO);
      const auto r = Call(*c, *s.admin, &v1::Admin::Stub::GetTree, req);
      const std::string chosen = format->empty() ? FormatFromPath(*out) : *format;
      if (chosen == "json") {  // the API's own message, as every -o json prints it
        OutputFile file(*out);
        file.stream() << ProtoJson(r.tree());
        file.Finish();
        return;
      }
      auto tree = iti::FromProto(r.tree());
      if (!tree.ok()) {
        throw CommandError{absl::StrCat("the server sent a tree that does not read back: ",
                                        tree.status().message())};
      }
      WriteTree(*tree, {.format = chosen,
                        .path = *out,
                        .title = absl::StrCat(*name, ": context ", r.context()),
                        .legend = true});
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
    Command k = NewCommand(
        app, "events",
        "Print a session's context events; with --follow, then live ones and the progress of a "
        "chain running on it, until interrupted.",
        true);
    auto c = k.c;
    auto name = k.session;
    CLI::App* cmd = k.app;
    auto follow = std::make_shared<bool>(false);
    auto until_chain_ends = std::make_shared<bool>(false);
    cmd->add_flag("-f,--follow", *follow, "keep printing new events until interrupted");
    cmd->add_flag("--until-chain-ends", *until_chain_ends,
                  "with --follow: stop when the session's chain is done, stopped or failed");
    OnRun(cmd, c, [c, name, follow, until_chain_ends](Stubs& s) {
      v1::WatchEventsRequest req;
      req.set_session(*name);
      req.set_follow(*follow);
      // Watch prints the events one server streams; it returns that call's status and context
      // (for a redirect: the server that serves the session names itself in the metadata).
      bool ended_by_us = false;  // --until-chain-ends saw the chain end
      bool connected = false;    // an event came: the server was there
      auto watch = [&](v1::Admin::Stub& admin, grpc::ClientContext& ctx) {
        auto reader = admin.WatchEvents(&ctx, req);
        v1::SessionEvent e;
        while (reader->Read(&e)) {
          connected = true;
          if (c->output == "json") {
            std::printf("%s\n", ProtoJsonLine(e).c_str());
          } else if (e.has_context()) {
            PrintEvent(e.context());
          } else {
            PrintChainProgress(e.chain());
          }
          std::fflush(stdout);
          if (*until_chain_ends && e.has_chain() && ChainEnded(e.chain().state())) {
            ended_by_us = true;
            ctx.TryCancel();
            break;
          }
        }
        return reader->Finish();
      };
      const grpc::Status st =
          net::FollowRedirect<v1::Admin::Stub>(Opener(*c), *s.admin, {.session = *name}, watch);
      if (ended_by_us || (st.ok() && !*follow)) return;
      if (st.error_code() == grpc::StatusCode::UNAVAILABLE && !connected) {
        throw Unreachable(*c, st);
      }
      // A followed stream ends only when we end it: anything else is the server going away
      // (a drain ends the stream with OK or CANCELLED, a crash with UNAVAILABLE).
      if (st.ok() || st.error_code() == grpc::StatusCode::CANCELLED ||
          st.error_code() == grpc::StatusCode::UNAVAILABLE) {
        throw CommandError{absl::StrFormat("oldex-server at %s ended the event stream (%s); it "
                                           "stopped or restarted",
                                           ServerAddress(*c), st.ok() ? "OK" : st.error_message()),
                           util::kExitUnreachable};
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
        throw UsageError("cannot write " + *file);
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
          throw UsageError(*file + " is not an oldex session export");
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
  {
    Command k = NewCommand(app, "robots", "List the robots connected to the server now.", false);
    auto c = k.c;
    OnRun(k.app, c, [c](Stubs& s) {
      const auto r = Call(*c, *s.admin, &v1::Admin::Stub::ListRobots, v1::ListRobotsRequest{});
      if (PrintedJson(*c, r)) return;
      std::printf("%-16s %-16s %-8s %-16s %12s  %s\n", "ROBOT", "SESSION", "BODY", "JOINTS",
                  "OBSERVATIONS", "STATE");
      for (const auto& x : r.robots()) {
        std::printf("%-16s %-16s %-8s %-16s %12llu  %s\n", x.robot_id().c_str(),
                    x.session().c_str(), x.virtual_body() ? "virtual" : "real",
                    absl::StrJoin(x.joint_names(), ",").c_str(),
                    static_cast<unsigned long long>(x.observations()), x.state().c_str());
      }
    });
  }
  {
    Command k = NewCommand(
        app, "classify",
        "Classify the sequences of FILE with the session's models: the label, its share of the "
        "leaf, and the context used (the one serving each sequence's configuration, or "
        "--context).",
        true);
    auto c = k.c;
    auto name = k.session;
    auto file = std::make_shared<std::string>();
    auto context = std::make_shared<int>(-1);
    k.app
        ->add_option("FILE", *file,
                     "CSV with <joint>_<NN> columns (as `oldexctl simulate` writes; a behavior "
                     "column is the expected label) or JSON oldex.v1.JointSequence (one, or one "
                     "per line)")
        ->required()
        ->check(CLI::ExistingFile);
    auto best = std::make_shared<bool>(false);
    k.app->add_option("--context", *context, "use this context for every sequence");
    k.app
        ->add_flag("--best-context", *best,
                   "use, for each sequence, the context of its configuration whose tree is most "
                   "confident about it (CONTEXT_CHOICE_BEST; -o json gives every candidate)")
        ->excludes("--context");
    OnRun(k.app, c, [c, name, file, context, best](Stubs& s) {
      const std::vector<api::Query> queries = ReadQueries(*file);
      // The session first: a wrong name is one error, not one blamed on the file's first row.
      v1::GetSessionRequest session_request;
      session_request.set_session(*name);
      Call(*c, *s.admin, &v1::Admin::Stub::GetSession, session_request);
      int known = 0, right = 0;
      if (c->output != "json") {
        std::printf("%-28s %-14s %-14s %6s %7s\n", "SEQUENCE", "EXPECTED", "LABEL", "P", "CONTEXT");
      }
      for (const api::Query& q : queries) {
        v1::ClassifyRequest req;
        req.set_session(*name);
        *req.mutable_sequence() = q.sequence;
        if (*context >= 0) req.set_context(*context);
        if (*best) req.set_choice(v1::CONTEXT_CHOICE_BEST);
        v1::ClassifyResponse r;
        try {
          r = Call(*c, *s.learner, &v1::Learner::Stub::Classify, req);
        } catch (CommandError& e) {
          e.message = q.where + ": " + e.message;
          throw;
        }
        double p = 0;
        for (const auto& sc : r.scores()) {
          if (sc.label() == r.label()) p = sc.probability();
        }
        if (!q.expected.empty()) {
          ++known;
          right += q.expected == r.label();
        }
        if (c->output == "json") {
          std::printf("{\"sequence\": \"%s\", \"expected\": \"%s\", \"result\": %s}\n",
                      q.where.c_str(), q.expected.c_str(), ProtoJsonLine(r).c_str());
        } else {
          std::printf("%-28s %-14s %-14s %6.2f %7d\n", q.where.c_str(),
                      q.expected.empty() ? "-" : q.expected.c_str(), r.label().c_str(), p,
                      r.context());
        }
      }
      if (c->output != "json" && known > 0) {
        std::printf("%d of %d as expected (%.1f %%)\n", right, known, 100.0 * right / known);
      }
    });
  }
  {
    CLI::App* chain = app.add_subcommand(
        "chain",
        "Run the imitation game on a session between connected robots: start, stop, "
        "status.");
    chain->require_subcommand(1);
    chain->footer(util::kExitCodesHelp);
    {
      Command k = NewCommand(*chain, "start",
                             "Start a chain: ROBOT... in turn (one robot imitates itself), the "
                             "behaviours, repetitions and an optional damage schedule.",
                             true);
      auto c = k.c;
      auto name = k.session;
      auto req = std::make_shared<v1::StartChainRequest>();
      auto robots = std::make_shared<std::vector<std::string>>();
      auto behaviors = std::make_shared<std::vector<std::string>>();
      auto damage = std::make_shared<std::vector<std::string>>();
      auto repetitions = std::make_shared<int>(20);
      auto fps = std::make_shared<double>(5);
      auto repair = std::make_shared<bool>(false);
      auto offline_timeout = std::make_shared<double>(600);
      k.app->add_option("--robots", *robots, "robot ids in turn, e.g. r1,r2")
          ->required()
          ->delimiter(',');
      k.app->add_option("--behaviors", *behaviors, "catalog behaviours (default: all nine)")
          ->delimiter(',');
      k.app->add_option("--repetitions", *repetitions, "repetitions of the game")
          ->check(CLI::Range(1, 10000))
          ->capture_default_str();
      k.app->add_option("--fps", *fps, "the performances' pace, frames per second")
          ->check(CLI::Range(0.1, 1000.0))
          ->capture_default_str();
      k.app
          ->add_option("--damage", *damage,
                       "ROBOT:JOINT@REPETITION, e.g. r2:theta3@10 (r2 loses its elbow at "
                       "repetition 10)")
          ->delimiter(',');
      k.app
          ->add_option("--offline-timeout", *offline_timeout,
                       "seconds a robot may be offline (the chain paused) before the chain fails")
          ->check(CLI::Range(1.0, 86400.0))
          ->capture_default_str();
      k.app->add_flag("--repair", *repair,
                      "repair every robot first (damage lasts until repaired or until its "
                      "daemon restarts, also across chains)");
      k.app->footer(
          std::string(util::kExitCodesHelp) +
          "\nThe robots must be connected to SESSION (oldexctl robots).\nExample:\n  "
          "oldexctl chain start demo --robots r1,r2 --repetitions 20 --damage r2:theta3@10 "
          "--repair");
      OnRun(k.app, c,
            [c, name, req, robots, behaviors, damage, repetitions, fps, repair,
             offline_timeout](Stubs& s) {
              req->set_session(*name);
              for (const auto& r : *robots) req->add_robots(r);
              for (const auto& b : *behaviors) req->add_behaviors(b);
              req->set_repetitions(*repetitions);
              req->set_frames_per_second(*fps);
              req->set_repair(*repair);
              req->set_offline_timeout_s(*offline_timeout);
              for (const std::string& d : *damage) {
                const std::size_t colon = d.find(':'), at = d.find('@');
                int rep = 0;
                if (colon == std::string::npos || at == std::string::npos || at < colon ||
                    !absl::SimpleAtoi(d.substr(at + 1), &rep)) {
                  throw UsageError("--damage is ROBOT:JOINT@REPETITION, e.g. r2:theta3@10; got '" +
                                   d + "'");
                }
                v1::DamageSpec* x = req->add_damage();
                x->set_robot_id(d.substr(0, colon));
                x->set_joint(d.substr(colon + 1, at - colon - 1));
                x->set_repetition(rep);
              }
              const auto r = Call(*c, *s.admin, &v1::Admin::Stub::StartChain, *req);
              if (PrintedJson(*c, r)) return;
              PrintChain(r);
            });
    }
    AddChainQuery<v1::StopChainRequest>(*chain, "stop",
                                        "Stop the session's chain after the command in flight.",
                                        &v1::Admin::Stub::StopChain);
    AddChainQuery<v1::GetChainRequest>(*chain, "status",
                                       "Show the session's chain: state, progress, and the error "
                                       "of the observations against the catalog per repetition.",
                                       &v1::Admin::Stub::GetChain);
  }
  AddTokenCommands(app);
}

}  // namespace oldex::oldexctl

// session_commands.cc — oldexctl sessions, create, session, export, import, delete.
#include "clients/oldexctl/server_call.h"

#include <grpcpp/grpcpp.h>

#include <cstdio>
#include <fstream>
#include <memory>

#include "absl/strings/str_join.h"
#include "clients/common/connection.h"
#include "clients/common/proto_json.h"
#include "clients/oldexctl/command_error.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"

namespace oldex::oldexctl {

namespace {

void AddSessionsCommand(CLI::App& app) {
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

void AddCreateCommand(CLI::App& app) {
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

void AddSessionCommand(CLI::App& app) {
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

void AddExportCommand(CLI::App& app) {
  Command k = NewCommand(
      app, "export", "Write a session (configuration and observation log) to a file.", true, false);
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
    std::printf("exported %s: %d log entries to %s\n", name->c_str(), r.log_size(), file->c_str());
  });
}

void AddImportCommand(CLI::App& app) {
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

void AddDeleteCommand(CLI::App& app) {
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

}  // namespace

// AddSessionCommands adds the commands that list, create, show, move and delete sessions.
void AddSessionCommands(CLI::App& app) {
  AddSessionsCommand(app);
  AddCreateCommand(app);
  AddSessionCommand(app);
  AddExportCommand(app);
  AddImportCommand(app);
  AddDeleteCommand(app);
}

}  // namespace oldex::oldexctl

// context_commands.cc — oldexctl contexts, tree, diff, events.
#include "clients/oldexctl/chain_output.h"
#include "clients/oldexctl/server_call.h"

#include <grpcpp/grpcpp.h>

#include <cstdio>
#include <memory>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "clients/common/connection.h"
#include "clients/common/proto_json.h"
#include "clients/oldexctl/command_error.h"
#include "clients/oldexctl/output_file.h"
#include "clients/oldexctl/tree_output.h"
#include "common/iti/tree_proto.h"
#include "common/net/call.h"
#include "common/net/channel.h"
#include "common/util/exit_codes.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"

namespace oldex::oldexctl {

using client::ProtoJson;
using client::ProtoJsonLine;

namespace {

std::string KindName(v1::EventKind k) { return EnumName(v1::EventKind_Name(k), "EVENT_KIND_"); }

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

void AddContextsCommand(CLI::App& app) {
  Command k =
      NewCommand(app, "contexts",
                 "List a session's contexts: configuration, iteration spans, size, reason.", true);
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

void AddTreeCommand(CLI::App& app) {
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

void AddDiffCommand(CLI::App& app) {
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
    std::printf("only in %d: %s\nonly in %d: %s\nin both:   %s\n", *a, list(r.only_in_a()).c_str(),
                *b, list(r.only_in_b()).c_str(), list(r.in_both()).c_str());
  });
}

void AddEventsCommand(CLI::App& app) {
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

}  // namespace

// AddContextCommands adds the commands that show what OLDEX made of a session.
void AddContextCommands(CLI::App& app) {
  AddContextsCommand(app);
  AddTreeCommand(app);
  AddDiffCommand(app);
  AddEventsCommand(app);
}

}  // namespace oldex::oldexctl

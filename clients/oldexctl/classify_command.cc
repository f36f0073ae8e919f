// classify_command.cc — oldexctl classify.
#include "clients/oldexctl/server_call.h"

#include <grpcpp/grpcpp.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include "clients/common/connection.h"
#include "clients/common/proto_json.h"
#include "clients/oldexctl/command_error.h"
#include "common/api/queries.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"

namespace oldex::oldexctl {

using client::ProtoJsonLine;

namespace {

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

}  // namespace

// AddClassifyCommand adds `classify SESSION FILE`.
void AddClassifyCommand(CLI::App& app) {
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
}

}  // namespace oldex::oldexctl

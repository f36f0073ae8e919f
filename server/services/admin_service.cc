#include "server/services/admin_service.h"

#include <algorithm>
#include <chrono>

#include "absl/strings/str_cat.h"
#include "common/iti/render.h"
#include "common/iti/tree_proto.h"
#include "server/services/grpc_status.h"

namespace oldex::server {
namespace {

// ContextAt: the context `id` of a snapshot, or NOT_FOUND.
absl::StatusOr<const ContextModel*> ContextAt(const Session& s, const Snapshot& snap, int id) {
  if (id < 0 || static_cast<std::size_t>(id) >= snap.models->contexts.size()) {
    return absl::NotFoundError(absl::StrCat("session '", s.name(), "' has no context ", id,
                                            " (it has ", snap.models->contexts.size(), ")"));
  }
  return &snap.models->contexts[static_cast<std::size_t>(id)];
}

}  // namespace

grpc::Status AdminService::ListSessions(grpc::ServerContext* context,
                                        const v1::ListSessionsRequest*,
                                        v1::ListSessionsResponse* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kRead, "", "ListSessions"); !a.ok()) return ToGrpc(a);
  for (const auto& s : sessions_.List()) *response->add_sessions() = SessionMessage(*s);
  return grpc::Status::OK;
}

grpc::Status AdminService::GetSession(grpc::ServerContext* context,
                                      const v1::GetSessionRequest* request, v1::Session* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kRead, request->session(), "GetSession"); !a.ok())
    return ToGrpc(a);
  auto s = sessions_.Get(request->session());
  if (!s.ok()) return ToGrpc(s.status());
  *response = SessionMessage(**s);
  return grpc::Status::OK;
}

grpc::Status AdminService::ListContexts(grpc::ServerContext* context,
                                        const v1::ListContextsRequest* request,
                                        v1::ListContextsResponse* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kRead, request->session(), "ListContexts"); !a.ok())
    return ToGrpc(a);
  auto s = sessions_.Get(request->session());
  if (!s.ok()) return ToGrpc(s.status());
  const auto snap = (*s)->snapshot();
  for (const ContextModel& c : snap->models->contexts) {
    v1::ContextInfo* m = response->add_contexts();
    m->set_id(c.info.id);
    for (const auto& j : c.info.configuration) m->add_configuration(j);
    for (const auto& span : c.info.spans) {
      v1::Span* p = m->add_spans();
      p->set_first_iteration(span.first);
      p->set_last_iteration(span.last);
    }
    m->set_reason(context::ToProto(c.info.reason));
    m->set_derived_from(c.info.derived_from);
    m->set_instances(c.info.instances);
    m->set_current(c.info.id == snap->current_context);
    m->set_tests(static_cast<std::uint32_t>(c.tree->num_tests()));
    for (const auto& a : c.tree->TestedAttributeSet()) m->add_tested_attributes(a);
    if (const context::IterationErrors settled = c.info.errors.Total(); settled.examples > 0) {
      m->set_tolerance(c.info.tolerance);  // the evidence rule's: a paper session has none
      *m->mutable_settled_errors() = context::ToProto(settled);
    }
  }
  return grpc::Status::OK;
}

grpc::Status AdminService::GetTree(grpc::ServerContext* context, const v1::GetTreeRequest* request,
                                   v1::GetTreeResponse* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kRead, request->session(), "GetTree"); !a.ok())
    return ToGrpc(a);
  auto s = sessions_.Get(request->session());
  if (!s.ok()) return ToGrpc(s.status());
  const auto snap = (*s)->snapshot();
  if (!request->has_context() && snap->current_context < 0) {
    return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                        "session '" + (*s)->name() + "' has no context yet");
  }
  const int id = request->has_context() ? request->context() : snap->current_context;
  auto c = ContextAt(**s, *snap, id);
  if (!c.ok()) return ToGrpc(c.status());
  response->set_context(id);
  const iti::Tree& tree = *(*c)->tree;
  switch (request->format()) {
    case v1::TREE_FORMAT_UNSPECIFIED:
    case v1::TREE_FORMAT_PROTO:
      *response->mutable_tree() = iti::ToProto(tree);
      break;
    case v1::TREE_FORMAT_TEXT:
      response->set_text(iti::ToText(tree));
      break;
    case v1::TREE_FORMAT_DOT:
      response->set_text(iti::ToDot(
          tree, {.title = absl::StrCat((*s)->name(), ": context ", id), .highlight = {}}));
      break;
    default:
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "format is unknown");
  }
  return grpc::Status::OK;
}

grpc::Status AdminService::DiffContexts(grpc::ServerContext* context,
                                        const v1::DiffContextsRequest* request,
                                        v1::DiffContextsResponse* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kRead, request->session(), "DiffContexts"); !a.ok())
    return ToGrpc(a);
  auto s = sessions_.Get(request->session());
  if (!s.ok()) return ToGrpc(s.status());
  const auto snap = (*s)->snapshot();
  auto a = ContextAt(**s, *snap, request->a());
  if (!a.ok()) return ToGrpc(a.status());
  auto b = ContextAt(**s, *snap, request->b());
  if (!b.ok()) return ToGrpc(b.status());
  const std::vector<std::string> ta = (*a)->tree->TestedAttributeSet(),
                                 tb = (*b)->tree->TestedAttributeSet();
  for (const auto& x : ta) {
    (std::binary_search(tb.begin(), tb.end(), x) ? response->add_in_both()
                                                 : response->add_only_in_a())
        ->assign(x);
  }
  for (const auto& x : tb) {
    if (!std::binary_search(ta.begin(), ta.end(), x)) response->add_only_in_b(x);
  }
  return grpc::Status::OK;
}

grpc::Status AdminService::WatchEvents(grpc::ServerContext* context,
                                       const v1::WatchEventsRequest* request,
                                       grpc::ServerWriter<v1::SessionEvent>* writer) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kRead, request->session(), "WatchEvents"); !a.ok())
    return ToGrpc(a);
  auto s = sessions_.Get(request->session());
  if (!s.ok()) return ToGrpc(s.status());
  // Chain progress is live news: a watcher sees what happens after it joins.
  const std::size_t live_from = (*s)->event_count();
  std::size_t next = 0;
  while (!context->IsCancelled() && !state_.stopping) {
    const auto events = (*s)->EventsFrom(
        next, request->follow() ? std::chrono::milliseconds(200) : std::chrono::milliseconds(0));
    for (const v1::SessionEvent& e : events) {
      const std::size_t index = next++;
      if (e.has_context() && e.context().iteration() < request->from_iteration()) continue;
      if (e.has_chain() && (!request->follow() || index < live_from)) continue;
      if (!writer->Write(e)) return grpc::Status::OK;
    }
    if (!request->follow() || (events.empty() && (*s)->closed())) break;
  }
  return grpc::Status::OK;
}

grpc::Status AdminService::ExportSession(grpc::ServerContext* context,
                                         const v1::ExportSessionRequest* request,
                                         v1::SessionExport* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kAdmin, request->session(), "ExportSession"); !a.ok())
    return ToGrpc(a);
  auto e = sessions_.Export(request->session());
  if (!e.ok()) return ToGrpc(e.status());
  if (const std::size_t bytes = e->ByteSizeLong(); bytes > max_reply_bytes_) {
    return grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        absl::StrCat("session '", request->session(), "' exports to ", bytes,
                     " bytes, more than this server's largest reply (--max-message-bytes ",
                     max_reply_bytes_,
                     "); start the server with a larger --max-message-bytes "
                     "to export it"));
  }
  *response = *std::move(e);
  return grpc::Status::OK;
}

grpc::Status AdminService::ImportSession(grpc::ServerContext* context,
                                         const v1::ImportSessionRequest* request,
                                         v1::Session* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kAdmin, "", "ImportSession"); !a.ok())
    return ToGrpc(a);
  auto s = sessions_.Import(request->export_(), request->rename_to());
  if (!s.ok()) return ToGrpc(s.status());
  *response = SessionMessage(**s);
  return grpc::Status::OK;
}

grpc::Status AdminService::DeleteSession(grpc::ServerContext* context,
                                         const v1::DeleteSessionRequest* request,
                                         v1::DeleteSessionResponse*) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kAdmin, request->session(), "DeleteSession"); !a.ok())
    return ToGrpc(a);
  return ToGrpc(sessions_.Delete(request->session()));
}

grpc::Status AdminService::ListRobots(grpc::ServerContext* context, const v1::ListRobotsRequest*,
                                      v1::ListRobotsResponse* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kRead, "", "ListRobots"); !a.ok()) return ToGrpc(a);
  for (v1::Robot& r : robots_.List()) *response->add_robots() = std::move(r);
  return grpc::Status::OK;
}

namespace {

// ChainAnswer turns a chain result into the RPC's answer.
grpc::Status ChainAnswer(absl::StatusOr<v1::Chain> chain, v1::Chain* response) {
  if (!chain.ok()) return ToGrpc(chain.status());
  *response = *std::move(chain);
  return grpc::Status::OK;
}

}  // namespace

grpc::Status AdminService::StartChain(grpc::ServerContext* context,
                                      const v1::StartChainRequest* request, v1::Chain* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kAdmin, request->session(), "StartChain"); !a.ok())
    return ToGrpc(a);
  return ChainAnswer(chains_.Start(*request), response);
}

grpc::Status AdminService::StopChain(grpc::ServerContext* context,
                                     const v1::StopChainRequest* request, v1::Chain* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kAdmin, request->session(), "StopChain"); !a.ok())
    return ToGrpc(a);
  return ChainAnswer(chains_.Stop(request->session()), response);
}

grpc::Status AdminService::GetChain(grpc::ServerContext* context,
                                    const v1::GetChainRequest* request, v1::Chain* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kRead, request->session(), "GetChain"); !a.ok())
    return ToGrpc(a);
  return ChainAnswer(chains_.Get(request->session()), response);
}

grpc::Status AdminService::CreateToken(grpc::ServerContext* context,
                                       const v1::CreateTokenRequest* request,
                                       v1::CreateTokenResponse* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kAdmin, "", "CreateToken"); !a.ok()) return ToGrpc(a);
  auto made = auth_.Create(*request);
  if (!made.ok()) return ToGrpc(made.status());
  *response = *std::move(made);
  return grpc::Status::OK;
}

grpc::Status AdminService::ListTokens(grpc::ServerContext* context, const v1::ListTokensRequest*,
                                      v1::ListTokensResponse* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kAdmin, "", "ListTokens"); !a.ok()) return ToGrpc(a);
  auto all = auth_.List();
  if (!all.ok()) return ToGrpc(all.status());
  *response = *std::move(all);
  return grpc::Status::OK;
}

grpc::Status AdminService::RevokeToken(grpc::ServerContext* context,
                                       const v1::RevokeTokenRequest* request,
                                       v1::TokenInfo* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kAdmin, "", "RevokeToken"); !a.ok()) return ToGrpc(a);
  auto revoked = auth_.Revoke(request->id());
  if (!revoked.ok()) return ToGrpc(revoked.status());
  *response = *std::move(revoked);
  return grpc::Status::OK;
}

}  // namespace oldex::server

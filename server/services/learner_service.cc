#include "server/services/learner_service.h"

#include <chrono>

#include "common/util/process_cpu.h"
#include "server/services/grpc_status.h"
#include "server/sessions/thread_priority.h"

namespace oldex::server {

v1::Session SessionMessage(const Session& s) {
  const auto snap = s.snapshot();
  v1::Session m;
  m.set_name(s.name());
  *m.mutable_config() = s.config();
  m.set_iterations_ended(snap->iterations_ended);
  m.set_sequences(snap->sequences);
  m.set_contexts(static_cast<std::uint32_t>(snap->models->contexts.size()));
  m.set_current_context(snap->current_context);
  m.set_created_unix_ms(s.created_unix_ms());
  return m;
}

grpc::Status LearnerService::CreateSession(grpc::ServerContext* context,
                                           const v1::CreateSessionRequest* request,
                                           v1::Session* response) {
  if (!state_.ready) return NotReady();
  if (auto a = auth_.Allow(*context, Access::kAdmin, request->name(), "CreateSession"); !a.ok()) {
    return ToGrpc(a);
  }
  auto s = sessions_.Create(request->name(), request->config());
  if (!s.ok()) return ToGrpc(s.status());
  *response = SessionMessage(**s);
  return grpc::Status::OK;
}

grpc::Status LearnerService::Train(grpc::ServerContext* context, const v1::TrainRequest* request,
                                   v1::TrainResponse* response) {
  if (!state_.ready) return NotReady();
  auto caller = auth_.Identify(*context);
  if (!caller.ok()) return ToGrpc(caller.status());
  if (auto a = MayTrain(*caller, *request, "Train"); !a.ok()) return ToGrpc(a);
  if (auto r = sessions_.rates().Admit({context->peer(), caller->token_id}, request->session(),
                                       static_cast<std::size_t>(request->sequences_size()));
      !r.ok()) {
    return ToGrpc(r);
  }
  LowerForIngest();
  auto s = sessions_.Get(request->session());
  if (!s.ok()) return ToGrpc(s.status());
  auto r = (*s)->Train(*request, store_);
  if (!r.ok()) return ToGrpc(r.status());
  metrics_.AddSequences(r->accepted(), r->duplicates());
  *response = *std::move(r);
  return grpc::Status::OK;
}

grpc::ServerBidiReactor<v1::TrainRequest, v1::TrainResponse>* LearnerService::StreamTrain(
    grpc::CallbackServerContext* context) {
  if (!state_.ready) return streams_.Open(context, NotReadyStatus());
  return streams_.Open(context, auth_.Identify(*context));
}

grpc::ServerUnaryReactor* LearnerService::Classify(grpc::CallbackServerContext* context,
                                                   const v1::ClassifyRequest* request,
                                                   v1::ClassifyResponse* response) {
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = util::ThreadCpuSeconds();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  Principal caller;
  absl::Status allowed =
      auth_.Allow(*context, Access::kRead, request->session(), "Classify", &caller);
  if (allowed.ok()) allowed = sessions_.rates().Admit({context->peer(), caller.token_id}, "", 0);
  const grpc::Status status = allowed.ok() ? ClassifyImpl(*request, response) : ToGrpc(allowed);
  metrics_.ObserveClassify(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
      util::ThreadCpuSeconds() - cpu_start);
  reactor->Finish(status);
  return reactor;
}

grpc::Status LearnerService::ClassifyImpl(const v1::ClassifyRequest& request,
                                          v1::ClassifyResponse* response) {
  if (!state_.ready) return NotReady();
  auto s = sessions_.Get(request.session());
  if (!s.ok()) return ToGrpc(s.status());
  auto r =
      (*s)->Classify(request.sequence(),
                     request.has_context() ? std::optional<int>(request.context()) : std::nullopt,
                     request.choice());
  if (!r.ok()) return ToGrpc(r.status());
  *response = *std::move(r);
  return grpc::Status::OK;
}

}  // namespace oldex::server

// admin_service.h — oldex.v1.Admin over Sessions (proto/oldex/v1/admin.proto).  Every call is
// authorised first (auth.h): reads need a reader token or better, the rest an admin token.
#pragma once

#include "oldex/v1/admin.grpc.pb.h"
#include "server/chain/chain.h"
#include "server/chain/robots.h"
#include "server/security/auth.h"
#include "server/services/learner_service.h"

namespace oldex::server {

class AdminService final : public v1::Admin::Service {
 public:
  // `max_reply_bytes` is the server's largest reply (--max-message-bytes): an export larger
  // than that is refused with a message that says so, not gRPC's own.
  AdminService(Sessions& sessions, RobotRegistry& robots, Chains& chains, Auth& auth,
               const ServingState& state, std::size_t max_reply_bytes)
      : sessions_(sessions),
        robots_(robots),
        chains_(chains),
        auth_(auth),
        state_(state),
        max_reply_bytes_(max_reply_bytes) {}

  grpc::Status ListSessions(grpc::ServerContext*, const v1::ListSessionsRequest*,
                            v1::ListSessionsResponse* response) override;
  grpc::Status GetSession(grpc::ServerContext*, const v1::GetSessionRequest* request,
                          v1::Session* response) override;
  grpc::Status ListContexts(grpc::ServerContext*, const v1::ListContextsRequest* request,
                            v1::ListContextsResponse* response) override;
  grpc::Status GetTree(grpc::ServerContext*, const v1::GetTreeRequest* request,
                       v1::GetTreeResponse* response) override;
  grpc::Status DiffContexts(grpc::ServerContext*, const v1::DiffContextsRequest* request,
                            v1::DiffContextsResponse* response) override;
  // Streams the past events; with `follow`, then live ones until the client cancels, the
  // session is deleted or the server stops.
  grpc::Status WatchEvents(grpc::ServerContext* context, const v1::WatchEventsRequest* request,
                           grpc::ServerWriter<v1::SessionEvent>* writer) override;
  grpc::Status ExportSession(grpc::ServerContext*, const v1::ExportSessionRequest* request,
                             v1::SessionExport* response) override;
  grpc::Status ImportSession(grpc::ServerContext*, const v1::ImportSessionRequest* request,
                             v1::Session* response) override;
  grpc::Status DeleteSession(grpc::ServerContext*, const v1::DeleteSessionRequest* request,
                             v1::DeleteSessionResponse*) override;
  grpc::Status ListRobots(grpc::ServerContext*, const v1::ListRobotsRequest*,
                          v1::ListRobotsResponse* response) override;
  grpc::Status StartChain(grpc::ServerContext*, const v1::StartChainRequest* request,
                          v1::Chain* response) override;
  grpc::Status StopChain(grpc::ServerContext*, const v1::StopChainRequest* request,
                         v1::Chain* response) override;
  grpc::Status GetChain(grpc::ServerContext*, const v1::GetChainRequest* request,
                        v1::Chain* response) override;
  grpc::Status CreateToken(grpc::ServerContext*, const v1::CreateTokenRequest* request,
                           v1::CreateTokenResponse* response) override;
  grpc::Status ListTokens(grpc::ServerContext*, const v1::ListTokensRequest*,
                          v1::ListTokensResponse* response) override;
  grpc::Status RevokeToken(grpc::ServerContext*, const v1::RevokeTokenRequest* request,
                           v1::TokenInfo* response) override;

 private:
  Sessions& sessions_;
  RobotRegistry& robots_;
  Chains& chains_;
  Auth& auth_;
  const ServingState& state_;
  std::size_t max_reply_bytes_;
};

}  // namespace oldex::server

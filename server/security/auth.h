// auth.h — who is calling, and what they may do (docs/security.md).
//
// A token is "oldex_ID_SECRET": ID (16 hex digits) is public — it names the token in lists,
// revocations and logs — and SECRET (64 hex digits, 256 random bits) is known only to its
// holder; the store keeps the SHA-256 of SECRET.  Clients send "authorization: Bearer TOKEN".
//
// With auth required, a call without a valid token (missing, malformed, unknown, revoked) is
// UNAUTHENTICATED; a valid token used beyond its role is PERMISSION_DENIED.  Roles:
//   admin   everything;
//   reader  every read (sessions, contexts, trees, events, robots, chains) and Classify;
//   robot   on its enrolled sessions only: read, Classify, Train, and RobotLink.Connect as its
//           own robot id (sequences it trains carry that id).
// With auth not required, every caller is an anonymous admin (loopback development, demos).
//
// Tokens are cached in memory; Create and Revoke update the cache at once.  With a shared
// store (several servers), the cache is reloaded every `refresh`, so a revocation on one server
// holds on the others within that time.  No secret ever reaches a log: logs name token ids.
//
// Thread-safe.
#pragma once

#include <grpcpp/server_context.h>

#include <chrono>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <utility>

#include "absl/status/statusor.h"
#include "oldex/v1/admin.pb.h"
#include "server/store/store.h"

namespace oldex::server {

enum class Access { kRead, kWrite, kAdmin };

struct Principal {
  v1::TokenRole role = v1::TOKEN_ROLE_ADMIN;
  std::string token_id;  // empty: anonymous (auth not required)
  std::string robot;
  std::set<std::string> sessions;
  // "token 0123456789abcdef (reader)", or "anonymous".
  std::string Describe() const;
};

class Auth {
 public:
  Auth(Store& store, bool required,
       std::chrono::milliseconds refresh = std::chrono::milliseconds(5000));

  bool required() const { return required_; }
  // Load reads the tokens from the store.
  absl::Status Load();
  // Bootstrap: when auth is required and no unrevoked admin token exists, creates one and
  // writes it to `file` (mode 0600), so the first admin can create the others.  Returns the
  // new token's id, or "" when there was an admin token already.
  absl::StatusOr<std::string> Bootstrap(const std::string& file);

  // Identify: the caller of `ctx`; UNAUTHENTICATED when auth is required and the call has no
  // valid token.
  absl::StatusOr<Principal> Identify(const grpc::ServerContextBase& ctx);
  // Authorize: PERMISSION_DENIED unless `p` may do `access` on `session` ("" for calls about
  // no one session) — the message names the token, the method and what its role allows.
  static absl::Status Authorize(const Principal& p, Access access, const std::string& session,
                                const char* method);
  // Allow = Identify + Authorize (a refusal is logged); `caller`, when given, receives the
  // caller once identified (left as it is when auth is not required).
  absl::Status Allow(const grpc::ServerContextBase& ctx, Access access, const std::string& session,
                     const char* method, Principal* caller = nullptr);
  // MayReadServer: whether `token` (the whole "oldex_ID_SECRET") is a valid token that may read
  // what is about every session (admin and reader tokens): the metrics endpoint's check.
  bool MayReadServer(const std::string& token, const char* what);
  // AuthorizeRobot: a robot token acts only as its own robot.
  static absl::Status AuthorizeRobot(const Principal& p, const std::string& robot_id,
                                     const char* method);

  absl::StatusOr<v1::CreateTokenResponse> Create(const v1::CreateTokenRequest& request);
  absl::StatusOr<v1::ListTokensResponse> List();
  absl::StatusOr<v1::TokenInfo> Revoke(const std::string& id);

 private:
  absl::Status LoadLocked();
  absl::StatusOr<Principal> Verify(const std::string& token);
  // Mint: a new token for `request` (validated) and its text; not stored.
  static absl::StatusOr<std::pair<StoredToken, std::string>> Mint(
      const v1::CreateTokenRequest& request);

  Store& store_;
  const bool required_;
  const std::chrono::milliseconds refresh_;
  std::mutex mu_;
  std::map<std::string, StoredToken> tokens_;  // by id
  std::chrono::steady_clock::time_point loaded_{};
};

// TokenInfoOf: what the API shows of a stored token (never its hash).
v1::TokenInfo TokenInfoOf(const StoredToken& t);

}  // namespace oldex::server

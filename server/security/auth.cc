#include "server/security/auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/rand.h>

#include <algorithm>
#include <cstring>
#include <tuple>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/net/tls.h"
#include "common/util/clock.h"
#include "common/util/names.h"
#include "spdlog/spdlog.h"

namespace oldex::server {
namespace {

constexpr absl::string_view kPrefix = "oldex_";
constexpr std::size_t kIdBytes = 8, kSecretBytes = 32;

std::string Hex(const unsigned char* p, std::size_t n) {
  static const char* const kDigits = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < n; ++i) {
    out += kDigits[p[i] >> 4];
    out += kDigits[p[i] & 15];
  }
  return out;
}

absl::StatusOr<std::string> RandomHex(std::size_t bytes) {
  unsigned char buf[64];
  if (bytes > sizeof buf || RAND_bytes(buf, static_cast<int>(bytes)) != 1) {
    return absl::InternalError("the system's random generator failed");
  }
  return Hex(buf, bytes);
}

std::string Sha256Hex(absl::string_view text) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_Digest(text.data(), text.size(), digest, &n, EVP_sha256(), nullptr);
  return Hex(digest, n);
}

bool IsHex(absl::string_view s) {
  for (char c : s) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

const char* RoleName(v1::TokenRole r) {
  switch (r) {
    case v1::TOKEN_ROLE_ADMIN:
      return "admin";
    case v1::TOKEN_ROLE_ROBOT:
      return "robot";
    case v1::TOKEN_ROLE_READER:
      return "reader";
    default:
      return "unknown role";
  }
}

}  // namespace

std::string Principal::Describe() const {
  if (token_id.empty()) return "anonymous";
  return absl::StrCat("token ", token_id, " (", RoleName(role),
                      role == v1::TOKEN_ROLE_ROBOT ? " " + robot : std::string(), ")");
}

v1::TokenInfo TokenInfoOf(const StoredToken& t) {
  v1::TokenInfo m;
  m.set_id(t.id);
  m.set_role(static_cast<v1::TokenRole>(t.role));
  m.set_robot(t.robot);
  for (const auto& s : t.sessions) m.add_sessions(s);
  m.set_description(t.description);
  m.set_created_unix_ms(t.created_unix_ms);
  m.set_revoked_unix_ms(t.revoked_unix_ms);
  return m;
}

Auth::Auth(Store& store, bool required, std::chrono::milliseconds refresh)
    : store_(store), required_(required), refresh_(refresh) {}

absl::Status Auth::Load() {
  std::lock_guard lock(mu_);
  return LoadLocked();
}

absl::Status Auth::LoadLocked() {
  auto all = store_.ListTokens();
  if (!all.ok()) return all.status();
  tokens_.clear();
  for (auto& t : *all) tokens_[t.id] = std::move(t);
  loaded_ = std::chrono::steady_clock::now();
  return absl::OkStatus();
}

absl::StatusOr<std::string> Auth::Bootstrap(const std::string& file) {
  std::lock_guard lock(mu_);
  if (!required_) return std::string();
  for (const auto& [id, t] : tokens_) {
    if (t.role == v1::TOKEN_ROLE_ADMIN && t.revoked_unix_ms == 0) return std::string();
  }
  v1::CreateTokenRequest request;
  request.set_role(v1::TOKEN_ROLE_ADMIN);
  request.set_description("first admin, written to " + file.substr(0, 150));
  auto minted = Mint(request);
  if (!minted.ok()) return minted.status();
  auto& [t, token] = *minted;
  // The file is written before the token is stored: a stored admin token that no one can read
  // would stop the next start from making another.
  if (auto s = net::WriteSecretFile(file, token + "\n"); !s.ok()) {
    return absl::UnavailableError(
        absl::StrCat("cannot write the first admin token: ", s.message()));
  }
  if (auto s = store_.SaveToken(t); !s.ok()) return s;
  tokens_[t.id] = t;
  return t.id;
}

absl::StatusOr<Principal> Auth::Verify(const std::string& token) {
  // oldex_<16 hex>_<64 hex>
  const std::size_t id_len = 2 * kIdBytes, secret_len = 2 * kSecretBytes;
  const absl::string_view t(token);
  if (t.size() != kPrefix.size() + id_len + 1 + secret_len || !absl::StartsWith(t, kPrefix) ||
      t[kPrefix.size() + id_len] != '_' || !IsHex(t.substr(kPrefix.size(), id_len)) ||
      !IsHex(t.substr(kPrefix.size() + id_len + 1))) {
    return absl::UnauthenticatedError("the token is malformed (expected oldex_ID_SECRET)");
  }
  const std::string id(t.substr(kPrefix.size(), id_len));
  const std::string hash = Sha256Hex(t.substr(kPrefix.size() + id_len + 1));
  std::lock_guard lock(mu_);
  const auto age = std::chrono::steady_clock::now() - loaded_;
  if (store_.shared() && (age > refresh_ || (!tokens_.count(id) && age > refresh_ / 10))) {
    if (auto s = LoadLocked(); !s.ok()) {
      spdlog::warn("tokens not reloaded (the cached ones hold): {}", s.ToString());
    }
  }
  auto it = tokens_.find(id);
  if (it == tokens_.end() || it->second.hash.size() != hash.size() ||
      CRYPTO_memcmp(it->second.hash.data(), hash.data(), hash.size()) != 0) {
    return absl::UnauthenticatedError(absl::StrCat("token ", id, " is not known here"));
  }
  if (it->second.revoked_unix_ms != 0) {
    return absl::UnauthenticatedError(absl::StrCat("token ", id, " has been revoked"));
  }
  Principal p;
  p.role = static_cast<v1::TokenRole>(it->second.role);
  p.token_id = id;
  p.robot = it->second.robot;
  p.sessions.insert(it->second.sessions.begin(), it->second.sessions.end());
  return p;
}

absl::StatusOr<Principal> Auth::Identify(const grpc::ServerContextBase& ctx) {
  if (!required_) return Principal{};
  const auto& md = ctx.client_metadata();
  const auto it = md.find("authorization");
  if (it == md.end()) {
    return absl::UnauthenticatedError(
        "this server requires a token: send \"authorization: Bearer TOKEN\" (oldexctl and "
        "robotd: --token-file or OLDEX_TOKEN)");
  }
  const absl::string_view value(it->second.data(), it->second.size());
  if (!absl::StartsWith(value, "Bearer ")) {
    return absl::UnauthenticatedError("the authorization metadata is not \"Bearer TOKEN\"");
  }
  return Verify(std::string(value.substr(7)));
}

bool Auth::MayReadServer(const std::string& token, const char* what) {
  auto p = Verify(token);
  absl::Status s = p.ok() ? Authorize(*p, Access::kRead, "", what) : p.status();
  if (!s.ok()) spdlog::warn("{} refused: {}", what, std::string(s.message()));
  return s.ok();
}

absl::Status Auth::Authorize(const Principal& p, Access access, const std::string& session,
                             const char* method) {
  switch (p.role) {
    case v1::TOKEN_ROLE_ADMIN:
      return absl::OkStatus();
    case v1::TOKEN_ROLE_READER:
      if (access == Access::kRead) return absl::OkStatus();
      return absl::PermissionDeniedError(absl::StrCat(p.Describe(), " may not call ", method,
                                                      ": reader tokens only read and classify"));
    case v1::TOKEN_ROLE_ROBOT:
      if (access == Access::kAdmin) {
        return absl::PermissionDeniedError(
            absl::StrCat(p.Describe(), " may not call ", method, ": it needs an admin token"));
      }
      if (session.empty() || !p.sessions.count(session)) {
        return absl::PermissionDeniedError(
            absl::StrCat(p.Describe(), " may not call ", method,
                         session.empty() ? std::string(" (about every session)")
                                         : absl::StrCat(" on session '", session, "'"),
                         ": it is enrolled in ", absl::StrJoin(p.sessions, ", ")));
      }
      return absl::OkStatus();
    default:
      return absl::PermissionDeniedError(absl::StrCat(p.Describe(), " has no role"));
  }
}

absl::Status Auth::AuthorizeRobot(const Principal& p, const std::string& robot_id,
                                  const char* method) {
  if (p.role != v1::TOKEN_ROLE_ROBOT || robot_id == p.robot) return absl::OkStatus();
  return absl::PermissionDeniedError(
      absl::StrCat(p.Describe(), " may not call ", method, " as robot '", robot_id, "'"));
}

absl::Status Auth::Allow(const grpc::ServerContextBase& ctx, Access access,
                         const std::string& session, const char* method, Principal* caller) {
  if (!required_) return absl::OkStatus();
  auto p = Identify(ctx);
  if (!p.ok()) return p.status();
  if (caller != nullptr) *caller = *p;
  return Authorize(*p, access, session, method);
}

absl::StatusOr<v1::CreateTokenResponse> Auth::Create(const v1::CreateTokenRequest& r) {
  std::lock_guard lock(mu_);
  auto minted = Mint(r);
  if (!minted.ok()) return minted.status();
  const auto& [t, token] = *minted;
  if (auto s = store_.SaveToken(t); !s.ok()) return s;
  tokens_[t.id] = t;
  v1::CreateTokenResponse out;
  *out.mutable_info() = TokenInfoOf(t);
  out.set_token(token);
  spdlog::info("token {} created ({})", t.id, RoleName(r.role()));
  return out;
}

absl::StatusOr<std::pair<StoredToken, std::string>> Auth::Mint(const v1::CreateTokenRequest& r) {
  StoredToken t;
  t.role = r.role();
  switch (r.role()) {
    case v1::TOKEN_ROLE_ADMIN:
    case v1::TOKEN_ROLE_READER:
      if (!r.robot().empty() || r.sessions_size() > 0) {
        return absl::InvalidArgumentError(
            "robot and sessions belong to robot tokens; admin and reader tokens cover every "
            "session");
      }
      break;
    case v1::TOKEN_ROLE_ROBOT:
      if (auto s = util::ValidateName("robot", r.robot()); !s.ok()) return s;
      if (r.sessions_size() == 0) {
        return absl::InvalidArgumentError("a robot token needs the sessions it may write to");
      }
      for (const auto& s : r.sessions()) {
        if (auto v = util::ValidateName("session", s); !v.ok()) return v;
        t.sessions.push_back(s);
      }
      t.robot = r.robot();
      break;
    default:
      return absl::InvalidArgumentError("role must be admin, robot or reader");
  }
  if (r.description().size() > 200) {
    return absl::InvalidArgumentError("description is longer than 200 bytes");
  }
  auto id = RandomHex(kIdBytes);
  auto secret = RandomHex(kSecretBytes);
  if (!id.ok()) return id.status();
  if (!secret.ok()) return secret.status();
  t.id = *id;
  t.hash = Sha256Hex(*secret);
  t.description = r.description();
  t.created_unix_ms = util::NowUnixMs();
  return std::pair{t, absl::StrCat(kPrefix, t.id, "_", *secret)};
}

absl::StatusOr<v1::ListTokensResponse> Auth::List() {
  std::lock_guard lock(mu_);
  if (store_.shared()) {
    if (auto s = LoadLocked(); !s.ok()) return s;
  }
  v1::ListTokensResponse out;
  std::vector<const StoredToken*> by_creation;
  for (const auto& [id, t] : tokens_) by_creation.push_back(&t);
  std::sort(by_creation.begin(), by_creation.end(), [](const auto* a, const auto* b) {
    return std::tie(a->created_unix_ms, a->id) < std::tie(b->created_unix_ms, b->id);
  });
  for (const auto* t : by_creation) *out.add_tokens() = TokenInfoOf(*t);
  return out;
}

absl::StatusOr<v1::TokenInfo> Auth::Revoke(const std::string& id) {
  std::lock_guard lock(mu_);
  if (auto s = store_.RevokeToken(id, util::NowUnixMs()); !s.ok()) return s;
  if (auto s = LoadLocked(); !s.ok()) return s;
  spdlog::info("token {} revoked", id);
  return TokenInfoOf(tokens_.at(id));
}

}  // namespace oldex::server

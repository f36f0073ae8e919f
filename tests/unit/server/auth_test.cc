// Auth (server/security/auth.h) on a real SQLite store: what each role may do, tokens minted with
// their secrets hashed, the first admin token written once, revocation.
#include "server/security/auth.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include "server/store/sqlite_store.h"
#include "tests/testing/scratch_dir.h"

namespace oldex::server {
namespace {

using AuthTest = oldex::testing::ScratchDir;

Principal Of(v1::TokenRole role, std::string robot = "", std::set<std::string> sessions = {}) {
  Principal p;
  p.role = role;
  p.token_id = "0123456789abcdef";
  p.robot = std::move(robot);
  p.sessions = std::move(sessions);
  return p;
}

TEST(Authorize, EachRoleMayDoWhatTheTableSaysAndNoMore) {
  const Principal admin = Of(v1::TOKEN_ROLE_ADMIN), reader = Of(v1::TOKEN_ROLE_READER),
                  robot = Of(v1::TOKEN_ROLE_ROBOT, "r1", {"s"});
  struct Case {
    const Principal& who;
    Access access;
    std::string session;
    bool allowed;
  };
  const Case cases[] = {
      {admin, Access::kAdmin, "", true},    {admin, Access::kWrite, "x", true},
      {reader, Access::kRead, "", true},    {reader, Access::kRead, "x", true},
      {reader, Access::kWrite, "x", false}, {reader, Access::kAdmin, "", false},
      {robot, Access::kRead, "s", true},    {robot, Access::kWrite, "s", true},
      {robot, Access::kRead, "x", false},   {robot, Access::kWrite, "x", false},
      {robot, Access::kRead, "", false},    {robot, Access::kAdmin, "s", false},
  };
  for (const Case& c : cases) {
    const absl::Status s = Auth::Authorize(c.who, c.access, c.session, "M");
    EXPECT_EQ(s.ok(), c.allowed) << c.who.Describe() << " " << static_cast<int>(c.access) << " "
                                 << c.session << ": " << s;
    if (!c.allowed) {
      EXPECT_EQ(s.code(), absl::StatusCode::kPermissionDenied);
      EXPECT_NE(s.message().find("token 0123456789abcdef"), absl::string_view::npos) << s;
    }
  }
  EXPECT_TRUE(Auth::AuthorizeRobot(robot, "r1", "M").ok());
  EXPECT_EQ(Auth::AuthorizeRobot(robot, "r2", "M").code(), absl::StatusCode::kPermissionDenied);
  EXPECT_TRUE(Auth::AuthorizeRobot(admin, "r2", "M").ok());
}

TEST_F(AuthTest, TokensAreMintedHashedAndRevoked) {
  auto store = SqliteStore::Open((dir_ / "oldex.db").string());
  ASSERT_TRUE(store.ok());
  Auth auth(**store, true);
  ASSERT_TRUE(auth.Load().ok());
  v1::CreateTokenRequest req;
  req.set_role(v1::TOKEN_ROLE_ROBOT);
  req.set_robot("r1");
  req.add_sessions("s");
  auto made = auth.Create(req);
  ASSERT_TRUE(made.ok()) << made.status();
  const std::string& token = made->token();
  ASSERT_EQ(token.size(), 6 + 16 + 1 + 64u);
  EXPECT_EQ(token.substr(0, 6), "oldex_");
  EXPECT_EQ(token.substr(6, 16), made->info().id());
  auto stored = (*store)->ListTokens();
  ASSERT_TRUE(stored.ok());
  ASSERT_EQ(stored->size(), 1u);
  EXPECT_EQ((*stored)[0].hash.size(), 64u);  // SHA-256, hex
  EXPECT_EQ(token.find((*stored)[0].hash), std::string::npos);
  EXPECT_NE((*stored)[0].hash, token.substr(23));
  // Another Auth on the same file loads the token, and after a Load its revocation.  (A SQLite
  // store has one server; the reload of a shared store is tested across two servers on one
  // PostgreSQL in tests/integration/replicas_test.cc.)
  Auth other(**store, true);
  ASSERT_TRUE(other.Load().ok());
  ASSERT_EQ(other.List()->tokens_size(), 1);
  EXPECT_EQ(other.List()->tokens(0).revoked_unix_ms(), 0);
  auto revoked = auth.Revoke(made->info().id());
  ASSERT_TRUE(revoked.ok());
  EXPECT_GT(revoked->revoked_unix_ms(), 0);
  EXPECT_EQ(auth.List()->tokens(0).revoked_unix_ms(), revoked->revoked_unix_ms());
  ASSERT_TRUE(other.Load().ok());
  EXPECT_EQ(other.List()->tokens(0).revoked_unix_ms(), revoked->revoked_unix_ms());
  EXPECT_EQ(auth.Revoke("ffffffffffffffff").status().code(), absl::StatusCode::kNotFound);
  // Bad requests.
  for (auto bad : {v1::TOKEN_ROLE_UNSPECIFIED, v1::TOKEN_ROLE_ROBOT}) {
    v1::CreateTokenRequest r;
    r.set_role(bad);
    EXPECT_EQ(auth.Create(r).status().code(), absl::StatusCode::kInvalidArgument);
  }
  v1::CreateTokenRequest reader_with_robot;
  reader_with_robot.set_role(v1::TOKEN_ROLE_READER);
  reader_with_robot.set_robot("r1");
  EXPECT_EQ(auth.Create(reader_with_robot).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(AuthTest, TheFirstAdminTokenIsWrittenOnceOwnerOnly) {
  auto store = SqliteStore::Open((dir_ / "oldex.db").string());
  ASSERT_TRUE(store.ok());
  const std::string file = (dir_ / "admin.token").string();
  {
    Auth off(**store, false);
    ASSERT_TRUE(off.Load().ok());
    EXPECT_EQ(*off.Bootstrap(file), "");  // auth not required: nothing to bootstrap
    EXPECT_FALSE(std::filesystem::exists(file));
  }
  Auth auth(**store, true);
  ASSERT_TRUE(auth.Load().ok());
  auto first = auth.Bootstrap(file);
  ASSERT_TRUE(first.ok()) << first.status();
  ASSERT_EQ(first->size(), 16u);
  struct stat st {};
  ASSERT_EQ(stat(file.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_EQ(testing::ReadFile(file).substr(6, 16), *first);
  EXPECT_EQ(*auth.Bootstrap(file), "");  // there is an admin token now
  // Revoking it makes the next start write a new one; a file that cannot be written stores none.
  ASSERT_TRUE(auth.Revoke(*first).ok());
  EXPECT_EQ(auth.Bootstrap((dir_ / "no" / "such" / "dir").string()).status().code(),
            absl::StatusCode::kUnavailable);
  EXPECT_EQ(auth.List()->tokens_size(), 1);
  EXPECT_EQ(auth.Bootstrap(file)->size(), 16u);
}

}  // namespace
}  // namespace oldex::server

// Transport security and tokens against the real oldex-server (docs/security.md): TLS and mutual
// TLS with certificates made by deploy/tls/make-certs.sh, each kind of certificate mistake
// reported as what it is, plaintext kept on loopback; tokens: UNAUTHENTICATED without a valid
// one, PERMISSION_DENIED beyond its role, robots confined to their own id and sessions, secrets
// stored hashed and never logged, revocation at once.  oldexctl, robotd's link and the Python
// client are the clients.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>

#include "common/api/sequence_proto.h"
#include "common/experiments/simulator.h"
#include "common/net/channel.h"
#include "common/net/tls.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"
#include "robotd/link/link_client.h"
#include "tests/testing/channel.h"
#include "tests/testing/free_port.h"
#include "tests/testing/run_command.h"
#include "tests/testing/server_process.h"
#include "tests/testing/wait.h"

namespace oldex {
namespace {

namespace fs = std::filesystem;
using testing::ChildProcess;
using testing::RunCommand;
using testing::ServerProcess;

class Security : public testing::ScratchDir {
 protected:
  static void SetUpTestSuite() {
    certs_ =
        new fs::path(fs::temp_directory_path() / ("oldex_certs_" + std::to_string(::getpid())));
    const auto r = RunCommand(std::string(MAKE_CERTS) + " " + certs_->string() +
                              " --test-extras localhost 127.0.0.1 2>&1");
    ASSERT_EQ(r.exit_code, 0) << r.out;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*certs_);
    delete certs_;
  }
  static std::string Cert(const std::string& name) { return (*certs_ / name).string(); }

  std::unique_ptr<ServerProcess> Start(std::vector<std::string> args) {
    args.insert(args.begin(), {"--data-dir", (dir_ / "var").string()});
    return std::make_unique<ServerProcess>(OLDEX_SERVER, args);
  }
  // Runs oldexctl with `args` against `server`; stdout and stderr together.
  testing::CommandResult Ctl(const std::string& server, const std::string& args) {
    return RunCommand(std::string(OLDEXCTL) + " " + args + " --server " + server + " 2>&1");
  }
  std::string Tls() const {
    return " --tls-ca " + Cert("ca.pem") + " --tls-cert " + Cert("client.pem") + " --tls-key " +
           Cert("client.key");
  }
  // The result of a server that exits at start: its exit code and log.
  std::pair<int, std::string> FailedStart(const std::vector<std::string>& args) {
    auto s = Start(args);
    EXPECT_FALSE(s->started());
    const std::string log = s->log();
    return {s->Stop(), log};
  }

  static fs::path* certs_;
};
fs::path* Security::certs_ = nullptr;

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST_F(Security, PlaintextOnlyOnLoopbackUnlessAllowed) {
  const std::string any = "0.0.0.0:" + std::to_string(testing::FreePort());
  auto refused = std::make_unique<ServerProcess>(
      OLDEX_SERVER, std::vector<std::string>{"--data-dir", (dir_ / "var").string()},
      std::chrono::seconds(10), any);
  EXPECT_FALSE(refused->started());
  const std::string log = refused->log();
  EXPECT_EQ(refused->Stop(), 2);
  EXPECT_TRUE(Has(log, "refusing to serve plaintext on " + any)) << log;
  EXPECT_FALSE(fs::exists(dir_ / "var" / "oldex.db")) << "nothing opened before the refusal";

  ServerProcess allowed(OLDEX_SERVER, {"--data-dir", (dir_ / "var").string(), "--allow-insecure"},
                        std::chrono::seconds(30), any);
  ASSERT_TRUE(allowed.started()) << allowed.log();
  EXPECT_EQ(allowed.Stop(), 0);
}

TEST_F(Security, BadServerCertificatesStopTheServerNamingTheFile) {
  auto [code, log] =
      FailedStart({"--tls-cert", Cert("expired.pem"), "--tls-key", Cert("expired.key")});
  EXPECT_EQ(code, 2);
  EXPECT_TRUE(
      Has(log, "server certificate " + Cert("expired.pem") + " expired on 2020-02-01 00:00:00 UTC"))
      << log;
  std::tie(code, log) =
      FailedStart({"--tls-cert", Cert("server.pem"), "--tls-key", Cert("client.key")});
  EXPECT_EQ(code, 2);
  EXPECT_TRUE(Has(log, "private key " + Cert("client.key") + " is not the key of certificate"))
      << log;
  std::tie(code, log) = FailedStart({"--tls-cert", Cert("server.pem"), "--tls-key",
                                     Cert("server.key"), "--tls-client-ca", Cert("server.key")});
  EXPECT_EQ(code, 2);
  EXPECT_TRUE(Has(log, "holds no PEM certificate")) << log;
  std::tie(code, log) = FailedStart({"--tls-cert", Cert("server.pem")});
  EXPECT_EQ(code, 2);
  EXPECT_TRUE(Has(log, "both --tls-cert and --tls-key")) << log;
}

TEST_F(Security, TlsClientsTrustOnlyTheirCaAndSayWhyNot) {
  auto server = Start({"--tls-cert", Cert("server.pem"), "--tls-key", Cert("server.key")});
  ASSERT_TRUE(server->started()) << server->log();
  const std::string at = server->address();
  auto ok = Ctl(at, "create s --tls-ca " + Cert("ca.pem"));
  EXPECT_EQ(ok.exit_code, 0) << ok.out;
  auto plain = Ctl(at, "sessions");
  EXPECT_EQ(plain.exit_code, 3) << plain.out;
  EXPECT_TRUE(Has(plain.out, at + " requires TLS: give --tls-ca")) << plain.out;
  auto other = Ctl(at, "sessions --tls-ca " + Cert("other-ca.pem"));
  EXPECT_EQ(other.exit_code, 3) << other.out;
  EXPECT_TRUE(Has(other.out, "is not trusted by " + Cert("other-ca.pem"))) << other.out;
  // The same CA through the environment, and a name the certificate does not carry.
  auto env = RunCommand("OLDEX_TLS_CA=" + Cert("ca.pem") + " " + OLDEXCTL +
                        " sessions --server localhost:" + at.substr(at.rfind(':') + 1) + " 2>&1");
  EXPECT_EQ(env.exit_code, 0) << env.out;
  EXPECT_TRUE(Has(env.out, "s ")) << env.out;
  auto named = Ctl(at, "sessions --tls-ca " + Cert("ca.pem") + " --tls-server-name elsewhere");
  EXPECT_EQ(named.exit_code, 3) << named.out;
  EXPECT_TRUE(Has(named.out, "it does not name elsewhere")) << named.out;
  // A client certificate that has expired is refused before anything is sent.
  auto expired = Ctl(at, "sessions --tls-ca " + Cert("ca.pem") + " --tls-cert " +
                             Cert("expired.pem") + " --tls-key " + Cert("expired.key"));
  EXPECT_EQ(expired.exit_code, 2) << expired.out;
  EXPECT_TRUE(Has(expired.out, "client certificate " + Cert("expired.pem") + " expired on"))
      << expired.out;
}

TEST_F(Security, ExpiredAndMisnamedServerCertificatesAreNamedByTheClient) {
  // oldex-server refuses such certificates, so a plain TLS server presents them here.
  for (const auto& [cert, expect] :
       {std::pair{std::string("expired"), std::string("certificate has expired")},
        std::pair{std::string("wrong-name"), std::string("it does not name 127.0.0.1")}}) {
    const int port = testing::FreePort();
    ChildProcess tls(
        {"/usr/bin/openssl", "s_server", "-accept", "127.0.0.1:" + std::to_string(port), "-cert",
         Cert(cert + ".pem"), "-key", Cert(cert + ".key"), "-quiet", "-alpn", "h2"},
        "", std::chrono::seconds(0));
    ASSERT_TRUE(
        testing::WaitUntil([&] { return testing::Listening(port); }, std::chrono::seconds(10)))
        << "openssl s_server did not listen on " << port << " within 10 s: " << tls.log();
    const absl::Status probe = net::ProbeTls("127.0.0.1:" + std::to_string(port), Cert("ca.pem"),
                                             "", "", "", std::chrono::milliseconds(3000));
    EXPECT_EQ(probe.code(), absl::StatusCode::kUnavailable) << probe;
    EXPECT_TRUE(Has(std::string(probe.message()), expect)) << probe;
    auto r =
        Ctl("127.0.0.1:" + std::to_string(port), "sessions --timeout 3 --tls-ca " + Cert("ca.pem"));
    EXPECT_EQ(r.exit_code, 3) << r.out;
    EXPECT_TRUE(Has(r.out, expect)) << r.out;
  }
}

TEST_F(Security, MutualTlsRequiresAClientCertificateFromItsCa) {
  auto server = Start({"--tls-cert", Cert("server.pem"), "--tls-key", Cert("server.key"),
                       "--tls-client-ca", Cert("ca.pem")});
  ASSERT_TRUE(server->started()) << server->log();
  EXPECT_TRUE(Has(server->log(), "serving mutual TLS")) << server->log();
  const std::string at = server->address();
  auto ok = Ctl(at, "create s" + Tls());
  EXPECT_EQ(ok.exit_code, 0) << ok.out;
  auto none = Ctl(at, "sessions --tls-ca " + Cert("ca.pem"));
  EXPECT_EQ(none.exit_code, 3) << none.out;
  EXPECT_TRUE(Has(none.out, "it requires a client certificate")) << none.out;
  auto foreign = Ctl(at, "sessions --tls-ca " + Cert("ca.pem") + " --tls-cert " +
                             Cert("untrusted.pem") + " --tls-key " + Cert("untrusted.key"));
  EXPECT_EQ(foreign.exit_code, 3) << foreign.out;
  EXPECT_TRUE(Has(foreign.out, "refused this client")) << foreign.out;
  auto half = Ctl(at, "sessions --tls-ca " + Cert("ca.pem") + " --tls-cert " + Cert("client.pem"));
  EXPECT_EQ(half.exit_code, 2) << half.out;
  EXPECT_TRUE(Has(half.out, "both --tls-cert and --tls-key")) << half.out;
}

TEST_F(Security, TokensAreNotSentInPlaintextToAnotherHost) {
  Write("t", "oldex_0123456789abcdef_" + std::string(64, 'a'));
  auto r = Ctl("192.0.2.1:50051", "sessions --timeout 1 --token-file " + (dir_ / "t").string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(Has(r.out, "refusing to send a token in plaintext to 192.0.2.1:50051")) << r.out;
}

// Auth: a server with --auth over mutual TLS, and direct gRPC calls to see the exact codes.
class Tokens : public Security {
 protected:
  void SetUp() override {
    Security::SetUp();
    std::vector<std::string> flags = {
        "--tls-cert",      Cert("server.pem"), "--tls-key", Cert("server.key"),
        "--tls-client-ca", Cert("ca.pem"),     "--auth"};
    for (const std::string& f : ServerFlags()) flags.push_back(f);
    server_ = Start(flags);
    ASSERT_TRUE(server_->started()) << server_->log();
    admin_token_ = testing::ReadFile(dir_ / "var" / "admin.token");
    while (!admin_token_.empty() && admin_token_.back() == '\n') admin_token_.pop_back();
    ASSERT_EQ(admin_token_.size(), 6 + 16 + 1 + 64u);
  }
  // ServerFlags: what a suite adds to the server's flags.
  virtual std::vector<std::string> ServerFlags() const { return {}; }
  net::ClientSecurity As(const std::string& token) const {
    net::ClientSecurity s;
    s.ca_file = Cert("ca.pem");
    s.cert_file = Cert("client.pem");
    s.key_file = Cert("client.key");
    s.token = token;
    return s;
  }
  std::shared_ptr<grpc::Channel> Channel(const std::string& token) {
    auto c = net::OpenChannel(server_->address(), As(token));
    EXPECT_TRUE(c.ok()) << c.status();
    return *c;
  }
  v1::CreateTokenResponse MakeToken(v1::TokenRole role, const std::string& robot = "",
                                    std::vector<std::string> sessions = {}) {
    grpc::ClientContext ctx;
    testing::WithCallDeadline(ctx);
    v1::CreateTokenRequest req;
    req.set_role(role);
    req.set_robot(robot);
    for (auto& s : sessions) req.add_sessions(s);
    v1::CreateTokenResponse r;
    const grpc::Status st = v1::Admin::NewStub(Channel(admin_token_))->CreateToken(&ctx, req, &r);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return r;
  }
  grpc::Status CreateSession(const std::string& token, const std::string& name) {
    grpc::ClientContext ctx;
    testing::WithCallDeadline(ctx);
    v1::CreateSessionRequest req;
    req.set_name(name);
    v1::Session s;
    return v1::Learner::NewStub(Channel(token))->CreateSession(&ctx, req, &s);
  }
  grpc::Status GetSession(const std::string& token, const std::string& name) {
    grpc::ClientContext ctx;
    testing::WithCallDeadline(ctx);
    v1::GetSessionRequest req;
    req.set_session(name);
    v1::Session s;
    return v1::Admin::NewStub(Channel(token))->GetSession(&ctx, req, &s);
  }
  grpc::Status Train(const std::string& token, const std::string& session,
                     const std::string& robot) {
    grpc::ClientContext ctx;
    testing::WithCallDeadline(ctx);
    v1::TrainRequest req;
    req.set_session(session);
    v1::JointSequence* s = req.add_sequences();
    *s = api::ToProto(experiments::Simulate({.seed = 1}).front().sequence);
    s->set_robot_id(robot);
    s->set_sequence_id(1);
    v1::TrainResponse r;
    return v1::Learner::NewStub(Channel(token))->Train(&ctx, req, &r);
  }
  std::unique_ptr<ServerProcess> server_;
  std::string admin_token_;
};

TEST_F(Tokens, FirstAdminTokenIsWrittenOwnerOnlyAndNotRepeated) {
  struct stat st {};
  ASSERT_EQ(stat((dir_ / "var" / "admin.token").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_TRUE(CreateSession(admin_token_, "s").ok());
  EXPECT_EQ(server_->Stop(), 0);
  fs::remove(dir_ / "var" / "admin.token");
  server_ = Start({"--tls-cert", Cert("server.pem"), "--tls-key", Cert("server.key"), "--auth"});
  ASSERT_TRUE(server_->started()) << server_->log();
  EXPECT_FALSE(fs::exists(dir_ / "var" / "admin.token")) << "an admin token exists already";
  EXPECT_TRUE(GetSession(admin_token_, "s").ok()) << "tokens are stored";
}

TEST_F(Tokens, MissingUnknownMalformedAndRevokedTokensAreUnauthenticated) {
  ASSERT_TRUE(CreateSession(admin_token_, "s").ok());
  EXPECT_EQ(GetSession("", "s").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(GetSession("not-a-token", "s").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  std::string forged = admin_token_;
  forged.back() = forged.back() == '0' ? '1' : '0';  // right id, wrong secret
  const grpc::Status f = GetSession(forged, "s");
  EXPECT_EQ(f.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(Has(f.error_message(), "is not known here")) << f.error_message();
  const auto reader = MakeToken(v1::TOKEN_ROLE_READER);
  EXPECT_TRUE(GetSession(reader.token(), "s").ok());
  auto r = Ctl(server_->address(), "token revoke " + reader.info().id() + Tls() + " --token-file " +
                                       (dir_ / "var" / "admin.token").string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  const grpc::Status revoked = GetSession(reader.token(), "s");
  EXPECT_EQ(revoked.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(Has(revoked.error_message(), "has been revoked")) << revoked.error_message();
}

TEST_F(Tokens, RolesGetPermissionDeniedBeyondWhatTheyMayDo) {
  ASSERT_TRUE(CreateSession(admin_token_, "s").ok());
  ASSERT_TRUE(CreateSession(admin_token_, "other").ok());
  const auto reader = MakeToken(v1::TOKEN_ROLE_READER);
  const auto robot = MakeToken(v1::TOKEN_ROLE_ROBOT, "r1", {"s"});
  // Reader: reads, never writes or administers.
  EXPECT_TRUE(GetSession(reader.token(), "other").ok());
  EXPECT_EQ(Train(reader.token(), "s", "r1").error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(CreateSession(reader.token(), "x").error_code(), grpc::StatusCode::PERMISSION_DENIED);
  // Robot: its own id on its own sessions.
  EXPECT_TRUE(Train(robot.token(), "s", "r1").ok());
  EXPECT_TRUE(GetSession(robot.token(), "s").ok());
  const grpc::Status as_other = Train(robot.token(), "s", "r2");
  EXPECT_EQ(as_other.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_TRUE(Has(as_other.error_message(), "as robot 'r2'")) << as_other.error_message();
  const grpc::Status elsewhere = Train(robot.token(), "other", "r1");
  EXPECT_EQ(elsewhere.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_TRUE(Has(elsewhere.error_message(), "on session 'other'")) << elsewhere.error_message();
  EXPECT_EQ(GetSession(robot.token(), "other").error_code(), grpc::StatusCode::PERMISSION_DENIED);
  {
    grpc::ClientContext ctx;
    testing::WithCallDeadline(ctx);
    v1::ListTokensResponse r;
    EXPECT_EQ(v1::Admin::NewStub(Channel(robot.token()))
                  ->ListTokens(&ctx, v1::ListTokensRequest(), &r)
                  .error_code(),
              grpc::StatusCode::PERMISSION_DENIED);
  }
  // Nothing refused was stored: one sequence, the robot's.
  grpc::ClientContext ctx;
  testing::WithCallDeadline(ctx);
  v1::GetSessionRequest req;
  req.set_session("s");
  v1::Session s;
  ASSERT_TRUE(v1::Admin::NewStub(Channel(admin_token_))->GetSession(&ctx, req, &s).ok());
  EXPECT_EQ(s.sequences(), 1u);
  // Bad token requests are INVALID_ARGUMENT.
  grpc::ClientContext bad_ctx;
  testing::WithCallDeadline(bad_ctx);
  v1::CreateTokenRequest bad;
  bad.set_role(v1::TOKEN_ROLE_ROBOT);
  bad.set_robot("r1");
  v1::CreateTokenResponse out;
  EXPECT_EQ(
      v1::Admin::NewStub(Channel(admin_token_))->CreateToken(&bad_ctx, bad, &out).error_code(),
      grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(Tokens, ARobotLinkConnectsOnlyAsItsOwnRobot) {
  ASSERT_TRUE(CreateSession(admin_token_, "s").ok());
  const auto robot = MakeToken(v1::TOKEN_ROLE_ROBOT, "r1", {"s"});
  auto link = [&](const std::string& id) {
    robotd::LinkOptions o;
    o.server = server_->address();
    o.security = As(robot.token());
    o.hello.set_robot_id(id);
    o.hello.set_session("s");
    o.initial_backoff = std::chrono::milliseconds(50);
    return std::make_unique<robotd::LinkClient>(
        o, [](const v1::ServerCommand&) { return v1::CommandDone(); });
  };
  auto own = link("r1");
  own->Start();
  EXPECT_TRUE(own->WaitConnected(std::chrono::seconds(10)));
  auto ticket = own->Send(api::ToProto(experiments::Simulate({.seed = 2}).front().sequence));
  ASSERT_TRUE(ticket.ok());
  EXPECT_TRUE(own->WaitAcked(*ticket, std::chrono::seconds(10)).ok());
  auto impostor = link("r2");
  impostor->Start();
  EXPECT_FALSE(impostor->WaitConnected(std::chrono::seconds(2)));
  EXPECT_TRUE(Has(server_->log(), "may not call RobotLink.Connect as robot 'r2'"))
      << server_->log();
}

// A client retrying with a bad token gets one log line per kind (method and code), a stream's
// refusal too, and never a second line for the same call (server/services/refusal_log.h).
TEST_F(Tokens, RefusedTokensAreLoggedOnceAKindAndOnceACall) {
  for (int i = 0; i < 20; ++i) {
    ASSERT_EQ(GetSession("not-a-token", "s").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  for (int i = 0; i < 3; ++i) {
    grpc::ClientContext ctx;
    testing::WithCallDeadline(ctx);
    auto stream = v1::Learner::NewStub(Channel("not-a-token"))->StreamTrain(&ctx);
    stream->WritesDone();
    ASSERT_EQ(stream->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  EXPECT_EQ(server_->LogLinesWith({"/oldex.v1.Admin/GetSession from ", "refused: UNAUTHENTICATED"}),
            1)
      << server_->log();
  EXPECT_EQ(
      server_->LogLinesWith({"/oldex.v1.Learner/StreamTrain from ", "refused: UNAUTHENTICATED"}), 1)
      << server_->log();
  EXPECT_EQ(server_->LogLinesWith({"refused"}), 2) << server_->log();
}

TEST_F(Tokens, SecretsAreStoredHashedAndNeverLogged) {
  const auto reader = MakeToken(v1::TOKEN_ROLE_READER);
  ASSERT_TRUE(GetSession(reader.token(), "none").error_code() == grpc::StatusCode::NOT_FOUND);
  auto listed = Ctl(server_->address(), "token list -o json" + Tls() + " --token-file " +
                                            (dir_ / "var" / "admin.token").string());
  EXPECT_EQ(listed.exit_code, 0) << listed.out;
  EXPECT_TRUE(Has(listed.out, reader.info().id())) << listed.out;
  EXPECT_EQ(server_->Stop(), 0);
  const std::string db = testing::ReadFile(dir_ / "var" / "oldex.db") +
                         testing::ReadFile(dir_ / "var" / "oldex.db-wal");
  const std::string log = server_->log();
  for (const std::string& token : {admin_token_, reader.token()}) {
    const std::string secret = token.substr(token.rfind('_') + 1);
    const std::string id = token.substr(6, 16);
    EXPECT_TRUE(Has(db, id)) << "the id is stored";
    EXPECT_FALSE(Has(db, secret)) << "the secret is not stored";
    EXPECT_FALSE(Has(log, secret)) << log;
    EXPECT_FALSE(Has(listed.out, secret)) << listed.out;
  }
}

// --token-rate: a token's requests per second hold over all the connections that carry it, so
// four connections get no more than one would; another token has a budget of its own.
class TokenRates : public Tokens {
 protected:
  std::vector<std::string> ServerFlags() const override { return {"--token-rate", "10"}; }
};

TEST_F(TokenRates, ATokensRateHoldsOverAllItsConnections) {
  ASSERT_TRUE(CreateSession(admin_token_, "s").ok());
  const std::string reader = MakeToken(v1::TOKEN_ROLE_READER).token();
  const std::string other = MakeToken(v1::TOKEN_ROLE_READER).token();
  auto learner = [&](const std::string& token, int connection) {
    grpc::ChannelArguments a;
    a.SetInt("oldex.test.connection", connection);  // a TCP connection of its own
    auto c = net::OpenChannel(server_->address(), As(token), a);
    EXPECT_TRUE(c.ok()) << c.status();
    return v1::Learner::NewStub(*c);
  };
  std::vector<std::unique_ptr<v1::Learner::Stub>> learners;
  for (int c = 0; c < 4; ++c) learners.push_back(learner(reader, c));
  v1::ClassifyRequest req;
  req.set_session("s");
  *req.mutable_sequence() = api::ToProto(experiments::Simulate({.seed = 1}).at(0).sequence);
  auto call = [&](v1::Learner::Stub& s) {
    grpc::ClientContext ctx;
    testing::WithCallDeadline(ctx);
    v1::ClassifyResponse r;
    return s.Classify(&ctx, req, &r);
  };
  // Calls in turn over the four connections for half a second, counted from the first call's
  // answer (which starts the bucket).  A bucket of 10 at 10/s admits 11 at once and then 10 a
  // second, give or take one at either end, however many connections.
  int calls = 1, admitted = call(*learners[0]).error_code() != grpc::StatusCode::RESOURCE_EXHAUSTED;
  std::string message;
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  while (std::chrono::steady_clock::now() - start < std::chrono::milliseconds(500)) {
    last = std::chrono::steady_clock::now();
    const grpc::Status st = call(*learners[static_cast<std::size_t>(calls++ % 4)]);
    if (st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      message = st.error_message();
    } else {
      ++admitted;
    }
  }
  const double expected = 11 + 10 * std::chrono::duration<double>(last - start).count();
  ASSERT_GT(calls, 3 * expected) << "the calls are too slow to test a rate of 10/s";
  EXPECT_LE(admitted, expected + 2) << calls << " calls over 4 connections";
  EXPECT_GE(admitted, expected - 2) << calls << " calls over 4 connections";
  EXPECT_EQ(message.rfind("token ", 0), 0u) << message;
  EXPECT_NE(message.find(" is over its 10 requests/s (over all its connections); retry in "),
            std::string::npos)
      << message;
  auto fresh = learner(other, 9);
  for (int i = 0; i < 5; ++i) {
    EXPECT_NE(call(*fresh).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
        << "another token is not charged for the first one's calls";
  }
}

// --metrics-auth: /metrics only for an admin or reader token given as the HTTP Basic password
// (read with Python's urllib, as a scraper would).
class MetricsAccess : public Tokens {
 protected:
  std::vector<std::string> ServerFlags() const override {
    return {"--metrics-listen", "127.0.0.1:" + std::to_string(port_), "--metrics-auth"};
  }
  // Get: the HTTP status of GET /metrics, with `password` as the Basic password unless it is
  // empty, and the page's first line when it is 200.
  std::string Get(const std::string& password) const {
    const std::string script =
        "import base64, sys, urllib.request, urllib.error\n"
        "r = urllib.request.Request('http://127.0.0.1:" +
        std::to_string(port_) +
        "/metrics')\n"
        "if sys.argv[1]:\n"
        "    r.add_header('Authorization', 'Basic ' + base64.b64encode(('prometheus:' + "
        "sys.argv[1]).encode()).decode())\n"
        "try:\n"
        "    with urllib.request.urlopen(r, timeout=10) as page:\n"
        "        print(page.status, page.read().decode().splitlines()[0])\n"
        "except urllib.error.HTTPError as e:\n"
        "    print(e.code)\n";
    std::ofstream(dir_ / "get.py") << script;
    const auto r =
        RunCommand("/usr/bin/python3 " + (dir_ / "get.py").string() + " '" + password + "' 2>&1");
    return r.out.substr(0, r.out.find('\n'));
  }
  const int port_ = testing::FreePort();
};

TEST_F(MetricsAccess, OnlyAnAdminOrReaderTokenReadsTheMetrics) {
  ASSERT_TRUE(server_->started()) << server_->log();
  EXPECT_EQ(Get(""), "401") << "no credentials";
  EXPECT_EQ(Get("oldex_0123456789abcdef_nope"), "401") << "not a token";
  const std::string reader = MakeToken(v1::TOKEN_ROLE_READER).token();
  const std::string robot = MakeToken(v1::TOKEN_ROLE_ROBOT, "r1", {"s"}).token();
  EXPECT_EQ(Get(robot), "401") << "a robot token reads nothing about every session";
  EXPECT_EQ(Get(reader).rfind("200 # HELP ", 0), 0u) << Get(reader);
  EXPECT_EQ(Get(admin_token_).rfind("200 # HELP ", 0), 0u);
  // A revoked token is refused from then on (the next refresh of the tokens at the latest).
  grpc::ClientContext ctx;
  testing::WithCallDeadline(ctx);
  v1::RevokeTokenRequest req;
  req.set_id(reader.substr(6, 16));
  v1::TokenInfo info;
  ASSERT_TRUE(v1::Admin::NewStub(Channel(admin_token_))->RevokeToken(&ctx, req, &info).ok());
  EXPECT_TRUE(testing::WaitUntil([&] { return Get(reader) == "401"; }, std::chrono::seconds(15)))
      << "the revoked reader token still reads the metrics";
}

TEST_F(Security, MetricsAuthWithoutAuthIsRefusedAtStart) {
  const auto [code, log] = FailedStart({"--metrics-listen", "127.0.0.1:1", "--metrics-auth"});
  EXPECT_EQ(code, 2);
  EXPECT_NE(log.find("metrics_auth checks tokens, and tokens need auth: give --auth too"),
            std::string::npos)
      << log;
}

TEST_F(Tokens, ThePythonClientUsesTlsAndAToken) {
  const auto robot = MakeToken(v1::TOKEN_ROLE_ROBOT, "py", {"py"});
  ASSERT_TRUE(CreateSession(admin_token_, "py").ok());
  Write("py.token", robot.token() + "\n");
  const std::string cmd = "PYTHONPATH=" PY_STUBS " /usr/bin/python3 " PY_EXAMPLE " --server " +
                          server_->address() + " --session py --tls-ca " + Cert("ca.pem") +
                          " --tls-cert " + Cert("client.pem") + " --tls-key " + Cert("client.key") +
                          " --token-file " + (dir_ / "py.token").string() + " 2>&1";
  const auto r = RunCommand(cmd);
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_TRUE(Has(r.out, "classified: waving")) << r.out;
  const auto denied =
      RunCommand("PYTHONPATH=" PY_STUBS " /usr/bin/python3 " PY_EXAMPLE " --server " +
                 server_->address() + " --session other --tls-ca " + Cert("ca.pem") +
                 " --tls-cert " + Cert("client.pem") + " --tls-key " + Cert("client.key") +
                 " --token-file " + (dir_ / "py.token").string() + " 2>&1");
  EXPECT_NE(denied.exit_code, 0);
  EXPECT_TRUE(Has(denied.out, "PERMISSION_DENIED")) << denied.out;
}

}  // namespace
}  // namespace oldex

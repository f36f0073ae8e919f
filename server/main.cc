// oldex-server — the classification server: sessions of OLDEX + ITI behind gRPC, durable in
// an embedded SQLite store or in PostgreSQL shared by several servers.  `oldex-server --help` lists
// the flags.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <set>
#include <thread>

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <fstream>
#include <sstream>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "common/util/cli_checks.h"
#include "common/util/stop_signals.h"
#include "common/util/version.h"
#include "oldex/v1/server_config.pb.h"
#include "server/security/auth.h"
#include "server/security/transport_security.h"
#include "server/services/admin_service.h"
#include "server/services/grpc_status.h"
#include "server/services/learner_service.h"
#include "server/services/robot_link_service.h"
#include "server/sessions/thread_priority.h"
#include "server/store/postgres_store.h"
#include "server/store/sqlite_store.h"
#include "spdlog/sinks/stdout_color_sinks.h"
#include "spdlog/spdlog.h"

namespace {

namespace fs = std::filesystem;
using oldex::server::Limits;

struct Flags {
  std::string listen = "127.0.0.1:50051";
  std::string data_dir = "./var/oldex";
  std::string store;  // empty: SQLite in data_dir; postgres://… or postgresql://…: PostgreSQL
  std::string log_level = "info";
  std::string metrics_listen;  // empty: off
  bool metrics_auth = false;
  int max_message_bytes = 16 << 20;
  Limits limits;
  double drain_seconds = 10;
  std::uint64_t checkpoint_every = 5000;
  int ingest_nice = 10;
  int training_threads = 8;
  double commit_window_ms = 0;
  std::string advertise;  // empty: the listen address with its port
  double lease_seconds = 10;
  oldex::server::ServerTls tls;
  bool auth = false;
  std::string admin_token_file;  // empty: DATA_DIR/admin.token
  bool skip_store_check = false;
};

// LineErrors collects text-format parse errors as "FILE:LINE:COLUMN: message".
class LineErrors : public google::protobuf::io::ErrorCollector {
 public:
  explicit LineErrors(std::string file) : file_(std::move(file)) {}
  void AddError(int line, int column, const std::string& message) override {
    errors_ += file_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " +
               message + "\n";
  }
  const std::string& errors() const { return errors_; }

 private:
  std::string file_;
  std::string errors_;
};

// ApplyConfigFile reads `path` (oldex.v1.ServerConfig, text format) into `f`, except the
// settings given on the command line (`given`).  Returns an error text, empty when fine.
std::string ApplyConfigFile(const std::string& path, const CLI::App& app, Flags& f) {
  std::ifstream in(path);
  if (!in) return "cannot read config file " + path;
  std::stringstream text;
  text << in.rdbuf();
  oldex::v1::ServerConfig c;
  google::protobuf::TextFormat::Parser parser;
  LineErrors errors(path);
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text.str(), &c)) return errors.errors();
  auto given = [&](const char* flag) { return app.count(flag) > 0; };
  if (c.has_listen() && !given("--listen")) f.listen = c.listen();
  if (c.has_data_dir() && !given("--data-dir")) f.data_dir = c.data_dir();
  if (c.has_store() && !given("--store")) f.store = c.store();
  if (c.has_advertise() && !given("--advertise")) f.advertise = c.advertise();
  if (c.has_lease_seconds() && !given("--lease-seconds")) f.lease_seconds = c.lease_seconds();
  if (c.has_metrics_listen() && !given("--metrics-listen")) f.metrics_listen = c.metrics_listen();
  if (c.has_metrics_auth() && !given("--metrics-auth")) f.metrics_auth = c.metrics_auth();
  if (c.has_log_level() && !given("--log-level")) f.log_level = c.log_level();
  if (c.has_drain_seconds() && !given("--drain-seconds")) f.drain_seconds = c.drain_seconds();
  if (c.has_ingest_nice() && !given("--ingest-nice")) f.ingest_nice = c.ingest_nice();
  if (c.has_training_threads() && !given("--training-threads")) {
    f.training_threads = static_cast<int>(c.training_threads());
  }
  if (c.has_commit_window_ms() && !given("--commit-window-ms")) {
    f.commit_window_ms = c.commit_window_ms();
  }
  if (c.tls().has_cert_file() && !given("--tls-cert")) f.tls.cert_file = c.tls().cert_file();
  if (c.tls().has_key_file() && !given("--tls-key")) f.tls.key_file = c.tls().key_file();
  if (c.tls().has_client_ca_file() && !given("--tls-client-ca")) {
    f.tls.client_ca_file = c.tls().client_ca_file();
  }
  if (c.has_allow_insecure() && !given("--allow-insecure"))
    f.tls.allow_insecure = c.allow_insecure();
  if (c.has_auth() && !given("--auth")) f.auth = c.auth();
  if (c.has_skip_store_check() && !given("--skip-store-check")) {
    f.skip_store_check = c.skip_store_check();
  }
  if (c.has_admin_token_file() && !given("--admin-token-file")) {
    f.admin_token_file = c.admin_token_file();
  }
  if (c.has_checkpoint_every() && !given("--checkpoint-every")) {
    f.checkpoint_every = c.checkpoint_every();
  }
  if (c.limits().has_max_message_bytes() && !given("--max-message-bytes")) {
    f.max_message_bytes = static_cast<int>(c.limits().max_message_bytes());
  }
  if (c.limits().has_max_sequences_per_request() && !given("--max-sequences-per-request")) {
    f.limits.max_sequences_per_request = c.limits().max_sequences_per_request();
  }
  if (c.limits().has_max_session_backlog() && !given("--max-session-backlog")) {
    f.limits.max_session_backlog = c.limits().max_session_backlog();
  }
  if (c.limits().has_connection_rate() && !given("--connection-rate")) {
    f.limits.rates.connection_rps = c.limits().connection_rate();
  }
  if (c.limits().has_token_rate() && !given("--token-rate")) {
    f.limits.rates.token_rps = c.limits().token_rate();
  }
  if (c.limits().has_session_rate() && !given("--session-rate")) {
    f.limits.rates.session_sps = c.limits().session_rate();
  }
  return "";
}

const char* const kServices[] = {"", "oldex.v1.Learner", "oldex.v1.Admin", "oldex.v1.RobotLink"};

void SetServing(grpc::Server& server, bool serving) {
  for (const char* name : kServices)
    server.GetHealthCheckService()->SetServingStatus(name, serving);
}

bool IsPostgres(const std::string& store) {
  return store.rfind("postgres://", 0) == 0 || store.rfind("postgresql://", 0) == 0;
}

// OpenStore opens the store the flags name; `db` is set to how logs name it (never with a
// password).
absl::StatusOr<std::unique_ptr<oldex::server::Store>> OpenStore(const Flags& f,
                                                                const std::string& owner,
                                                                std::string& db) {
  if (IsPostgres(f.store)) {
    auto pg = oldex::server::PostgresStore::Open(f.store, owner);
    if (!pg.ok()) return pg.status();
    db = "PostgreSQL";
    return std::unique_ptr<oldex::server::Store>(*std::move(pg));
  }
  std::error_code ec;
  fs::create_directories(f.data_dir, ec);
  if (ec) {
    return absl::UnavailableError("cannot create data dir " + f.data_dir + ": " + ec.message());
  }
  db = (fs::path(f.data_dir) / "oldex.db").string();
  auto sqlite = oldex::server::SqliteStore::Open(db, !f.skip_store_check);
  if (!sqlite.ok()) return sqlite.status();
  return std::unique_ptr<oldex::server::Store>(*std::move(sqlite));
}

// ServerId names this process for leases: host, pid and a random part (a restarted server is
// a new owner, and its old leases simply expire or are taken back at once).
std::string ServerId() {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  std::random_device rd;
  char id[300];
  std::snprintf(id, sizeof id, "%s:%d:%08x", host, static_cast<int>(getpid()), rd());
  return id;
}

// Advertised: where clients reach this server.
std::string Advertised(const Flags& f, int port) {
  if (!f.advertise.empty()) return f.advertise;
  std::string host = f.listen.substr(0, f.listen.rfind(':'));
  if (host == "0.0.0.0" || host == "[::]" || host.empty()) {
    char name[256] = {};
    gethostname(name, sizeof name - 1);
    host = name;
  }
  return host + ":" + std::to_string(port);
}

// StartAuth loads the stored tokens and, with --auth on a store without an admin token,
// writes the first one; false (logged) when either fails.
bool StartAuth(const Flags& f, oldex::server::Auth& auth, const std::string& db) {
  if (auto s = auth.Load(); !s.ok()) {
    spdlog::critical("cannot read the tokens in {}: {}", db, s.ToString());
    return false;
  }
  if (f.auth) {
    const std::string file = f.admin_token_file.empty()
                                 ? (fs::path(f.data_dir) / "admin.token").string()
                                 : f.admin_token_file;
    auto first = auth.Bootstrap(file);
    if (!first.ok()) {
      spdlog::critical("{}", first.status().ToString());
      return false;
    }
    if (!first->empty()) {
      spdlog::warn(
          "no admin token existed: created token {} and wrote it to {} (mode 0600); "
          "use it to create the others (oldexctl token create), then keep it safe",
          *first, file);
    }
  }
  return true;
}

// ServeMetrics serves /metrics as the flags say (nothing without --metrics-listen); false
// (logged) when it cannot.
bool ServeMetrics(const Flags& f, oldex::server::Metrics& metrics, oldex::server::Auth& auth) {
  if (f.metrics_listen.empty()) return true;
  std::function<bool(const std::string&)> allow;
  if (f.metrics_auth) {
    allow = [&auth](const std::string& token) { return auth.MayReadServer(token, "GET /metrics"); };
  }
  if (auto s = metrics.Serve(f.metrics_listen, std::move(allow)); !s.ok()) {
    spdlog::critical("{}", s.ToString());
    return false;
  }
  spdlog::info("metrics on http://{}/metrics ({})", f.metrics_listen,
               f.metrics_auth ? "an admin or reader token as the HTTP Basic password"
                              : "open to anyone who can reach it");
  return true;
}

// BuildServer starts the gRPC server on --listen with `services`, health, reflection and the
// interceptors (call counting and the log of refused calls, redirects); null (logged) when it
// cannot listen.  `port` is the port bound.
std::unique_ptr<grpc::Server> BuildServer(
    const Flags& f, const std::shared_ptr<grpc::ServerCredentials>& credentials,
    oldex::server::Metrics& metrics, oldex::server::RefusalLog& refusals,
    const std::vector<grpc::Service*>& services, int& port) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(f.listen, credentials, &port);
  builder.SetMaxReceiveMessageSize(f.max_message_bytes);
  builder.SetMaxSendMessageSize(f.max_message_bytes);
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(oldex::server::CallCounting(metrics, refusals));
  interceptors.push_back(oldex::server::RedirectToOwner());
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  for (grpc::Service* service : services) builder.RegisterService(service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    spdlog::critical("cannot listen on {}", f.listen);
    return nullptr;
  }
  return server;
}

// Drain stops accepting, lets in-flight calls finish (--drain-seconds), stops the streams and
// chains after their work in hand, checkpoints every session and gives the leases up.
void Drain(const Flags& f, grpc::Server& server, oldex::server::ServingState& state,
           oldex::server::LearnerService& learner, oldex::server::Chains& chains,
           oldex::server::RobotRegistry& robots, oldex::server::Sessions& sessions) {
  SetServing(server, false);
  state.stopping = true;
  learner.StopStreams();  // after the job in hand; the clients reconnect elsewhere
  chains.StopAll();       // after the command in flight
  robots.CloseAll();
  sessions.CloseAll();
  server.Shutdown(std::chrono::system_clock::now() +
                  std::chrono::milliseconds(static_cast<int>(f.drain_seconds * 1000)));
  // Every call has finished: checkpoint so that the next start replays nothing.
  const auto flush = std::chrono::steady_clock::now();
  if (auto s = sessions.CheckpointAll(); s.ok()) {
    spdlog::info("sessions checkpointed in {} ms",
                 std::chrono::duration_cast<std::chrono::milliseconds>(
                     std::chrono::steady_clock::now() - flush)
                     .count());
  }
  sessions.StopAndRelease();
  spdlog::info("stopped");
}

int Serve(const Flags& f) {
  std::string transport;
  auto credentials = oldex::server::ServerCredentials(f.listen, f.tls, transport);
  if (!credentials.ok()) {
    spdlog::critical("{}", std::string(credentials.status().message()));
    return 2;
  }
  std::string db;
  const std::string owner = ServerId();
  const auto opening = std::chrono::steady_clock::now();
  auto store = OpenStore(f, owner, db);
  if (!store.ok()) {
    spdlog::critical("{}", store.status().ToString());
    return 1;
  }
  if (const auto m = (*store)->migrated()) {
    spdlog::info("migrated {} from schema version {} to {} (opened in {:.1f} s)", db, m->from,
                 m->to,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - opening).count());
  }
  (*store)->SetCommitWindow(std::chrono::microseconds(std::llround(f.commit_window_ms * 1000)));
  if (f.commit_window_ms > 0) {
    spdlog::info("commit window {} ms: each commit holds the appends made meanwhile",
                 f.commit_window_ms);
  }
  oldex::server::Sessions sessions(
      **store, f.limits, f.checkpoint_every,
      {owner, "", std::chrono::milliseconds(static_cast<int>(f.lease_seconds * 1000))});
  oldex::server::SetIngestNice(f.ingest_nice);
  oldex::server::ServingState state;
  oldex::server::Auth auth(**store, f.auth);
  // After `sessions` and `auth`, which a scrape reads (the count; --metrics-auth's tokens).
  oldex::server::Metrics metrics;
  oldex::server::RefusalLog refusals;
  metrics.CountSessionsWith([&sessions] { return sessions.Count(); });
  if (!StartAuth(f, auth, db)) return 1;
  if (!ServeMetrics(f, metrics, auth)) return 1;
  // The threads that train for streaming calls (StreamTrain and RobotLink): before the services,
  // so that it outlives every call.
  oldex::server::TrainingPool training(static_cast<std::size_t>(f.training_threads));
  oldex::server::LearnerService learner(sessions, **store, auth, state, metrics, refusals,
                                        training);
  oldex::server::RobotRegistry robots;
  oldex::server::Chains chains(sessions, **store, robots);
  oldex::server::AdminService admin(sessions, robots, chains, auth, state,
                                    static_cast<std::size_t>(f.max_message_bytes));
  oldex::server::RobotLinkService link(sessions, **store, robots, auth, state, metrics, refusals,
                                       training);

  int port = 0;
  std::unique_ptr<grpc::Server> server =
      BuildServer(f, *credentials, metrics, refusals, {&learner, &admin, &link}, port);
  if (!server) return 1;
  SetServing(*server, false);  // health answers NOT_SERVING while the sessions load
  const auto start = std::chrono::steady_clock::now();
  sessions.SetAddress(Advertised(f, port));
  if (auto s = sessions.Load(); !s.ok()) {
    spdlog::critical("cannot load {}: {}", db, s.ToString());
    server->Shutdown();
    return 1;
  }
  sessions.StartRenewing();
  // The address bound, not the one asked for (port 0 picks a free one).
  const std::string host = f.listen.substr(0, f.listen.rfind(':'));
  const std::string bound = absl::StrCat(host, ":", port);
  spdlog::info("serving {} on {}; {}", transport, bound,
               f.auth ? "tokens required" : "no tokens required (--auth is off)");
  if ((*store)->shared()) {
    spdlog::info("serving as {} at {}; leases of {} s", owner, Advertised(f, port),
                 f.lease_seconds);
  }
  state.ready = true;
  SetServing(*server, true);
  spdlog::info("{} sessions loaded from {} in {} ms", sessions.List().size(), db,
               std::chrono::duration_cast<std::chrono::milliseconds>(
                   std::chrono::steady_clock::now() - start)
                   .count());
  std::printf("listening on %s\n", bound.c_str());
  std::fflush(stdout);
  if (const int resumed = chains.ResumeAll(); resumed > 0) {
    spdlog::info("{} chains resumed (their robots reconnect by themselves)", resumed);
  }

  // SIGTERM / SIGINT: stop accepting, finish in-flight calls, flush, exit 0.
  const sigset_t signals = oldex::util::StopSignals();  // blocked by main
  int sig = 0;
  sigwait(&signals, &sig);
  spdlog::info("{}: draining", sig == SIGTERM ? "SIGTERM" : "SIGINT");
  Drain(f, *server, state, learner, chains, robots, sessions);
  return 0;
}

// AddFlags adds every flag of oldex-server to `app` (the settings file's fields too).
void AddFlags(CLI::App& app, Flags& f, std::string& config, bool& check_config) {
  app.add_option("--listen", f.listen, "address to serve on; port 0 picks a free port")
      ->capture_default_str();
  app.add_option("--data-dir", f.data_dir, "directory of the store (oldex.db, SQLite WAL)")
      ->capture_default_str();
  app.add_option("--store", f.store,
                 "postgres://USER@HOST:PORT/DB (any libpq URI; a password is better kept in "
                 "~/.pgpass or PGPASSWORD) to keep everything in PostgreSQL, shared by several "
                 "servers; default: SQLite in --data-dir");
  app.add_flag("--skip-store-check", f.skip_store_check,
               "SQLite: do not read every page of the store at start (about 2 s per GB) to "
               "refuse a damaged file; for a very large store on storage trusted otherwise");
  app.add_option("--advertise", f.advertise,
                 "HOST:PORT clients should use to reach this server, sent to them when another "
                 "server on the same --store gets a call for one of this server's sessions; "
                 "default: the --listen address (the host name for 0.0.0.0) and its port");
  app.add_option("--lease-seconds", f.lease_seconds,
                 "with a shared --store: how long a session's lease lasts without renewal, so "
                 "how soon another server takes over the sessions of one that died")
      ->check(oldex::util::NumberIn(0.5, 3600))
      ->capture_default_str();
  app.add_option("--metrics-listen", f.metrics_listen,
                 "HOST:PORT to serve Prometheus metrics on (/metrics); off by default");
  app.add_flag("--metrics-auth", f.metrics_auth,
               "the metrics ask for HTTP Basic authentication whose password is an admin or "
               "reader token (any user name; Prometheus: basic_auth.password_file); needs "
               "--auth");
  app.add_option("--log-level", f.log_level, "trace, debug, info, warn, error, critical, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  app.add_option("--max-message-bytes", f.max_message_bytes, "largest request or reply")
      ->check(CLI::Range(1024, 1 << 30))
      ->capture_default_str();
  app.add_option("--max-sequences-per-request", f.limits.max_sequences_per_request,
                 "sequences one Train request may carry")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--max-session-backlog", f.limits.max_session_backlog,
                 "sequences a session holds waiting for its trainer before it refuses more "
                 "(RESOURCE_EXHAUSTED; a request alone always passes)")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  app.add_option("--connection-rate", f.limits.rates.connection_rps,
                 "requests per second one connection may make (unary calls over it are refused "
                 "with RESOURCE_EXHAUSTED, streams slowed down); 0 = unlimited")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--token-rate", f.limits.rates.token_rps,
                 "requests per second one token may make over all its connections, the same "
                 "way (with --auth; a client cannot multiply it by opening connections); "
                 "0 = unlimited")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--session-rate", f.limits.rates.session_sps,
                 "sequences per second one session may take, the same way; 0 = unlimited")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--drain-seconds", f.drain_seconds,
                 "on SIGTERM, how long in-flight calls may take to finish")
      ->check(oldex::util::NumberIn(0, 3600))
      ->capture_default_str();
  app.add_option("--checkpoint-every", f.checkpoint_every,
                 "sequences stored between a session's checkpoints, at least (a restart replays "
                 "only the log after the last one; a checkpoint waits until the log has grown "
                 "by its size too); 0 = only at shutdown")
      ->capture_default_str();
  app.add_option("--ingest-nice", f.ingest_nice,
                 "nice value of the threads that train (Classify keeps the default priority, "
                 "so it answers quickly while training loads the cores); 0 = off")
      ->check(CLI::Range(0, 19))
      ->capture_default_str();
  app.add_option("--training-threads", f.training_threads,
                 "threads that train for streaming calls (each waits for its commit's sync, so "
                 "more threads put more streams into one commit)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--commit-window-ms", f.commit_window_ms,
                 "how long the first append waiting for a commit holds it open for the appends "
                 "made meanwhile: adds up to this much latency to an acknowledgement and, under "
                 "light load, puts more sequences into each commit, so fewer page writes and "
                 "syncs per sequence (docs/server.md, \"Commit window\"); 0 = commit at once")
      ->check(oldex::util::NumberIn(0, 1000))
      ->capture_default_str();
  app.add_option("--tls-cert", f.tls.cert_file, "PEM certificate (chain) to serve TLS with")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-key", f.tls.key_file, "PEM private key of --tls-cert")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-client-ca", f.tls.client_ca_file,
                 "PEM CA certificate(s): require every client to present a certificate signed "
                 "by one (mutual TLS)")
      ->check(CLI::ExistingFile);
  app.add_flag("--allow-insecure", f.tls.allow_insecure,
               "serve plaintext on a non-loopback address (a trusted network, or a proxy that "
               "terminates TLS); without TLS the server otherwise listens only on loopback");
  app.add_flag("--auth", f.auth,
               "require a token on every call (docs/security.md: admin, robot and reader "
               "tokens); on a store without an admin token, the first is written to "
               "--admin-token-file");
  app.add_option("--admin-token-file", f.admin_token_file,
                 "where --auth writes the first admin token (default DATA_DIR/admin.token)");
  app.add_option("--config", config,
                 "settings file, oldex.v1.ServerConfig in protobuf text format "
                 "(proto/oldex/v1/server_config.proto); command-line flags win")
      ->check(CLI::ExistingFile);
  app.add_flag("--check-config", check_config,
               "check the settings (file and flags) and exit: 0 if they are valid");
}

// CheckFlags: 0 when the settings (file and flags) are usable, else 2 with the reason printed.
// The flags' own checks cover the command line; these cover values from the settings file.
int CheckFlags(const Flags& f) {
  static const std::set<std::string> kLevels = {"trace", "debug",    "info", "warn",
                                                "error", "critical", "off"};
  if (!kLevels.count(f.log_level)) {
    std::fprintf(stderr,
                 "oldex-server: log level '%s' is not one of trace, debug, info, warn, "
                 "error, critical, off\n",
                 f.log_level.c_str());
    return 2;
  }
  if (f.ingest_nice < 0 || f.ingest_nice > 19) {
    std::fprintf(stderr, "oldex-server: ingest_nice %d is not in 0..19\n", f.ingest_nice);
    return 2;
  }
  if (f.training_threads < 1 || f.training_threads > 256) {
    std::fprintf(stderr, "oldex-server: training_threads %d is not in 1..256\n",
                 f.training_threads);
    return 2;
  }
  if (!(f.commit_window_ms >= 0 && f.commit_window_ms <= 1000)) {
    std::fprintf(stderr, "oldex-server: commit_window_ms %g is not in 0..1000\n",
                 f.commit_window_ms);
    return 2;
  }
  if (f.metrics_auth && !f.auth) {
    std::fprintf(stderr,
                 "oldex-server: metrics_auth checks tokens, and tokens need auth: give --auth "
                 "too\n");
    return 2;
  }
  if (f.metrics_auth && f.metrics_listen.empty()) {
    std::fprintf(stderr,
                 "oldex-server: metrics_auth is about the metrics endpoint: give "
                 "--metrics-listen too\n");
    return 2;
  }
  if (!f.store.empty() && !IsPostgres(f.store)) {
    std::fprintf(stderr,
                 "oldex-server: store '%s' is not a postgres:// or postgresql:// URI (leave it "
                 "unset for SQLite in the data dir)\n",
                 f.store.substr(0, f.store.find(':')).c_str());
    return 2;
  }
  return 0;
}

// CheckConfig (--check-config): the settings summarised, 0 if valid, 2 otherwise.
int CheckConfig(const Flags& f) {
  std::string transport;
  if (auto c = oldex::server::ServerCredentials(f.listen, f.tls, transport); !c.ok()) {
    std::fprintf(stderr, "oldex-server: %s\n", std::string(c.status().message()).c_str());
    return 2;
  }
  std::printf("settings valid: listen %s (%s), store %s, metrics %s, log level %s, %s\n",
              f.listen.c_str(), transport.c_str(),
              f.store.empty() ? ("SQLite in " + f.data_dir).c_str() : "PostgreSQL",
              f.metrics_listen.empty() ? "off" : f.metrics_listen.c_str(), f.log_level.c_str(),
              f.auth ? "tokens required" : "no tokens");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Signals are taken by sigwait in Serve; block them before any thread starts.
  oldex::util::BlockStopSignals();

  Flags f;
  CLI::App app{
      "oldex-server: learns behaviours from robots' joint sequences (ITI), delimits contexts "
      "on-line (OLDEX) and classifies, over gRPC (services oldex.v1.Learner, oldex.v1.Admin, "
      "oldex.v1.RobotLink, grpc.health.v1.Health, reflection).  Prints 'listening on HOST:PORT' "
      "on stdout once it serves; logs go to stderr."};
  std::string config;
  bool check_config = false;
  AddFlags(app, f, config, check_config);
  app.set_version_flag("--version", std::string("oldex-server ") + oldex::util::kVersion);
  CLI11_PARSE(app, argc, argv);
  if (!config.empty()) {
    if (const std::string err = ApplyConfigFile(config, app, f); !err.empty()) {
      std::fprintf(stderr, "oldex-server: %s", err.c_str());
      if (err.back() != '\n') std::fputc('\n', stderr);
      return 2;
    }
  }
  if (const int bad = CheckFlags(f); bad != 0) return bad;
  if (check_config) return CheckConfig(f);

  auto logger = spdlog::stderr_color_mt("oldex-server");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(f.log_level));
  return Serve(f);
}

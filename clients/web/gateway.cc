#include "clients/web/gateway.h"

#include <google/protobuf/util/json_util.h>
#include <httplib.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <thread>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "clients/web/assets.h"
#include "clients/web/event_pump.h"
#include "clients/web/json.h"
#include "clients/web/svg.h"
#include "common/api/queries.h"
#include "common/iti/render.h"
#include "common/iti/tree_proto.h"
#include "common/net/tls.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/console.pb.h"
#include "oldex/v1/learner.grpc.pb.h"

namespace oldex::web {
namespace {

constexpr std::size_t kMaxBody = 16 << 20;            // an upload to classify, a chain request
constexpr std::size_t kMaxSequences = 10000;          // per classify request
constexpr auto kKeepAlive = std::chrono::seconds(5);  // also how soon a closed tab is noticed
constexpr int kWorkers = 64;
// Event streams open at once: each holds a worker, so some are always left for the rest.
constexpr int kMaxStreams = 48;
constexpr auto kSvgTimeout = std::chrono::seconds(10);

int HttpStatus(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return 200;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE:
      return 400;
    case grpc::StatusCode::UNAUTHENTICATED:
      return 401;
    case grpc::StatusCode::PERMISSION_DENIED:
      return 403;
    case grpc::StatusCode::NOT_FOUND:
      return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::ABORTED:
      return 409;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return 429;
    case grpc::StatusCode::UNIMPLEMENTED:
      return 501;
    case grpc::StatusCode::UNAVAILABLE:
      return 502;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return 504;
    default:
      return 500;
  }
}

// Answers go uncompressed: cpp-httplib compresses exactly "application/json" and
// "image/svg+xml" with Brotli at its top quality when a browser accepts it, which took 1.2 s
// for a session's 0.5 MB of events (gzip: 0.1 s; none: 0.14 s with the server's call).
constexpr char kJson[] = "application/json; charset=utf-8";
constexpr char kSvg[] = "image/svg+xml; charset=utf-8";

void Reply(httplib::Response& res, const google::protobuf::Message& m) {
  res.set_header("Cache-Control", "no-store");
  res.set_content(ToJson(m), kJson);
}

void ReplyError(httplib::Response& res, grpc::StatusCode code, const std::string& message) {
  v1::ConsoleError e;
  e.set_code(CodeName(code));
  e.set_message(message);
  res.status = HttpStatus(code);
  Reply(res, e);
}

void ReplyError(httplib::Response& res, const absl::Status& s) {
  ReplyError(res, static_cast<grpc::StatusCode>(s.code()), std::string(s.message()));
}

// IntParam: query parameter `name` as an int; nullopt when absent; INVALID_ARGUMENT when not an
// int.
absl::StatusOr<std::optional<int>> IntParam(const httplib::Request& req, const char* name) {
  if (!req.has_param(name)) return std::optional<int>();
  int v = 0;
  if (!absl::SimpleAtoi(req.get_param_value(name), &v)) {
    return absl::InvalidArgumentError(
        absl::StrCat("?", name, "=", req.get_param_value(name), ": not a whole number"));
  }
  return std::optional<int>(v);
}

// BearerToken: the token of `Authorization: Bearer TOKEN`, "" without one.
std::string BearerToken(const httplib::Request& req) {
  const std::string h = req.get_header_value("Authorization");
  constexpr std::string_view kPrefix = "Bearer ";
  return h.starts_with(kPrefix) ? h.substr(kPrefix.size()) : "";
}

}  // namespace

Gateway::Gateway(GatewayOptions options) : options_(std::move(options)) {}

Gateway::~Gateway() = default;

absl::StatusOr<std::string> Gateway::Bind(const std::string& listen) {
  const std::size_t colon = listen.rfind(':');
  int port = -1;
  if (colon == std::string::npos || !absl::SimpleAtoi(listen.substr(colon + 1), &port) ||
      port < 0 || port > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("--listen ", listen, ": expected HOST:PORT with a port in 0-65535"));
  }
  std::string host = listen.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  const bool tls = !options_.tls_cert_file.empty() || !options_.tls_key_file.empty();
  if (tls && (options_.tls_cert_file.empty() || options_.tls_key_file.empty())) {
    return absl::InvalidArgumentError("--tls-listen-cert and --tls-listen-key go together");
  }
  if (!tls && !net::IsLoopback(listen) && !options_.allow_insecure) {
    return absl::InvalidArgumentError(absl::StrCat(
        "refusing plain HTTP on ", listen,
        " (off loopback a token would cross the network in "
        "the clear): give --tls-listen-cert and --tls-listen-key, or --allow-insecure behind a "
        "proxy that terminates TLS"));
  }
  options_.server.long_lived = true;  // the event streams' channel
  auto channel = options_.server.Open(options_.server.Address());
  if (!channel.ok()) return channel.status();
  channel_ = *channel;
  if (tls) {
    auto server = std::make_unique<httplib::SSLServer>(options_.tls_cert_file.c_str(),
                                                       options_.tls_key_file.c_str());
    if (!server->is_valid()) {
      return absl::InvalidArgumentError(
          absl::StrCat("cannot serve HTTPS with ", options_.tls_cert_file, " and ",
                       options_.tls_key_file, " (unreadable, not PEM, or not a pair)"));
    }
    http_ = std::move(server);
  } else {
    http_ = std::make_unique<httplib::Server>();
  }
  // Each event stream holds a worker for as long as its page is open.
  http_->new_task_queue = [] { return new httplib::ThreadPool(kWorkers); };
  http_->set_payload_max_length(kMaxBody);
  // A small answer goes out as headers and body in two writes: with Nagle's algorithm the
  // second waited for the browser's delayed ACK (40 ms per call, measured by tests/web).
  http_->set_tcp_nodelay(true);
  Route();
  const int bound =
      port == 0 ? http_->bind_to_any_port(host) : (http_->bind_to_port(host, port) ? port : -1);
  if (bound < 0) return absl::UnavailableError(absl::StrCat("cannot listen on ", listen));
  const std::string shown = host.find(':') != std::string::npos ? "[" + host + "]" : host;
  return absl::StrCat(tls ? "https" : "http", "://", shown, ":", bound);
}

void Gateway::Serve() {
  serving_ = true;
  if (!stopping_) http_->listen_after_bind();
  serving_ = false;
}

void Gateway::Stop() {
  stopping_ = true;
  if (!http_) return;
  // cpp-httplib ignores stop() until its loop runs: ask again until Serve has returned.
  http_->stop();
  while (serving_) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    http_->stop();
  }
}

void Gateway::Route() {
  auto admin = std::shared_ptr<v1::Admin::Stub>(v1::Admin::NewStub(channel_));
  auto learner = std::shared_ptr<v1::Learner::Stub>(v1::Learner::NewStub(channel_));
  const client::ServerConnection& server = options_.server;
  auto deadline = [&server] {
    return std::chrono::system_clock::now() +
           std::chrono::milliseconds(static_cast<int>(server.timeout * 1000));
  };
  // Proxy: one Admin call with `request`, answered as its response or its error.
  auto proxy = [&server, admin, deadline](httplib::Response& res, auto method, const auto& request,
                                          auto response) {
    const grpc::Status st =
        net::UnaryCall(server.Opener(), *admin, method, request, &response, deadline());
    if (!st.ok()) return ReplyError(res, st.error_code(), st.error_message());
    Reply(res, response);
  };

  http_->set_logger([](const httplib::Request& req, const httplib::Response& res) {
    spdlog::debug("{} {} -> {}", req.method, req.path, res.status);
  });
  http_->Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_redirect("/index.html");
  });
  http_->Get(R"(/([a-z_]+\.(html|js|css|svg)))",
             [](const httplib::Request& req, httplib::Response& res) {
               const std::optional<Asset> a = FindAsset(req.matches[1].str());
               if (!a)
                 return ReplyError(res, grpc::StatusCode::NOT_FOUND, "no such file: " + req.path);
               res.set_content(std::string(a->body), std::string(a->content_type));
             });

  http_->Get("/api/status", [&server, admin](const httplib::Request&, httplib::Response& res) {
    v1::ListSessionsResponse sessions;
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(3));
    const grpc::Status st = admin->ListSessions(&ctx, {}, &sessions);
    v1::ConsoleStatus s;
    s.set_server(server.Address());
    s.set_connected(st.ok());
    if (!st.ok()) s.set_message(CodeName(st.error_code()) + ": " + st.error_message());
    s.set_version(kVersion);
    Reply(res, s);
  });
  http_->Get("/api/sessions", [proxy](const httplib::Request&, httplib::Response& res) {
    proxy(res, &v1::Admin::Stub::ListSessions, v1::ListSessionsRequest(),
          v1::ListSessionsResponse());
  });
  http_->Get("/api/robots", [proxy](const httplib::Request&, httplib::Response& res) {
    proxy(res, &v1::Admin::Stub::ListRobots, v1::ListRobotsRequest(), v1::ListRobotsResponse());
  });
  http_->Get(R"(/api/sessions/([^/]+))",
             [proxy](const httplib::Request& req, httplib::Response& res) {
               v1::GetSessionRequest r;
               r.set_session(req.matches[1]);
               proxy(res, &v1::Admin::Stub::GetSession, r, v1::Session());
             });
  http_->Get(R"(/api/sessions/([^/]+)/contexts)",
             [proxy](const httplib::Request& req, httplib::Response& res) {
               v1::ListContextsRequest r;
               r.set_session(req.matches[1]);
               proxy(res, &v1::Admin::Stub::ListContexts, r, v1::ListContextsResponse());
             });
  http_->Get(R"(/api/sessions/([^/]+)/diff)", [proxy](const httplib::Request& req,
                                                      httplib::Response& res) {
    const auto a = IntParam(req, "a"), b = IntParam(req, "b");
    if (!a.ok() || !b.ok()) return ReplyError(res, a.ok() ? b.status() : a.status());
    if (!*a || !*b) {
      return ReplyError(res, grpc::StatusCode::INVALID_ARGUMENT, "give ?a=CONTEXT&b=CONTEXT");
    }
    v1::DiffContextsRequest r;
    r.set_session(req.matches[1]);
    r.set_a(**a);
    r.set_b(**b);
    proxy(res, &v1::Admin::Stub::DiffContexts, r, v1::DiffContextsResponse());
  });
  http_->Get(R"(/api/sessions/([^/]+)/chain)",
             [proxy](const httplib::Request& req, httplib::Response& res) {
               v1::GetChainRequest r;
               r.set_session(req.matches[1]);
               proxy(res, &v1::Admin::Stub::GetChain, r, v1::Chain());
             });

  http_->Get(R"(/api/sessions/([^/]+)/events)",
             [&server, admin, deadline](const httplib::Request& req, httplib::Response& res) {
               v1::WatchEventsRequest r;
               r.set_session(req.matches[1]);
               v1::ConsoleEvents events;
               const grpc::Status st = net::FollowRedirect<v1::Admin::Stub>(
                   server.Opener(), *admin, {.session = r.session(), .deadline = deadline()},
                   [&](v1::Admin::Stub& on, grpc::ClientContext& ctx) {
                     events.clear_events();
                     auto reader = on.WatchEvents(&ctx, r);
                     v1::SessionEvent e;
                     while (reader->Read(&e)) *events.add_events() = e;
                     return reader->Finish();
                   });
               if (!st.ok()) return ReplyError(res, st.error_code(), st.error_message());
               Reply(res, events);
             });

  // A context's tree: SVG (tests it has and `against` has not in red), or the text format.
  http_->Get(
      R"(/api/sessions/([^/]+)/contexts/(\d+)/tree\.(svg|txt))",
      [&server, admin, deadline](const httplib::Request& req, httplib::Response& res) {
        const std::string session = req.matches[1];
        int context = 0;
        if (!absl::SimpleAtoi(req.matches[2].str(), &context)) {
          return ReplyError(res, grpc::StatusCode::INVALID_ARGUMENT,
                            "no context " + req.matches[2].str());
        }
        const bool svg = req.matches[3] == "svg";
        const auto against = IntParam(req, "against");
        if (!against.ok()) return ReplyError(res, against.status());
        v1::GetTreeRequest r;
        r.set_session(session);
        r.set_context(context);
        r.set_format(svg ? v1::TREE_FORMAT_PROTO : v1::TREE_FORMAT_TEXT);
        v1::GetTreeResponse tree;
        grpc::Status st = net::UnaryCall(server.Opener(), *admin, &v1::Admin::Stub::GetTree, r,
                                         &tree, deadline());
        if (!st.ok()) return ReplyError(res, st.error_code(), st.error_message());
        if (!svg) return res.set_content(tree.text(), "text/plain; charset=utf-8");
        auto parsed = iti::FromProto(tree.tree());
        if (!parsed.ok()) return ReplyError(res, parsed.status());
        iti::DotOptions dot{.title = absl::StrCat(session, ": context ", context), .highlight = {}};
        if (*against) {
          v1::DiffContextsRequest d;
          d.set_session(session);
          d.set_a(context);
          d.set_b(**against);
          v1::DiffContextsResponse diff;
          st = net::UnaryCall(server.Opener(), *admin, &v1::Admin::Stub::DiffContexts, d, &diff,
                              deadline());
          if (!st.ok()) return ReplyError(res, st.error_code(), st.error_message());
          const auto& nodes = parsed->nodes();
          for (std::uint32_t i = 0; i < nodes.size(); ++i) {
            if (nodes[i].is_leaf) continue;
            const std::string& name = parsed->schema().attributes()[nodes[i].test.attribute].name;
            for (const std::string& changed : diff.only_in_a()) {
              if (changed == name) dot.highlight.insert(i);
            }
          }
        }
        auto picture = DotToSvg(iti::ToDot(*parsed, dot), kSvgTimeout);
        if (!picture.ok()) return ReplyError(res, picture.status());
        res.set_header("Cache-Control", "no-store");
        res.set_content(*picture, kSvg);
      });

  // Writes: only with the page's token, on a channel carrying it.
  auto with_token = [&server](const httplib::Request& req, httplib::Response& res)
      -> std::optional<std::pair<client::ServerConnection, std::shared_ptr<grpc::Channel>>> {
    const std::string token = BearerToken(req);
    if (token.empty()) {
      ReplyError(res, grpc::StatusCode::UNAUTHENTICATED,
                 "starting or stopping a chain needs a token: paste one (the page is read-only "
                 "without it)");
      return std::nullopt;
    }
    client::ServerConnection c = server;
    c.token = token;  // this one, on a redirected call too; never the gateway's own
    c.long_lived = false;
    auto channel = c.Open(c.Address());
    if (!channel.ok()) {
      ReplyError(res, channel.status());
      return std::nullopt;
    }
    return std::pair(c, *channel);
  };
  http_->Post(R"(/api/sessions/([^/]+)/chain)", [with_token, deadline](const httplib::Request& req,
                                                                       httplib::Response& res) {
    v1::StartChainRequest r;
    google::protobuf::util::JsonParseOptions strict;
    if (const auto st = google::protobuf::util::JsonStringToMessage(req.body, &r, strict);
        !st.ok()) {
      return ReplyError(
          res, grpc::StatusCode::INVALID_ARGUMENT,
          "the body is not an oldex.v1.StartChainRequest in JSON: " + std::string(st.message()));
    }
    r.set_session(req.matches[1]);
    auto w = with_token(req, res);
    if (!w) return;
    v1::Admin::Stub stub(w->second);
    v1::Chain chain;
    const grpc::Status st = net::UnaryCall(w->first.Opener(), stub, &v1::Admin::Stub::StartChain, r,
                                           &chain, deadline());
    if (!st.ok()) return ReplyError(res, st.error_code(), st.error_message());
    Reply(res, chain);
  });
  http_->Post(R"(/api/sessions/([^/]+)/chain/stop)",
              [with_token, deadline](const httplib::Request& req, httplib::Response& res) {
                auto w = with_token(req, res);
                if (!w) return;
                v1::StopChainRequest r;
                r.set_session(req.matches[1]);
                v1::Admin::Stub stub(w->second);
                v1::Chain chain;
                const grpc::Status st = net::UnaryCall(
                    w->first.Opener(), stub, &v1::Admin::Stub::StopChain, r, &chain, deadline());
                if (!st.ok()) return ReplyError(res, st.error_code(), st.error_message());
                Reply(res, chain);
              });

  // Classify every sequence of the body (CSV or JSON, as `oldexctl classify` reads a file).
  http_->Post(
      R"(/api/sessions/([^/]+)/classify)",
      [this, &server, learner, deadline](const httplib::Request& req, httplib::Response& res) {
        const auto context = IntParam(req, "context");
        if (!context.ok()) return ReplyError(res, context.status());
        const bool best = req.get_param_value("choice") == "best";
        if (best && *context) {
          return ReplyError(res, grpc::StatusCode::INVALID_ARGUMENT,
                            "choose ?context=N or ?choice=best, not both");
        }
        auto queries = api::ParseQueries(req.body, "upload");
        if (!queries.ok()) return ReplyError(res, queries.status());
        if (queries->size() > kMaxSequences) {
          return ReplyError(res, grpc::StatusCode::INVALID_ARGUMENT,
                            absl::StrCat("upload: ", queries->size(), " sequences; at most ",
                                         kMaxSequences, " per request"));
        }
        v1::ConsoleClassifyResponse out;
        for (api::Query& q : *queries) {
          if (stopping_) {
            return ReplyError(res, grpc::StatusCode::UNAVAILABLE, "oldex-web is stopping");
          }
          v1::ClassifyRequest r;
          r.set_session(req.matches[1]);
          *r.mutable_sequence() = std::move(q.sequence);
          if (*context) r.set_context(**context);
          if (best) r.set_choice(v1::CONTEXT_CHOICE_BEST);
          v1::ClassifiedSequence* row = out.add_sequences();
          row->set_where(q.where);
          row->set_expected(q.expected);
          const grpc::Status st =
              net::UnaryCall(server.Opener(), *learner, &v1::Learner::Stub::Classify, r,
                             row->mutable_answer(), deadline());
          if (st.error_code() == grpc::StatusCode::INVALID_ARGUMENT) {
            row->set_error(st.error_message());  // this sequence's own problem
            continue;
          }
          if (!st.ok())
            return ReplyError(res, st.error_code(), q.where + ": " + st.error_message());
          if (!q.expected.empty()) {
            out.set_labelled(out.labelled() + 1);
            if (row->answer().label() == q.expected) out.set_correct(out.correct() + 1);
          }
        }
        Reply(res, out);
      });

  // Live events as Server-Sent Events (event_pump.h).
  http_->Get(R"(/api/sessions/([^/]+)/watch)", [this, &server](const httplib::Request& req,
                                                               httplib::Response& res) {
    auto from = IntParam(req, "from");
    if (!from.ok()) return ReplyError(res, from.status());
    int start = from->value_or(0), delivered = 0;
    // A browser reconnecting after losing the gateway names the last event it had:
    // ITERATION.N, the N-th event of that iteration.
    if (const std::string last = req.get_header_value("Last-Event-ID"); !last.empty()) {
      const std::size_t dot = last.find('.');
      int iteration = 0, n = 0;
      if (dot != std::string::npos && absl::SimpleAtoi(last.substr(0, dot), &iteration) &&
          absl::SimpleAtoi(last.substr(dot + 1), &n) && iteration >= 0 && n >= 0) {
        start = iteration, delivered = n;
      }
    }
    if (streams_.fetch_add(1) >= kMaxStreams) {
      streams_.fetch_sub(1);
      res.set_header("Retry-After", "5");
      return ReplyError(res, grpc::StatusCode::RESOURCE_EXHAUSTED,
                        absl::StrCat(kMaxStreams,
                                     " event streams are open; close a console "
                                     "tab or try again later"));
    }
    auto pump = std::make_shared<EventPump>(server, channel_, req.matches[1], start, delivered);
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Accel-Buffering", "no");
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, pump](std::size_t, httplib::DataSink& sink) {
          if (stopping_) {
            sink.done();
            return true;
          }
          // In slices, so that a stopping gateway is not held up by a quiet session.
          std::optional<std::string> frame = "";
          const auto keep_alive_at = std::chrono::steady_clock::now() + kKeepAlive;
          while (frame && frame->empty() && !stopping_ &&
                 std::chrono::steady_clock::now() < keep_alive_at) {
            frame = pump->Next(std::chrono::milliseconds(250));
          }
          if (!frame || stopping_) {
            sink.done();
            return true;
          }
          const std::string data = frame->empty() ? std::string(": keep-alive\n\n") : *frame;
          return sink.write(data.data(), data.size());
        },
        [this, pump](bool) {
          pump->Stop();
          streams_.fetch_sub(1);
        });
  });
}

}  // namespace oldex::web

// metrics.h — what the server counts, in Prometheus form.  The registry always exists; it is
// served over HTTP (text exposition) only when --metrics-listen is given, to anyone who can
// reach it or, with --metrics-auth, to callers whose HTTP Basic password is a token that may
// read the server (docs/server.md, "Metrics").
//
// Thread safety: all methods may be called from any thread (prometheus-cpp metrics are atomic).
#pragma once

#include <grpcpp/support/server_interceptor.h>
#include <prometheus/counter.h>
#include <prometheus/exposer.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"
#include "server/services/refusal_log.h"

namespace oldex::server {

class Metrics {
 public:
  Metrics();

  // Serve exposes /metrics on `address` (HOST:PORT), to anyone when `allow` is empty, else
  // behind HTTP Basic authentication, admitted when `allow` says yes to the password.
  // UNAVAILABLE if it cannot bind.
  absl::Status Serve(const std::string& address,
                     std::function<bool(const std::string& password)> allow = nullptr);

  // Counts one RPC of `method` ("/oldex.v1.Learner/Train") that ended with `code` (a
  // grpc::StatusCode number).  CallCounting() does it for every call the server handles.
  void CountCall(const std::string& method, int code);
  // Counts one observation received on a RobotLink stream, by the code it was answered with.
  void CountObservation(int code);
  void AddSequences(std::uint64_t accepted, std::uint64_t duplicates);
  // ObserveClassify records one Classify handler's time: `wall` from its start to its answer,
  // and `cpu`, the part of it its thread ran (the rest it waited for a core or a lock).
  void ObserveClassify(double wall_seconds, double cpu_seconds);
  // CountSessionsWith sets how the oldex_sessions gauge is read: `count` is called at every
  // scrape, so the gauge is right whatever changed the sessions (created, imported, deleted, a
  // lease taken or lost).  `count` must stay callable while this object exists.
  void CountSessionsWith(std::function<std::size_t()> count);

 private:
  class Scraped;  // what the exposer collects: the registry, with the gauges read at scrape time
  // Refresh sets the gauges read at scrape time.
  void Refresh();

  std::shared_ptr<prometheus::Registry> registry_;
  std::shared_ptr<Scraped> scraped_;
  prometheus::Family<prometheus::Counter>& calls_;
  prometheus::Family<prometheus::Counter>& observations_;
  prometheus::Counter& accepted_;
  prometheus::Counter& duplicates_;
  prometheus::Histogram& classify_seconds_;
  prometheus::Histogram& classify_cpu_seconds_;
  prometheus::Gauge& sessions_;
  std::mutex count_mu_;
  std::function<std::size_t()> count_sessions_;  // guarded by count_mu_
  // Last, so it is destroyed first: no scrape outlives what it reads.
  std::unique_ptr<prometheus::Exposer> exposer_;
};

// CallCounting: a server interceptor that counts every RPC, whatever service answered it and
// however it ended (unknown sessions, refused requests and the loading phase included), and
// hands each one's end to `refusals`, which logs the refused ones; the calls that
// ReportsItself() names (grpc_status.h) count themselves with CountCall and log their own ends.
std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> CallCounting(
    Metrics& metrics, RefusalLog& refusals);

}  // namespace oldex::server

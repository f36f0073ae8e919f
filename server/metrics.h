// metrics.h — what the server counts, in Prometheus form.  The registry always exists; it is
// served over HTTP (text exposition) only when --metrics-listen is given.
//
// Thread safety: all methods may be called from any thread (prometheus-cpp metrics are atomic).
#pragma once

#include <prometheus/counter.h>
#include <prometheus/exposer.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace oldex::server {

class Metrics {
 public:
  Metrics();

  // Serve exposes /metrics on `address` (HOST:PORT).  UNAVAILABLE if it cannot bind.
  absl::Status Serve(const std::string& address);

  // Counts one RPC of `method` that ended with `code` (a grpc::StatusCode number).
  void CountCall(const std::string& method, int code);
  void AddSequences(std::uint64_t accepted, std::uint64_t duplicates);
  void ObserveClassifySeconds(double seconds);
  void SetSessions(std::size_t n);

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  prometheus::Family<prometheus::Counter>& calls_;
  prometheus::Counter& accepted_;
  prometheus::Counter& duplicates_;
  prometheus::Histogram& classify_seconds_;
  prometheus::Gauge& sessions_;
};

}  // namespace oldex::server

#include "server/services/metrics.h"

#include <grpcpp/server_context.h>
#include <prometheus/collectable.h>

#include "absl/strings/str_cat.h"
#include "server/services/grpc_status.h"

namespace oldex::server {

class Metrics::Scraped final : public prometheus::Collectable {
 public:
  explicit Scraped(Metrics& metrics) : metrics_(metrics) {}
  std::vector<prometheus::MetricFamily> Collect() const override {
    metrics_.Refresh();
    return metrics_.registry_->Collect();
  }

 private:
  Metrics& metrics_;
};

namespace {

// ClassifyHistogram registers one of Classify's time histograms: buckets from 10 µs to 100 ms,
// fine enough to read a p99 near 50 µs.
prometheus::Histogram& ClassifyHistogram(prometheus::Registry& registry, const std::string& name,
                                         const std::string& help) {
  return prometheus::BuildHistogram().Name(name).Help(help).Register(registry).Add(
      {}, prometheus::Histogram::BucketBoundaries{0.00001, 0.000025, 0.00005, 0.0001, 0.00025,
                                                  0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.1});
}

}  // namespace

Metrics::Metrics()
    : registry_(std::make_shared<prometheus::Registry>()),
      calls_(prometheus::BuildCounter()
                 .Name("oldex_rpc_calls_total")
                 .Help("RPCs handled, by method and gRPC status code")
                 .Register(*registry_)),
      observations_(prometheus::BuildCounter()
                        .Name("oldex_robot_observations_total")
                        .Help("Observations received on RobotLink streams, by answer code")
                        .Register(*registry_)),
      accepted_(prometheus::BuildCounter()
                    .Name("oldex_sequences_trained_total")
                    .Help("Sequences stored and trained")
                    .Register(*registry_)
                    .Add({})),
      duplicates_(prometheus::BuildCounter()
                      .Name("oldex_sequences_duplicate_total")
                      .Help("Re-sent sequences acknowledged again and not trained")
                      .Register(*registry_)
                      .Add({})),
      classify_seconds_(ClassifyHistogram(*registry_, "oldex_classify_seconds",
                                          "Classify handler time, wall clock: authentication, "
                                          "rate limits, the session's snapshot, the tree and "
                                          "the answer")),
      classify_cpu_seconds_(ClassifyHistogram(*registry_, "oldex_classify_cpu_seconds",
                                              "Classify handler time its thread ran (the rest of "
                                              "oldex_classify_seconds it waited for a core or a "
                                              "lock)")),
      sessions_(prometheus::BuildGauge()
                    .Name("oldex_sessions")
                    .Help("Sessions hosted")
                    .Register(*registry_)
                    .Add({})) {
  scraped_ = std::make_shared<Scraped>(*this);
}

absl::Status Metrics::Serve(const std::string& address,
                            std::function<bool(const std::string& password)> allow) {
  try {
    exposer_ = std::make_unique<prometheus::Exposer>(address);
  } catch (const std::exception& e) {
    return absl::UnavailableError(
        absl::StrCat("cannot serve metrics on ", address, ": ", e.what()));
  }
  if (allow) {
    exposer_->RegisterAuth(
        [allow = std::move(allow)](const std::string&, const std::string& password) {
          return allow(password);
        },
        "oldex-server metrics");
  }
  exposer_->RegisterCollectable(scraped_);
  return absl::OkStatus();
}

void Metrics::CountCall(const std::string& method, int code) {
  calls_.Add({{"method", method}, {"code", std::to_string(code)}}).Increment();
}

void Metrics::CountObservation(int code) {
  observations_.Add({{"code", std::to_string(code)}}).Increment();
}

void Metrics::AddSequences(std::uint64_t accepted, std::uint64_t duplicates) {
  accepted_.Increment(static_cast<double>(accepted));
  duplicates_.Increment(static_cast<double>(duplicates));
}

void Metrics::ObserveClassify(double wall_seconds, double cpu_seconds) {
  classify_seconds_.Observe(wall_seconds);
  classify_cpu_seconds_.Observe(cpu_seconds);
}

void Metrics::CountSessionsWith(std::function<std::size_t()> count) {
  std::lock_guard lock(count_mu_);
  count_sessions_ = std::move(count);
}

void Metrics::Refresh() {
  std::lock_guard lock(count_mu_);
  if (count_sessions_) sessions_.Set(static_cast<double>(count_sessions_()));
}

namespace {

class CallCounter final : public grpc::experimental::Interceptor {
 public:
  CallCounter(grpc::experimental::ServerRpcInfo* info, Metrics& metrics, RefusalLog& refusals)
      : info_(info), metrics_(metrics), refusals_(refusals) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      const grpc::Status status = methods->GetSendStatus();
      metrics_.CountCall(info_->method(), static_cast<int>(status.error_code()));
      if (!status.ok()) refusals_.Refused(info_->method(), info_->server_context()->peer(), status);
    }
    methods->Proceed();
  }

 private:
  grpc::experimental::ServerRpcInfo* const info_;  // outlives its interceptors
  Metrics& metrics_;
  RefusalLog& refusals_;
};

class CallCounterFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  CallCounterFactory(Metrics& metrics, RefusalLog& refusals)
      : metrics_(metrics), refusals_(refusals) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override {
    return ReportsItself(info->method()) ? nullptr : new CallCounter(info, metrics_, refusals_);
  }

 private:
  Metrics& metrics_;
  RefusalLog& refusals_;
};

}  // namespace

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> CallCounting(
    Metrics& metrics, RefusalLog& refusals) {
  return std::make_unique<CallCounterFactory>(metrics, refusals);
}

}  // namespace oldex::server

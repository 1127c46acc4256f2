#include "rpc/health_service.h"

#include <chrono>

namespace orthonet {

using grpc::health::v1::HealthCheckResponse;

bool HealthService::Known(const std::string& service) {
  return service.empty() || service == "orthonet.v1.Recognizer" || service == kStoreService;
}

bool HealthService::Serving(const std::string& service) const {
  return service == kStoreService ? serving_ && store_reachable_ : serving_;
}

void HealthService::SetStoreReachable(bool reachable) {
  {
    std::lock_guard lock(mu_);
    if (shut_down_ || store_reachable_ == reachable) return;
    store_reachable_ = reachable;
    ++version_;
  }
  changed_.notify_all();
}

void HealthService::Set(bool serving) {
  {
    std::lock_guard lock(mu_);
    if (shut_down_ || serving_ == serving) return;
    serving_ = serving;
    ++version_;
  }
  changed_.notify_all();
}

void HealthService::Shutdown() {
  {
    std::lock_guard lock(mu_);
    shut_down_ = true;
    serving_ = false;
    ++version_;
  }
  changed_.notify_all();
}

grpc::Status HealthService::Check(grpc::ServerContext*,
                                  const grpc::health::v1::HealthCheckRequest* req,
                                  HealthCheckResponse* resp) {
  if (!Known(req->service())) {
    return {grpc::StatusCode::NOT_FOUND, "unknown service '" + req->service() +
                                             "'; orthonetd reports '', orthonet.v1.Recognizer "
                                             "and orthonet.v1.MemoryStore"};
  }
  std::lock_guard lock(mu_);
  resp->set_status(Serving(req->service()) ? HealthCheckResponse::SERVING
                                           : HealthCheckResponse::NOT_SERVING);
  return grpc::Status::OK;
}

bool HealthService::WaitWatchersDone(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock lock(mu_);
  return changed_.wait_until(lock, deadline, [this] { return watching_ == 0; });
}

grpc::Status HealthService::Watch(grpc::ServerContext* ctx,
                                  const grpc::health::v1::HealthCheckRequest* req,
                                  grpc::ServerWriter<HealthCheckResponse>* writer) {
  {
    std::lock_guard lock(mu_);
    ++watching_;
  }
  const grpc::Status status = WatchUntilDone(ctx, req->service(), writer);
  {
    std::lock_guard lock(mu_);
    --watching_;
  }
  changed_.notify_all();
  return status;
}

grpc::Status HealthService::WatchUntilDone(grpc::ServerContext* ctx, const std::string& service,
                                           grpc::ServerWriter<HealthCheckResponse>* writer) {
  const bool known = Known(service);
  std::unique_lock lock(mu_);
  std::uint64_t sent = version_ + 1;  // differs: the first status goes out at once
  for (;;) {
    if (sent != version_) {
      sent = version_;
      HealthCheckResponse resp;
      resp.set_status(!known             ? HealthCheckResponse::SERVICE_UNKNOWN
                      : Serving(service) ? HealthCheckResponse::SERVING
                                         : HealthCheckResponse::NOT_SERVING);
      const bool last = shut_down_;
      lock.unlock();
      if (!writer->Write(resp) || last) return grpc::Status::OK;  // client gone, or shutting down
      lock.lock();
    }
    // A sync stream learns of a client that went away only by looking: poll while waiting.
    changed_.wait_for(lock, std::chrono::milliseconds(200));
    if (ctx->IsCancelled()) return grpc::Status::CANCELLED;
  }
}

}  // namespace orthonet

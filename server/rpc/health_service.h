// HealthService: grpc.health.v1.Health for orthonetd. gRPC's built-in health service starts out
// SERVING and can only be told otherwise once the server runs, so a client polling it at start-up
// could see SERVING before the memory was loaded (seen under ThreadSanitizer: the first Recognize
// then got "still loading"). This one is NOT_SERVING until Set(true). The overall status ("")
// and "orthonet.v1.Recognizer" are the same. "orthonet.v1.MemoryStore" says whether the memory's
// store takes writes: NOT_SERVING while its database server is unreachable (recognition goes on
// from RAM then, so the overall status stays SERVING). Other names are unknown.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "grpc/health/v1/health.grpc.pb.h"

namespace orthonet {

class HealthService final : public grpc::health::v1::Health::Service {
 public:
  void Set(bool serving);
  // The memory store's reachability ("orthonet.v1.MemoryStore"); reachable until told otherwise.
  void SetStoreReachable(bool reachable);
  static constexpr const char* kStoreService = "orthonet.v1.MemoryStore";
  // NOT_SERVING for good; every Watch stream sends it and ends.
  void Shutdown();
  // After Shutdown: waits (until `deadline`) for every Watch stream to have sent its last status
  // and ended, so that gRPC's Shutdown does not cancel a NOT_SERVING still on its way.
  bool WaitWatchersDone(std::chrono::steady_clock::time_point deadline);

  grpc::Status Check(grpc::ServerContext* ctx, const grpc::health::v1::HealthCheckRequest* req,
                     grpc::health::v1::HealthCheckResponse* resp) override;
  grpc::Status Watch(grpc::ServerContext* ctx, const grpc::health::v1::HealthCheckRequest* req,
                     grpc::ServerWriter<grpc::health::v1::HealthCheckResponse>* writer) override;

 private:
  static bool Known(const std::string& service);
  // Under mu_.
  bool Serving(const std::string& service) const;
  grpc::Status WatchUntilDone(grpc::ServerContext* ctx, const std::string& service,
                              grpc::ServerWriter<grpc::health::v1::HealthCheckResponse>* writer);

  std::mutex mu_;
  std::condition_variable changed_;
  bool serving_ = false;
  bool store_reachable_ = true;
  bool shut_down_ = false;
  std::uint64_t version_ = 0;  // bumped on every change, so watchers notice
  std::size_t watching_ = 0;   // Watch streams not yet ended
};

}  // namespace orthonet

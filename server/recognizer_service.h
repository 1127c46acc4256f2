// RecognizerService: the orthonet.v1.Recognizer RPCs. Thin: translates messages, calls core
// (validation, frame, encoder) and LearnedMemory, maps Status onto gRPC codes, logs one line each.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>

#include "access_control.h"
#include "config.h"
#include "learned_memory.h"
#include "orthonet/core/batching_encoder.h"
#include "orthonet/core/encoder.h"
#include "orthonet/v1/orthonet.grpc.pb.h"
#include "recent_views.h"
#include "request_gate.h"
#include "rpc_stats.h"

namespace orthonet {

class RecognizerService final : public v1::Recognizer::Service {
 public:
  RecognizerService(const ServerConfig& config, const Encoder& encoder, MemoryStore& db,
                    AccessControl access = {});

  // Until this is called every RPC answers UNAVAILABLE ("still loading").
  void SetMemory(LearnedMemory* memory) { memory_.store(memory); }
  // Replaces the tokens (SIGHUP re-reads the tokens file); calls in flight keep the old ones.
  void SetAccess(AccessControl access);
  // Shutdown, first step: from now on new calls answer UNAVAILABLE; the running ones go on.
  void StopAccepting();
  // Waits until the handlers still running have returned (gRPC then sends their answers, within
  // the short deadline main.cpp gives Shutdown) or `deadline` passes; true if none is left.
  bool WaitForHandlers(std::chrono::steady_clock::time_point deadline);
  std::size_t handlers_running() const;

  grpc::Status Recognize(grpc::ServerContext* ctx, const v1::RecognizeRequest* req,
                         v1::RecognizeResponse* resp) override;
  grpc::Status Teach(grpc::ServerContext* ctx, const v1::TeachRequest* req,
                     v1::TeachResponse* resp) override;
  grpc::Status Correct(grpc::ServerContext* ctx, const v1::CorrectRequest* req,
                       v1::CorrectResponse* resp) override;
  grpc::Status ListCategories(grpc::ServerContext* ctx, const v1::ListCategoriesRequest* req,
                              v1::ListCategoriesResponse* resp) override;
  grpc::Status GetMemoryInfo(grpc::ServerContext* ctx, const v1::GetMemoryInfoRequest* req,
                             v1::GetMemoryInfoResponse* resp) override;
  grpc::Status GetCategory(grpc::ServerContext* ctx, const v1::GetCategoryRequest* req,
                           v1::GetCategoryResponse* resp) override;
  grpc::Status ForgetCategory(grpc::ServerContext* ctx, const v1::ForgetCategoryRequest* req,
                              v1::ForgetCategoryResponse* resp) override;
  grpc::Status DeleteView(grpc::ServerContext* ctx, const v1::DeleteViewRequest* req,
                          v1::DeleteViewResponse* resp) override;
  grpc::Status RenameCategory(grpc::ServerContext* ctx, const v1::RenameCategoryRequest* req,
                              v1::RenameCategoryResponse* resp) override;
  grpc::Status Backup(grpc::ServerContext* ctx, const v1::BackupRequest* req,
                      v1::BackupResponse* resp) override;
  grpc::Status GetStats(grpc::ServerContext* ctx, const v1::GetStatsRequest* req,
                        v1::GetStatsResponse* resp) override;

 private:
  // The handlers; the public overrides call them inside an exception guard that also holds a
  // pass of the shutdown gate.
  template <typename F>
  grpc::Status Guarded(const char* method, grpc::ServerContext* ctx, F&& body);
  grpc::Status RecognizeImpl(grpc::ServerContext* ctx, const v1::RecognizeRequest* req,
                             v1::RecognizeResponse* resp);
  grpc::Status TeachImpl(grpc::ServerContext* ctx, const v1::TeachRequest* req,
                         v1::TeachResponse* resp);
  grpc::Status CorrectImpl(grpc::ServerContext* ctx, const v1::CorrectRequest* req,
                           v1::CorrectResponse* resp);
  grpc::Status ListCategoriesImpl(grpc::ServerContext* ctx, const v1::ListCategoriesRequest* req,
                                  v1::ListCategoriesResponse* resp);
  grpc::Status GetMemoryInfoImpl(grpc::ServerContext* ctx, const v1::GetMemoryInfoRequest* req,
                                 v1::GetMemoryInfoResponse* resp);
  grpc::Status GetCategoryImpl(grpc::ServerContext* ctx, const v1::GetCategoryRequest* req,
                               v1::GetCategoryResponse* resp);
  grpc::Status ForgetCategoryImpl(grpc::ServerContext* ctx, const v1::ForgetCategoryRequest* req,
                                  v1::ForgetCategoryResponse* resp);
  grpc::Status DeleteViewImpl(grpc::ServerContext* ctx, const v1::DeleteViewRequest* req,
                              v1::DeleteViewResponse* resp);
  grpc::Status RenameCategoryImpl(grpc::ServerContext* ctx, const v1::RenameCategoryRequest* req,
                                  v1::RenameCategoryResponse* resp);
  grpc::Status BackupImpl(grpc::ServerContext* ctx, const v1::BackupRequest* req,
                          v1::BackupResponse* resp);
  grpc::Status GetStatsImpl(grpc::ServerContext* ctx, const v1::GetStatsRequest* req,
                            v1::GetStatsResponse* resp);

  struct Encoded {
    PreparedObject object;
    std::shared_ptr<NewView> view;
  };
  StatusOr<PreparedObject> PrepareCloud(const v1::PointCloud& msg) const;
  static std::shared_ptr<NewView> MakeView(const PreparedObject& object, Descriptor descriptor);
  // Encodes through the encoder (queued, if it is a BatchingEncoder) within the caller's deadline;
  // `arrival` (announced when the request began) is withdrawn as the objects are submitted.
  // Under overload, refuses (RESOURCE_EXHAUSTED) before the decode of a request that the encoder
  // queue could not take anyway.
  Status RoomInQueue(std::size_t objects) const;
  StatusOr<Encoded> EncodeCloud(const grpc::ServerContext* ctx, BatchingEncoder::Arrival& arrival,
                                const v1::PointCloud& msg) const;
  StatusOr<std::vector<Descriptor>> EncodeForCaller(
      const grpc::ServerContext* ctx, BatchingEncoder::Arrival& arrival,
      std::span<const PreparedObject* const> objects) const;
  // The descriptors to store for `objects`: each under every frame of the memory's
  // stored_frames, all in one EncodeForCaller; `own` as EncodeForMemory's (descriptors already
  // encoded in an object's own frame are not encoded again).
  StatusOr<std::vector<Descriptor>> EncodeToStore(
      const grpc::ServerContext* ctx, BatchingEncoder::Arrival& arrival,
      std::span<const PreparedObject* const> objects, StoredFrames frames,
      std::span<const Descriptor* const> own = {}) const;
  template <typename Response>
  grpc::Status StoreViews(grpc::ServerContext* ctx, const std::string& category, ViewSource source,
                          std::vector<NewView> views, const std::string& request_id, Response* resp,
                          std::string* detail);

  const ServerConfig& config_;
  const Encoder& encoder_;
  const BatchingEncoder* queue_;  // encoder_ if it queues work, else null
  MemoryStore& db_;
  DistanceKind distance_;
  float unknown_distance_;
  NeighbourRule rule_;  // config's neighbours and vote_rule, "auto" resolved by the encoder
  std::atomic<LearnedMemory*> memory_{nullptr};
  RecentViews recent_;
  std::string backup_dir_;
  grpc::Status Allow(const grpc::ServerContext* ctx, Role needed, const char* method) const;
  mutable std::mutex access_mu_;
  std::shared_ptr<const AccessControl> access_;
  RpcStats stats_;
  RequestGate gate_;
};

}  // namespace orthonet

// RecognizerServiceImpl: the orthonet.v1.Recognizer RPCs. Thin: each handler runs in one pipeline
// (Serve: gate, guard, log, statistics and its RpcPolicy's checks), translates the request
// (proto_convert.h), calls the app (RecognitionPipeline: recognize, teach, correct; the learned
// memory's edits; Operations: reads, backup, classifier training) and translates the answer.
// Handlers never reach the store themselves.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>

#include "app/learned_memory.h"
#include "app/operations.h"
#include "app/recognition_pipeline.h"
#include "app/server_config.h"
#include "orthonet/core/encoders/batching_encoder.h"
#include "orthonet/core/encoders/encoder.h"
#include "orthonet/v1/orthonet.grpc.pb.h"
#include "rpc/access_control.h"
#include "rpc/request_gate.h"
#include "rpc/rpc_policy.h"
#include "rpc/rpc_stats.h"
#include "rpc/stream_frames.h"

namespace orthonet {

class RecognizerServiceImpl final : public v1::Recognizer::Service {
 public:
  // `queue` is `encoder` when it batches across requests (the CNN's BatchingEncoder), else null.
  RecognizerServiceImpl(const ServerConfig& config, const Encoder& encoder,
                        const BatchingEncoder* queue, MemoryStore& db, AccessControl access = {});

  // Until this is called every RPC answers UNAVAILABLE ("still loading").
  void SetMemory(LearnedMemory* memory) { memory_.store(memory); }
  // Why the memory's store takes no writes now ("" when it does), for GetMemoryInfo.
  void SetStoreProblem(std::string problem);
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
  grpc::Status RecognizeScene(grpc::ServerContext* ctx, const v1::RecognizeSceneRequest* req,
                              v1::RecognizeSceneResponse* resp) override;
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
  grpc::Status GetViewImages(grpc::ServerContext* ctx, const v1::GetViewImagesRequest* req,
                             v1::GetViewImagesResponse* resp) override;
  grpc::Status GetStreamFrame(grpc::ServerContext* ctx, const v1::GetStreamFrameRequest* req,
                              v1::GetStreamFrameResponse* resp) override;
  grpc::Status ForgetCategory(grpc::ServerContext* ctx, const v1::ForgetCategoryRequest* req,
                              v1::ForgetCategoryResponse* resp) override;
  grpc::Status DeleteView(grpc::ServerContext* ctx, const v1::DeleteViewRequest* req,
                          v1::DeleteViewResponse* resp) override;
  grpc::Status RenameCategory(grpc::ServerContext* ctx, const v1::RenameCategoryRequest* req,
                              v1::RenameCategoryResponse* resp) override;
  grpc::Status Backup(grpc::ServerContext* ctx, const v1::BackupRequest* req,
                      v1::BackupResponse* resp) override;
  grpc::Status TrainClassifier(grpc::ServerContext* ctx, const v1::TrainClassifierRequest* req,
                               v1::TrainClassifierResponse* resp) override;
  grpc::Status GetClassifierInfo(grpc::ServerContext* ctx, const v1::GetClassifierInfoRequest* req,
                                 v1::GetClassifierInfoResponse* resp) override;
  grpc::Status GetStats(grpc::ServerContext* ctx, const v1::GetStatsRequest* req,
                        v1::GetStatsResponse* resp) override;

 private:
  // What a handler gets: the memory (when its policy needs it) and the detail its log line shows.
  struct Call {
    LearnedMemory* memory = nullptr;
    std::string detail;
  };
  // The one pipeline of every RPC: the shutdown gate (UNAVAILABLE once shutdown began), the
  // exception guard (INTERNAL), the log line and statistics, then the policy's checks (token
  // role, writable memory, loaded memory), then `handler(call)`.
  template <typename Handler>
  grpc::Status Serve(const RpcPolicy& policy, grpc::ServerContext* ctx, Handler&& handler);
  grpc::Status Allow(const grpc::ServerContext* ctx, Role needed, const char* method) const;
  // min_memory_version: waits until the memory has applied it, within the call's deadline and
  // kMaxVersionWait; UNAVAILABLE naming both versions when it does not get there.
  static grpc::Status AwaitVersion(const LearnedMemory& memory, std::uint64_t version,
                                   const grpc::ServerContext* ctx);
  static constexpr std::chrono::seconds kMaxVersionWait{5};
  // Answered this long before the client's deadline, so that the UNAVAILABLE (which says what to
  // do) reaches it rather than its own DEADLINE_EXCEEDED.
  static constexpr std::chrono::milliseconds kVersionAnswerMargin{100};

  const ServerConfig& config_;
  const Encoder& encoder_;
  std::atomic<LearnedMemory*> memory_{nullptr};
  RecognitionPipeline recognition_;
  Operations operations_;
  // Each camera stream's last frame and answer (GetStreamFrame).
  StreamFrames stream_frames_;
  mutable std::mutex store_mu_;
  std::string store_problem_;
  mutable std::mutex access_mu_;
  std::shared_ptr<const AccessControl> access_;
  RpcStats stats_;
  RequestGate gate_;
};

}  // namespace orthonet

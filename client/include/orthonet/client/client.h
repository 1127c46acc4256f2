// orthonet::Client: a thin synchronous C++ client for orthonetd. One method per RPC; every call has
// a deadline. Depends only on the generated orthonet.v1 API (no PCL, no core).
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "orthonet/v1/orthonet.grpc.pb.h"

namespace orthonet {

struct ClientOptions {
  // Deadline of each call.
  std::chrono::milliseconds timeout{10000};
  // Sent as "orthonet-client" metadata; the daemon stores it with every view this client teaches.
  std::string client_name;
  // Largest message the client sends or accepts.
  int max_message_bytes = 64 << 20;
  // Bearer token for a daemon with tokens_file (sent as "authorization: Bearer TOKEN").
  std::string token{};
  // TLS: the CA (PEM text) that signed the daemon's certificate; empty = plaintext. For mutual
  // TLS also this client's certificate chain and key (PEM text).
  std::string tls_root_ca{}, tls_cert{}, tls_key{};
};

// A channel to `target` as ClientOptions asks (TLS when tls_root_ca is set, message sizes), for
// a process that makes many Clients over one connection (one per caller's token, say).
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target, const ClientOptions& options);

// The outcome of one call: the gRPC status, and the response when status is OK.
template <typename Response>
struct Reply {
  grpc::Status status;
  Response response;
  bool ok() const { return status.ok(); }
};

class Client {
 public:
  // target: "host:port" or "unix:/path"; plaintext.
  explicit Client(const std::string& target, ClientOptions options = {});
  // Uses an existing channel (TLS, custom arguments).
  Client(std::shared_ptr<grpc::Channel> channel, ClientOptions options);

  Reply<v1::RecognizeResponse> Recognize(const v1::PointCloud& cloud, std::uint32_t top_k = 0);
  // With every field of the request (min_memory_version: read another daemon's write).
  Reply<v1::RecognizeResponse> Recognize(const v1::RecognizeRequest& request);
  // A view of the object the client tracks as `track_id`: the response's `track` answers from
  // every view of that track so far (RecognizeRequest.track_id).
  Reply<v1::RecognizeResponse> RecognizeInTrack(const v1::PointCloud& cloud,
                                                const std::string& track_id,
                                                std::uint32_t top_k = 0);
  // Teach a track's key views (TeachRequest.track_id): a turntable sequence in one call.
  Reply<v1::TeachResponse> TeachTrack(const std::string& category, const std::string& track_id,
                                      const std::string& request_id = "");
  // Correct a track: its key views are stored under `category`.
  Reply<v1::CorrectResponse> CorrectTrack(const std::string& track_id, const std::string& category,
                                          const std::string& request_id = "");
  // Teach of views that all show one named object (TeachRequest.object).
  Reply<v1::TeachResponse> TeachObject(const std::string& category, const std::string& object,
                                       const std::vector<v1::PointCloud>& views,
                                       const std::string& request_id = "",
                                       std::uint32_t camera_views = 0);
  // camera_views: TeachRequest.camera_views (for complete models).
  Reply<v1::TeachResponse> Teach(const std::string& category,
                                 const std::vector<v1::PointCloud>& views,
                                 const std::string& request_id = "",
                                 std::uint32_t camera_views = 0);
  // Every object on the table in a whole frame, each recognized (see RecognizeScene).
  Reply<v1::RecognizeSceneResponse> RecognizeScene(const v1::PointCloud& scene,
                                                   const v1::SceneOptions& options = {});
  // With every field of the request: stream_id and world_from_camera follow the objects of a
  // camera stream from frame to frame (SceneObject.track_id, each object's track answer).
  Reply<v1::RecognizeSceneResponse> RecognizeScene(const v1::RecognizeSceneRequest& request);
  // Teach views of recent Recognize / RecognizeScene answers by their view_ids (no cloud resent).
  Reply<v1::TeachResponse> TeachViews(const std::string& category,
                                      const std::vector<std::string>& view_ids,
                                      const std::string& request_id = "");
  // Correct the answer of a recent Recognize by its view_id.
  Reply<v1::CorrectResponse> CorrectView(const std::string& view_id, const std::string& category,
                                         const std::string& request_id = "");
  // Correct with the cloud sent along.
  Reply<v1::CorrectResponse> CorrectCloud(const v1::PointCloud& cloud, const std::string& category,
                                          const std::string& request_id = "");
  Reply<v1::ListCategoriesResponse> ListCategories();
  Reply<v1::GetMemoryInfoResponse> GetMemoryInfo();
  // Memory management.
  Reply<v1::GetCategoryResponse> GetCategory(const std::string& category);
  // A camera stream's last frame and its answer (after_frame: the frame already held; when it is
  // still the last, the answer says unchanged and carries none).
  Reply<v1::GetStreamFrameResponse> GetStreamFrame(const std::string& stream_id,
                                                   std::uint64_t after_frame = 0);
  // A stored view's three projections as PNG images (what the CNN sees of it).
  Reply<v1::GetViewImagesResponse> GetViewImages(std::uint64_t view_id);
  Reply<v1::ForgetCategoryResponse> ForgetCategory(const std::string& category);
  Reply<v1::DeleteViewResponse> DeleteView(std::uint64_t view_id);
  Reply<v1::RenameCategoryResponse> RenameCategory(const std::string& category,
                                                   const std::string& new_name);
  // file_name empty: a time-stamped name chosen by the daemon.
  Reply<v1::BackupResponse> Backup(const std::string& file_name = "");
  Reply<v1::GetStatsResponse> GetStats();
  // The trained classifier head: start a training (request.wait: return when it is done, which
  // needs options.timeout longer than the training), and follow it.
  Reply<v1::TrainClassifierResponse> TrainClassifier(
      const v1::TrainClassifierRequest& request = {});
  Reply<v1::GetClassifierInfoResponse> GetClassifierInfo();
  // Starts a training and polls GetClassifierInfo every `poll` until it is over (or the call
  // fails); the last info tells whether a head is ready or what went wrong.
  Reply<v1::GetClassifierInfoResponse> TrainClassifierAndWait(
      v1::TrainClassifierRequest request = {},
      std::chrono::milliseconds poll = std::chrono::milliseconds(500));

  // Waits until the channel is connected (true) or the timeout passes (false).
  bool WaitForConnected(std::chrono::milliseconds timeout);

 private:
  void Prepare(grpc::ClientContext* ctx) const;
  // One unary call with this client's deadline and metadata.
  template <typename Request, typename Response>
  Reply<Response> Call(grpc::Status (v1::Recognizer::Stub::*method)(grpc::ClientContext*,
                                                                    const Request&, Response*),
                       const Request& request) {
    Reply<Response> r;
    grpc::ClientContext ctx;
    Prepare(&ctx);
    r.status = (stub_.get()->*method)(&ctx, request, &r.response);
    return r;
  }

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Recognizer::Stub> stub_;
  ClientOptions options_;
};

// Cloud helpers.
// From flat x, y, z triples (xyz.size() must be a multiple of 3).
v1::PointCloud CloudFromXyz(std::span<const float> xyz, const std::string& frame_id = "");
// Reads a PCD file's bytes into PointCloud.pcd (the daemon decodes it). False if unreadable.
bool CloudFromPcdFile(const std::string& path, v1::PointCloud* cloud, std::string* error);

}  // namespace orthonet

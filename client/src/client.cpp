#include "orthonet/client/client.h"

#include <fstream>
#include <sstream>
#include <thread>

namespace orthonet {

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           const ClientOptions& options) {
  grpc::ChannelArguments args;
  args.SetMaxSendMessageSize(options.max_message_bytes);
  args.SetMaxReceiveMessageSize(options.max_message_bytes);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (!options.tls_root_ca.empty()) {
    grpc::SslCredentialsOptions tls;
    tls.pem_root_certs = options.tls_root_ca;
    tls.pem_cert_chain = options.tls_cert;
    tls.pem_private_key = options.tls_key;
    credentials = grpc::SslCredentials(tls);
  }
  return grpc::CreateCustomChannel(target, credentials, args);
}

Client::Client(const std::string& target, ClientOptions options)
    : Client(MakeChannel(target, options), options) {}

Client::Client(std::shared_ptr<grpc::Channel> channel, ClientOptions options)
    : channel_(std::move(channel)),
      stub_(v1::Recognizer::NewStub(channel_)),
      options_(std::move(options)) {}

void Client::Prepare(grpc::ClientContext* ctx) const {
  ctx->set_deadline(std::chrono::system_clock::now() + options_.timeout);
  if (!options_.client_name.empty()) ctx->AddMetadata("orthonet-client", options_.client_name);
  if (!options_.token.empty()) ctx->AddMetadata("authorization", "Bearer " + options_.token);
}

bool Client::WaitForConnected(std::chrono::milliseconds timeout) {
  return channel_->WaitForConnected(std::chrono::system_clock::now() + timeout);
}

Reply<v1::RecognizeResponse> Client::Recognize(const v1::PointCloud& cloud, std::uint32_t top_k) {
  v1::RecognizeRequest req;
  *req.mutable_cloud() = cloud;
  req.set_top_k(top_k);
  return Call(&v1::Recognizer::Stub::Recognize, req);
}

Reply<v1::RecognizeResponse> Client::Recognize(const v1::RecognizeRequest& request) {
  return Call(&v1::Recognizer::Stub::Recognize, request);
}

Reply<v1::TeachResponse> Client::Teach(const std::string& category,
                                       const std::vector<v1::PointCloud>& views,
                                       const std::string& request_id, std::uint32_t camera_views) {
  return TeachObject(category, "", views, request_id, camera_views);  // '' = no object named
}

Reply<v1::TeachResponse> Client::TeachObject(const std::string& category, const std::string& object,
                                             const std::vector<v1::PointCloud>& views,
                                             const std::string& request_id,
                                             std::uint32_t camera_views) {
  v1::TeachRequest req;
  req.set_category(category);
  req.set_object(object);
  for (const auto& v : views) *req.add_views() = v;
  req.set_request_id(request_id);
  req.set_camera_views(camera_views);
  return Call(&v1::Recognizer::Stub::Teach, req);
}

Reply<v1::RecognizeSceneResponse> Client::RecognizeScene(const v1::PointCloud& scene,
                                                         const v1::SceneOptions& options) {
  v1::RecognizeSceneRequest req;
  *req.mutable_cloud() = scene;
  *req.mutable_options() = options;
  return Call(&v1::Recognizer::Stub::RecognizeScene, req);
}

Reply<v1::RecognizeSceneResponse> Client::RecognizeScene(const v1::RecognizeSceneRequest& request) {
  return Call(&v1::Recognizer::Stub::RecognizeScene, request);
}

Reply<v1::TeachResponse> Client::TeachViews(const std::string& category,
                                            const std::vector<std::string>& view_ids,
                                            const std::string& request_id) {
  v1::TeachRequest req;
  req.set_category(category);
  for (const auto& id : view_ids) req.add_view_ids(id);
  req.set_request_id(request_id);
  return Call(&v1::Recognizer::Stub::Teach, req);
}

Reply<v1::RecognizeResponse> Client::RecognizeInTrack(const v1::PointCloud& cloud,
                                                      const std::string& track_id,
                                                      std::uint32_t top_k) {
  v1::RecognizeRequest req;
  *req.mutable_cloud() = cloud;
  req.set_top_k(top_k);
  req.set_track_id(track_id);
  return Recognize(req);
}

Reply<v1::TeachResponse> Client::TeachTrack(const std::string& category,
                                            const std::string& track_id,
                                            const std::string& request_id) {
  v1::TeachRequest req;
  req.set_category(category);
  req.set_track_id(track_id);
  req.set_request_id(request_id);
  return Call(&v1::Recognizer::Stub::Teach, req);
}

Reply<v1::CorrectResponse> Client::CorrectTrack(const std::string& track_id,
                                                const std::string& category,
                                                const std::string& request_id) {
  v1::CorrectRequest req;
  req.set_track_id(track_id);
  req.set_category(category);
  req.set_request_id(request_id);
  return Call(&v1::Recognizer::Stub::Correct, req);
}

Reply<v1::CorrectResponse> Client::CorrectView(const std::string& view_id,
                                               const std::string& category,
                                               const std::string& request_id) {
  v1::CorrectRequest req;
  req.set_view_id(view_id);
  req.set_category(category);
  req.set_request_id(request_id);
  return Call(&v1::Recognizer::Stub::Correct, req);
}

Reply<v1::CorrectResponse> Client::CorrectCloud(const v1::PointCloud& cloud,
                                                const std::string& category,
                                                const std::string& request_id) {
  v1::CorrectRequest req;
  *req.mutable_cloud() = cloud;
  req.set_category(category);
  req.set_request_id(request_id);
  return Call(&v1::Recognizer::Stub::Correct, req);
}

Reply<v1::ListCategoriesResponse> Client::ListCategories() {
  return Call(&v1::Recognizer::Stub::ListCategories, v1::ListCategoriesRequest());
}

Reply<v1::GetMemoryInfoResponse> Client::GetMemoryInfo() {
  return Call(&v1::Recognizer::Stub::GetMemoryInfo, v1::GetMemoryInfoRequest());
}

Reply<v1::GetCategoryResponse> Client::GetCategory(const std::string& category) {
  v1::GetCategoryRequest req;
  req.set_category(category);
  return Call(&v1::Recognizer::Stub::GetCategory, req);
}

Reply<v1::GetStreamFrameResponse> Client::GetStreamFrame(const std::string& stream_id,
                                                         std::uint64_t after_frame) {
  v1::GetStreamFrameRequest req;
  req.set_stream_id(stream_id);
  req.set_after_frame(after_frame);
  return Call(&v1::Recognizer::Stub::GetStreamFrame, req);
}

Reply<v1::GetViewImagesResponse> Client::GetViewImages(std::uint64_t view_id) {
  v1::GetViewImagesRequest req;
  req.set_view_id(view_id);
  return Call(&v1::Recognizer::Stub::GetViewImages, req);
}

Reply<v1::ForgetCategoryResponse> Client::ForgetCategory(const std::string& category) {
  v1::ForgetCategoryRequest req;
  req.set_category(category);
  return Call(&v1::Recognizer::Stub::ForgetCategory, req);
}

Reply<v1::DeleteViewResponse> Client::DeleteView(std::uint64_t view_id) {
  v1::DeleteViewRequest req;
  req.set_view_id(view_id);
  return Call(&v1::Recognizer::Stub::DeleteView, req);
}

Reply<v1::RenameCategoryResponse> Client::RenameCategory(const std::string& category,
                                                         const std::string& new_name) {
  v1::RenameCategoryRequest req;
  req.set_category(category);
  req.set_new_name(new_name);
  return Call(&v1::Recognizer::Stub::RenameCategory, req);
}

Reply<v1::BackupResponse> Client::Backup(const std::string& file_name) {
  v1::BackupRequest req;
  req.set_file_name(file_name);
  return Call(&v1::Recognizer::Stub::Backup, req);
}

Reply<v1::GetStatsResponse> Client::GetStats() {
  return Call(&v1::Recognizer::Stub::GetStats, v1::GetStatsRequest());
}

Reply<v1::TrainClassifierResponse> Client::TrainClassifier(const v1::TrainClassifierRequest& req) {
  return Call(&v1::Recognizer::Stub::TrainClassifier, req);
}

Reply<v1::GetClassifierInfoResponse> Client::GetClassifierInfo() {
  return Call(&v1::Recognizer::Stub::GetClassifierInfo, v1::GetClassifierInfoRequest());
}

Reply<v1::GetClassifierInfoResponse> Client::TrainClassifierAndWait(
    v1::TrainClassifierRequest request, std::chrono::milliseconds poll) {
  request.set_wait(false);
  Reply<v1::TrainClassifierResponse> started = TrainClassifier(request);
  Reply<v1::GetClassifierInfoResponse> info;
  if (!started.ok()) {
    info.status = started.status;
    return info;
  }
  for (;;) {
    std::this_thread::sleep_for(poll);
    info = GetClassifierInfo();
    if (!info.ok() || !info.response.training()) return info;
  }
}

v1::PointCloud CloudFromXyz(std::span<const float> xyz, const std::string& frame_id) {
  v1::PointCloud cloud;
  cloud.mutable_xyz()->Add(xyz.begin(), xyz.end());
  cloud.set_frame_id(frame_id);
  return cloud;
}

bool CloudFromPcdFile(const std::string& path, v1::PointCloud* cloud, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (error) *error = "cannot open " + path;
    return false;
  }
  // The stream's own block copy: a byte-by-byte istreambuf_iterator is slow where it is
  // instrumented (a sanitizer build of a tool that sends many files).
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) {
    if (error) *error = "cannot read " + path;
    return false;
  }
  cloud->Clear();
  cloud->set_pcd(std::move(bytes).str());
  return true;
}

}  // namespace orthonet

#include "console_server.h"

#include <google/protobuf/util/json_util.h>
#include <openssl/evp.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/whole_number.h"
#include "frame_upload.h"
#include "page_files.h"
#include "status_reply.h"

namespace orthonet::console {
namespace {

using nlohmann::json;

std::string ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;  // the page reads every field, zero or not
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

template <typename Response>
void Answer(const Reply<Response>& reply, const std::string& target, httplib::Response& res) {
  if (!reply.ok()) return ReplyDaemonError(reply.status, target, res);
  ReplyJson(ToJson(reply.response), res);
}

std::string Base64(const std::vector<std::uint8_t>& bytes) {
  std::string out(4 * ((bytes.size() + 2) / 3) + 1, '\0');
  const int n = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()), bytes.data(),
                                static_cast<int>(bytes.size()));
  out.resize(static_cast<std::size_t>(n));
  return out;
}

// The JSON body of a POST, or nullopt after replying why not.
std::optional<json> Body(const httplib::Request& req, httplib::Response& res) {
  json body = json::parse(req.body, nullptr, false);
  if (body.is_discarded() || !body.is_object()) {
    ReplyError(400, "INVALID_ARGUMENT", "the request body must be a JSON object", res);
    return std::nullopt;
  }
  return body;
}

// A text field of a JSON body ("" when missing or not text).
std::string Text(const json& body, const char* key) {
  const auto it = body.find(key);
  return it != body.end() && it->is_string() ? it->get<std::string>() : "";
}

// Host names a request may give in its Host header: the console's own address and loopback.
bool LoopbackOrOwn(std::string host, const std::string& listen_host) {
  if (host.size() > 1 && host.front() == '[') {  // [::1]:8470
    host = host.substr(1, host.find(']') - 1);
  } else if (const std::size_t colon = host.rfind(':');
             colon != std::string::npos && host.find(':') == colon) {
    host = host.substr(0, colon);
  }
  return host == "localhost" || host == "127.0.0.1" || host == "::1" || host == listen_host;
}

// What the page gets for a frame and its answer: the picture (a PNG data URL) with each object's
// box in it, and the answer without the point indices (the picture shows the points already).
// `why_not` says why there is no `frame` to draw.
json DrawnAnswer(const std::optional<SceneFrame>& frame, std::string why_not,
                 v1::RecognizeSceneResponse scene) {
  json out;
  std::optional<ScenePicture> picture;
  if (frame) picture = DrawScene(*frame, scene, &why_not);
  std::vector<std::uint8_t> png;
  if (picture && cv::imencode(".png", picture->image, png)) {
    out["picture"] = "data:image/png;base64," + Base64(png);
    out["width"] = picture->image.cols;
    out["height"] = picture->image.rows;
    out["boxes"] = json::array();
    for (const cv::Rect& b : picture->boxes) out["boxes"].push_back({b.x, b.y, b.width, b.height});
  } else {
    out["picture"] = nullptr;
    out["warning"] = "the daemon answered, but the frame cannot be drawn: " + why_not;
  }
  for (v1::SceneObject& object : *scene.mutable_objects()) object.clear_indices();
  out["scene"] = json::parse(ToJson(scene));
  return out;
}

}  // namespace

ConsoleServer::ConsoleServer(ConsoleFlags flags)
    : flags_(std::move(flags)), channel_(MakeChannel(flags_.target, flags_.client)) {
  Routes();
}

bool ConsoleServer::Bind(std::string* error) {
  if (!http_.bind_to_port(flags_.listen_host, flags_.listen_port)) {
    *error = "cannot listen on " + flags_.listen_host + ":" + std::to_string(flags_.listen_port) +
             " (in use, or not an address of this machine)";
    return false;
  }
  return true;
}

void ConsoleServer::Serve() { http_.listen_after_bind(); }

Client ConsoleServer::ClientFor(const httplib::Request& req) const {
  ClientOptions options = flags_.client;
  const std::string auth = req.get_header_value("Authorization");
  if (auth.rfind("Bearer ", 0) == 0) options.token = auth.substr(7);
  return Client(channel_, std::move(options));
}

bool ConsoleServer::Allowed(const httplib::Request& req, httplib::Response& res) const {
  const bool wildcard = flags_.listen_host == "0.0.0.0" || flags_.listen_host == "::";
  if (!wildcard && !LoopbackOrOwn(req.get_header_value("Host"), flags_.listen_host)) {
    ReplyError(
        403, "PERMISSION_DENIED",
        "this console answers only requests addressed to " + flags_.listen_host + " or loopback",
        res);
    return false;
  }
  if (req.path.rfind("/api/", 0) == 0 && req.get_header_value("X-Orthonet-Console") != "1") {
    ReplyError(403, "PERMISSION_DENIED",
               "the console's API answers its own page only (header X-Orthonet-Console: 1)", res);
    return false;
  }
  return true;
}

void ConsoleServer::Routes() {
  // httplib's default also sets SO_REUSEPORT, with which a second console would bind the same
  // port and take half of the page's requests; only a restart's TIME_WAIT is to be reused.
  http_.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  // The whole upload plus the form's own fields; larger ones are refused before they are read.
  http_.set_payload_max_length(flags_.max_upload_bytes + (1 << 20));
  http_.set_default_headers(
      {{"Content-Security-Policy",
        "default-src 'self'; img-src 'self' data:; frame-ancestors 'none'; form-action 'none'"},
       {"X-Content-Type-Options", "nosniff"},
       {"Cache-Control", "no-store"}});
  http_.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    return Allowed(req, res) ? httplib::Server::HandlerResponse::Unhandled
                             : httplib::Server::HandlerResponse::Handled;
  });
  // httplib's own refusals (no route, an upload over the limit) come without a body.
  http_.set_error_handler(
      httplib::Server::HandlerWithResponse([this](const httplib::Request&, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        if (res.status == 413) {
          ReplyError(413, "RESOURCE_EXHAUSTED",
                     "the upload is larger than this console accepts (" +
                         std::to_string(flags_.max_upload_bytes >> 20) +
                         " MiB; orthonet-console --max-upload-mb)",
                     res);
        } else {
          ReplyError(res.status, res.status == 404 ? "NOT_FOUND" : "INVALID_ARGUMENT",
                     "no such page or API call", res);
        }
        return httplib::Server::HandlerResponse::Handled;
      }));

  for (const PageFile& file : PageFiles()) {
    const std::string path = file.path == "/index.html" ? "/" : std::string(file.path);
    http_.Get(path, [&file](const httplib::Request&, httplib::Response& res) {
      res.set_content(file.body.data(), file.body.size(), std::string(file.content_type).c_str());
    });
  }

  http_.Get("/api/console", [this](const httplib::Request&, httplib::Response& res) {
    ReplyJson(json{{"target", flags_.target},
                   {"max_upload_bytes", flags_.max_upload_bytes},
                   {"version", ORTHONET_VERSION}}
                  .dump(),
              res);
  });
  http_.Get("/api/health", [this](const httplib::Request& req, httplib::Response& res) {
    Client client = ClientFor(req);
    auto stats = client.GetStats();
    if (!stats.ok()) return ReplyDaemonError(stats.status, flags_.target, res);
    auto memory = client.GetMemoryInfo();
    if (!memory.ok()) return ReplyDaemonError(memory.status, flags_.target, res);
    ReplyJson(
        "{\"stats\": " + ToJson(stats.response) + ", \"memory\": " + ToJson(memory.response) + "}",
        res);
  });
  http_.Get("/api/categories", [this](const httplib::Request& req, httplib::Response& res) {
    Answer(ClientFor(req).ListCategories(), flags_.target, res);
  });
  http_.Get("/api/category", [this](const httplib::Request& req, httplib::Response& res) {
    Answer(ClientFor(req).GetCategory(req.get_param_value("name")), flags_.target, res);
  });
  http_.Get("/api/view-images", [this](const httplib::Request& req, httplib::Response& res) {
    const auto view = WholeNumber<std::uint64_t>(req.get_param_value("id"));
    if (!view) return ReplyError(400, "INVALID_ARGUMENT", "id must be a stored view's number", res);
    Answer(ClientFor(req).GetViewImages(*view), flags_.target, res);
  });
  http_.Get("/api/stream", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string after = req.get_param_value("after");
    const std::optional<std::uint64_t> frame_number =
        after.empty() ? std::optional<std::uint64_t>(0) : WholeNumber<std::uint64_t>(after);
    if (!frame_number)
      return ReplyError(400, "INVALID_ARGUMENT", "after must be a frame number", res);
    auto reply = ClientFor(req).GetStreamFrame(req.get_param_value("id"), *frame_number);
    if (!reply.ok()) return ReplyDaemonError(reply.status, flags_.target, res);
    const v1::GetStreamFrameResponse& r = reply.response;
    json out = {{"unchanged", true}};
    if (!r.unchanged()) {
      std::string why_not;
      const std::optional<SceneFrame> frame = FrameOfCloud(r.cloud(), &why_not);
      out = DrawnAnswer(frame, why_not, r.scene());
    }
    out["stream"] = r.stream_id();
    out["frame"] = r.frame();
    out["received_ms"] = r.received_ms();
    ReplyJson(out.dump(), res);
  });
  http_.Post("/api/scene",
             [this](const httplib::Request& req, httplib::Response& res) { Scene(req, res); });
  http_.Post("/api/teach", [this](const httplib::Request& req, httplib::Response& res) {
    Store(req, res, false);
  });
  http_.Post("/api/correct", [this](const httplib::Request& req, httplib::Response& res) {
    Store(req, res, true);
  });
  http_.Post("/api/rename", [this](const httplib::Request& req, httplib::Response& res) {
    const auto body = Body(req, res);
    if (!body) return;
    Answer(ClientFor(req).RenameCategory(Text(*body, "category"), Text(*body, "new_name")),
           flags_.target, res);
  });
  http_.Post("/api/forget", [this](const httplib::Request& req, httplib::Response& res) {
    const auto body = Body(req, res);
    if (!body) return;
    Answer(ClientFor(req).ForgetCategory(Text(*body, "category")), flags_.target, res);
  });
  http_.Post("/api/delete-view", [this](const httplib::Request& req, httplib::Response& res) {
    const auto body = Body(req, res);
    if (!body) return;
    const auto view = WholeNumber<std::uint64_t>(Text(*body, "view_id"));
    if (!view) {
      return ReplyError(400, "INVALID_ARGUMENT", "view_id must be a stored view's number", res);
    }
    Answer(ClientFor(req).DeleteView(*view), flags_.target, res);
  });
}

void ConsoleServer::Store(const httplib::Request& req, httplib::Response& res, bool correct) const {
  const auto body = Body(req, res);
  if (!body) return;
  const std::string category = Text(*body, "category"), view = Text(*body, "view_id");
  if (view.empty()) {
    return ReplyError(400, "INVALID_ARGUMENT", "click an object of the frame first", res);
  }
  Client client = ClientFor(req);
  if (correct) return Answer(client.CorrectView(view, category), flags_.target, res);
  Answer(client.TeachViews(category, {view}), flags_.target, res);
}

void ConsoleServer::Scene(const httplib::Request& req, httplib::Response& res) const {
  std::string error;
  std::optional<UploadedFrame> frame = ReadUploadedFrame(req, &error);
  if (!frame) return ReplyError(400, "INVALID_ARGUMENT", error, res);
  v1::RecognizeSceneRequest request;
  *request.mutable_cloud() = std::move(frame->cloud);
  request.mutable_options()->set_return_indices(true);
  if (req.has_file("stream")) request.set_stream_id(req.get_file_value("stream").content);
  auto reply = ClientFor(req).RecognizeScene(request);
  if (!reply.ok()) return ReplyDaemonError(reply.status, flags_.target, res);

  if (!frame->picture) frame->picture = ReadPcdForPicture(frame->pcd, &error);
  ReplyJson(DrawnAnswer(frame->picture, error, reply.response).dump(), res);
}

}  // namespace orthonet::console

// orthonet: command-line client for orthonetd (teach by hand, recognize a file, inspect memory).
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <iterator>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bulk_import.h"
#include "common/whole_number.h"
#include "orthonet/client/client.h"
#include "orthonet/v1/status_code_name.h"
#include "scene_picture/scene_picture.h"

using orthonet::WholeNumber;

namespace {

constexpr const char* kUsage = R"(orthonet: client for the orthonetd object recognition daemon

usage:
  orthonet [global options] teach --category NAME [--camera-views N] [--object-name NAME]
                                   FILE.pcd|FOLDER [...]
                                   (a folder: its .pcd files; --camera-views N: complete models,
                                   also stored as N camera views each; --object-name: all the
                                   files show this one object, e.g. a turntable's frames; see
                                   TeachRequest)
  orthonet [global options] import MANIFEST.csv [--split S] [--batch N] [--limit-per-class N]
                                   [--camera-views N]
                                   (teach a dataset: columns path, category, split and, where
                                   rows are views of one object, object; progress bar)
  orthonet [global options] teach --category NAME --scene FILE.pcd --object N
                                   (the N-th object `scene FILE.pcd` lists)
  orthonet [global options] teach --category NAME --track ID
                                   (the key views of a track that recognize --track built)
  orthonet [global options] recognize [--top-k N] FILE.pcd
  orthonet [global options] recognize --track ID [--top-k N] FILE.pcd [...]
                                   (the files are views of one object, sent in order as the
                                   track ID: each view's answer and the track's so far)
  orthonet [global options] scene [--image OUT.png] [--max-objects N] [--top-k N]
                                   [--roi XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX] FILE.pcd
                                   (every object on the table in a whole frame, one line each;
                                   --image draws them over the camera's view, as .png or .jpg;
                                   --roi: only the points in that box of the cloud's frame)
  orthonet [global options] scene --stream ID [options] FRAME.pcd [...]
                                   (the frames of one still camera in order: each object's
                                   track_id and its track's answer over the frames so far)
  orthonet [global options] correct --category NAME (--view-id ID | --track ID | FILE.pcd)
  orthonet [global options] categories
  orthonet [global options] info
  orthonet [global options] category --category NAME      (its views, with ids)
  orthonet [global options] view-images --view-id ID [--image PREFIX]
                                   (a stored view's three projections, as the CNN sees them:
                                   PREFIX-front.png, -top.png, -right-side.png; default
                                   PREFIX view-ID)
  orthonet [global options] forget --category NAME        (removes it and all its views)
  orthonet [global options] delete-view --view-id ID      (a stored view's id)
  orthonet [global options] rename --category NAME --new-name NAME   (merges if NAME exists)
  orthonet [global options] backup [FILE_NAME]    (a copy in the daemon's backup folder)
  orthonet [global options] stats                 (calls, errors, latency per RPC)
  orthonet [global options] train-classifier [--epochs N] [--hidden 1024,512 | --linear]
                                   [--seed N] [--frames own|all] [--background]
                                   (trains the classifier head on the memory and waits for it,
                                   printing its progress; --frames: each view's own frame or
                                   every frame it is stored under, default all with the
                                   daemon's frame_up and several stored frames, else own;
                                   --background: start it and return)
  orthonet [global options] classifier            (the head: ready, training, what it knows)

global options:
  --target HOST:PORT   daemon address (default 127.0.0.1:50051, or $ORTHONET_TARGET)
  --timeout SECONDS    deadline of each call (default 30)
  --json               print the daemon's answer as JSON (proto3 JSON mapping)
  --request-id ID      retry-safe id for teach/correct (import: a prefix, one id per batch)
  --client NAME        name stored with taught views (default: the user name)
  --token TOKEN        bearer token, for a daemon with tokens_file (default $ORTHONET_TOKEN)
  --tls-ca FILE        connect with TLS, trusting this CA (PEM) for the daemon's certificate
  --up X,Y,Z           the direction that is up in the files' coordinates, sent with every
                       cloud of teach, recognize, correct and scene (PointCloud.up; needs a
                       daemon with frame_up set)
  -h, --help           this text

Exit status: 0 on success, 1 when the daemon returned an error, 2 on bad usage.
)";

struct Args {
  std::string target =
      std::getenv("ORTHONET_TARGET") ? std::getenv("ORTHONET_TARGET") : "127.0.0.1:50051";
  double timeout = 30;
  bool json = false;
  std::string request_id, client, category, new_name, view_id, command, tls_ca, track, stream;
  std::string object_name;  // --object-name
  std::string token = std::getenv("ORTHONET_TOKEN") ? std::getenv("ORTHONET_TOKEN") : "";
  std::uint32_t top_k = 0;
  std::uint32_t camera_views = 0;
  std::optional<std::array<double, 3>> up;  // --up
  std::string scene, image, roi;
  std::uint32_t object = 0, max_objects = 0;
  std::uint32_t epochs = 0;
  std::uint64_t seed = 0;
  std::string hidden, frames;
  bool linear = false, background = false;
  std::vector<std::string> files;
  orthonet::cli::ImportOptions import;
};

int Usage(const std::string& error) {
  std::cerr << "orthonet: " << error << "\n\n" << kUsage;
  return 2;
}

int Fail(const grpc::Status& s) {
  std::cerr << "orthonet: " << orthonet::v1::StatusCodeName(s.error_code()) << ": "
            << s.error_message() << "\n";
  return 1;
}

void PrintJson(const google::protobuf::Message& m) {
  std::string out;
  google::protobuf::util::JsonPrintOptions opts;
  opts.add_whitespace = true;
  opts.always_print_primitive_fields = true;
  opts.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(m, &out, opts);
  std::cout << out;
}

template <typename R>
void PrintStored(const R& r) {
  std::cout << "stored " << r.stored_views() << " view(s) in '" << r.category() << "'"
            << (r.created() ? " (new category)" : "") << "; it now holds " << r.category_views()
            << " view(s)\n";
}

// "x,y,z": three numbers (the daemon checks that they are a direction).
std::optional<std::array<double, 3>> ParseUp(const std::string& text) {
  std::array<double, 3> up{};
  std::istringstream in(text);
  char comma = 0;
  if (!(in >> up[0] >> comma) || comma != ',' || !(in >> up[1] >> comma) || comma != ',' ||
      !(in >> up[2]) || !in.eof()) {
    return std::nullopt;
  }
  return up;
}

bool LoadFile(const std::string& path, const Args& a, orthonet::v1::PointCloud* cloud) {
  std::string error;
  if (!orthonet::CloudFromPcdFile(path, cloud, &error)) {
    std::cerr << "orthonet: " << error << "\n";
    return false;
  }
  if (a.up) {
    cloud->mutable_up()->set_x((*a.up)[0]);
    cloud->mutable_up()->set_y((*a.up)[1]);
    cloud->mutable_up()->set_z((*a.up)[2]);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) return nullptr;
      (void)name;
      return argv[++i];
    };
    if (arg == "-h" || arg == "--help") {
      std::cout << kUsage;
      return 0;
    } else if (arg == "--json") {
      a.json = true;
    } else if (arg == "--linear") {
      a.linear = true;
    } else if (arg == "--background") {
      a.background = true;
    } else if (arg == "--target" || arg == "--timeout" || arg == "--request-id" ||
               arg == "--client" || arg == "--category" || arg == "--view-id" || arg == "--track" ||
               arg == "--stream" || arg == "--top-k" || arg == "--new-name" || arg == "--token" ||
               arg == "--tls-ca" || arg == "--split" || arg == "--batch" ||
               arg == "--limit-per-class" || arg == "--camera-views" || arg == "--scene" ||
               arg == "--object" || arg == "--image" || arg == "--max-objects" || arg == "--roi" ||
               arg == "--epochs" || arg == "--hidden" || arg == "--seed" || arg == "--frames" ||
               arg == "--up" || arg == "--object-name") {
      const char* v = value(arg.c_str());
      if (!v) return Usage(arg + " needs a value");
      // A number flag's value, whole and >= 0.
      auto set = [&](auto& field) {
        const auto n = WholeNumber<std::decay_t<decltype(field)>>(v);
        if (n) field = *n;
        return n.has_value();
      };
      auto bad = [&] { return Usage(arg + " needs a number >= 0, got '" + std::string(v) + "'"); };
      if (arg == "--target") a.target = v;
      if (arg == "--timeout" && !set(a.timeout)) return bad();
      if (arg == "--request-id") a.request_id = v;
      if (arg == "--client") a.client = v;
      if (arg == "--category") a.category = v;
      if (arg == "--view-id") a.view_id = v;
      if (arg == "--track") a.track = v;
      if (arg == "--stream") a.stream = v;
      if (arg == "--new-name") a.new_name = v;
      if (arg == "--token") a.token = v;
      if (arg == "--tls-ca") a.tls_ca = v;
      if (arg == "--split") a.import.split = v;
      if (arg == "--batch" && !set(a.import.batch)) return bad();
      if (arg == "--limit-per-class" && !set(a.import.limit_per_class)) return bad();
      if (arg == "--top-k" && !set(a.top_k)) return bad();
      if (arg == "--camera-views" && !set(a.camera_views)) return bad();
      if (arg == "--scene") a.scene = v;
      if (arg == "--object-name") a.object_name = v;
      if (arg == "--roi") a.roi = v;
      if (arg == "--image") a.image = v;
      if (arg == "--object" && !set(a.object)) return bad();
      if (arg == "--max-objects" && !set(a.max_objects)) return bad();
      if (arg == "--epochs" && !set(a.epochs)) return bad();
      if (arg == "--seed" && !set(a.seed)) return bad();
      if (arg == "--hidden") a.hidden = v;
      if (arg == "--frames") a.frames = v;
      if (arg == "--up" && !(a.up = ParseUp(v)))
        return Usage("--up needs X,Y,Z, got '" + std::string(v) + "'");
    } else if (arg.rfind("--", 0) == 0) {
      return Usage("unknown option " + arg);
    } else if (a.command.empty()) {
      a.command = arg;
    } else {
      a.files.push_back(arg);
    }
  }
  if (a.command.empty()) return Usage("no command given");
  if (a.timeout <= 0) return Usage("--timeout must be positive");

  orthonet::ClientOptions options;
  options.timeout = std::chrono::milliseconds(static_cast<long>(a.timeout * 1000));
  options.client_name = !a.client.empty()     ? a.client
                        : std::getenv("USER") ? std::string("orthonet-cli:") + std::getenv("USER")
                                              : "orthonet-cli";
  options.token = a.token;
  if (!a.tls_ca.empty()) {
    std::ifstream in(a.tls_ca);
    if (!in) return Usage("cannot read --tls-ca " + a.tls_ca);
    options.tls_root_ca.assign(std::istreambuf_iterator<char>(in), {});
  }
  orthonet::Client client(a.target, options);

  if (a.command == "teach" && !a.scene.empty()) {
    if (a.category.empty()) return Usage("teach needs --category");
    if (a.object == 0) return Usage("teach --scene needs --object N (1 = the first object)");
    orthonet::v1::PointCloud cloud;
    if (!LoadFile(a.scene, a, &cloud)) return 2;
    auto scene = client.RecognizeScene(cloud);
    if (!scene.ok()) return Fail(scene.status);
    if (a.object > static_cast<std::uint32_t>(scene.response.objects_size())) {
      std::cerr << "orthonet: the scene has " << scene.response.objects_size()
                << " objects; --object " << a.object << " is not one of them\n";
      return 1;
    }
    const std::string& id =
        scene.response.objects(static_cast<int>(a.object - 1)).recognition().view_id();
    auto r = client.TeachViews(a.category, {id}, a.request_id);
    if (!r.ok()) return Fail(r.status);
    a.json ? PrintJson(r.response) : PrintStored(r.response);
  } else if (a.command == "scene") {
    if (a.files.empty() || (a.files.size() > 1 && a.stream.empty())) {
      return Usage("scene needs one PCD file (or, with --stream, the stream's frames in order)");
    }
    if (a.files.size() > 1 && !a.image.empty()) return Usage("--image draws one frame");
    orthonet::v1::SceneOptions options;
    options.set_max_objects(a.max_objects);
    options.set_top_k(a.top_k);
    options.set_return_indices(!a.image.empty());
    if (!a.roi.empty()) {
      double b[6];
      char tail = 0;
      if (std::sscanf(a.roi.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf%c", &b[0], &b[1], &b[2], &b[3], &b[4],
                      &b[5], &tail) != 6) {
        return Usage("--roi needs six numbers XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX");
      }
      options.mutable_roi_min()->set_x(b[0]);
      options.mutable_roi_min()->set_y(b[1]);
      options.mutable_roi_min()->set_z(b[2]);
      options.mutable_roi_max()->set_x(b[3]);
      options.mutable_roi_max()->set_y(b[4]);
      options.mutable_roi_max()->set_z(b[5]);
    }
    for (const std::string& file : a.files) {
      orthonet::v1::RecognizeSceneRequest request;
      if (!LoadFile(file, a, request.mutable_cloud())) return 2;
      *request.mutable_options() = options;
      request.set_stream_id(a.stream);
      auto r = client.RecognizeScene(request);
      if (!r.ok()) return Fail(r.status);
      if (!a.image.empty()) {
        std::string error;
        if (!orthonet::DrawSceneFile(file, r.response, a.image, &error)) {
          std::cerr << "orthonet: " << error << "\n";
          return 1;
        }
      }
      if (a.json) {
        PrintJson(r.response);
      } else {
        const auto& x = r.response;
        if (a.files.size() > 1) std::cout << file << ": ";
        std::cout << x.objects_size() << " object(s) on a plane of " << x.plane_inliers()
                  << " grid points (" << x.plane().a() << ", " << x.plane().b() << ", "
                  << x.plane().c() << ", " << x.plane().d() << ")\n";
        if (!x.diagnosis().empty()) std::cout << x.diagnosis() << "\n";
        int n = 0;
        for (const auto& o : x.objects()) {
          const auto& r1 = o.recognition();
          const auto& p = r1.pose();
          std::cout << std::setw(2) << ++n << "  " << std::left << std::setw(20)
                    << (r1.category() + (r1.known() ? "" : " (?)")) << std::right << "  confidence "
                    << std::setprecision(2) << std::fixed << r1.confidence() << "  at ("
                    << std::setprecision(3) << p.position().x() << ", " << p.position().y() << ", "
                    << p.position().z() << ")  size (" << p.size().x() << ", " << p.size().y()
                    << ", " << p.size().z() << ")  " << o.points() << " points  view_id "
                    << r1.view_id();
          if (!o.track_id().empty()) {
            const auto& t = r1.track();
            std::cout << "\n    track " << o.track_id() << " (" << t.views()
                      << " views): " << t.category() << (t.known() ? "" : " (?)") << "  confidence "
                      << std::setprecision(2) << t.confidence();
          }
          std::cout << "\n" << std::defaultfloat << std::setprecision(6);
        }
        if (!a.image.empty()) std::cout << "picture written to " << a.image << "\n";
      }
    }
  } else if (a.command == "teach" && !a.track.empty()) {
    if (a.category.empty()) return Usage("teach needs --category");
    if (!a.files.empty()) return Usage("teach --track takes no files (the track holds the views)");
    auto r = client.TeachTrack(a.category, a.track, a.request_id);
    if (!r.ok()) return Fail(r.status);
    a.json ? PrintJson(r.response) : PrintStored(r.response);
  } else if (a.command == "recognize" && !a.track.empty()) {
    if (a.files.empty()) return Usage("recognize --track needs at least one PCD file");
    for (std::size_t i = 0; i < a.files.size(); ++i) {
      orthonet::v1::PointCloud cloud;
      if (!LoadFile(a.files[i], a, &cloud)) return 2;
      auto r = client.RecognizeInTrack(cloud, a.track, a.top_k);
      if (!r.ok()) return Fail(r.status);
      const auto& x = r.response;
      if (a.json) {
        PrintJson(x);
        continue;
      }
      const auto& t = x.track();
      std::cout << a.files[i] << ": " << x.category() << (x.known() ? "" : " (?)")
                << "  confidence " << std::setprecision(2) << std::fixed << x.confidence()
                << "   track " << t.track_id() << " (" << t.views() << " views): " << t.category()
                << (t.known() ? "" : " (not close to anything taught)") << "  confidence "
                << t.confidence() << (t.restarted() ? "  (expired before: restarted)" : "") << "\n"
                << std::defaultfloat << std::setprecision(6);
    }
  } else if (a.command == "teach") {
    if (a.category.empty()) return Usage("teach needs --category");
    a.files = orthonet::cli::ExpandPcdPaths(a.files);
    if (a.files.empty()) return Usage("teach needs at least one PCD file");
    std::vector<orthonet::v1::PointCloud> views(a.files.size());
    for (std::size_t i = 0; i < a.files.size(); ++i) {
      if (!LoadFile(a.files[i], a, &views[i])) return 2;
    }
    auto r = a.object_name.empty() ? client.Teach(a.category, views, a.request_id, a.camera_views)
                                   : client.TeachObject(a.category, a.object_name, views,
                                                        a.request_id, a.camera_views);
    if (!r.ok()) return Fail(r.status);
    a.json ? PrintJson(r.response) : PrintStored(r.response);
  } else if (a.command == "recognize") {
    if (a.files.size() != 1) return Usage("recognize needs exactly one PCD file");
    orthonet::v1::PointCloud cloud;
    if (!LoadFile(a.files[0], a, &cloud)) return 2;
    auto r = client.Recognize(cloud, a.top_k);
    if (!r.ok()) return Fail(r.status);
    if (a.json) {
      PrintJson(r.response);
    } else {
      const auto& x = r.response;
      std::cout << x.category() << (x.known() ? "" : " (not close to anything taught)")
                << "  distance " << x.distance() << "  confidence " << x.confidence()
                << (x.decided_by() == orthonet::v1::DECIDER_HEAD ? "  (decided by the head)" : "")
                << "\n";
      for (const auto& c : x.candidates()) {
        std::cout << "  " << std::left << std::setw(24) << c.category() << c.distance() << "\n";
      }
      const auto& p = x.pose();
      std::cout << "pose: position (" << p.position().x() << ", " << p.position().y() << ", "
                << p.position().z() << ")  size (" << p.size().x() << ", " << p.size().y() << ", "
                << p.size().z() << ")\nview_id " << x.view_id() << "\n";
    }
  } else if (a.command == "correct") {
    if (a.category.empty()) return Usage("correct needs --category");
    orthonet::Reply<orthonet::v1::CorrectResponse> r;
    if (!a.track.empty()) {
      if (!a.view_id.empty() || !a.files.empty()) {
        return Usage("correct takes one of --view-id, --track and a PCD file");
      }
      r = client.CorrectTrack(a.track, a.category, a.request_id);
    } else if (!a.view_id.empty()) {
      r = client.CorrectView(a.view_id, a.category, a.request_id);
    } else if (a.files.size() == 1) {
      orthonet::v1::PointCloud cloud;
      if (!LoadFile(a.files[0], a, &cloud)) return 2;
      r = client.CorrectCloud(cloud, a.category, a.request_id);
    } else {
      return Usage("correct needs --view-id or one PCD file");
    }
    if (!r.ok()) return Fail(r.status);
    a.json ? PrintJson(r.response) : PrintStored(r.response);
  } else if (a.command == "categories") {
    auto r = client.ListCategories();
    if (!r.ok()) return Fail(r.status);
    if (a.json) {
      PrintJson(r.response);
    } else {
      for (const auto& c : r.response.categories()) {
        std::cout << std::left << std::setw(32) << c.name() << c.views() << " views, "
                  << c.objects() << " objects\n";
      }
    }
  } else if (a.command == "info") {
    auto r = client.GetMemoryInfo();
    if (!r.ok()) return Fail(r.status);
    PrintJson(r.response);
  } else if (a.command == "category") {
    if (a.category.empty()) return Usage("category needs --category");
    auto r = client.GetCategory(a.category);
    if (!r.ok()) return Fail(r.status);
    if (a.json) {
      PrintJson(r.response);
    } else {
      const auto& c = r.response.category();
      std::cout << c.name() << ": " << c.views() << " views (" << c.taught_views() << " taught, "
                << c.corrected_views() << " corrected) of " << c.objects() << " objects\n";
      for (const auto& v : r.response.views()) {
        std::cout << "  view " << std::left << std::setw(10) << v.id() << std::setw(9) << v.source()
                  << v.points() << " points  " << v.client()
                  << (v.object().empty() ? "" : "  object " + v.object()) << "\n";
      }
    }
  } else if (a.command == "forget") {
    if (a.category.empty()) return Usage("forget needs --category");
    auto r = client.ForgetCategory(a.category);
    if (!r.ok()) return Fail(r.status);
    if (a.json) {
      PrintJson(r.response);
    } else {
      std::cout << "forgot " << r.response.category() << " (" << r.response.removed_views()
                << " views)\n";
    }
  } else if (a.command == "view-images") {
    const std::optional<std::uint64_t> id = WholeNumber<std::uint64_t>(a.view_id);
    if (!id) return Usage("view-images needs --view-id N (a number)");
    auto r = client.GetViewImages(*id);
    if (!r.ok()) return Fail(r.status);
    const std::string prefix = a.image.empty() ? "view-" + std::to_string(*id) : a.image;
    for (const auto& image : r.response.images()) {
      const std::string path = prefix + "-" + image.plane() + ".png";
      std::ofstream out(path, std::ios::binary);
      if (!out.write(image.png().data(), static_cast<std::streamsize>(image.png().size()))) {
        std::cerr << "orthonet: cannot write " << path << "\n";
        return 1;
      }
      std::cout << path << " (" << image.width() << " x " << image.height() << ")\n";
    }
    std::cout << "view " << *id << " of " << r.response.category() << ", " << r.response.points()
              << " points\n";
  } else if (a.command == "delete-view") {
    const std::optional<std::uint64_t> id = WholeNumber<std::uint64_t>(a.view_id);
    if (!id) return Usage("delete-view needs --view-id N (a number)");
    auto r = client.DeleteView(*id);
    if (!r.ok()) return Fail(r.status);
    if (a.json) {
      PrintJson(r.response);
    } else {
      std::cout << "deleted view " << r.response.view_id() << " of " << r.response.category()
                << (r.response.category_removed()
                        ? " (its last view: the category is gone)"
                        : " (" + std::to_string(r.response.category_views()) + " views left)")
                << "\n";
    }
  } else if (a.command == "rename") {
    if (a.category.empty() || a.new_name.empty()) {
      return Usage("rename needs --category and --new-name");
    }
    auto r = client.RenameCategory(a.category, a.new_name);
    if (!r.ok()) return Fail(r.status);
    if (a.json) {
      PrintJson(r.response);
    } else {
      std::cout << (r.response.merged() ? "merged " : "renamed ") << a.category << " into "
                << r.response.category() << " (" << r.response.category_views() << " views)\n";
    }
  } else if (a.command == "import") {
    if (a.files.size() != 1) return Usage("import needs one manifest file");
    if (a.import.batch == 0) return Usage("--batch must be positive");
    a.import.request_prefix = a.request_id;
    a.import.camera_views = a.camera_views;
    return orthonet::cli::ImportManifest(client, a.files[0], a.import);
  } else if (a.command == "stats") {
    auto r = client.GetStats();
    if (!r.ok()) return Fail(r.status);
    if (a.json) {
      PrintJson(r.response);
    } else {
      std::cout << "up " << r.response.uptime_seconds() << " s, " << r.response.views()
                << " views in " << r.response.categories() << " categories\n"
                << "method            calls  errors   p50 ms   p99 ms   max ms\n"
                << std::fixed << std::setprecision(2);
      for (const auto& m : r.response.methods()) {
        std::cout << std::left << std::setw(16) << m.method() << std::right << std::setw(7)
                  << m.calls() << std::setw(8) << m.errors() << std::setw(9) << m.latency_ms_p50()
                  << std::setw(9) << m.latency_ms_p99() << std::setw(9) << m.latency_ms_max()
                  << "\n";
      }
      if (r.response.has_encoder_queue()) {
        const auto& q = r.response.encoder_queue();
        std::cout << "CNN queue: " << q.objects() << " objects in " << q.batches()
                  << " batches (largest " << q.largest_batch() << " of at most "
                  << q.max_batch_objects() << "), " << q.queued_objects() << " waiting, "
                  << q.rejected_objects() << " refused when full, " << q.expired_objects()
                  << " past their deadline; network busy "
                  << static_cast<double>(q.busy_microseconds()) / 1e6 << " s\n";
      }
    }
  } else if (a.command == "train-classifier") {
    orthonet::v1::TrainClassifierRequest req;
    req.set_linear(a.linear);
    for (std::size_t p = 0; p < a.hidden.size();) {
      const std::size_t q = std::min(a.hidden.find(',', p), a.hidden.size());
      const std::optional<std::uint32_t> width =
          WholeNumber<std::uint32_t>(a.hidden.substr(p, q - p));
      if (!width || *width == 0) return Usage("--hidden takes widths like 1024,512,256,128");
      req.add_hidden_layers(*width);
      p = q + 1;
    }
    req.set_epochs(a.epochs);
    req.set_seed(a.seed);
    if (!a.frames.empty() && a.frames != "own" && a.frames != "all")
      return Usage("--frames takes own or all");
    req.set_frames(a.frames);
    auto started = client.TrainClassifier(req);
    if (!started.ok()) return Fail(started.status);
    orthonet::v1::GetClassifierInfoResponse info = started.response.info();
    std::uint32_t shown = 0;
    while (!a.background && info.training()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      auto r = client.GetClassifierInfo();
      if (!r.ok()) return Fail(r.status);
      info = r.response;
      if (!a.json && info.epoch() != shown && info.training()) {
        shown = info.epoch();
        std::cerr << "\repoch " << info.epoch() << "/" << info.epochs() << "  loss " << info.loss()
                  << "  train accuracy " << info.train_accuracy() << "   " << std::flush;
      }
    }
    if (!a.json && !a.background) std::cerr << "\n";
    if (a.json) {
      PrintJson(info);
    } else if (a.background) {
      std::cout << "training started; follow it with: orthonet classifier\n";
    } else if (!info.ready() || !info.problem().empty()) {
      std::cerr << "orthonet: the training did not give a head: " << info.problem() << "\n";
      return 1;
    } else {
      std::cout << "head trained on " << info.trained_views() << " views of "
                << info.categories_size() << " categories in " << info.train_seconds()
                << " s (train accuracy " << info.train_accuracy()
                << "); classifier = " << info.mode() << "\n";
    }
  } else if (a.command == "classifier") {
    auto r = client.GetClassifierInfo();
    if (!r.ok()) return Fail(r.status);
    const auto& x = r.response;
    if (a.json) {
      PrintJson(x);
    } else {
      std::cout << "classifier = " << x.mode() << "; head " << (x.ready() ? "ready" : "none")
                << (x.training() ? ", training" : "") << "\n";
      if (x.training()) std::cout << "epoch " << x.epoch() << " of " << x.epochs() << "\n";
      if (x.ready()) {
        std::cout << "trained on " << x.trained_views() << " views (up to view "
                  << x.trained_last_view_id() << ") in " << x.train_seconds() << " s; outputs:";
        for (const auto& c : x.categories()) std::cout << " " << (c.empty() ? "(forgotten)" : c);
        std::cout << "\n";
      }
      if (!x.problem().empty()) std::cout << "problem: " << x.problem() << "\n";
    }
  } else if (a.command == "backup") {
    if (a.files.size() > 1) return Usage("backup takes at most one file name");
    auto r = client.Backup(a.files.empty() ? "" : a.files[0]);
    if (!r.ok()) return Fail(r.status);
    if (a.json) {
      PrintJson(r.response);
    } else {
      std::cout << "backup written to " << r.response.path() << " (" << r.response.bytes()
                << " bytes, " << r.response.seconds() << " s)\n";
    }
  } else {
    return Usage("unknown command '" + a.command + "'");
  }
  return 0;
}

// ConsoleServer: the teaching console's HTTP side. It serves the page and a small JSON API that
// the page calls; each API call is one or two calls of the C++ client library to orthonetd,
// made with the token the page sent (the console keeps none).
//
//   GET  /api/console                  where the console points and its upload limit
//   GET  /api/health                   GetStats and GetMemoryInfo
//   GET  /api/categories               ListCategories
//   GET  /api/category?name=N          GetCategory
//   GET  /api/view-images?id=N         GetViewImages (the three projections as PNG, base64)
//   POST /api/scene (multipart)        RecognizeScene of a frame, with its picture and each
//                                      object's box in the picture
//   GET  /api/stream?id=S&after=N      GetStreamFrame: a robot's stream's last frame, drawn so
//                                      (or unchanged: true while N is still the last)
//   POST /api/teach, /api/correct      {"category", "view_id"}: Teach / Correct by view_id
//   POST /api/rename                   {"category", "new_name"}
//   POST /api/forget                   {"category"}
//   POST /api/delete-view              {"view_id"}
//
// Every /api/ request must carry the header "X-Orthonet-Console: 1" (a page elsewhere cannot
// send it without the browser asking first, which is refused) and a Host of the console's own
// address or loopback (no DNS rebinding).
#pragma once

#include "httplib_include.h"

#include <memory>
#include <string>

#include "console_flags.h"
#include "orthonet/client/client.h"

namespace orthonet::console {

class ConsoleServer {
 public:
  explicit ConsoleServer(ConsoleFlags flags);

  // Binds the address; false (with `error` set) when it cannot.
  bool Bind(std::string* error);
  // Serves until Stop(); call after Bind.
  void Serve();
  // From another thread (a signal's): ends Serve.
  void Stop() { http_.stop(); }

 private:
  void Routes();
  // A client of the daemon for one request, with the token of its Authorization header.
  Client ClientFor(const httplib::Request& req) const;
  bool Allowed(const httplib::Request& req, httplib::Response& res) const;

  void Scene(const httplib::Request& req, httplib::Response& res) const;
  void Store(const httplib::Request& req, httplib::Response& res, bool correct) const;

  ConsoleFlags flags_;
  std::shared_ptr<grpc::Channel> channel_;
  httplib::Server http_;
};

}  // namespace orthonet::console

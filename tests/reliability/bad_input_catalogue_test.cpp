// The catalogue of malformed and hostile requests: each goes to the real daemon and must get its
// expected status code with a message a person can act on; after each, the daemon is alive, the
// memory is unchanged, and the daemon's log names the refused call and why.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <thread>

#include "daemon_process.h"
#include "orthonet/client/client.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct Case {
  std::string name;
  std::function<grpc::Status()> call;
  grpc::StatusCode code;
  std::string message;  // must appear in the status message ("" = any)
};

v1::PointCloud Xyz(const std::vector<float>& xyz) { return CloudFromXyz(xyz); }

// A cloud of n points spread in 3D (valid unless changed).
std::vector<float> Blob(int n) {
  std::vector<float> v;
  for (int i = 0; i < n; ++i) {
    v.insert(v.end(), {static_cast<float>(i % 10) * 0.1f, static_cast<float>((i / 10) % 10) * 0.07f,
                       static_cast<float>((i * 7) % 13) * 0.05f});
  }
  return v;
}

TEST(BadInputCatalogue, EveryHostileRequestGetsItsStatusAndChangesNothing) {
  const fs::path dir = testing::FreshTestDir("orthonet_catalogue");
  testing::DaemonProcess daemon(testing::OrthonetdPath(), (dir / "memory.db").string(),
                                (dir / "orthonetd.log").string());
  daemon.Start({"--max-points", "100000", "--max-message-bytes", "8000000"});
  ASSERT_TRUE(daemon.WaitServing()) << daemon.Log();
  Client c(daemon.target(), ClientOptions{.client_name = "catalogue"});

  v1::PointCloud chair;
  std::string error;
  ASSERT_TRUE(
      CloudFromPcdFile(testing::ModelNetPath("chair/train/chair_0001.pcd"), &chair, &error));
  ASSERT_TRUE(c.Teach("chair", {chair}, "first-request").ok());
  ASSERT_TRUE(c.Teach("table", {Xyz(Blob(200))}).ok());
  const std::string pcd = chair.pcd();

  std::vector<float> nan = Blob(100), inf = Blob(100), ninf = Blob(100), huge = Blob(100);
  nan[31] = std::numeric_limits<float>::quiet_NaN();
  inf[5] = std::numeric_limits<float>::infinity();
  ninf[299] = -std::numeric_limits<float>::infinity();
  huge[0] = 1e30f;
  std::vector<float> same, line;
  for (int i = 0; i < 100; ++i) {
    same.insert(same.end(), {1.5f, 2.5f, -3.0f});
    line.insert(line.end(), {i * 0.01f, i * 0.02f, i * 0.03f});
  }
  v1::PointCloud bad_rgb = Xyz(Blob(100));
  bad_rgb.set_rgb(std::string(100 * 3 - 1, '\x7f'));
  v1::PointCloud both = chair;
  both.add_xyz(1);
  both.add_xyz(2);
  both.add_xyz(3);
  auto pcd_cloud = [](const std::string& bytes) {
    v1::PointCloud p;
    p.set_pcd(bytes);
    return p;
  };
  const std::string header_only = pcd.substr(0, pcd.find("DATA"));
  std::string wrong_count = pcd;
  if (auto at = wrong_count.find("POINTS 1024"); at != std::string::npos)
    wrong_count.replace(at, 11, "POINTS 9999");
  std::string no_xyz =
      "VERSION 0.7\nFIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 20\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 20\nDATA ascii\n";
  for (int i = 0; i < 20; ++i) no_xyz += std::to_string(i) + " " + std::to_string(i * i) + " 1\n";
  const auto rec = [&](v1::PointCloud cloud) { return c.Recognize(cloud).status; };
  const auto teach = [&](const std::string& label) { return c.Teach(label, {chair}).status; };
  std::vector<v1::PointCloud> too_many(65, chair);
  Client hurried(daemon.target(),
                 ClientOptions{.timeout = std::chrono::milliseconds(1), .client_name = "hurry"});
  std::vector<v1::PointCloud> sixty_four(64, chair);
  constexpr auto kInvalid = grpc::StatusCode::INVALID_ARGUMENT;
  constexpr auto kNotFound = grpc::StatusCode::NOT_FOUND;

  const std::vector<Case> cases = {
      // Clouds.
      {"empty cloud", [&] { return rec(v1::PointCloud()); }, kInvalid, "no points"},
      {"correct with an empty cloud and no view_id",
       [&] { return c.CorrectCloud(v1::PointCloud(), "chair").status; }, kInvalid, "view_id"},
      {"one point",
       [&] {
         return rec(Xyz({1, 2, 3}));
       },
       kInvalid, "at least"},
      {"two points",
       [&] {
         return rec(Xyz({0, 0, 0, 1, 1, 1}));
       },
       kInvalid, "at least"},
      {"15 points", [&] { return rec(Xyz(Blob(15))); }, kInvalid, "at least 16"},
      {"NaN coordinate", [&] { return rec(Xyz(nan)); }, kInvalid, "not finite"},
      {"+Inf coordinate", [&] { return rec(Xyz(inf)); }, kInvalid, "not finite"},
      {"-Inf coordinate", [&] { return rec(Xyz(ninf)); }, kInvalid, "not finite"},
      {"coordinate 1e30", [&] { return rec(Xyz(huge)); }, kInvalid, "coordinate range"},
      {"all points identical", [&] { return rec(Xyz(same)); }, kInvalid, "identical"},
      {"collinear points", [&] { return rec(Xyz(line)); }, kInvalid, "collinear"},
      {"xyz not a multiple of 3",
       [&] {
         return rec(Xyz({0, 0, 0, 1}));
       },
       kInvalid, "multiple of 3"},
      {"rgb one byte short", [&] { return rec(bad_rgb); }, kInvalid, "rgb"},
      {"both xyz and pcd", [&] { return rec(both); }, kInvalid, "more than one of"},
      {"garbage pcd", [&] { return rec(pcd_cloud("hello, I am not a PCD file")); }, kInvalid,
       "PCD"},
      {"pcd header only", [&] { return rec(pcd_cloud(header_only)); }, kInvalid, "PCD"},
      {"pcd truncated to half", [&] { return rec(pcd_cloud(pcd.substr(0, pcd.size() / 2))); },
       kInvalid, "PCD"},
      {"pcd POINTS larger than its data", [&] { return rec(pcd_cloud(wrong_count)); }, kInvalid,
       "PCD"},
      {"pcd without x y z", [&] { return rec(pcd_cloud(no_xyz)); }, kInvalid, "x y z"},
      // Inputs tests/fuzz/pcd_fuzzer found (a zero-size field read past the buffer; a huge SIZE
      // made PCL allocate terabytes).
      {"pcd with a zero-size field",
       [&] {
         return rec(pcd_cloud("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 0\nPOINTS 1024\nDATA binary\n" +
                              std::string(12288, '\x11')));
       },
       kInvalid, "SIZE"},
      {"pcd with a 20-digit SIZE",
       [&] {
         return rec(
             pcd_cloud("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 41111111111111111111\n"
                       "TYPE F F F\nCOUNT 1 1 1\nWIDTH 1024\nHEIGHT 1\nPOINTS 1024\n"
                       "DATA binary\n" +
                       std::string(64, '\x01')));
       },
       kInvalid, "SIZE"},
      {"pcd with rgb bytes beside it",
       [&] {
         v1::PointCloud p = pcd_cloud(pcd);
         p.set_rgb("abc");
         return rec(p);
       },
       kInvalid, "rgb"},
      {"150,000 points (over max_points)", [&] { return rec(Xyz(Blob(150000))); }, kInvalid,
       "at most 100000"},
      {"1,000,000 points (over the message limit)", [&] { return rec(Xyz(Blob(1000000))); },
       grpc::StatusCode::RESOURCE_EXHAUSTED, ""},
      // Labels.
      {"empty label", [&] { return teach(""); }, kInvalid, "empty"},
      {"label of spaces", [&] { return teach("   "); }, kInvalid, "space"},
      {"leading space", [&] { return teach(" mug"); }, kInvalid, "space"},
      {"trailing space", [&] { return teach("mug "); }, kInvalid, "space"},
      {"newline in label", [&] { return teach("mug\nbox"); }, kInvalid, "not allowed"},
      {"tab in label", [&] { return teach("mug\tbox"); }, kInvalid, "not allowed"},
      {"NUL in label", [&] { return teach(std::string("mug\0box", 7)); }, kInvalid, "not allowed"},
      {"65-character label", [&] { return teach(std::string(65, 'a')); }, kInvalid, "64"},
      {"10 kB label", [&] { return teach(std::string(10240, 'a')); }, kInvalid, "64"},
      {"SQL-looking label", [&] { return teach("x'); DROP TABLE views;--"); }, kInvalid,
       "not allowed"},
      {"non-ASCII label", [&] { return teach("tasse\xe2\x98\x95"); }, kInvalid, "not allowed"},
      {"reserved label", [&] { return teach("unknown"); }, kInvalid, "reserved"},
      // Teach requests.
      {"teach without views", [&] { return c.Teach("mug", {}).status; }, kInvalid,
       "at least one view"},
      {"teach 65 views", [&] { return c.Teach("mug", too_many).status; }, kInvalid, "at most 64"},
      {"teach with one bad view of two",
       [&] {
         return c.Teach("mug", {chair, Xyz({1, 2, 3})}).status;
       },
       kInvalid, "views[1]"},
      {"request_id of 129 characters",
       [&] { return c.Teach("mug", {chair}, std::string(129, 'r')).status; }, kInvalid, "128"},
      {"request_id reused for another category",
       [&] { return c.Teach("mug", {chair}, "first-request").status; }, kInvalid, "already used"},
      {"teach with a 1 ms deadline", [&] { return hurried.Teach("mug", sixty_four).status; },
       grpc::StatusCode::DEADLINE_EXCEEDED, ""},
      // Correct.
      {"correct without view_id or cloud", [&] { return c.CorrectView("", "chair").status; },
       kInvalid, "view_id"},
      {"correct with an unknown view_id",
       [&] { return c.CorrectView("0123456789abcdef0123456789abcdef", "chair").status; }, kNotFound,
       "resend"},
      {"correct with a malformed view_id", [&] { return c.CorrectView("x'; --", "chair").status; },
       kNotFound, "resend"},
      {"correct with a bad label", [&] { return c.CorrectCloud(chair, "a\nb").status; }, kInvalid,
       "not allowed"},
      {"correct with a NaN cloud", [&] { return c.CorrectCloud(Xyz(nan), "chair").status; },
       kInvalid, "not finite"},
      // A scene's doubles beside its cloud, beyond what a float (the cloud's type) can hold.
      {"scene region of interest at 1e300",
       [&] {
         v1::RecognizeSceneRequest r;
         *r.mutable_cloud() = chair;
         r.mutable_options()->mutable_roi_min()->set_x(-1e300);
         r.mutable_options()->mutable_roi_max()->set_x(1e300);
         return c.RecognizeScene(r).status;
       },
       kInvalid, "within +-1e9"},
      {"scene camera at 1e300",
       [&] {
         v1::RecognizeSceneRequest r;
         *r.mutable_cloud() = chair;
         r.set_stream_id("far");
         r.mutable_world_from_camera()->mutable_rotation()->set_w(1);
         r.mutable_world_from_camera()->mutable_translation()->set_x(1e300);
         return c.RecognizeScene(r).status;
       },
       kInvalid, "translation must be within +-1e9"},
      // Management.
      {"GetCategory of an unknown category", [&] { return c.GetCategory("nothing").status; },
       kNotFound, "no category"},
      {"Forget an unknown category", [&] { return c.ForgetCategory("Chair").status; }, kNotFound,
       "no category"},
      {"DeleteView 0", [&] { return c.DeleteView(0).status; }, kInvalid, "view_id"},
      {"DeleteView of an unknown id", [&] { return c.DeleteView(987654321).status; }, kNotFound,
       "no stored view"},
      {"Rename to the reserved label", [&] { return c.RenameCategory("chair", "unknown").status; },
       kInvalid, "reserved"},
      {"Rename an unknown category", [&] { return c.RenameCategory("sofa", "couch").status; },
       kNotFound, "no category"},
      {"Rename to itself", [&] { return c.RenameCategory("chair", "chair").status; }, kInvalid,
       "already its name"},
      {"Backup to ../", [&] { return c.Backup("../escape.db").status; }, kInvalid, "plain file"},
      {"Backup to a hidden name", [&] { return c.Backup(".hidden").status; }, kInvalid,
       "plain file"},
      {"Backup to an absolute path", [&] { return c.Backup("/etc/passwd").status; }, kInvalid,
       "plain file"},
  };

  auto snapshot = [&] {
    auto listed = c.ListCategories();
    EXPECT_TRUE(listed.ok());
    std::map<std::string, std::uint64_t> m;
    for (const auto& x : listed.response.categories()) m[x.name()] = x.views();
    return m;
  };
  const auto before = snapshot();
  int handled = 0;
  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    const grpc::Status s = k.call();
    EXPECT_EQ(s.error_code(), k.code) << s.error_message();
    if (!k.message.empty()) EXPECT_THAT(s.error_message(), HasSubstr(k.message));
    // Alive, unchanged.
    auto alive = c.GetMemoryInfo();
    ASSERT_TRUE(alive.ok()) << "daemon died after: " << k.name;
    std::this_thread::sleep_for(
        std::chrono::milliseconds(k.code == grpc::StatusCode::DEADLINE_EXCEEDED ? 200 : 0));
    EXPECT_EQ(snapshot(), before);
    // The log says why (calls the daemon saw; the message-size refusal happens in gRPC itself).
    if (s.error_code() == kInvalid || s.error_code() == kNotFound) {
      EXPECT_THAT(daemon.Log(), HasSubstr(s.error_message().substr(0, 40)));
    }
    handled += s.error_code() == k.code;
  }
  std::cout << "bad-input catalogue: " << cases.size() << " cases, " << handled
            << " handled as expected\n";
  EXPECT_GE(cases.size(), 40u);
  EXPECT_EQ(c.Recognize(chair).response.category(), "chair");
  daemon.Kill();
}

}  // namespace
}  // namespace orthonet

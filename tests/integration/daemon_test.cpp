// End to end through the real orthonetd binary, the real SQLite file and the real C++ client:
// teach chairs and tables from ModelNet10 train, recognize held-out test objects, restart, check
// that the memory survived and the answers are identical; SIGKILL after an acknowledged Teach;
// bad input gets a clear status and changes nothing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>

#include <opencv2/core.hpp>

#include "daemon_process.h"
#include "manifest.h"
#include "orthonet/client/client.h"
#include "orthonet/core/images/png.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct Answer {
  std::string category;
  float distance;
  bool operator==(const Answer&) const = default;
};

class DaemonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir("orthonet_it");
    db_ = (dir_ / "memory.db").string();
    daemon_ = std::make_unique<testing::DaemonProcess>(testing::OrthonetdPath(), db_,
                                                       (dir_ / "orthonetd.log").string());
    auto manifest = ReadManifest(testing::ModelNetPath("manifest.csv"));
    ASSERT_TRUE(manifest.ok()) << manifest.status().ToString();
    manifest_ = std::move(manifest).value();
  }
  void TearDown() override {
    if (HasFailure() || std::getenv("ORTHONET_SHOW_LOG"))
      std::cerr << "---- orthonetd log ----\n" << daemon_->Log();
    daemon_.reset();
  }

  // Closes our channel first: a connected client keeps the daemon's graceful shutdown waiting for
  // its full grace period.
  int StopDaemon() {
    client_.reset();
    return daemon_->Stop();
  }

  void StartDaemon(const std::vector<std::string>& flags = {}) {
    daemon_->Start(flags);
    ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
    client_ = std::make_unique<Client>(
        daemon_->target(), ClientOptions{.timeout = testing::kDaemonWait, .client_name = "it"});
  }

  // For a memory taught under a setting whose fingerprint holds `setting` (a default daemon must
  // not compare its descriptors): stops the daemon, sees a default one refuse the memory naming
  // the setting and --reencode, re-encodes its `views` views and serves them with the defaults.
  void ReencodeUnderTheDefaults(const std::string& setting, int views) {
    ASSERT_EQ(StopDaemon(), 0);
    daemon_->Start({});
    EXPECT_EQ(daemon_->WaitExit(), 1);
    EXPECT_THAT(daemon_->Log(), HasSubstr(setting + "'"));
    EXPECT_THAT(daemon_->Log(), HasSubstr("--reencode"));
    daemon_->Start({"--reencode"});
    ASSERT_EQ(daemon_->WaitExit(), 0) << daemon_->Log();
    EXPECT_THAT(daemon_->Log(), HasSubstr("re-encoded " + std::to_string(views) + " views"));
    StartDaemon();
    auto info = client_->GetMemoryInfo();
    ASSERT_TRUE(info.ok());
    EXPECT_THAT(info.response.encoder_fingerprint(), ::testing::Not(HasSubstr(setting)));
  }

  std::vector<ManifestEntry> Objects(const std::string& category, const std::string& split,
                                     std::size_t count) {
    std::vector<ManifestEntry> out;
    for (const auto& e : manifest_) {
      if (e.category == category && e.split == split && out.size() < count) out.push_back(e);
    }
    return out;
  }

  static v1::PointCloud Pcd(const ManifestEntry& e) {
    v1::PointCloud c;
    std::string error;
    EXPECT_TRUE(CloudFromPcdFile(e.path, &c, &error)) << error;
    return c;
  }

  void TeachInBatches(const std::string& category, const std::vector<ManifestEntry>& objects) {
    for (std::size_t i = 0; i < objects.size(); i += 5) {
      std::vector<v1::PointCloud> views;
      for (std::size_t j = i; j < std::min(i + 5, objects.size()); ++j)
        views.push_back(Pcd(objects[j]));
      auto r = client_->Teach(category, views);
      ASSERT_TRUE(r.ok()) << r.status.error_message();
      EXPECT_EQ(r.response.stored_views(), views.size());
    }
  }

  std::map<std::string, std::uint64_t> Categories() {
    auto r = client_->ListCategories();
    EXPECT_TRUE(r.ok()) << r.status.error_message();
    std::map<std::string, std::uint64_t> out;
    for (const auto& c : r.response.categories()) out[c.name()] = c.views();
    return out;
  }

  std::vector<Answer> RecognizeAll(const std::vector<ManifestEntry>& queries) {
    std::vector<Answer> out;
    for (const auto& q : queries) {
      auto r = client_->Recognize(Pcd(q));
      EXPECT_TRUE(r.ok()) << r.status.error_message();
      out.push_back({r.response.category(), r.response.distance()});
    }
    return out;
  }

  fs::path dir_;
  std::string db_;
  std::vector<ManifestEntry> manifest_;
  std::unique_ptr<testing::DaemonProcess> daemon_;
  std::unique_ptr<Client> client_;
};

TEST_F(DaemonTest, TeachRecognizeRestartSameAnswers) {
  StartDaemon();
  // An empty memory knows nothing.
  const auto chairs_test = Objects("chair", "test", 20), tables_test = Objects("table", "test", 20);
  auto empty = client_->Recognize(Pcd(chairs_test[0]));
  ASSERT_TRUE(empty.ok());
  EXPECT_FALSE(empty.response.known());
  EXPECT_EQ(empty.response.category(), "unknown");

  TeachInBatches("chair", Objects("chair", "train", 40));
  TeachInBatches("table", Objects("table", "train", 40));
  EXPECT_EQ(Categories(), (std::map<std::string, std::uint64_t>{{"chair", 40}, {"table", 40}}));

  std::vector<ManifestEntry> queries = chairs_test;
  queries.insert(queries.end(), tables_test.begin(), tables_test.end());
  const std::vector<Answer> before = RecognizeAll(queries);
  int correct = 0;
  for (std::size_t i = 0; i < queries.size(); ++i)
    correct += before[i].category == queries[i].category;
  std::cout << "chair/table accuracy " << correct << "/40\n";
  // GOOD with 40 views per category separates ModelNet10 chairs from tables well (measured 36/40
  // when this test was written); the floor leaves room for encoder tweaks, not for a broken path.
  EXPECT_GE(correct, 32) << "accuracy " << correct << "/40";

  // The pose is the object frame: a unit quaternion, positive box size.
  auto one = client_->Recognize(Pcd(chairs_test[0]));
  ASSERT_TRUE(one.ok());
  const auto& q = one.response.pose().orientation();
  EXPECT_NEAR(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w(), 1.0, 1e-6);
  EXPECT_GT(one.response.pose().size().x(), 0);
  EXPECT_GE(one.response.confidence(), 0.0f);
  EXPECT_LE(one.response.confidence(), 1.0f);
  EXPECT_EQ(one.response.view_id().size(), 32u);

  ASSERT_EQ(StopDaemon(), 0) << "orthonetd did not exit cleanly on SIGTERM";
  StartDaemon();
  EXPECT_EQ(Categories(), (std::map<std::string, std::uint64_t>{{"chair", 40}, {"table", 40}}));
  EXPECT_EQ(RecognizeAll(queries), before);
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.views(), 80u);
  EXPECT_EQ(info.response.encoder(), "good");
  EXPECT_GT(info.response.database_bytes(), 0u);
}

// vote_rule = local-mean reaches Recognize: a taught cloud is still found at distance 0 under its
// category, but its confidence now compares category means (its own category's mean over its 3
// nearest views is above 0), where the nearest-view rule gives exactly 1 - 0 / d2 = 1.
TEST_F(DaemonTest, LocalMeanVoteRuleDecidesRecognize) {
  StartDaemon();
  const auto chairs = Objects("chair", "train", 20), tables = Objects("table", "train", 20);
  TeachInBatches("chair", chairs);
  TeachInBatches("table", tables);
  auto nearest = client_->Recognize(Pcd(chairs[3]));
  ASSERT_TRUE(nearest.ok()) << nearest.status.error_message();
  EXPECT_EQ(nearest.response.category(), "chair");
  EXPECT_EQ(nearest.response.confidence(), 1.0f);

  ASSERT_EQ(StopDaemon(), 0);
  StartDaemon({"--neighbours", "3", "--vote-rule", "local-mean"});
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.neighbours(), 3u);
  EXPECT_EQ(info.response.vote_rule(), "local-mean");
  auto mean = client_->Recognize(Pcd(chairs[3]));
  ASSERT_TRUE(mean.ok()) << mean.status.error_message();
  EXPECT_EQ(mean.response.category(), "chair");
  EXPECT_EQ(mean.response.distance(), 0.0f);  // still the winner's nearest view
  EXPECT_GT(mean.response.confidence(), 0.0f);
  EXPECT_LT(mean.response.confidence(), 1.0f);
  const auto queries = Objects("table", "test", 20);
  int correct = 0;
  for (const Answer& a : RecognizeAll(queries)) correct += a.category == "table";
  std::cout << "local-mean, k = 3: " << correct << "/20 test tables\n";
  // Measured 19/20 with 20 taught views per category; the floor catches a broken rule, not noise.
  EXPECT_GE(correct, 16) << correct << "/20 tables";
}

// A memory past the cluster index's threshold (20,000 views), taught over gRPC as synthetic
// 48-point clouds (ellipsoids of 100 shapes, each view a fresh sample of the surface), then
// served with search_index = clusters: the index is built at start-up, a taught view is found
// again at distance 0 under its category, a view taught later is filed and found too, and
// forgetting a category reaches the index.
TEST_F(DaemonTest, ClusterIndexServesALargeMemory) {
  StartDaemon({"--max-views-per-request", "200"});
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::vector<std::array<float, 3>> radii(100);
  for (auto& r : radii)
    r = {1.0f + 0.9f * unit(rng), 0.6f + 0.4f * unit(rng), 0.3f + 0.2f * unit(rng)};
  auto view_of = [&](std::size_t shape) {
    v1::PointCloud c;
    for (int p = 0; p < 48; ++p) {
      float x = unit(rng), y = unit(rng), z = unit(rng);
      const float n = std::sqrt(x * x + y * y + z * z) + 1e-6f;
      c.add_xyz(radii[shape][0] * x / n);
      c.add_xyz(radii[shape][1] * y / n);
      c.add_xyz(radii[shape][2] * z / n);
    }
    return c;
  };
  std::vector<std::pair<std::size_t, v1::PointCloud>> kept;  // (shape, view) to recognise later
  for (std::size_t shape = 0; shape < radii.size(); ++shape) {
    std::vector<v1::PointCloud> views;
    for (int v = 0; v < 200; ++v) views.push_back(view_of(shape));
    kept.emplace_back(shape, views[0]);
    auto r = client_->Teach("shape" + std::to_string(shape), views);
    ASSERT_TRUE(r.ok()) << r.status.error_message();
  }
  ASSERT_EQ(StopDaemon(), 0);
  StartDaemon({"--search-index", "clusters", "--index-probe", "8"});
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.views(), 20000u);
  EXPECT_EQ(info.response.search_index(), "clusters");
  EXPECT_EQ(info.response.index_lists(), 128u);  // 2^round(log2(sqrt(20000)))
  EXPECT_EQ(info.response.index_probe(), 8u);
  // float16 (2 bytes a value), twice: the memory's rows and the index's own contiguous lists.
  EXPECT_EQ(info.response.descriptor_ram_bytes(), 20000u * info.response.descriptor_size() * 4);
  EXPECT_THAT(daemon_->Log(), HasSubstr("search_index = clusters: 128 lists"));
  for (const auto& [shape, view] : kept) {
    auto r = client_->Recognize(view);
    ASSERT_TRUE(r.ok()) << r.status.error_message();
    EXPECT_EQ(r.response.category(), "shape" + std::to_string(shape));
    EXPECT_EQ(r.response.distance(), 0.0f);
  }
  const v1::PointCloud later = view_of(7);
  ASSERT_TRUE(client_->Teach("late", {later}).ok());
  auto r = client_->Recognize(later);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.response.category(), "late");
  EXPECT_EQ(r.response.distance(), 0.0f);
  ASSERT_TRUE(client_->ForgetCategory("late").ok());
  r = client_->Recognize(later);
  ASSERT_TRUE(r.ok());
  EXPECT_NE(r.response.category(), "late");
  EXPECT_GT(r.response.distance(), 0.0f);
}

// The same memory held as float32 and as float16 (the default) in RAM: half the descriptor
// bytes, the same answers within half-float rounding, and a restart as float32 reads the exact
// float32 the database kept.
TEST_F(DaemonTest, Float16MemoryGivesTheFloat32AnswersAtHalfTheRam) {
  StartDaemon({"--memory-precision", "float32"});
  TeachInBatches("chair", Objects("chair", "train", 20));
  TeachInBatches("table", Objects("table", "train", 20));
  std::vector<ManifestEntry> queries = Objects("chair", "test", 10);
  const auto tables = Objects("table", "test", 10);
  queries.insert(queries.end(), tables.begin(), tables.end());
  const std::vector<Answer> exact = RecognizeAll(queries);
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.memory_precision(), "float32");
  EXPECT_EQ(info.response.descriptor_ram_bytes(), 40u * info.response.descriptor_size() * 4);
  EXPECT_GE(info.response.search_threads(), 1u);

  ASSERT_EQ(StopDaemon(), 0);
  StartDaemon({"--search-threads", "2"});
  info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.memory_precision(), "float16");
  EXPECT_EQ(info.response.descriptor_ram_bytes(), 40u * info.response.descriptor_size() * 2);
  EXPECT_EQ(info.response.search_threads(), 2u);
  const std::vector<Answer> half = RecognizeAll(queries);
  ASSERT_EQ(half.size(), exact.size());
  for (std::size_t i = 0; i < half.size(); ++i) {
    EXPECT_EQ(half[i].category, exact[i].category) << queries[i].path;
    EXPECT_NEAR(half[i].distance, exact[i].distance, 2e-3 * (1 + exact[i].distance));
  }

  ASSERT_EQ(StopDaemon(), 0);
  // float32 again: the database kept float32, so the exact answers come back.
  StartDaemon({"--memory-precision", "float32"});
  EXPECT_EQ(RecognizeAll(queries), exact);

  // A view taught into a float16 memory is found again at distance 0: the query is rounded to
  // float16 like the stored view.
  ASSERT_EQ(StopDaemon(), 0);
  StartDaemon();
  auto taught = client_->Teach("chair", {Pcd(queries[0])});
  ASSERT_TRUE(taught.ok()) << taught.status.error_message();
  auto again = client_->Recognize(Pcd(queries[0]));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.response.category(), "chair");
  EXPECT_EQ(again.response.distance(), 0.0f);
}

TEST_F(DaemonTest, AcknowledgedTeachSurvivesSigkill) {
  StartDaemon();
  const auto chairs = Objects("chair", "train", 3);
  auto r = client_->Teach("chair", {Pcd(chairs[0]), Pcd(chairs[1])}, "kill-test-1");
  ASSERT_TRUE(r.ok()) << r.status.error_message();
  // No pause, no clean shutdown: the OK alone must mean "on disk".
  EXPECT_EQ(daemon_->Kill(), -SIGKILL);
  StartDaemon();
  EXPECT_EQ(Categories(), (std::map<std::string, std::uint64_t>{{"chair", 2}}));
  // The same request id again is recognised as already applied: same answer, nothing added.
  auto again = client_->Teach("chair", {Pcd(chairs[0]), Pcd(chairs[1])}, "kill-test-1");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(std::vector<std::uint64_t>(again.response.view_ids().begin(),
                                       again.response.view_ids().end()),
            std::vector<std::uint64_t>(r.response.view_ids().begin(), r.response.view_ids().end()));
  EXPECT_EQ(Categories(), (std::map<std::string, std::uint64_t>{{"chair", 2}}));
}

TEST_F(DaemonTest, CorrectByViewIdAndByCloud) {
  StartDaemon();
  const auto tables = Objects("table", "train", 2);
  ASSERT_TRUE(client_->Teach("table", {Pcd(tables[0])}).ok());
  const auto chair = Objects("chair", "test", 1)[0];
  auto rec = client_->Recognize(Pcd(chair));
  ASSERT_TRUE(rec.ok());
  auto fix = client_->CorrectView(rec.response.view_id(), "chair");
  ASSERT_TRUE(fix.ok()) << fix.status.error_message();
  EXPECT_TRUE(fix.response.created());
  EXPECT_EQ(fix.response.category_views(), 1u);
  // The corrected view is now in memory: the same cloud is recognized exactly.
  auto again = client_->Recognize(Pcd(chair));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.response.category(), "chair");
  EXPECT_EQ(again.response.distance(), 0.0f);

  auto by_cloud = client_->CorrectCloud(Pcd(tables[1]), "table");
  ASSERT_TRUE(by_cloud.ok());
  EXPECT_EQ(by_cloud.response.category_views(), 2u);

  auto unknown = client_->CorrectView("0123456789abcdef0123456789abcdef", "chair");
  EXPECT_EQ(unknown.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(unknown.status.error_message(), HasSubstr("resend"));
  auto cats = Categories();
  EXPECT_EQ(cats["chair"], 1u);
  EXPECT_EQ(cats["table"], 2u);
  auto list = client_->ListCategories();
  ASSERT_TRUE(list.ok());
  for (const auto& c : list.response.categories()) {
    if (c.name() == "chair") EXPECT_EQ(c.corrected_views(), 1u);
    if (c.name() == "table") EXPECT_EQ(c.taught_views(), 1u);
  }
}

// GetViewImages draws a stored view as the CNN would see it, after a restart too (from the cloud
// on disk), at the daemon's image size: dark object pixels on a white background, three planes.
TEST_F(DaemonTest, StoredViewsAreDrawnAsTheCnnSeesThem) {
  StartDaemon({"--cnn-input", "96"});
  auto taught = client_->Teach("chair", {Pcd(Objects("chair", "train", 1)[0])});
  ASSERT_TRUE(taught.ok()) << taught.status.error_message();
  const std::uint64_t id = taught.response.view_ids(0);
  ASSERT_EQ(StopDaemon(), 0);
  StartDaemon({"--cnn-input", "96"});
  auto drawn = client_->GetViewImages(id);
  ASSERT_TRUE(drawn.ok()) << drawn.status.error_message();
  EXPECT_EQ(drawn.response.view_id(), id);
  EXPECT_EQ(drawn.response.category(), "chair");
  EXPECT_GT(drawn.response.points(), 100u);
  ASSERT_EQ(drawn.response.images_size(), 3);
  const std::array<std::string, 3> planes = {"front", "top", "right-side"};
  for (int i = 0; i < 3; ++i) {
    const v1::ViewImage& image = drawn.response.images(i);
    EXPECT_EQ(image.plane(), planes[static_cast<std::size_t>(i)]);
    EXPECT_EQ(image.width(), 96u);
    EXPECT_EQ(image.height(), 96u);
    const StatusOr<cv::Mat> read = orthonet::DecodePng(image.png());
    ASSERT_TRUE(read.ok()) << image.plane() << " is not a PNG: " << read.status().message();
    const cv::Mat& decoded = *read;
    EXPECT_EQ(decoded.cols, 96);
    EXPECT_EQ(decoded.type(), CV_8UC1);
    double lo = 0, hi = 0;
    cv::minMaxLoc(decoded, &lo, &hi);
    EXPECT_EQ(hi, 255) << image.plane() << ": no background";
    EXPECT_LT(lo, 128) << image.plane() << ": no object";
  }
  auto zero = client_->GetViewImages(0);
  EXPECT_EQ(zero.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  auto missing = client_->GetViewImages(id + 1000);
  EXPECT_EQ(missing.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(missing.status.error_message(), HasSubstr("GetCategory lists"));
  auto stats = client_->GetStats();
  ASSERT_TRUE(stats.ok());
  bool counted = false;
  for (const auto& m : stats.response.methods()) {
    counted = counted || (m.method() == "GetViewImages" && m.calls() == 3);
  }
  EXPECT_TRUE(counted) << stats.response.DebugString();
}

TEST_F(DaemonTest, OperatorsForgetDeleteAndRenameAndTheEditsSurviveSigkill) {
  StartDaemon();
  const auto chairs = Objects("chair", "train", 3);
  const auto tables = Objects("table", "train", 2);
  const auto beds = Objects("bed", "train", 1);
  auto chair = client_->Teach("chair", {Pcd(chairs[0]), Pcd(chairs[1]), Pcd(chairs[2])});
  ASSERT_TRUE(chair.ok()) << chair.status.error_message();
  ASSERT_TRUE(client_->Teach("table", {Pcd(tables[0]), Pcd(tables[1])}).ok());
  ASSERT_TRUE(client_->Teach("cot", {Pcd(beds[0])}).ok());

  auto shown = client_->GetCategory("chair");
  ASSERT_TRUE(shown.ok()) << shown.status.error_message();
  ASSERT_EQ(shown.response.views_size(), 3);
  EXPECT_EQ(shown.response.views(0).id(), chair.response.view_ids(0));
  EXPECT_EQ(shown.response.views(0).source(), "teach");
  EXPECT_EQ(shown.response.views(0).client(), "it");
  EXPECT_GT(shown.response.views(0).points(), 0u);
  EXPECT_EQ(shown.response.category().views(), 3u);

  // A chair taught by mistake is deleted; the exact cloud is no longer recognized at distance 0.
  auto del = client_->DeleteView(chair.response.view_ids(2));
  ASSERT_TRUE(del.ok()) << del.status.error_message();
  EXPECT_EQ(del.response.category(), "chair");
  EXPECT_EQ(del.response.category_views(), 2u);
  EXPECT_FALSE(del.response.category_removed());
  auto rec = client_->Recognize(Pcd(chairs[2]));
  ASSERT_TRUE(rec.ok());
  EXPECT_GT(rec.response.distance(), 0.0f);

  // "cot" becomes "bed"; then "table" is merged into "bed" (nonsense, but it shows the merge).
  auto ren = client_->RenameCategory("cot", "bed");
  ASSERT_TRUE(ren.ok()) << ren.status.error_message();
  EXPECT_FALSE(ren.response.merged());
  auto merge = client_->RenameCategory("table", "bed");
  ASSERT_TRUE(merge.ok());
  EXPECT_TRUE(merge.response.merged());
  EXPECT_EQ(merge.response.category_views(), 3u);
  auto on_table = client_->Recognize(Pcd(tables[0]));
  ASSERT_TRUE(on_table.ok());
  EXPECT_EQ(on_table.response.category(), "bed");
  EXPECT_EQ(on_table.response.distance(), 0.0f);

  auto forgot = client_->ForgetCategory("chair");
  ASSERT_TRUE(forgot.ok()) << forgot.status.error_message();
  EXPECT_EQ(forgot.response.removed_views(), 2u);

  // Unknown names and ids: NOT_FOUND with a message; bad new names: INVALID_ARGUMENT.
  EXPECT_EQ(client_->ForgetCategory("chair").status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(client_->GetCategory("chair").status.error_code(), grpc::StatusCode::NOT_FOUND);
  auto no_view = client_->DeleteView(chair.response.view_ids(2));
  EXPECT_EQ(no_view.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(no_view.status.error_message(), HasSubstr("GetCategory"));
  EXPECT_EQ(client_->DeleteView(0).status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(client_->RenameCategory("bed", "unknown").status.error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(client_->RenameCategory("bed", " bed").status.error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(client_->RenameCategory("", "x").status.error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);

  const std::map<std::string, std::uint64_t> expected{{"bed", 3}};
  EXPECT_EQ(Categories(), expected);
  EXPECT_EQ(client_->GetMemoryInfo().response.views(), 3u);
  EXPECT_EQ(daemon_->Kill(), -SIGKILL);
  StartDaemon();
  EXPECT_EQ(Categories(), expected);
  auto after = client_->Recognize(Pcd(tables[1]));
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after.response.category(), "bed");
  EXPECT_EQ(after.response.distance(), 0.0f);
}

TEST_F(DaemonTest, BadInputGetsAClearStatusAndLosesNothing) {
  StartDaemon();
  const auto chair = Objects("chair", "train", 1)[0];
  ASSERT_TRUE(client_->Teach("chair", {Pcd(chair)}).ok());

  struct Case {
    const char* name;
    std::function<grpc::Status()> call;
    grpc::StatusCode code;
    const char* fragment;
  };
  auto xyz = [](std::vector<float> v) { return CloudFromXyz(v); };
  std::vector<float> line, with_nan;
  for (int i = 0; i < 50; ++i) line.insert(line.end(), {i * 1.0f, i * 2.0f, i * 3.0f});
  with_nan = line;
  for (int i = 0; i < 50; ++i) with_nan[static_cast<std::size_t>(i)] += static_cast<float>(i % 7);
  with_nan[40] = std::numeric_limits<float>::quiet_NaN();
  v1::PointCloud both = Pcd(chair);
  both.add_xyz(1);
  both.add_xyz(2);
  both.add_xyz(3);
  v1::PointCloud garbage;
  garbage.set_pcd("VERSION 0.7\nthis is not a pcd");
  const std::vector<Case> cases = {
      {"empty cloud", [&] { return client_->Recognize(v1::PointCloud()).status; },
       grpc::StatusCode::INVALID_ARGUMENT, "no points"},
      {"two points",
       [&] {
         return client_->Recognize(xyz({0, 0, 0, 1, 1, 1})).status;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "at least"},
      {"xyz not multiple of 3",
       [&] {
         return client_->Recognize(xyz({0, 0, 0, 1})).status;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "multiple of 3"},
      {"NaN point", [&] { return client_->Recognize(xyz(with_nan)).status; },
       grpc::StatusCode::INVALID_ARGUMENT, "not finite"},
      {"collinear", [&] { return client_->Recognize(xyz(line)).status; },
       grpc::StatusCode::INVALID_ARGUMENT, "collinear"},
      {"both xyz and pcd", [&] { return client_->Recognize(both).status; },
       grpc::StatusCode::INVALID_ARGUMENT, "more than one of"},
      {"garbage pcd", [&] { return client_->Recognize(garbage).status; },
       grpc::StatusCode::INVALID_ARGUMENT, "PCD"},
      {"teach no views", [&] { return client_->Teach("chair", {}).status; },
       grpc::StatusCode::INVALID_ARGUMENT, "at least one view"},
      {"teach empty label", [&] { return client_->Teach("", {Pcd(chair)}).status; },
       grpc::StatusCode::INVALID_ARGUMENT, "empty"},
      {"teach control character", [&] { return client_->Teach("mug\n", {Pcd(chair)}).status; },
       grpc::StatusCode::INVALID_ARGUMENT, "not allowed"},
      {"teach reserved label", [&] { return client_->Teach("unknown", {Pcd(chair)}).status; },
       grpc::StatusCode::INVALID_ARGUMENT, "reserved"},
      {"teach one bad view of two",
       [&] {
         return client_->Teach("mug", {Pcd(chair), xyz({1, 2, 3})}).status;
       },
       grpc::StatusCode::INVALID_ARGUMENT, "views[1]"},
      {"correct nothing", [&] { return client_->CorrectView("", "mug").status; },
       grpc::StatusCode::INVALID_ARGUMENT, "view_id"},
      {"correct unknown id", [&] { return client_->CorrectView("nope", "mug").status; },
       grpc::StatusCode::NOT_FOUND, "resend"},
  };
  for (const Case& c : cases) {
    const grpc::Status s = c.call();
    EXPECT_EQ(s.error_code(), c.code) << c.name << ": " << s.error_message();
    EXPECT_THAT(s.error_message(), HasSubstr(c.fragment)) << c.name;
  }
  // Still serving, and the memory is exactly what it was.
  EXPECT_TRUE(daemon_->Running());
  EXPECT_EQ(Categories(), (std::map<std::string, std::uint64_t>{{"chair", 1}}));
  EXPECT_EQ(client_->Recognize(Pcd(chair)).response.category(), "chair");
}

TEST_F(DaemonTest, RefusesAForeignDatabaseAndLeavesItAlone) {
  { std::ofstream(db_) << "not a database, just someone's notes\n"; }
  const auto size = fs::file_size(db_);
  daemon_->Start();
  EXPECT_EQ(daemon_->WaitExit(), 1);
  EXPECT_THAT(daemon_->Log(), HasSubstr("not a usable SQLite database"));
  EXPECT_EQ(fs::file_size(db_), size);
}

// A second daemon given the address of one that serves (another memory, a mistyped unit) is
// refused, rather than sharing the port with it and answering half of its clients.
TEST_F(DaemonTest, ASecondDaemonOnAnAddressInUseIsRefusedAndTheFirstServesOn) {
  StartDaemon();
  ASSERT_TRUE(client_->Teach("chair", {Pcd(Objects("chair", "train", 1)[0])}).ok());
  testing::DaemonProcess second(testing::OrthonetdPath(), (dir_ / "other.db").string(),
                                (dir_ / "other.log").string());
  second.Start({"--listen", daemon_->target()});  // the later --listen wins
  EXPECT_EQ(second.WaitExit(), 1) << second.Log();
  EXPECT_THAT(second.Log(), HasSubstr("cannot listen on " + daemon_->target()));
  // Every new connection still reaches the first daemon and its memory.
  for (int i = 0; i < 8; ++i) {
    Client fresh(daemon_->target(), ClientOptions{.timeout = testing::kDaemonWait});
    const auto info = fresh.GetMemoryInfo();
    ASSERT_TRUE(info.ok()) << info.status.error_message();
    EXPECT_EQ(info.response.views(), 1u);
  }
}

TEST_F(DaemonTest, RefusesAMemoryWrittenByAnotherEncoder) {
  StartDaemon();
  ASSERT_TRUE(client_->Teach("chair", {Pcd(Objects("chair", "train", 1)[0])}).ok());
  ASSERT_EQ(StopDaemon(), 0);
  daemon_->Start({"--good-bins", "7"});
  EXPECT_EQ(daemon_->WaitExit(), 1);
  EXPECT_THAT(daemon_->Log(), HasSubstr("encoded with 'good/v1/bins=5"));
}

TEST_F(DaemonTest, CnnEncoderServesWithTheRealMobileNet) {
  const std::vector<std::string> cnn = {
      "--encoder",          "cnn",
      "--cnn-model",        testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx"),
      "--unknown-distance", "0"};
  daemon_->Start(cnn);
  ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
  client_ =
      std::make_unique<Client>(daemon_->target(), ClientOptions{.timeout = testing::kDaemonWait});
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.encoder(), "cnn");
  EXPECT_EQ(info.response.descriptor_size(), 3u * 1280);  // density images, concatenated views
  EXPECT_THAT(info.response.encoder_fingerprint(), HasSubstr("sha256:d524a3006d7f8d8b"));
  // One Teach of 8 views goes through the network as one batch.
  std::vector<v1::PointCloud> chairs, tables;
  for (const auto& e : Objects("chair", "train", 8)) chairs.push_back(Pcd(e));
  for (const auto& e : Objects("table", "train", 8)) tables.push_back(Pcd(e));
  ASSERT_TRUE(client_->Teach("chair", chairs).ok());
  ASSERT_TRUE(client_->Teach("table", tables).ok());
  std::vector<ManifestEntry> queries = Objects("chair", "test", 5);
  for (const auto& e : Objects("table", "test", 5)) queries.push_back(e);
  const std::vector<Answer> before = RecognizeAll(queries);
  int correct = 0;
  for (std::size_t i = 0; i < queries.size(); ++i)
    correct += before[i].category == queries[i].category;
  std::cout << "cnn chair/table accuracy " << correct << "/10\n";
  EXPECT_GE(correct, 7);
  ASSERT_EQ(StopDaemon(), 0);
  daemon_->Start(cnn);
  ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
  client_ =
      std::make_unique<Client>(daemon_->target(), ClientOptions{.timeout = testing::kDaemonWait});
  EXPECT_EQ(RecognizeAll(queries), before);
}

TEST_F(DaemonTest, ReencodeMakesTheMemoryUsableWithNewEncoderSettings) {
  StartDaemon();
  const auto chair = Objects("chair", "train", 1)[0], table = Objects("table", "train", 1)[0];
  ASSERT_TRUE(client_->Teach("chair", {Pcd(chair)}).ok());
  ASSERT_TRUE(client_->Teach("table", {Pcd(table)}).ok());
  ASSERT_EQ(StopDaemon(), 0);
  // Re-encode with 7 bins, then serve with 7 bins: the stored raw views were re-described.
  daemon_->Start({"--good-bins", "7", "--reencode"});
  ASSERT_EQ(daemon_->WaitExit(), 0) << daemon_->Log();
  EXPECT_THAT(daemon_->Log(), HasSubstr("re-encoded 2 views"));
  daemon_->Start({"--good-bins", "7"});
  ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
  client_ =
      std::make_unique<Client>(daemon_->target(), ClientOptions{.timeout = testing::kDaemonWait});
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.descriptor_size(), 3u * 7 * 7);
  EXPECT_EQ(info.response.views(), 2u);
  auto r = client_->Recognize(Pcd(table));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.response.category(), "table");
  EXPECT_EQ(r.response.distance(), 0.0f);
}

// Smoothing moves every point of a view before its frame, so a memory names the setting it was
// written with and another needs --reencode (from the raw clouds, stored as received).
TEST_F(DaemonTest, ChangingTheSmoothingNeedsReencode) {
  const std::vector<std::string> smooth = {"--cleanup-smoothing-radius", "2"};
  StartDaemon(smooth);
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_THAT(info.response.encoder_fingerprint(), HasSubstr("/smooth=2"));
  const auto chair = Objects("chair", "train", 1)[0], table = Objects("table", "train", 1)[0];
  ASSERT_TRUE(client_->Teach("chair", {Pcd(chair)}).ok());
  ASSERT_TRUE(client_->Teach("table", {Pcd(table)}).ok());
  auto same = client_->Recognize(Pcd(table));
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same.response.distance(), 0.0f);  // the same cloud smooths the same way
  ASSERT_NO_FATAL_FAILURE(ReencodeUnderTheDefaults("/smooth=2", 2));  // the default: off
  auto r = client_->Recognize(Pcd(table));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.response.category(), "table");
  EXPECT_EQ(r.response.distance(), 0.0f);
}

// Upright frames (frame_up): the pose keeps Z along up, the memory is written with them and the
// default daemon refuses it until --reencode.
TEST_F(DaemonTest, UprightFramesKeepThePoseUpAndTurningThemOffNeedsReencode) {
  StartDaemon({"--frame-up", "0,0,1"});
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_THAT(info.response.encoder_fingerprint(), HasSubstr("/upright"));
  const auto chair = Objects("chair", "train", 1)[0], table = Objects("table", "train", 1)[0];
  ASSERT_TRUE(client_->Teach("chair", {Pcd(chair)}).ok());
  ASSERT_TRUE(client_->Teach("table", {Pcd(table)}).ok());
  auto same = client_->Recognize(Pcd(table));
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same.response.category(), "table");
  EXPECT_EQ(same.response.distance(), 0.0f);
  const auto& q = same.response.pose().orientation();
  // The object's Z axis in the cloud frame: the rotation's third column.
  EXPECT_NEAR(2 * (q.x() * q.z() + q.w() * q.y()), 0.0, 1e-6);
  EXPECT_NEAR(2 * (q.y() * q.z() - q.w() * q.x()), 0.0, 1e-6);
  EXPECT_NEAR(1 - 2 * (q.x() * q.x() + q.y() * q.y()), 1.0, 1e-6);
  ASSERT_NO_FATAL_FAILURE(ReencodeUnderTheDefaults("/upright", 2));  // default: principal axes
  auto r = client_->Recognize(Pcd(table));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.response.category(), "table");
  EXPECT_EQ(r.response.distance(), 0.0f);
  daemon_->Stop();
  daemon_->Start({"--frame-up", "up"});
  EXPECT_EQ(daemon_->WaitExit(), 2);
  EXPECT_THAT(daemon_->Log(), HasSubstr("frame_up: an up direction is 'none' or three numbers"));
}

// The CNN's default stores every taught and corrected view under the four sign choices of its
// frame; the memory is written under that setting, and switching it needs --reencode.
TEST_F(DaemonTest, CnnStoresEveryViewUnderAllFourSignsAndSwitchingNeedsReencode) {
  const std::vector<std::string> cnn = {
      "--encoder",          "cnn",
      "--cnn-model",        testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx"),
      "--unknown-distance", "0"};
  StartDaemon(cnn);
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.stored_frames(), "all-signs");
  EXPECT_THAT(info.response.encoder_fingerprint(), HasSubstr("/frames=all-signs"));
  const auto chair = Objects("chair", "train", 1)[0], table = Objects("table", "train", 1)[0];
  // Objects through the CNN so far (GetStats counts them in the queue in front of it).
  auto encoded = [&] {
    auto stats = client_->GetStats();
    EXPECT_TRUE(stats.ok());
    return stats.response.encoder_queue().objects();
  };
  std::uint64_t before = encoded();
  ASSERT_TRUE(client_->Teach("chair", {Pcd(chair)}).ok());
  EXPECT_EQ(encoded() - before, 4u) << "a taught view is encoded in its four frames";
  // A Correct by view_id stores the recent view under all four frames too; its own frame's
  // descriptor is the one its Recognize computed, so only the other three are encoded.
  auto wrong = client_->Recognize(Pcd(table));
  ASSERT_TRUE(wrong.ok());
  EXPECT_EQ(wrong.response.category(), "chair");  // the only category
  before = encoded();
  auto corrected = client_->CorrectView(wrong.response.view_id(), "table");
  ASSERT_TRUE(corrected.ok()) << corrected.status.error_message();
  EXPECT_EQ(encoded() - before, 3u);
  // So does a Correct that sends the cloud, all four frames encoded.
  const auto bed = Objects("bed", "train", 1)[0];
  before = encoded();
  ASSERT_TRUE(client_->CorrectCloud(Pcd(bed), "bed").ok());
  EXPECT_EQ(encoded() - before, 4u);
  info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.views(), 3u);  // a view counts once, whatever its frames
  // Four float16 descriptors per view.
  EXPECT_EQ(info.response.descriptor_ram_bytes(), 3u * 4 * info.response.descriptor_size() * 2);
  for (const auto& [e, category] : {std::pair{chair, "chair"}, {table, "table"}, {bed, "bed"}}) {
    auto r = client_->Recognize(Pcd(e));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.response.category(), category);
    EXPECT_EQ(r.response.distance(), 0.0f);
  }
  auto listed = client_->GetCategory("table");
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed.response.views_size(), 1);
  EXPECT_THAT(listed.response.views(0).encoder_fingerprint(), HasSubstr("/frames=all-signs"));
  ASSERT_EQ(StopDaemon(), 0);

  // The paper's one-frame memory is another layout: refused, with the way out.
  std::vector<std::string> object = cnn;
  object.insert(object.end(), {"--stored-frames", "object"});
  daemon_->Start(object);
  EXPECT_EQ(daemon_->WaitExit(), 1);
  EXPECT_THAT(daemon_->Log(), HasSubstr("/frames=all-signs'"));
  EXPECT_THAT(daemon_->Log(), HasSubstr("--reencode"));
  std::vector<std::string> reencode = object;
  reencode.push_back("--reencode");
  daemon_->Start(reencode);
  ASSERT_EQ(daemon_->WaitExit(), 0) << daemon_->Log();
  EXPECT_THAT(daemon_->Log(), HasSubstr("re-encoded 3 views"));
  StartDaemon(object);
  info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.stored_frames(), "object");
  EXPECT_THAT(info.response.encoder_fingerprint(), ::testing::Not(HasSubstr("/frames=")));
  EXPECT_EQ(info.response.descriptor_ram_bytes(), 3u * info.response.descriptor_size() * 2);
  auto r = client_->Recognize(Pcd(table));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.response.category(), "table");
  EXPECT_EQ(r.response.distance(), 0.0f);
}

}  // namespace
}  // namespace orthonet

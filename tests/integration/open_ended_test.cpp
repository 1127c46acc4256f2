// The open-ended simulated teacher through the real orthonetd and the real client library, against
// the same teacher in process: with the same seed and encoder settings every question, answer and
// metric must be identical (GOOD and the real MobileNet-v2). And the teacher does not wipe a
// memory it did not fill unless allowed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "daemon_agent.h"
#include "daemon_process.h"
#include "memory_agent.h"
#include "orthonet/core/encoders/encoder_factory.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;

class OpenEndedDaemonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir("orthonet_oe");
    daemon_ = std::make_unique<testing::DaemonProcess>(
        testing::OrthonetdPath(), (dir_ / "memory.db").string(), (dir_ / "orthonetd.log").string());
    auto manifest = ReadManifest(testing::ModelNetPath("manifest.csv"));
    ASSERT_TRUE(manifest.ok()) << manifest.status().ToString();
    // Four categories, the first objects of each (all splits): a run of a few seconds.
    std::vector<ManifestEntry> some;
    for (const ManifestEntry& e : SelectEntries(*manifest, "", per_class_)) {
      if (e.category == "chair" || e.category == "table" || e.category == "sofa" ||
          e.category == "monitor")
        some.push_back(e);
    }
    pool_ = MakePool(std::move(some));
  }
  void TearDown() override {
    if (HasFailure()) std::cerr << "---- orthonetd log ----\n" << daemon_->Log();
    client_.reset();
    daemon_.reset();
  }
  void Start(const std::vector<std::string>& args) {
    daemon_->Start(args);
    ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
    client_ = std::make_unique<Client>(
        daemon_->target(),
        ClientOptions{.timeout = testing::kDaemonWait, .client_name = "oe-test"});
  }

  // Runs `experiments` experiments on both agents and checks they agree in every detail.
  void ExpectIdentical(const Encoder& encoder, std::size_t experiments) {
    // The daemon's defaults: "auto" (the encoder's unknown distance and neighbour rule), its
    // cleanup and its calibrated "unknown".
    const NeighbourRule rule = encoder.default_neighbour_rule();
    MemoryAgent local(pool_, encoder,
                      MemoryAgentSettings{.unknown_distance = encoder.default_unknown_distance(),
                                          .neighbours = rule.neighbours,
                                          .vote = rule.vote,
                                          .frames = encoder.default_stored_frames(),
                                          .cleanup = SensorCleanupDefaults(),
                                          .open_set = OpenSetOptions{}});
    DaemonAgent remote(pool_, *client_, /*may_clear_existing_memory=*/false);
    ProtocolOptions options;
    options.seed = 7;
    for (std::size_t e = 0; e < experiments; ++e) {
      auto a = RunExperiment(pool_, local, options, e);
      auto b = RunExperiment(pool_, remote, options, e);
      ASSERT_TRUE(a.ok()) << a.status().ToString();
      ASSERT_TRUE(b.ok()) << b.status().ToString();
      std::cout << "experiment " << e << ": QCI " << a->qci << ", ALC " << a->alc << ", GCA "
                << a->gca << ", " << a->stop_reason << "; in-process " << a->seconds
                << " s, over gRPC " << b->seconds << " s\n";
      EXPECT_GT(a->qci, 4u);  // a real run, not a trivial one
      ASSERT_EQ(a->trace.size(), b->trace.size());
      for (std::size_t i = 0; i < a->trace.size(); ++i) {
        EXPECT_EQ(a->trace[i].asked, b->trace[i].asked) << "iteration " << i;
        EXPECT_EQ(a->trace[i].answer, b->trace[i].answer) << "iteration " << i;
      }
      EXPECT_EQ(a->qci, b->qci);
      EXPECT_EQ(a->alc, b->alc);
      EXPECT_EQ(a->aic, b->aic);
      EXPECT_EQ(a->gca, b->gca);
      EXPECT_EQ(a->apa, b->apa);
      EXPECT_EQ(a->instances, b->instances);
      EXPECT_EQ(a->stop_reason, b->stop_reason);
      // The daemon's memory is what the teacher stored: initial + corrected per category.
      auto listed = client_->ListCategories();
      ASSERT_TRUE(listed.ok());
      std::map<std::string, std::size_t> held;
      for (const auto& c : listed.response.categories()) held[c.name()] = c.views();
      EXPECT_EQ(held, b->instances);
    }
  }

  std::size_t per_class_ = 30;
  fs::path dir_;
  InstancePool pool_;
  std::unique_ptr<testing::DaemonProcess> daemon_;
  std::unique_ptr<Client> client_;
};

TEST_F(OpenEndedDaemonTest, GoodInProcessAndOverGrpcGiveTheSameRun) {
  Start({});
  auto encoder = MakeEncoder(EncoderSettings{});
  ASSERT_TRUE(encoder.ok());
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  // neighbours and vote_rule left at auto: GOOD's rule is the paper's nearest view.
  EXPECT_EQ(info.response.neighbours(), 1u);
  EXPECT_EQ(info.response.vote_rule(), "majority");
  ExpectIdentical(**encoder, 3);
}

TEST_F(OpenEndedDaemonTest, MobileNetInProcessAndOverGrpcGiveTheSameRun) {
  const std::string model = testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx");
  Start({"--encoder", "cnn", "--cnn-model", model});
  EncoderSettings settings;
  settings.kind = "cnn";
  settings.cnn.model_path = model;
  auto encoder = MakeEncoder(settings);
  ASSERT_TRUE(encoder.ok()) << encoder.status().ToString();
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  // stored_frames left at auto: the CNN's views are stored under all four sign choices.
  EXPECT_EQ(info.response.stored_frames(), "all-signs");
  ASSERT_EQ(info.response.encoder_fingerprint(),
            MemoryFingerprint((*encoder)->fingerprint(), StoredFrames::kAllSigns,
                              SensorCleanupDefaults(), FrameOptions{}));
  // neighbours and vote_rule left at auto: the CNN's measured best, the local mean of 3.
  EXPECT_EQ(info.response.neighbours(), 3u);
  EXPECT_EQ(info.response.vote_rule(), "local-mean");
  ExpectIdentical(**encoder, 2);
}

TEST_F(OpenEndedDaemonTest, RefusesToEraseAMemoryItDidNotFill) {
  Start({});
  v1::PointCloud cloud;
  std::string error;
  ASSERT_TRUE(CloudFromPcdFile(pool_.entries[0].path, &cloud, &error)) << error;
  ASSERT_TRUE(client_->Teach("robot-knowledge", {cloud}).ok());
  DaemonAgent careful(pool_, *client_, false);
  const Status s = careful.Reset();
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.message(), ::testing::HasSubstr("erase"));
  auto listed = client_->ListCategories();
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed.response.categories_size(), 1);
  DaemonAgent allowed(pool_, *client_, true);
  EXPECT_TRUE(allowed.Reset().ok());
  EXPECT_EQ(client_->ListCategories().response.categories_size(), 0);
}

}  // namespace
}  // namespace orthonet

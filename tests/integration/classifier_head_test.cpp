// The trained classifier head through the real orthonetd and the real C++ client, on real
// ModelNet10 objects: TrainClassifier in the background, the head deciding for the categories it
// was trained on and the memory for one taught after it, a rename and a forget carried into the
// head, the head surviving a SIGKILL and retrained by --reencode, classifier = head and = memory,
// and bad requests refused with the memory unchanged. GOOD descriptors keep it fast under the
// sanitizers; the CNN's figures are offline (docs/results/trained_classifier.md).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>

#include "daemon_fixture.h"
#include "manifest.h"
#include "orthonet/client/client.h"
#include "shared_data.h"

namespace orthonet {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

class ClassifierHeadTest : public testing::DaemonFixture {
 protected:
  ClassifierHeadTest() : DaemonFixture("orthonet_classifier_head") {
    auto m = ReadManifest(testing::ModelNetPath("manifest.csv"));
    EXPECT_TRUE(m.ok()) << m.status().ToString();
    if (m.ok()) manifest_ = std::move(m).value();
  }
  void Start(const std::vector<std::string>& flags = {}) {
    DaemonFixture::Start(flags, ClientOptions{.timeout = std::chrono::seconds(60)});
  }

  std::vector<v1::PointCloud> Objects(const std::string& category, const std::string& split,
                                      std::size_t count, std::size_t skip = 0) {
    std::vector<v1::PointCloud> out;
    for (const auto& e : manifest_) {
      if (e.category != category || e.split != split) continue;
      if (skip > 0) {
        --skip;
        continue;
      }
      if (out.size() == count) break;
      v1::PointCloud c;
      std::string error;
      EXPECT_TRUE(CloudFromPcdFile(e.path, &c, &error)) << error;
      out.push_back(std::move(c));
    }
    return out;
  }
  void TeachEach(const std::string& category, std::size_t count) {
    for (const v1::PointCloud& c : Objects(category, "train", count)) {
      ASSERT_TRUE(client_->Teach(category, {c}).ok());
    }
  }
  // A small network, quick to train: what is tested is the service, not the figure.
  static v1::TrainClassifierRequest Quick() {
    v1::TrainClassifierRequest r;
    r.add_hidden_layers(64);
    r.set_epochs(40);
    return r;
  }
  v1::GetClassifierInfoResponse Train(v1::TrainClassifierRequest request = Quick()) {
    auto r = client_->TrainClassifierAndWait(request, std::chrono::milliseconds(100));
    EXPECT_TRUE(r.ok()) << r.status.error_message();
    EXPECT_TRUE(r.response.ready()) << r.response.problem();
    return r.response;
  }
  // category -> [answers decided by the head, answers decided by the memory]
  std::map<std::string, std::pair<int, int>> Answers(const std::vector<v1::PointCloud>& clouds) {
    std::map<std::string, std::pair<int, int>> out;
    for (const v1::PointCloud& c : clouds) {
      auto r = client_->Recognize(c);
      EXPECT_TRUE(r.ok()) << r.status.error_message();
      auto& [head, memory] = out[r.response.category()];
      ++(r.response.decided_by() == v1::DECIDER_HEAD ? head : memory);
      if (r.response.decided_by() == v1::DECIDER_HEAD) {
        EXPECT_GT(r.response.head_probability(), 0.0f);
        EXPECT_EQ(r.response.confidence(), r.response.head_probability());
      }
    }
    return out;
  }

  std::vector<ManifestEntry> manifest_;
};

TEST_F(ClassifierHeadTest, TheHeadDecidesForItsCategoriesAndTheMemoryForNewOnes) {
  Start();
  for (const char* c : {"chair", "monitor", "toilet"}) TeachEach(c, 10);
  auto before = client_->GetClassifierInfo();
  ASSERT_TRUE(before.ok());
  EXPECT_EQ(before.response.mode(), "auto");
  EXPECT_FALSE(before.response.ready());
  EXPECT_EQ(Answers(Objects("chair", "test", 1))["chair"].first, 0);  // no head yet

  const v1::GetClassifierInfoResponse info = Train();
  EXPECT_FALSE(info.training());
  EXPECT_EQ(info.epoch(), 40u);
  EXPECT_EQ(info.epochs(), 40u);
  EXPECT_EQ(info.trained_views(), 30u);
  EXPECT_GE(info.trained_last_view_id(), 30u);
  EXPECT_THAT(info.categories(), ElementsAre("chair", "monitor", "toilet"));
  EXPECT_FALSE(info.encoder_fingerprint().empty());
  EXPECT_GT(info.trained_at(), 0);
  EXPECT_THAT(info.report(), HasSubstr("\"epochs\":40"));
  EXPECT_THAT(info.module_path(), HasSubstr("liborthonet_torch_classifier.so"));

  // Test objects of the trained categories: the head answers, and mostly right.
  int right = 0, total = 0;
  for (const char* c : {"chair", "monitor", "toilet"}) {
    const auto answers = Answers(Objects(c, "test", 6));
    for (const auto& [category, by] : answers) {
      EXPECT_EQ(by.second, 0) << category << " was answered by the memory";
      total += by.first;
      if (category == c) right += by.first;
    }
  }
  EXPECT_EQ(total, 18);
  EXPECT_GE(right, 14);

  // A category taught after the training: its objects are the memory's to answer.
  TeachEach("bathtub", 10);
  const auto bathtubs = Answers(Objects("bathtub", "test", 6));
  ASSERT_TRUE(bathtubs.count("bathtub"));
  EXPECT_GE(bathtubs.at("bathtub").second, 3);
  EXPECT_EQ(bathtubs.at("bathtub").first, 0);  // the head has no bathtub output

  // A rename follows into the head; a forgotten category is never answered again.
  ASSERT_TRUE(client_->RenameCategory("chair", "seat").ok());
  ASSERT_TRUE(client_->ForgetCategory("toilet").ok());
  auto edited = client_->GetClassifierInfo();
  ASSERT_TRUE(edited.ok());
  EXPECT_THAT(edited.response.categories(), ElementsAre("seat", "monitor", ""));
  EXPECT_GE(Answers(Objects("chair", "test", 4))["seat"].first, 3);
  for (const auto& [category, by] : Answers(Objects("toilet", "test", 4))) {
    EXPECT_NE(category, "toilet");
  }

  // A SIGKILL: the stored head comes back with its edited outputs.
  daemon_->Kill();
  Start();
  auto again = client_->GetClassifierInfo();
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again.response.ready());
  EXPECT_THAT(again.response.categories(), ElementsAre("seat", "monitor", ""));
  EXPECT_EQ(again.response.trained_at(), info.trained_at());
  EXPECT_GE(Answers(Objects("monitor", "test", 4))["monitor"].first, 3);

  // classifier = memory: the head is kept but never decides.
  daemon_->Kill();
  Start({"--classifier", "memory"});
  auto memory_only = client_->GetClassifierInfo();
  ASSERT_TRUE(memory_only.ok());
  EXPECT_EQ(memory_only.response.mode(), "memory");
  EXPECT_TRUE(memory_only.response.ready());
  for (const auto& [category, by] : Answers(Objects("monitor", "test", 4))) {
    EXPECT_EQ(by.first, 0) << category;
  }
}

TEST_F(ClassifierHeadTest, ClassifierHeadRefusesRecognizeUntilAHeadIsTrained) {
  Start({"--classifier", "head"});
  TeachEach("chair", 4);
  TeachEach("table", 4);
  const v1::PointCloud query = Objects("table", "test", 1)[0];
  auto refused = client_->Recognize(query);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(refused.status.error_message(), HasSubstr("TrainClassifier"));
  Train();
  auto r = client_->Recognize(query);
  ASSERT_TRUE(r.ok()) << r.status.error_message();
  EXPECT_EQ(r.response.decided_by(), v1::DECIDER_HEAD);
}

TEST_F(ClassifierHeadTest, BadTrainingRequestsAreRefusedAndChangeNothing) {
  Start();
  TeachEach("chair", 3);
  auto one = client_->TrainClassifier(Quick());
  EXPECT_EQ(one.status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(one.status.error_message(), HasSubstr("at least two categories"));
  TeachEach("table", 3);

  v1::TrainClassifierRequest both = Quick();
  both.set_linear(true);
  EXPECT_EQ(client_->TrainClassifier(both).status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  v1::TrainClassifierRequest huge = Quick();
  huge.set_epochs(1'000'000);
  auto bad = client_->TrainClassifier(huge);
  EXPECT_EQ(bad.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(bad.status.error_message(), HasSubstr("epochs"));

  // One training at a time.
  v1::TrainClassifierRequest slow = Quick();
  slow.set_epochs(5000);
  ASSERT_TRUE(client_->TrainClassifier(slow).ok());
  auto second = client_->TrainClassifier(Quick());
  EXPECT_EQ(second.status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(second.status.error_message(), HasSubstr("already running"));
  // While it trains the memory answers, and Teach goes on.
  auto r = client_->Recognize(Objects("chair", "test", 1)[0]);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.response.decided_by(), v1::DECIDER_MEMORY);
  ASSERT_TRUE(client_->Teach("chair", Objects("chair", "train", 1, 5)).ok());
  auto training = client_->GetClassifierInfo();
  ASSERT_TRUE(training.ok());
  EXPECT_TRUE(training.response.training());
  EXPECT_FALSE(training.response.ready());

  // A stop cancels it: nothing is stored, and the restarted daemon has no head.
  ASSERT_EQ(daemon_->Stop(), 0);
  Start();
  auto after = client_->GetClassifierInfo();
  ASSERT_TRUE(after.ok());
  EXPECT_FALSE(after.response.ready());
  auto info = client_->GetMemoryInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info.response.views(), 7u);
}

// With frame_up a view's stored frames are its quarter turns about up, and by default each is a
// training row (with the default epochs divided by the frames: as many row updates); "own" asks
// for the view's own frame only, anything else is refused and leaves the head as it was.
TEST_F(ClassifierHeadTest, UprightFramesTrainOnEveryQuarterTurnUnlessAskedForTheirOwn) {
  Start({"--frame-up", "0,0,1", "--stored-frames", "all-signs"});
  TeachEach("chair", 3);
  TeachEach("table", 3);
  const v1::GetClassifierInfoResponse all = Train(v1::TrainClassifierRequest{});
  EXPECT_THAT(all.report(), HasSubstr("\"frames\":\"all\""));
  EXPECT_THAT(all.report(), HasSubstr("\"training_rows\":24"));
  EXPECT_EQ(all.epochs(), 50u);
  EXPECT_EQ(all.trained_views(), 6u);
  // Epochs given are kept; own frames keep the default epochs.
  v1::TrainClassifierRequest all_given = Quick();
  all_given.set_frames("all");
  const v1::GetClassifierInfoResponse given = Train(all_given);
  EXPECT_THAT(given.report(), HasSubstr("\"training_rows\":24"));
  EXPECT_EQ(given.epochs(), 40u);
  v1::TrainClassifierRequest own_default;
  own_default.set_frames("own");
  EXPECT_EQ(Train(own_default).epochs(), 200u);

  v1::TrainClassifierRequest own = Quick();
  own.set_frames("own");
  const v1::GetClassifierInfoResponse one = Train(own);
  EXPECT_THAT(one.report(), HasSubstr("\"frames\":\"own\""));
  EXPECT_THAT(one.report(), HasSubstr("\"training_rows\":6"));
  EXPECT_EQ(one.epochs(), 40u);

  v1::TrainClassifierRequest bad = Quick();
  bad.set_frames("every");
  auto refused = client_->TrainClassifier(bad);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(refused.status.error_message(), HasSubstr("frames is \"every\": own"));
  auto after = client_->GetClassifierInfo();
  ASSERT_TRUE(after.ok());
  EXPECT_TRUE(after.response.ready());
  EXPECT_FALSE(after.response.training());
  EXPECT_EQ(after.response.report(), one.report());
  auto r = client_->Recognize(Objects("table", "test", 1)[0]);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.response.decided_by(), v1::DECIDER_HEAD);
}

TEST_F(ClassifierHeadTest, ReencodeRetrainsTheHeadAsItWasTrained) {
  Start();
  TeachEach("chair", 4);
  TeachEach("table", 4);
  const v1::GetClassifierInfoResponse first = Train();
  // Without frame_up a head trains on each view's own frame.
  EXPECT_THAT(first.report(), HasSubstr("\"frames\":\"own\""));
  ASSERT_EQ(daemon_->Stop(), 0);
  daemon_->Start({"--good-bins", "7", "--reencode"});
  ASSERT_EQ(daemon_->WaitExit(), 0) << daemon_->Log();
  EXPECT_THAT(daemon_->Log(), HasSubstr("classifier head retrained"));
  Start({"--good-bins", "7"});
  auto info = client_->GetClassifierInfo();
  ASSERT_TRUE(info.ok());
  EXPECT_TRUE(info.response.ready()) << info.response.problem();
  EXPECT_NE(info.response.encoder_fingerprint(), first.encoder_fingerprint());
  EXPECT_THAT(info.response.report(), HasSubstr("\"epochs\":40"));
  auto r = client_->Recognize(Objects("table", "test", 1)[0]);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.response.decided_by(), v1::DECIDER_HEAD);
}

}  // namespace
}  // namespace orthonet

#include "orthonet/core/classifier/descriptor_classifier.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace orthonet {
namespace {

// `classes` Gaussian blobs in `dim` dimensions, `per_class` rows each, centred apart on
// different coordinates (non-negative like the CNN's ReLU features).
struct Blobs {
  std::vector<float> rows;
  std::vector<int> labels;
};
Blobs MakeBlobs(std::size_t classes, std::size_t per_class, std::size_t dim, unsigned seed,
                float noise = 0.4f) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> gauss(0, noise);
  Blobs b;
  for (std::size_t i = 0; i < per_class; ++i) {
    for (std::size_t c = 0; c < classes; ++c) {
      for (std::size_t d = 0; d < dim; ++d) {
        const float centre = (d % classes == c) ? 2.0f : 0.5f;
        b.rows.push_back(std::max(0.0f, centre + gauss(rng)));
      }
      b.labels.push_back(static_cast<int>(c));
    }
  }
  return b;
}

ClassifierOptions Small() {
  ClassifierOptions o;
  o.hidden = {32, 16};
  o.epochs = 15;
  o.batch_size = 16;
  o.learning_rate = 0.01f;
  return o;
}

double Accuracy(const DescriptorClassifier& c, const Blobs& b) {
  const std::size_t n = b.labels.size();
  auto p = c.PredictBatch(b.rows, n);
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  std::size_t right = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float* row = p->data() + i * c.classes();
    const auto best = std::max_element(row, row + c.classes()) - row;
    right += best == b.labels[i] ? 1 : 0;
  }
  return static_cast<double>(right) / static_cast<double>(n);
}

TEST(DescriptorClassifier, LearnsSeparableCategoriesAndGeneralises) {
  const Blobs train = MakeBlobs(4, 40, 24, 1), test = MakeBlobs(4, 25, 24, 2);
  std::vector<TrainingProgress> seen;
  auto c = DescriptorClassifier::Train(train.rows, train.labels, 4, Small(),
                                       [&](const TrainingProgress& p) {
                                         seen.push_back(p);
                                         return true;
                                       });
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->input_size(), 24u);
  EXPECT_EQ(c->classes(), 4u);
  ASSERT_EQ(seen.size(), 15u);
  EXPECT_EQ(seen.back().epoch, 15u);
  EXPECT_LT(seen.back().loss, seen.front().loss);
  EXPECT_GE(Accuracy(*c, test), 0.95);
  // Probabilities: a softmax.
  auto p = c->Predict(std::span<const float>(test.rows).first(24));
  ASSERT_TRUE(p.ok());
  float sum = 0;
  for (float v : *p) sum += v;
  EXPECT_NEAR(sum, 1.0f, 1e-4f);
}

TEST(DescriptorClassifier, ALinearSoftmaxIsAClassifierToo) {
  const Blobs train = MakeBlobs(3, 30, 12, 3), test = MakeBlobs(3, 20, 12, 4);
  ClassifierOptions o = Small();
  o.hidden.clear();
  o.dropout = 0;
  auto c = DescriptorClassifier::Train(train.rows, train.labels, 3, o);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_GE(Accuracy(*c, test), 0.95);
}

TEST(DescriptorClassifier, TheSameSeedGivesTheSameWeightsAnotherSeedOthers) {
  const Blobs train = MakeBlobs(3, 20, 10, 5);
  ClassifierOptions o = Small();
  o.epochs = 4;
  auto a = DescriptorClassifier::Train(train.rows, train.labels, 3, o);
  auto b = DescriptorClassifier::Train(train.rows, train.labels, 3, o);
  o.seed = 2;
  auto other = DescriptorClassifier::Train(train.rows, train.labels, 3, o);
  ASSERT_TRUE(a.ok() && b.ok() && other.ok());
  EXPECT_EQ(a->Serialize(), b->Serialize());
  EXPECT_NE(a->Serialize(), other->Serialize());
}

TEST(DescriptorClassifier, RoundTripsThroughItsBytesAndRefusesBrokenOnes) {
  const Blobs train = MakeBlobs(3, 20, 10, 6), test = MakeBlobs(3, 5, 10, 7);
  auto c = DescriptorClassifier::Train(train.rows, train.labels, 3, Small());
  ASSERT_TRUE(c.ok());
  const std::string bytes = c->Serialize();
  auto back = DescriptorClassifier::Deserialize(bytes);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->options().hidden, c->options().hidden);
  EXPECT_EQ(*back->PredictBatch(test.rows, 15), *c->PredictBatch(test.rows, 15));
  EXPECT_EQ(back->Serialize(), bytes);

  for (std::string broken :
       {bytes.substr(0, bytes.size() - 4), bytes + "x", std::string("junk"), std::string()}) {
    auto r = DescriptorClassifier::Deserialize(broken);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  }
}

TEST(DescriptorClassifier, MaxPoolsTheViewsOfAConcatenatedDescriptor) {
  // Three "views" of 8 values; the category shows in whichever view is largest, so only the
  // pooled maximum carries it consistently.
  std::mt19937 rng(8);
  std::uniform_int_distribution<int> view(0, 2);
  std::vector<float> rows;
  std::vector<int> labels;
  for (int i = 0; i < 90; ++i) {
    const int c = i % 3, v = view(rng);
    for (int w = 0; w < 3; ++w) {
      for (int d = 0; d < 8; ++d) rows.push_back(w == v && d % 3 == c ? 3.0f : 0.2f);
    }
    labels.push_back(c);
  }
  ClassifierOptions o = Small();
  o.max_pool = 8;
  auto c = DescriptorClassifier::Train(rows, labels, 3, o);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->input_size(), 24u);
  auto back = DescriptorClassifier::Deserialize(c->Serialize());
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->options().max_pool, 8u);
  std::size_t right = 0;
  auto p = back->PredictBatch(rows, 90);
  for (int i = 0; i < 90; ++i) {
    const float* r = p->data() + i * 3;
    right += (std::max_element(r, r + 3) - r) == labels[i] ? 1 : 0;
  }
  EXPECT_EQ(right, 90u);

  o.max_pool = 7;  // 24 values are not views of 7
  EXPECT_EQ(DescriptorClassifier::Train(rows, labels, 3, o).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(DescriptorClassifier, BadTrainingInputIsRefusedClearly) {
  const Blobs b = MakeBlobs(2, 5, 4, 9);
  auto code = [](const StatusOr<DescriptorClassifier>& r) { return r.status().code(); };
  EXPECT_EQ(code(DescriptorClassifier::Train(b.rows, b.labels, 1, Small())),
            StatusCode::kInvalidArgument);  // one category
  std::vector<int> wrong = b.labels;
  wrong[0] = 5;
  EXPECT_EQ(code(DescriptorClassifier::Train(b.rows, wrong, 2, Small())),
            StatusCode::kInvalidArgument);  // label out of range
  std::vector<float> nan = b.rows;
  nan[3] = std::nanf("");
  EXPECT_EQ(code(DescriptorClassifier::Train(nan, b.labels, 2, Small())),
            StatusCode::kInvalidArgument);
  std::vector<float> ragged(b.rows.begin(), b.rows.end() - 1);
  EXPECT_EQ(code(DescriptorClassifier::Train(ragged, b.labels, 2, Small())),
            StatusCode::kInvalidArgument);
  ClassifierOptions o = Small();
  o.dropout = 1.0f;
  EXPECT_EQ(code(DescriptorClassifier::Train(b.rows, b.labels, 2, o)),
            StatusCode::kInvalidArgument);
  o = Small();
  o.epochs = 0;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);

  auto c = DescriptorClassifier::Train(b.rows, b.labels, 2, Small());
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->Predict(std::vector<float>(5, 1.0f)).status().code(),
            StatusCode::kInvalidArgument);  // 5 values, not 4
}

TEST(DescriptorClassifier, AProgressThatSaysStopCancelsTheTraining) {
  const Blobs b = MakeBlobs(2, 10, 4, 10);
  std::size_t calls = 0;
  auto r =
      DescriptorClassifier::Train(b.rows, b.labels, 2, Small(), [&](const TrainingProgress& p) {
        ++calls;
        return p.epoch < 3;
      });
  EXPECT_EQ(r.status().code(), StatusCode::kCancelled);
  EXPECT_EQ(calls, 3u);
}

}  // namespace
}  // namespace orthonet

// A process whose classifier module cannot be loaded (not installed: the orthonet-classifier
// package is optional) gets an actionable status from Train and Deserialize, never a crash. Its
// own executable: the module is looked for once per process, before anything else loads it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "orthonet/core/classifier/descriptor_classifier.h"

namespace orthonet {
namespace {

TEST(ClassifierModule, AMissingModuleIsAFailedPreconditionThatSaysWhatToInstall) {
  ASSERT_EQ(
      ::setenv("ORTHONET_CLASSIFIER_MODULE", "/nonexistent/liborthonet_torch_classifier.so", 1), 0);
  const std::vector<float> rows = {0, 1, 1, 0};
  const std::vector<int> labels = {0, 1};
  ClassifierOptions o;
  o.epochs = 1;
  auto trained = DescriptorClassifier::Train(rows, labels, 2, o);
  ASSERT_FALSE(trained.ok());
  EXPECT_EQ(trained.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(trained.status().message(), ::testing::HasSubstr("orthonet-classifier package"));
  EXPECT_THAT(trained.status().message(), ::testing::HasSubstr("/nonexistent/"));
  auto read = DescriptorClassifier::Deserialize("orthonet-classifier 1\n");
  EXPECT_EQ(read.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(ClassifierModulePath(), "");
}

}  // namespace
}  // namespace orthonet

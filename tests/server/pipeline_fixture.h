// A RecognitionPipeline on real parts for the server's in-process tests: the weight-free GOOD
// encoder, an SQLite memory in a fresh folder, and the memory loaded from it. Configure() may
// change the configuration before the parts are made.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>

#include "app/recognition_pipeline.h"
#include "orthonet/core/encoders/encoder_factory.h"
#include "test_dir.h"

namespace orthonet::testing {

class PipelineFixture : public ::testing::Test {
 protected:
  explicit PipelineFixture(std::string prefix) : prefix_(std::move(prefix)) {}
  virtual void Configure(ServerConfig&) {}

  void SetUp() override {
    dir_ = FreshTestDir(prefix_);
    config_.encoder.kind = "good";
    Configure(config_);
    encoder_ = std::move(MakeEncoder(config_.encoder)).value();
    store_ = std::move(OpenMemoryStore((dir_ / "memory.db").string())).value();
    memory_ =
        std::move(LearnedMemory::Load(*store_, *encoder_, StoredFrames::kObject, config_.cleanup,
                                      config_.frame, DistanceKind::kChiSquared))
            .value();
    recognition_ = std::make_unique<RecognitionPipeline>(config_, *encoder_, nullptr);
  }

  std::uint64_t StoredViews() const { return *store_->CountViews(); }

  std::filesystem::path dir_;
  ServerConfig config_;
  std::unique_ptr<Encoder> encoder_;
  std::unique_ptr<MemoryStore> store_;
  std::unique_ptr<LearnedMemory> memory_;
  std::unique_ptr<RecognitionPipeline> recognition_;
  Caller caller_{.client = "test"};

 private:
  std::string prefix_;
};

}  // namespace orthonet::testing

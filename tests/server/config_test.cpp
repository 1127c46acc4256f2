// orthonetd's configuration: file + flags (flags win), clear errors with file and line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "daemon/config.h"

namespace orthonet {
namespace {

using ::testing::HasSubstr;

StatusOr<CommandLine> Parse(std::vector<std::string> args) {
  args.insert(args.begin(), "orthonetd");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return ParseCommandLine(static_cast<int>(argv.size()), argv.data());
}

std::string WriteConfig(const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("orthonetd_config_test_" + std::to_string(::getpid()) + ".conf");
  std::ofstream(path) << text;
  return path.string();
}

TEST(Config, DefaultsNeedNoFile) {
  StatusOr<CommandLine> cl = Parse({});
  ASSERT_TRUE(cl.ok());
  EXPECT_EQ(cl->config.listen, "127.0.0.1:50051");
  EXPECT_EQ(cl->config.encoder.kind, "cnn");              // OrthographicNet by default
  EXPECT_FALSE(cl->config.unknown_distance.has_value());  // auto
  EXPECT_FALSE(cl->config.neighbours.has_value());        // auto: the encoder's
  EXPECT_FALSE(cl->config.vote_rule.has_value());
  EXPECT_FALSE(cl->config.stored_frames.has_value());  // auto: the encoder's
}

TEST(Config, FlagsOverrideTheFileWhateverTheirOrder) {
  const std::string path =
      WriteConfig("# comment\nlisten = 0.0.0.0:6000\ngood_bins = 9  # trailing\n");
  StatusOr<CommandLine> cl = Parse({"--good-bins", "7", "--config", path, "--unknown_distance=0"});
  ASSERT_TRUE(cl.ok()) << cl.status().ToString();
  EXPECT_EQ(cl->config.listen, "0.0.0.0:6000");
  EXPECT_EQ(cl->config.encoder.good.bins, 7);
  ASSERT_TRUE(cl->config.unknown_distance.has_value());
  EXPECT_EQ(*cl->config.unknown_distance, 0.0f);
  std::filesystem::remove(path);
}

TEST(Config, ErrorsNameTheFileLineAndKey) {
  const std::string path = WriteConfig("listen = x:1\n\nno_such_key = 3\n");
  StatusOr<CommandLine> cl = Parse({"--config", path});
  EXPECT_EQ(cl.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(cl.status().message(), HasSubstr(path + ":3"));
  EXPECT_THAT(cl.status().message(), HasSubstr("no_such_key"));
  std::filesystem::remove(path);
  EXPECT_EQ(Parse({"--config", "/nonexistent.conf"}).status().code(), StatusCode::kNotFound);
}

TEST(Config, RefusesBadValues) {
  EXPECT_THAT(Parse({"--max-points", "-1"}).status().message(), HasSubstr("--max-points"));
  EXPECT_FALSE(Parse({"--good-bins", "abc"}).ok());
  EXPECT_FALSE(Parse({"--distance", "manhattan"}).ok());
  EXPECT_FALSE(Parse({"--neighbours", "0"}).ok());
  EXPECT_THAT(Parse({"--vote-rule", "mean"}).status().message(), HasSubstr("majority, local-mean"));
  EXPECT_EQ(Parse({"--vote-rule", "local-mean"})->config.vote_rule, VoteRule::kLocalMean);
  EXPECT_EQ(Parse({"--neighbours", "3"})->config.neighbours, 3u);
  EXPECT_FALSE(Parse({"--neighbours", "3", "--neighbours", "auto"})->config.neighbours);
  EXPECT_FALSE(Parse({"--vote-rule", "majority", "--vote-rule", "auto"})->config.vote_rule);
  EXPECT_EQ(Parse({"--stored-frames", "all-signs"})->config.stored_frames, StoredFrames::kAllSigns);
  EXPECT_EQ(Parse({"--stored-frames", "object"})->config.stored_frames, StoredFrames::kObject);
  EXPECT_FALSE(
      Parse({"--stored-frames", "object", "--stored-frames", "auto"})->config.stored_frames);
  EXPECT_THAT(Parse({"--stored-frames", "four"}).status().message(),
              HasSubstr("stored_frames must be object, all-signs or auto"));
  EXPECT_FALSE(Parse({})->config.frame.up);  // the paper's principal axes
  EXPECT_EQ(*Parse({"--frame-up", "0,-1,0"})->config.frame.up, Eigen::Vector3d(0, -1, 0));
  EXPECT_FALSE(Parse({"--frame-up", "0,0,1", "--frame-up", "none"})->config.frame.up);
  EXPECT_THAT(Parse({"--frame-up", "0,0,0"}).status().message(),
              HasSubstr("frame_up: an up direction is 'none' or three numbers x,y,z"));
  EXPECT_FALSE(Parse({"--cnn-pooling", "median"}).ok());
  EXPECT_FLOAT_EQ(Parse({"--cnn-margin", "0.1"})->config.encoder.cnn.render.margin, 0.1f);
  EXPECT_THAT(Parse({"--cnn-margin", "0.5"}).status().message(), HasSubstr("between 0 and 0.4"));
  EXPECT_EQ(Parse({"--cnn-image", "shaded", "--cnn-normal-neighbours", "32"})
                ->config.encoder.cnn.render.normal_neighbours,
            32);
  EXPECT_THAT(Parse({"--cnn-normal-neighbours", "2"}).status().message(),
              HasSubstr("between 3 and 1024"));
  EXPECT_FALSE(Parse({"--log-level", "loud"}).ok());
  EXPECT_THAT(Parse({"--memory-precision", "int8"}).status().message(),
              HasSubstr("float32 or float16"));
  EXPECT_EQ(Parse({"--memory-precision", "f16"})->config.memory_precision,
            DescriptorPrecision::kFloat16);
  EXPECT_THAT(Parse({"--search-threads", "100000"}).status().message(), HasSubstr("at most 256"));
  EXPECT_EQ(Parse({})->config.search_index, SearchIndex::kExact);
  EXPECT_EQ(Parse({"--search-index", "clusters"})->config.search_index, SearchIndex::kClusters);
  EXPECT_THAT(Parse({"--search-index", "hnsw"}).status().message(), HasSubstr("exact or clusters"));
  EXPECT_EQ(Parse({"--index-probe", "64"})->config.index_probe, 64u);
  EXPECT_THAT(Parse({"--index-probe", "0"}).status().message(), HasSubstr("between 1 and"));
  EXPECT_EQ(Parse({"--shutdown-grace-ms", "250"})->config.shutdown_grace_ms, 250u);
  EXPECT_THAT(Parse({"--read-only", "yes"}).status().message(), HasSubstr("true or false"));
  EXPECT_TRUE(Parse({"--read-only", "true"})->config.read_only);
  EXPECT_FALSE(Parse({})->config.read_only);
  // 0 refused every request (gRPC's limit 0); above 2^31 - 1 it wrapped to gRPC's "no limit".
  EXPECT_THAT(Parse({"--max-message-bytes", "0"}).status().message(),
              HasSubstr("max_message_bytes must be between 1024 and 2147483647"));
  EXPECT_FALSE(Parse({"--max-message-bytes", "3000000000"}).ok());
  EXPECT_EQ(Parse({"--max-message-bytes", "2147483647"})->config.max_message_bytes, 2147483647u);
  EXPECT_THAT(Parse({"--max-message-bytes", "4294967296"}).status().message(),
              HasSubstr("'max_message_bytes' is too large, got '4294967296'"));
  // Bounds on what a query allocates or renders (accepted before, each cost memory per call).
  EXPECT_THAT(Parse({"--neighbours", "1025"}).status().message(),
              HasSubstr("neighbours must be between 1 and 1024"));
  EXPECT_EQ(Parse({"--neighbours", "1024"})->config.neighbours, 1024u);
  EXPECT_THAT(Parse({"--scene-max-height", "1e9"}).status().message(),
              HasSubstr("scene_max_height must be at most 1000"));
  EXPECT_THAT(Parse({"--colour-weight", "1e20"}).status().message(),
              HasSubstr("colour_weight must be at most 1e+06"));
  // GetViewImages renders at cnn_input whatever the encoder.
  EXPECT_THAT(Parse({"--encoder", "good", "--cnn-input", "0"}).status().message(),
              HasSubstr("cnn_input (the CNN's input size) must be between 16 and 1024"));
  EXPECT_THAT(Parse({"--bogus", "1"}).status().message(), HasSubstr("unknown option"));
  EXPECT_THAT(Parse({"--listen"}).status().message(), HasSubstr("needs a value"));
}

TEST(Config, HelpListsEveryKeyAndDescribeRoundTrips) {
  const std::string help = HelpText();
  StatusOr<CommandLine> cl =
      Parse({"--cnn-image", "depth", "--neighbours", "3", "--vote-rule", "local-mean"});
  ASSERT_TRUE(cl.ok());
  const std::string described = DescribeConfig(cl->config);
  // Every described key is documented in --help (as a flag) and re-parses to the same config.
  std::istringstream lines(described);
  std::string line;
  std::vector<std::string> args;
  while (std::getline(lines, line)) {
    const std::string key = line.substr(0, line.find(" = "));
    std::string flag = key;
    for (char& c : flag) c = c == '_' ? '-' : c;
    EXPECT_THAT(help, HasSubstr("--" + flag + " ")) << key;
    const std::string value = line.substr(line.find(" = ") + 3);
    if (!value.empty()) args.push_back("--" + key + "=" + value);
  }
  StatusOr<CommandLine> again = Parse(args);
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(DescribeConfig(again->config), described);
}

TEST(Config, KeysThatContradictEachOtherAreRefusedTogether) {
  EXPECT_THAT(Parse({"--min-points", "500", "--max-points", "100"}).status().message(),
              HasSubstr("min_points (500) is larger than max_points (100)"));
  EXPECT_THAT(Parse({"--tls-cert", "server.pem"}).status().message(),
              HasSubstr("TLS needs both tls_cert and tls_key"));
  EXPECT_THAT(Parse({"--tls-client-ca", "ca.pem"}).status().message(),
              HasSubstr("tls_client_ca needs tls_cert and tls_key"));
  EXPECT_THAT(Parse({"--max-views-per-request", "0"}).status().message(), HasSubstr("at least 1"));
  EXPECT_TRUE(Parse({"--tls-cert", "a.pem", "--tls-key", "a.key"}).ok());
}

TEST(Config, TheMarkdownPageHasARowForEveryKeyWithItsDefault) {
  const std::string page = HelpMarkdown();
  std::istringstream lines(DescribeConfig(ServerConfig{}));
  std::string line;
  int keys = 0;
  while (std::getline(lines, line)) {
    const std::string key = line.substr(0, line.find(" = "));
    const std::string value = line.substr(line.find(" = ") + 3);
    EXPECT_THAT(page,
                HasSubstr("| `" + key + "` | " + (value.empty() ? "(empty)" : "`" + value + "`")))
        << key;
    ++keys;
  }
  EXPECT_GT(keys, 40);
}

}  // namespace
}  // namespace orthonet

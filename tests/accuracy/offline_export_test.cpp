// --export-descriptors (input of orthonet_index_benchmark): the file holds what the memory
// searches.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "manifest.h"
#include "offline_evaluation.h"
#include "orthonet/core/encoders/cnn_encoder.h"
#include "shared_data.h"
#include "test_dir.h"

namespace orthonet {
namespace {

struct ExportedRow {
  std::uint8_t split = 0;  // 0 train, 1 test
  std::string category;
  std::vector<float> values;
};

std::vector<ExportedRow> ReadExport(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  std::getline(in, magic);
  EXPECT_EQ(magic, "orthonet-descriptors 1");
  std::uint64_t count = 0;
  in.read(reinterpret_cast<char*>(&count), 8);
  std::vector<ExportedRow> rows(count);
  for (ExportedRow& r : rows) {
    std::uint64_t n = 0, dim = 0;
    in.read(reinterpret_cast<char*>(&r.split), 1);
    in.read(reinterpret_cast<char*>(&n), 8);
    r.category.resize(n);
    in.read(r.category.data(), static_cast<std::streamsize>(n));
    in.read(reinterpret_cast<char*>(&dim), 8);
    r.values.resize(dim);
    in.read(reinterpret_cast<char*>(r.values.data()), static_cast<std::streamsize>(dim * 4));
  }
  EXPECT_TRUE(in) << "the file ended early";
  return rows;
}

TEST(OfflineExport, AnAugmentedMemoryIsExportedOneTrainRowPerStoredFrame) {
  CnnOptions c;
  c.model_path = testing::SharedPath("models/mobilenetv2-12-int8-dequant-f32.onnx");
  StatusOr<std::unique_ptr<CnnEncoder>> cnn = CnnEncoder::Load(c);
  ASSERT_TRUE(cnn.ok()) << cnn.status().ToString();
  auto manifest = ReadManifest(testing::ModelNetPath("manifest.csv"));
  ASSERT_TRUE(manifest.ok()) << manifest.status().ToString();
  OfflineOptions o;
  o.progress = false;
  o.limit_per_class = 1;
  o.augment_signs = true;
  o.export_path = (testing::FreshTestDir("orthonet_export") / "mn10.desc").string();
  StatusOr<OfflineResult> r = RunOffline(*manifest, **cnn, o);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->train, 10u);
  ASSERT_EQ(r->test, 10u);

  const std::vector<ExportedRow> rows = ReadExport(o.export_path);
  ASSERT_EQ(rows.size(), 4 * 10u + 10u);  // four frames per train object, one per test object
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].split, i < 40 ? 0 : 1) << i;
    EXPECT_EQ(rows[i].values.size(), 3 * 1280u) << i;  // concatenated views
  }
  // One object's four rows: its own category each, and four different frames' descriptors.
  for (std::size_t v = 1; v < 4; ++v) {
    EXPECT_EQ(rows[v].category, rows[0].category);
    EXPECT_NE(rows[v].values, rows[0].values) << "frame " << v;
  }
  EXPECT_NE(rows[4].category, rows[0].category);
}

}  // namespace
}  // namespace orthonet

// A memory orthonetd may read but not write: the file and its folder are made read-only and the
// daemon runs as an unprivileged user (when the test runs as root, which ignores file modes; the
// user "nobody", uid/gid 65534). Without read_only the daemon must refuse to start and say what
// to fix; with read_only = true it must recognise, refuse every write with FAILED_PRECONDITION and
// never change the file; back on a writable file, everything must be as it was.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "daemon_process.h"
#include "modelnet_clouds.h"
#include "orthonet/client/client.h"
#include "orthonet/v1/status_code_name.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;

constexpr uid_t kNobody = 65534;

std::string FileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class ReadOnlyDatabase : public ::testing::Test {
 protected:
  void SetUp() override {
    objects_ = testing::ModelNetClouds("train", 2);
    ASSERT_GE(objects_.size(), 10u);
    dir_ = testing::FreshTestDir("orthonet_read_only");
    data_ = dir_ / "data";
    fs::create_directories(data_);
    db_ = data_ / "memory.db";
    // A copy of the daemon in the test's own folder: the unprivileged user may not be able to
    // reach the build tree (a checkout under /root, or in a 0700 folder made by mktemp -d).
    const fs::path binary = dir_ / "orthonetd";
    fs::copy_file(testing::OrthonetdPath(), binary);
    fs::permissions(binary, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                                fs::perms::others_read | fs::perms::others_exec);
    daemon_ = std::make_unique<testing::DaemonProcess>(binary.string(), db_.string(),
                                                       (dir_ / "orthonetd.log").string());
  }
  void TearDown() override {
    MakeWritable();
    daemon_.reset();
  }

  // Three categories taught by a daemon that may write; then the file and its folder are made
  // read-only for the daemon's next start.
  void TeachThenFreeze() {
    daemon_->Start();
    ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
    {
      // Closed before the stop: gRPC's shutdown waits for connected clients (up to 5 s).
      Client c(daemon_->target());
      for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE(c.Teach("object-" + std::to_string(i), {objects_[i]}).ok());
      }
    }
    ASSERT_EQ(daemon_->Stop(), 0);
    Freeze();
  }
  void Freeze() {
    fs::permissions(db_, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
    fs::permissions(data_, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                               fs::perms::group_exec | fs::perms::others_read |
                               fs::perms::others_exec);
    // Root ignores file modes: the daemon must run as someone who does not.
    if (::geteuid() == 0) daemon_->SetUser(kNobody, kNobody);
    frozen_bytes_ = FileBytes(db_);
  }
  // Only the file is read-only; the folder is everyone's to write (SQLite may create its -wal
  // and -shm there).
  void FreezeFileOnly() {
    Freeze();
    fs::permissions(data_, fs::perms::all);
  }
  void MakeWritable() {
    std::error_code ec;
    fs::permissions(data_,
                    fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                        fs::perms::others_read | fs::perms::others_exec,
                    ec);
    fs::permissions(db_,
                    fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                        fs::perms::others_read,
                    ec);
    daemon_->SetUser(0, 0);
  }
  // Nothing was written: same bytes, and (unless the folder is writable) no -wal or -shm.
  void ExpectUntouched(bool folder_frozen = true) {
    EXPECT_EQ(FileBytes(db_), frozen_bytes_) << "the read-only memory's file changed";
    if (!folder_frozen) return;
    EXPECT_FALSE(fs::exists(db_.string() + "-wal"));
    EXPECT_FALSE(fs::exists(db_.string() + "-shm"));
  }

  // Starts the daemon, expects it to refuse (exit status 1) and returns its log.
  std::string StartRefused(const std::vector<std::string>& extra = {}) {
    daemon_->Start(extra);
    EXPECT_EQ(daemon_->WaitExit(), 1) << daemon_->Log();
    return daemon_->Log();
  }

  std::vector<v1::PointCloud> objects_;
  fs::path dir_, data_, db_;
  std::unique_ptr<testing::DaemonProcess> daemon_;
  std::string frozen_bytes_;
};

TEST_F(ReadOnlyDatabase, WithoutReadOnlyTheDaemonRefusesToStartAndSaysWhatToFix) {
  ASSERT_NO_FATAL_FAILURE(TeachThenFreeze());
  const std::string log = StartRefused();
  std::cout << log.substr(log.rfind("[error]")) << "\n";
  EXPECT_NE(log.find("cannot be written by orthonetd"), std::string::npos) << log;
  EXPECT_NE(log.find("read_only = true"), std::string::npos) << log;
  EXPECT_NE(log.find("the file was left untouched"), std::string::npos) << log;
  ExpectUntouched();
}

// The folder is writable, the file is not: SQLite would open it read-only without a word.
TEST_F(ReadOnlyDatabase, AFileTheDaemonMayNotWriteIsNamedAsTheProblem) {
  ASSERT_NO_FATAL_FAILURE(TeachThenFreeze());
  FreezeFileOnly();
  const std::string log = StartRefused();
  EXPECT_NE(log.find("the file is read-only for this user"), std::string::npos) << log;
  EXPECT_NE(log.find("read_only = true"), std::string::npos) << log;
  ExpectUntouched();
}

// The same with read_only = true: a normal read-only connection (not immutable), the file's bytes
// never change; SQLite may leave its -wal/-shm in the writable folder.
TEST_F(ReadOnlyDatabase, ReadOnlyInAWritableFolderServesAndNeverChangesTheFile) {
  ASSERT_NO_FATAL_FAILURE(TeachThenFreeze());
  FreezeFileOnly();
  daemon_->Start({"--read-only", "true"});
  ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
  {
    Client c(daemon_->target());
    auto r = c.Recognize(objects_[1]);
    ASSERT_TRUE(r.ok()) << r.status.error_message();
    EXPECT_EQ(r.response.category(), "object-1");
    EXPECT_EQ(c.Teach("new", {objects_[4]}).status.error_code(),
              grpc::StatusCode::FAILED_PRECONDITION);
    auto info = c.GetMemoryInfo();
    EXPECT_TRUE(info.response.read_only());
    EXPECT_EQ(info.response.views(), 3u);
    auto backup = c.Backup("copy.db");
    EXPECT_TRUE(backup.ok()) << backup.status.error_message();
  }
  ASSERT_EQ(daemon_->Stop(), 0);
  EXPECT_EQ(daemon_->Log().find("read as immutable"), std::string::npos) << daemon_->Log();
  ExpectUntouched(/*folder_frozen=*/false);
}

// The file itself is the daemon's to write, its folder is not: SQLite cannot create the -wal and
// -shm files it needs, which must read as a permission problem, not as a corrupt file.
TEST_F(ReadOnlyDatabase, AFolderTheDaemonMayNotWriteIsNamedAsTheProblem) {
  ASSERT_NO_FATAL_FAILURE(TeachThenFreeze());
  fs::permissions(db_, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                           fs::perms::others_read);
  if (::geteuid() == 0) ASSERT_EQ(::chown(db_.c_str(), kNobody, kNobody), 0);
  const std::string log = StartRefused();
  std::cout << log.substr(log.rfind("[error]")) << "\n";
  EXPECT_NE(log.find("the folder is read-only for this user"), std::string::npos) << log;
  EXPECT_EQ(log.find("not a usable SQLite database"), std::string::npos) << log;
  ExpectUntouched();
}

TEST_F(ReadOnlyDatabase, ReadOnlyServesRecognitionRefusesEveryWriteAndNeverTouchesTheFile) {
  ASSERT_NO_FATAL_FAILURE(TeachThenFreeze());
  const fs::path backups = dir_ / "backups";
  fs::create_directories(backups);
  fs::permissions(backups, fs::perms::all);
  daemon_->Start({"--read-only", "true", "--backup-dir", backups.string()});
  ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
  Client c(daemon_->target());

  auto info = c.GetMemoryInfo();
  ASSERT_TRUE(info.ok()) << info.status.error_message();
  EXPECT_TRUE(info.response.read_only());
  EXPECT_EQ(info.response.views(), 3u);
  EXPECT_EQ(info.response.categories(), 3u);
  for (int i = 0; i < 3; ++i) {
    auto r = c.Recognize(objects_[i]);
    ASSERT_TRUE(r.ok()) << r.status.error_message();
    EXPECT_EQ(r.response.category(), "object-" + std::to_string(i));
    EXPECT_EQ(r.response.distance(), 0.0f);
  }
  auto view = c.GetCategory("object-0");
  ASSERT_TRUE(view.ok()) << view.status.error_message();
  ASSERT_EQ(view.response.views_size(), 1);
  auto recognized = c.Recognize(objects_[5]);
  ASSERT_TRUE(recognized.ok());

  // Every write: FAILED_PRECONDITION that names the setting, and nothing changes.
  std::vector<std::pair<std::string, grpc::Status>> writes = {
      {"Teach", c.Teach("new", {objects_[4]}).status},
      {"Teach (existing category)", c.Teach("object-1", {objects_[4]}).status},
      {"Correct by view_id", c.CorrectView(recognized.response.view_id(), "object-2").status},
      {"Correct with cloud", c.CorrectCloud(objects_[6], "object-2").status},
      {"ForgetCategory", c.ForgetCategory("object-0").status},
      {"DeleteView", c.DeleteView(view.response.views(0).id()).status},
      {"RenameCategory", c.RenameCategory("object-0", "renamed").status},
  };
  for (const auto& [what, status] : writes) {
    EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION)
        << what << ": " << v1::StatusCodeName(status.error_code()) << " " << status.error_message();
    EXPECT_NE(status.error_message().find("read_only = true"), std::string::npos)
        << what << ": " << status.error_message();
  }
  std::cout << "Teach on a read-only memory: " << writes[0].second.error_message() << "\n";
  EXPECT_NE(daemon_->Log().find("read as immutable"), std::string::npos) << daemon_->Log();

  // A backup is a read: it works on the immutable memory too.
  auto backup = c.Backup("copy.db");
  ASSERT_TRUE(backup.ok()) << backup.status.error_message();
  EXPECT_GT(fs::file_size(backups / "copy.db"), 0u);

  // Still serving the same memory.
  EXPECT_TRUE(daemon_->Running());
  info = c.GetMemoryInfo();
  EXPECT_EQ(info.response.views(), 3u);
  auto cats = c.ListCategories();
  ASSERT_TRUE(cats.ok());
  EXPECT_EQ(cats.response.categories_size(), 3);
  auto again = c.Recognize(objects_[0]);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.response.category(), "object-0");
  ASSERT_EQ(daemon_->Stop(), 0);
  ExpectUntouched();

  // Writable again: the same memory, and it learns.
  MakeWritable();
  daemon_->Start();
  ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
  Client after(daemon_->target());
  EXPECT_FALSE(after.GetMemoryInfo().response.read_only());
  EXPECT_EQ(after.GetMemoryInfo().response.views(), 3u);
  ASSERT_TRUE(after.Teach("new", {objects_[4]}).ok());
  EXPECT_EQ(after.GetMemoryInfo().response.views(), 4u);
}

TEST_F(ReadOnlyDatabase, ReadOnlyNeverCreatesAMissingMemory) {
  const std::string log = StartRefused({"--read-only", "true"});
  EXPECT_NE(log.find("does not exist"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(db_));
}

// A copy of a memory whose last commits still sit in its -wal (the writer was killed), on a
// folder SQLite may not write: those commits cannot be read without a -shm index, so serving
// the main file alone would silently drop them. The daemon must refuse instead.
TEST_F(ReadOnlyDatabase, ReadOnlyRefusesAWalItCannotRead) {
  daemon_->Start();
  ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
  {
    Client c(daemon_->target());
    ASSERT_TRUE(c.Teach("in-the-wal", {objects_[0]}).ok());
  }
  daemon_->Kill();
  ASSERT_GT(fs::file_size(db_.string() + "-wal"), 0u);
  fs::remove(db_.string() + "-shm");
  const std::string wal = FileBytes(db_.string() + "-wal");
  Freeze();
  const std::string log = StartRefused({"--read-only", "true"});
  EXPECT_NE(log.find("-wal holds commits"), std::string::npos) << log;
  EXPECT_EQ(FileBytes(db_), frozen_bytes_);
  EXPECT_EQ(FileBytes(db_.string() + "-wal"), wal);

  // Writable again: the commit in the log is there.
  MakeWritable();
  daemon_->Start();
  ASSERT_TRUE(daemon_->WaitServing()) << daemon_->Log();
  Client after(daemon_->target());
  auto r = after.Recognize(objects_[0]);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.response.category(), "in-the-wal");
}

}  // namespace
}  // namespace orthonet

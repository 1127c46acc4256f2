// The storage test suite: what the daemon needs of every MemoryStore backend (round trip,
// reopen, retry-safe request ids, read-only, re-encoding, two stores on one memory writing at
// once, edits surviving a reopen, the change log another store follows, copies between
// backends), run against each backend (SQLite files; a real PostgreSQL server this program
// starts) through the interface only. Backend-specific behaviour (SQLite's files) is tested
// beside its backend.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <functional>
#include <thread>

#include "orthonet/storage/memory_copy.h"
#include "orthonet/storage/memory_store.h"
#include "postgres_server.h"
#include "store_test_views.h"
#include "test_dir.h"

namespace orthonet {
namespace {

namespace fs = std::filesystem;
using testing::View;

// What a read-only store must never change, as a backend sees it; kAbsent for no memory at all.
constexpr const char* kAbsent = "absent";

struct StoreBackend {
  std::string name;
  // Where a new memory goes, inside `dir` (a fresh empty folder of the test's).
  std::function<std::string(const fs::path& dir)> location;
  // The memory's state at `location`, compared before and after read-only use.
  std::function<std::string(const std::string& location)> state;
  // Why the backend cannot be tested here (nullopt: it can).
  std::function<std::optional<std::string>()> unavailable = [] { return std::nullopt; };
};

// gtest names and prints a parameter by its backend's name (not its bytes).
void PrintTo(const StoreBackend& backend, std::ostream* os) { *os << backend.name; }

// SQLite: a file; its state is its size and modification time (what a write would change).
StoreBackend Sqlite() {
  return {"sqlite", [](const fs::path& dir) { return (dir / "memory.db").string(); },
          [](const std::string& path) -> std::string {
            if (!fs::exists(path)) return kAbsent;
            return std::to_string(fs::file_size(path)) + "/" +
                   std::to_string(fs::last_write_time(path).time_since_epoch().count());
          }};
}

// PostgreSQL: one throwaway server for the whole program, a fresh database per test; the
// server is stopped when the program exits, and its folder removed unless a test failed or the
// server did not start (its log says why).
testing::PostgresServer* SharedPostgres() {
  struct Shared {
    fs::path dir = fs::temp_directory_path() / ("orthonet_store_pg_" + std::to_string(::getpid()));
    std::unique_ptr<testing::PostgresServer> server;
    Shared() {
      fs::remove_all(dir);
      fs::create_directories(dir);
      server = std::make_unique<testing::PostgresServer>(dir);
      if (testing::PostgresServer::Unavailable() || !server->Init() || !server->Start())
        server.reset();
    }
    ~Shared() {
      const bool keep = !server || ::testing::UnitTest::GetInstance()->Failed();
      server.reset();
      std::error_code ec;
      if (!keep) fs::remove_all(dir, ec);
    }
  };
  static Shared shared;
  return shared.server.get();
}

std::string DatabaseOf(const std::string& url) { return url.substr(url.rfind('/') + 1); }

StoreBackend Postgres() {
  return {"postgresql",
          [](const fs::path&) {
            static int n = 0;
            const std::string name = "memory_" + std::to_string(++n);
            if (!SharedPostgres()->CreateDatabase(name)) ADD_FAILURE() << SharedPostgres()->error();
            return SharedPostgres()->Url(name);
          },
          [](const std::string& url) -> std::string {
            const std::string db = DatabaseOf(url);
            std::optional<std::string> tables = SharedPostgres()->Query(
                db, "SELECT count(*) FROM information_schema.tables WHERE table_schema = 'public'");
            if (!tables || *tables == "0") return kAbsent;
            std::string state;
            for (const char* t : {"orthonet_schema", "categories", "views", "requests", "changes",
                                  "classifier", "classifier_outputs"}) {
              state += t + std::string("=") +
                       SharedPostgres()
                           ->Query(db, std::string("SELECT md5(coalesce(string_agg(t::text, '|' "
                                                   "ORDER BY t::text), '')) FROM ") +
                                           t + " t")
                           .value_or("?") +
                       ";";
            }
            return state;
          },
          []() -> std::optional<std::string> {
            if (auto why = testing::PostgresServer::Unavailable()) return why;
            if (!SharedPostgres()) return std::string("the PostgreSQL test server did not start");
            return std::nullopt;
          }};
}

class MemoryStoreTest : public ::testing::TestWithParam<StoreBackend> {
 protected:
  void SetUp() override {
    if (auto why = GetParam().unavailable()) GTEST_SKIP() << *why;
    dir_ = testing::FreshTestDir("orthonet_store_test");
    location_ = GetParam().location(dir_);
  }
  StatusOr<std::unique_ptr<MemoryStore>> Open(const StoreOptions& options = {}) {
    return OpenMemoryStore(location_, options);
  }
  std::string State() const { return GetParam().state(location_); }

  fs::path dir_;
  std::string location_;
};

TEST_P(MemoryStoreTest, CreatesSchemaAndRoundTripsViews) {
  auto db = Open();
  ASSERT_TRUE(db.ok()) << db.status().ToString();
  EXPECT_EQ((*db)->schema_version(), MemoryStore::kSchemaVersion);
  std::vector<NewView> views{View(0.1f), View(0.2f)};
  views[1].object = "mug_1";
  auto r = (*db)->InsertViews("mug", ViewSource::kTeach, "enc/1", views, "robot-a", "");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->created);
  EXPECT_EQ(r->view_ids.size(), 2u);
  EXPECT_EQ(r->category_views, 2u);
  auto r2 =
      (*db)->InsertViews("mug", ViewSource::kCorrect, "enc/1", std::vector{View(0.3f)}, "b", "");
  ASSERT_TRUE(r2.ok());
  EXPECT_FALSE(r2->created);
  EXPECT_EQ(r2->category_views, 3u);
  EXPECT_GT(r2->view_ids[0], r->view_ids[1]);

  std::vector<LoadedView> loaded;
  ASSERT_TRUE((*db)->ForEachView([&](LoadedView&& v) { loaded.push_back(std::move(v)); }).ok());
  ASSERT_EQ(loaded.size(), 3u);
  EXPECT_EQ(loaded[0].category, "mug");
  EXPECT_EQ(loaded[0].encoder, "enc/1");
  EXPECT_EQ(loaded[2].descriptor, View(0.3f).descriptor);
  EXPECT_EQ(loaded[0].object, "");
  EXPECT_EQ(loaded[1].object, "mug_1");
  EXPECT_EQ((*(*db)->LoadViews(std::vector{r->view_ids[1]}))[0].object, "mug_1");
  // Three views, two of them of no named object and one of mug_1: three objects.
  auto mug = (*db)->GetCategory("mug");
  ASSERT_TRUE(mug.ok());
  EXPECT_EQ(mug->first.objects, 3u);
  EXPECT_EQ(mug->second[1].object, "mug_1");
  auto more = views;  // mug_1 again and a second view of it: still three objects
  more[0].object = "mug_1";
  ASSERT_TRUE((*db)->InsertViews("mug", ViewSource::kTeach, "enc/1", more, "", "").ok());
  EXPECT_EQ((*(*db)->GetCategory("mug")).first.objects, 3u);

  auto cats = (*db)->ListCategories();
  ASSERT_TRUE(cats.ok());
  ASSERT_EQ(cats->size(), 1u);
  EXPECT_EQ((*cats)[0].views, 5u);
  EXPECT_EQ((*cats)[0].objects, 3u);
  EXPECT_EQ((*cats)[0].taught_views, 4u);
  EXPECT_EQ((*cats)[0].corrected_views, 1u);
}

// GetViewImages reads one view's cloud back as taught: its points, colour, frame and category.
TEST_P(MemoryStoreTest, LoadsOneViewsCloudAsTaughtOrNotFound) {
  auto db = Open();
  ASSERT_TRUE(db.ok()) << db.status().ToString();
  NewView coloured = View(0.4f, 3);
  coloured.rgb = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  auto r = (*db)->InsertViews("mug", ViewSource::kTeach, "enc/1", std::vector{View(0.1f), coloured},
                              "", "");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  auto plain = (*db)->LoadViewCloud(r->view_ids[0]);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  EXPECT_EQ(plain->category, "mug");
  EXPECT_EQ(plain->raw.id, r->view_ids[0]);
  EXPECT_EQ(plain->raw.xyz, View(0.1f).xyz);
  EXPECT_TRUE(plain->raw.rgb.empty());
  EXPECT_EQ(plain->raw.frame_id, "camera");
  auto with_colour = (*db)->LoadViewCloud(r->view_ids[1]);
  ASSERT_TRUE(with_colour.ok()) << with_colour.status().ToString();
  EXPECT_EQ(with_colour->raw.rgb, coloured.rgb);
  EXPECT_EQ(with_colour->raw.xyz, coloured.xyz);

  auto missing = (*db)->LoadViewCloud(r->view_ids[1] + 100);
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), ::testing::HasSubstr("GetCategory lists"));
  ASSERT_TRUE((*db)->DeleteView(r->view_ids[0]).ok());
  EXPECT_EQ((*db)->LoadViewCloud(r->view_ids[0]).status().code(), StatusCode::kNotFound);
}

TEST_P(MemoryStoreTest, SurvivesReopen) {
  std::vector<std::uint64_t> ids;
  {
    auto db = Open();
    ASSERT_TRUE(db.ok());
    ids = (*db)
              ->InsertViews("box", ViewSource::kTeach, "enc/1", std::vector{View(0.5f)}, "", "")
              ->view_ids;
  }
  auto db = Open();
  ASSERT_TRUE(db.ok());
  std::vector<LoadedView> loaded;
  ASSERT_TRUE((*db)->ForEachView([&](LoadedView&& v) { loaded.push_back(std::move(v)); }).ok());
  ASSERT_EQ(loaded.size(), 1u);
  EXPECT_EQ(loaded[0].id, ids[0]);
  EXPECT_EQ(loaded[0].category, "box");
  auto counts = (*db)->EncoderCounts();
  ASSERT_TRUE(counts.ok());
  EXPECT_EQ(counts->size(), 1u);
  EXPECT_EQ((*counts)[0].first, "enc/1");
}

TEST_P(MemoryStoreTest, RequestIdIsAppliedOnce) {
  auto db = Open();
  ASSERT_TRUE(db.ok());
  auto first =
      (*db)->InsertViews("mug", ViewSource::kTeach, "e", std::vector{View(0.1f)}, "", "req-1");
  auto again =
      (*db)->InsertViews("mug", ViewSource::kTeach, "e", std::vector{View(0.1f)}, "", "req-1");
  ASSERT_TRUE(first.ok() && again.ok());
  EXPECT_FALSE(first->replayed);
  EXPECT_TRUE(again->replayed);
  EXPECT_EQ(again->view_ids, first->view_ids);
  EXPECT_EQ(again->created, first->created);
  EXPECT_EQ(*(*db)->CountViews(), 1u);
  auto other =
      (*db)->InsertViews("box", ViewSource::kTeach, "e", std::vector{View(0.1f)}, "", "req-1");
  EXPECT_EQ(other.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(*(*db)->CountViews(), 1u);
}

TEST_P(MemoryStoreTest, ReadOnlyReadsEverythingRefusesEveryWriteAndNeverChangesTheMemory) {
  std::uint64_t view_id = 0;
  {
    auto db = Open();
    ASSERT_TRUE(db.ok());
    view_id = (*db)
                  ->InsertViews("box", ViewSource::kTeach, "enc/1", std::vector{View(0.5f)}, "", "")
                  ->view_ids[0];
  }
  const std::string before = State();
  StoreOptions options;
  options.read_only = true;
  auto db = Open(options);
  ASSERT_TRUE(db.ok()) << db.status().ToString();
  EXPECT_TRUE((*db)->read_only());
  EXPECT_EQ((*db)->schema_version(), MemoryStore::kSchemaVersion);
  EXPECT_EQ(*(*db)->CountViews(), 1u);
  std::vector<LoadedView> loaded;
  ASSERT_TRUE((*db)->ForEachView([&](LoadedView&& v) { loaded.push_back(std::move(v)); }).ok());
  ASSERT_EQ(loaded.size(), 1u);
  EXPECT_EQ(loaded[0].descriptor, View(0.5f).descriptor);

  const std::vector<Status> writes = {
      (*db)
          ->InsertViews("new", ViewSource::kTeach, "enc/1", std::vector{View(0.1f)}, "", "")
          .status(),
      (*db)->DeleteCategory("box").status(),
      (*db)->DeleteView(view_id).status(),
      (*db)->RenameCategory("box", "crate").status(),
      (*db)
          ->Reencode("enc/2", [](const RawView&) { return StatusOr<std::vector<float>>({1.f}); })
          .status(),
  };
  for (const Status& s : writes) {
    EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition) << s.ToString();
    EXPECT_THAT(s.message(), ::testing::HasSubstr("read-only"));
  }
  EXPECT_EQ(*(*db)->CountViews(), 1u);
  std::move(db).value().reset();  // closed before the memory is compared
  EXPECT_EQ(State(), before);
}

TEST_P(MemoryStoreTest, ReencodeReplacesEveryDescriptorOrNone) {
  auto db = Open();
  ASSERT_TRUE(db.ok());
  ASSERT_TRUE(
      (*db)
          ->InsertViews("a", ViewSource::kTeach, "old", std::vector{View(0.1f), View(0.2f)}, "", "")
          .ok());
  ASSERT_TRUE(
      (*db)->InsertViews("b", ViewSource::kTeach, "old", std::vector{View(0.3f)}, "", "").ok());
  // A failure half-way leaves the memory as it was.
  int calls = 0;
  auto failing = (*db)->Reencode("new", [&](const RawView&) -> StatusOr<std::vector<float>> {
    if (++calls == 2) return InvalidArgument("boom");
    return std::vector<float>{9, 9};
  });
  EXPECT_EQ(failing.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ((*(*db)->EncoderCounts())[0], (std::pair<std::string, std::uint64_t>{"old", 3}));
  // The encoder sees the raw cloud that was stored.
  auto n = (*db)->Reencode("new", [](const RawView& raw) -> StatusOr<std::vector<float>> {
    return std::vector<float>{raw.xyz[0], static_cast<float>(raw.xyz.size())};
  });
  ASSERT_TRUE(n.ok()) << n.status().ToString();
  EXPECT_EQ(*n, 3u);
  auto counts = (*db)->EncoderCounts();
  ASSERT_EQ(counts->size(), 1u);
  EXPECT_EQ((*counts)[0], (std::pair<std::string, std::uint64_t>{"new", 3}));
  std::vector<LoadedView> loaded;
  ASSERT_TRUE((*db)->ForEachView([&](LoadedView&& v) { loaded.push_back(std::move(v)); }).ok());
  EXPECT_EQ(loaded[2].descriptor, (std::vector<float>{0.3f, 12.0f}));
}

TEST_P(MemoryStoreTest, ConcurrentWritersOnTwoConnectionsWaitForEachOther) {
  // Two daemons sharing one file: each has its own connection; busy_timeout serialises them.
  auto a = Open(), b = Open();
  ASSERT_TRUE(a.ok() && b.ok());
  constexpr int kPerWriter = 60;
  std::atomic<int> failures{0};
  auto writer = [&](MemoryStore& db, const std::string& category) {
    for (int i = 0; i < kPerWriter; ++i) {
      auto r =
          db.InsertViews(category, ViewSource::kTeach, "e", std::vector{View(0.1f, 50)}, "", "");
      if (!r.ok()) ++failures;
    }
  };
  std::thread t1(writer, std::ref(**a), "left"), t2(writer, std::ref(**b), "right");
  std::thread t3(writer, std::ref(**a), "left"), t4(writer, std::ref(**b), "right");
  t1.join();
  t2.join();
  t3.join();
  t4.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(*(*a)->CountViews(), 4u * kPerWriter);
  auto cats = (*b)->ListCategories();
  ASSERT_TRUE(cats.ok());
  ASSERT_EQ(cats->size(), 2u);
  EXPECT_EQ((*cats)[0].views, 2u * kPerWriter);
  EXPECT_EQ((*cats)[1].views, 2u * kPerWriter);
}

TEST_P(MemoryStoreTest, ForgetDeleteAndRenameSurviveReopen) {
  {
    auto db = Open();
    ASSERT_TRUE(db.ok());
    auto mug = (*db)->InsertViews("mug", ViewSource::kTeach, "e",
                                  std::vector{View(0.1f), View(0.2f)}, "a", "teach-mug");
    auto cup =
        (*db)->InsertViews("cup", ViewSource::kCorrect, "e", std::vector{View(0.3f)}, "b", "");
    auto bowl =
        (*db)->InsertViews("bowl", ViewSource::kTeach, "e", std::vector{View(0.4f)}, "c", "");
    ASSERT_TRUE(mug.ok() && cup.ok() && bowl.ok());

    auto shown = (*db)->GetCategory("mug");
    ASSERT_TRUE(shown.ok()) << shown.status().ToString();
    EXPECT_EQ(shown->first.views, 2u);
    ASSERT_EQ(shown->second.size(), 2u);
    EXPECT_EQ(shown->second[0].id, mug->view_ids[0]);
    EXPECT_EQ(shown->second[0].points, 4u);
    EXPECT_EQ(shown->second[0].client, "a");
    EXPECT_EQ(shown->second[0].request_id, "teach-mug");
    EXPECT_EQ((*db)->GetCategory("Mug").status().code(), StatusCode::kNotFound);

    // Merge cup into mug: 3 views under mug, cup gone.
    auto merged = (*db)->RenameCategory("cup", "mug");
    ASSERT_TRUE(merged.ok()) << merged.status().ToString();
    EXPECT_TRUE(merged->merged);
    EXPECT_EQ(merged->moved_views, 1u);
    EXPECT_EQ(merged->category_views, 3u);
    // Plain rename.
    auto renamed = (*db)->RenameCategory("bowl", "dish");
    ASSERT_TRUE(renamed.ok());
    EXPECT_FALSE(renamed->merged);
    EXPECT_EQ(renamed->category_views, 1u);
    EXPECT_EQ((*db)->RenameCategory("nothing", "x").status().code(), StatusCode::kNotFound);
    EXPECT_EQ((*db)->RenameCategory("mug", "mug").status().code(), StatusCode::kInvalidArgument);

    // Deleting the last view of a category removes the category.
    auto gone = (*db)->DeleteView(bowl->view_ids[0]);
    ASSERT_TRUE(gone.ok()) << gone.status().ToString();
    EXPECT_EQ(gone->category, "dish");
    EXPECT_EQ(gone->category_views, 0u);
    EXPECT_EQ((*db)->DeleteView(bowl->view_ids[0]).status().code(), StatusCode::kNotFound);
    auto one = (*db)->DeleteView(mug->view_ids[1]);
    ASSERT_TRUE(one.ok());
    EXPECT_EQ(one->category_views, 2u);
  }
  {
    auto db = Open();
    ASSERT_TRUE(db.ok());
    auto cats = (*db)->ListCategories();
    ASSERT_TRUE(cats.ok());
    ASSERT_EQ(cats->size(), 1u);
    EXPECT_EQ((*cats)[0].name, "mug");
    EXPECT_EQ((*cats)[0].views, 2u);
    EXPECT_EQ((*cats)[0].corrected_views, 1u);
    auto forgot = (*db)->DeleteCategory("mug");
    ASSERT_TRUE(forgot.ok());
    EXPECT_EQ(forgot->views, 2u);
    EXPECT_EQ((*db)->DeleteCategory("mug").status().code(), StatusCode::kNotFound);
    EXPECT_EQ(*(*db)->CountViews(), 0u);
    // The forgotten category's request id no longer replays deleted view ids: it applies again.
    auto again = (*db)->InsertViews("mug", ViewSource::kTeach, "e", std::vector{View(0.5f)}, "a",
                                    "teach-mug");
    ASSERT_TRUE(again.ok());
    EXPECT_FALSE(again->replayed);
    EXPECT_EQ(again->category_views, 1u);
  }
}

TEST_P(MemoryStoreTest, ReadOnlyNeverCreates) {
  StoreOptions options;
  options.read_only = true;
  auto missing = Open(options);
  EXPECT_EQ(missing.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_THAT(missing.status().message(), ::testing::HasSubstr("does not exist"));
  EXPECT_EQ(State(), kAbsent);
}

ClassifierRecord Head(std::vector<std::string> categories) {
  ClassifierRecord r;
  r.encoder = "enc/1";
  r.views = 3;
  r.last_view_id = 3;
  r.categories = std::move(categories);
  r.weights = std::string("weights\0with a zero byte", 24);
  r.report = R"({"epochs": 5})";
  r.trained_at = 1234;
  return r;
}

TEST_P(MemoryStoreTest, TheClassifierIsStoredReplacedAndRemovedWhole) {
  {
    auto db = Open();
    ASSERT_TRUE(db.ok());
    auto none = (*db)->LoadClassifier();
    ASSERT_TRUE(none.ok()) << none.status().ToString();
    EXPECT_FALSE(none->has_value());
    ASSERT_TRUE((*db)->SaveClassifier(Head({"mug", "bowl", "can"})).ok());
  }
  auto db = Open();  // a saved head is on disk
  ASSERT_TRUE(db.ok());
  auto head = (*db)->LoadClassifier();
  ASSERT_TRUE(head.ok() && head->has_value()) << head.status().ToString();
  const ClassifierRecord& r = **head;
  EXPECT_EQ(r.encoder, "enc/1");
  EXPECT_EQ(r.views, 3u);
  EXPECT_EQ(r.last_view_id, 3u);
  EXPECT_EQ(r.categories, (std::vector<std::string>{"mug", "bowl", "can"}));
  EXPECT_EQ(r.weights, Head({}).weights);
  EXPECT_EQ(r.report, R"({"epochs": 5})");
  EXPECT_EQ(r.trained_at, 1234);

  ASSERT_TRUE((*db)->SaveClassifier(Head({"a", "b"})).ok());  // replaces, outputs too
  EXPECT_EQ((*(*db)->LoadClassifier())->categories, (std::vector<std::string>{"a", "b"}));
  ASSERT_TRUE((*db)->DeleteClassifier().ok());
  EXPECT_FALSE((*db)->LoadClassifier()->has_value());
  EXPECT_TRUE((*db)->DeleteClassifier().ok());  // none: still OK
}

TEST_P(MemoryStoreTest, RenameAndForgetCarryTheClassifiersOutputsAlong) {
  auto db = Open();
  ASSERT_TRUE(db.ok());
  std::vector<NewView> one{View(0.1f)};
  for (const char* c : {"mug", "bowl", "can"}) {
    ASSERT_TRUE((*db)->InsertViews(c, ViewSource::kTeach, "enc/1", one, "", "").ok());
  }
  ASSERT_TRUE((*db)->SaveClassifier(Head({"mug", "bowl", "can"})).ok());
  ASSERT_TRUE((*db)->RenameCategory("mug", "cup").ok());
  ASSERT_TRUE((*db)->DeleteCategory("bowl").ok());
  ASSERT_TRUE((*db)->RenameCategory("can", "cup").ok());  // a merge: two outputs, one category
  EXPECT_EQ((*(*db)->LoadClassifier())->categories, (std::vector<std::string>{"cup", "", "cup"}));
}

TEST_P(MemoryStoreTest, AReadOnlyMemoryRefusesToStoreAClassifier) {
  {
    auto db = Open();
    ASSERT_TRUE(db.ok());
    ASSERT_TRUE((*db)->SaveClassifier(Head({"mug", "bowl"})).ok());
  }
  const std::string before = State();
  StoreOptions options;
  options.read_only = true;
  auto db = Open(options);
  ASSERT_TRUE(db.ok()) << db.status().ToString();
  EXPECT_TRUE((*db)->LoadClassifier()->has_value());
  EXPECT_EQ((*db)->SaveClassifier(Head({"x", "y"})).code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ((*db)->DeleteClassifier().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(State(), before);
}

TEST_P(MemoryStoreTest, EveryWriteAppendsOneChangeInCommitOrder) {
  auto db = Open();
  ASSERT_TRUE(db.ok()) << db.status().ToString();
  EXPECT_EQ(*(*db)->MemoryVersion(), 0u);
  std::vector<NewView> two{View(0.1f), View(0.2f)};
  auto taught = (*db)->InsertViews("mug", ViewSource::kTeach, "e", two, "", "req-1");
  ASSERT_TRUE(taught.ok());
  EXPECT_EQ(taught->version, 1u);
  auto replay = (*db)->InsertViews("mug", ViewSource::kTeach, "e", two, "", "req-1");
  EXPECT_TRUE(replay->replayed);
  EXPECT_EQ(replay->version, 1u);  // the first write's version, nothing new
  auto box = (*db)->InsertViews("box", ViewSource::kCorrect, "e", std::vector{View(0.3f)}, "", "");
  EXPECT_EQ(box->version, 2u);
  EXPECT_EQ((*db)->RenameCategory("mug", "cup")->version, 3u);
  EXPECT_EQ((*db)->DeleteView(taught->view_ids[0])->version, 4u);
  EXPECT_EQ((*db)->DeleteCategory("box")->version, 5u);
  ASSERT_TRUE((*db)->SaveClassifier(Head({"cup"})).ok());
  EXPECT_EQ(*(*db)->MemoryVersion(), 6u);

  auto changes = (*db)->ChangesAfter(0, 100);
  ASSERT_TRUE(changes.ok()) << changes.status().ToString();
  ASSERT_EQ(changes->size(), 6u);
  const std::vector<ChangeKind> kinds = {ChangeKind::kViews,          ChangeKind::kViews,
                                         ChangeKind::kRenameCategory, ChangeKind::kDeleteView,
                                         ChangeKind::kForgetCategory, ChangeKind::kClassifier};
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    EXPECT_EQ((*changes)[i].version, i + 1);
    EXPECT_EQ((*changes)[i].kind, kinds[i]) << i;
  }
  EXPECT_EQ((*changes)[0].category, "mug");
  EXPECT_EQ((*changes)[0].view_ids, taught->view_ids);
  EXPECT_EQ((*changes)[2].target, "cup");
  EXPECT_EQ((*changes)[3].category, "cup");
  EXPECT_EQ((*changes)[3].view_ids, std::vector<std::uint64_t>{taught->view_ids[0]});
  auto tail = (*db)->ChangesAfter(3, 2);
  ASSERT_EQ(tail->size(), 2u);
  EXPECT_EQ((*tail)[0].version, 4u);

  // The snapshot says which version it is; the views taught are read back by id, the deleted
  // one left out.
  std::size_t n = 0;
  auto snapshot = (*db)->ReadSnapshot([&](LoadedView&&) { ++n; });
  ASSERT_TRUE(snapshot.ok());
  EXPECT_EQ(*snapshot, 6u);
  EXPECT_EQ(n, 1u);
  auto views = (*db)->LoadViews(taught->view_ids);
  ASSERT_TRUE(views.ok());
  ASSERT_EQ(views->size(), 1u);
  EXPECT_EQ((*views)[0].id, taught->view_ids[1]);
  EXPECT_EQ((*views)[0].category, "cup");
  EXPECT_EQ((*views)[0].descriptor, View(0.2f).descriptor);
}

TEST_P(MemoryStoreTest, AnotherStoreIsWokenByACommitAndReadsIt) {
  auto writer = Open(), follower = Open();
  ASSERT_TRUE(writer.ok() && follower.ok());
  // Nothing happens: the wait runs out and says so.
  auto idle = (*follower)->WaitForChange(0, std::chrono::milliseconds(100));
  ASSERT_TRUE(idle.ok()) << idle.status().ToString();
  EXPECT_FALSE(*idle);
  std::atomic<bool> woken{false};
  std::thread wait([&] {
    auto r = (*follower)->WaitForChange(0, std::chrono::seconds(20));
    woken = r.ok() && *r;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  auto r = (*writer)->InsertViews("mug", ViewSource::kTeach, "e", std::vector{View(0.4f)}, "", "");
  ASSERT_TRUE(r.ok());
  wait.join();
  EXPECT_TRUE(woken.load());
  // A change made before the call is never missed.
  ASSERT_TRUE((*writer)->RenameCategory("mug", "cup").ok());
  auto before = (*follower)->WaitForChange(1, std::chrono::seconds(20));
  ASSERT_TRUE(before.ok());
  EXPECT_TRUE(*before);
  auto changes = (*follower)->ChangesAfter(0, 10);
  ASSERT_EQ(changes->size(), 2u);
  EXPECT_EQ((*(*follower)->LoadViews((*changes)[0].view_ids))[0].descriptor, View(0.4f).descriptor);
}

TEST_P(MemoryStoreTest, ACopyToSqliteAndBackIsTheSameMemory) {
  std::vector<std::uint64_t> ids;
  {
    auto db = Open();
    ASSERT_TRUE(db.ok());
    NewView colour = View(0.7f);
    colour.rgb = std::vector<std::uint8_t>(colour.xyz.size(), 9);
    colour.object = "the white one";
    for (const char* c : {"mug", "bowl", "can"}) {
      auto r = (*db)->InsertViews(c, ViewSource::kTeach, "enc/1", std::vector{View(0.1f), colour},
                                  "robot", std::string("req-") + c);
      ids.insert(ids.end(), r->view_ids.begin(), r->view_ids.end());
    }
    ASSERT_TRUE((*db)->DeleteView(ids[0]).ok());
    ASSERT_TRUE((*db)->RenameCategory("can", "tin").ok());
    ASSERT_TRUE((*db)->SaveClassifier(Head({"mug", "bowl", "tin"})).ok());
  }
  auto source = Open();
  const std::string file = (dir_ / "copy.db").string();
  auto sqlite = OpenMemoryStore(file);
  ASSERT_TRUE(sqlite.ok());
  auto there = CopyMemory(**source, **sqlite);
  ASSERT_TRUE(there.ok()) << there.status().ToString();
  EXPECT_EQ(there->views, 5u);
  EXPECT_EQ(there->categories, 3u);
  EXPECT_EQ(there->requests, 3u);
  EXPECT_TRUE(there->classifier);
  // Into a new memory of this backend again: the same digest, the same ids, request ids still
  // answered, and new views numbered after the copied ones.
  fs::create_directories(dir_ / "again");
  const std::string again = GetParam().location(dir_ / "again");
  auto back = OpenMemoryStore(again);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  auto returned = CopyMemory(**sqlite, **back);
  ASSERT_TRUE(returned.ok()) << returned.status().ToString();
  EXPECT_EQ(*returned, *there);
  EXPECT_EQ(*DigestMemory(**source), *returned);
  auto replay = (*back)->InsertViews("bowl", ViewSource::kTeach, "enc/1", std::vector{View(0.1f)},
                                     "", "req-bowl");
  ASSERT_TRUE(replay.ok());
  EXPECT_TRUE(replay->replayed);
  EXPECT_EQ(replay->view_ids, (std::vector<std::uint64_t>{ids[2], ids[3]}));
  auto fresh =
      (*back)->InsertViews("bowl", ViewSource::kTeach, "enc/1", std::vector{View(0.1f)}, "", "");
  ASSERT_TRUE(fresh.ok()) << fresh.status().ToString();
  EXPECT_GT(fresh->view_ids[0], ids.back());
  EXPECT_EQ((*(*back)->GetCategory("tin")).second.size(), 2u);
  std::size_t named = 0;
  ASSERT_TRUE(
      (*back)->ForEachView([&](LoadedView&& v) { named += v.object == "the white one"; }).ok());
  EXPECT_EQ(named, 3u);
  EXPECT_EQ((*(*back)->LoadClassifier())->categories,
            (std::vector<std::string>{"mug", "bowl", "tin"}));
  // A copy goes only into an empty memory.
  auto refused = CopyMemory(**source, **back);
  EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(*(*back)->CountViews(), 6u);
}

TEST_P(MemoryStoreTest, ABackupIsAnSqliteMemoryOfTheSameContent) {
  auto db = Open();
  ASSERT_TRUE(db.ok());
  ASSERT_TRUE((*db)
                  ->InsertViews("mug", ViewSource::kTeach, "enc/1",
                                std::vector{View(0.1f), View(0.2f)}, "robot", "req-1")
                  .ok());
  ASSERT_TRUE((*db)->SaveClassifier(Head({"mug"})).ok());
  const std::string file = (dir_ / "backup.db").string();
  auto bytes = (*db)->Backup(file);
  ASSERT_TRUE(bytes.ok()) << bytes.status().ToString();
  EXPECT_GT(*bytes, 0u);
  EXPECT_EQ((*db)->Backup(file).status().code(), StatusCode::kAlreadyExists);
  auto copy = OpenMemoryStore(file);
  ASSERT_TRUE(copy.ok()) << copy.status().ToString();
  EXPECT_EQ(*DigestMemory(**copy), *DigestMemory(**db));
}

TEST(MemoryLocation, APasswordNeverLeavesTheUriItWasWrittenIn) {
  EXPECT_TRUE(IsPostgresLocation("postgresql://orthonet@db/orthonet"));
  EXPECT_TRUE(IsPostgresLocation("postgres://db/orthonet"));
  EXPECT_FALSE(IsPostgresLocation("/var/lib/orthonet/orthonet.db"));
  EXPECT_EQ(RedactedLocation("postgresql://orthonet:s3cret@db:5432/orthonet"),
            "postgresql://orthonet:***@db:5432/orthonet");
  EXPECT_EQ(RedactedLocation("postgresql://orthonet@db/orthonet?password=s3cret&sslmode=require"),
            "postgresql://orthonet@db/orthonet?password=***&sslmode=require");
  EXPECT_EQ(RedactedLocation("postgresql://db:5432/orthonet"), "postgresql://db:5432/orthonet");
  EXPECT_EQ(RedactedLocation("/tmp/a:b@c.db"), "/tmp/a:b@c.db");  // a file keeps its name
}

INSTANTIATE_TEST_SUITE_P(Backends, MemoryStoreTest, ::testing::Values(Sqlite(), Postgres()),
                         [](const ::testing::TestParamInfo<StoreBackend>& info) {
                           return info.param.name;
                         });

}  // namespace
}  // namespace orthonet

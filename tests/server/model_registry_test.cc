// The model directory an operator points the server at: broken, foreign and
// misnamed files are skipped with a warning and the good models are served;
// a directory with nothing loadable, or none at all, is a clear error; lookups
// say what was wrong. A reload keeps what did not change, loads what did, and
// never trades a served model for a broken file.
#include "server/model_registry.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

namespace fs = std::filesystem;

class ModelRegistryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir();
    const fs::path good = fs::path(testing::ModelsDir()) / "default_fcrbm.smm";
    std::ifstream in(good, std::ios::binary);
    ASSERT_TRUE(in) << good;
    good_bytes_.assign(std::istreambuf_iterator<char>(in),
                       std::istreambuf_iterator<char>());
    ASSERT_GT(good_bytes_.size(), 1000u);
  }

  void Write(const std::string& name, const std::string& bytes) {
    std::ofstream out(dir_ / name, std::ios::binary);
    out << bytes;
  }
  // As a deployment does: write elsewhere, then rename over the old file.
  void Replace(const std::string& name, const std::string& bytes) {
    Write(name + ".partial", bytes);
    fs::rename(dir_ / (name + ".partial"), dir_ / name);
  }
  std::unique_ptr<ModelRegistry> Load() {
    absl::StatusOr<std::unique_ptr<ModelRegistry>> registry =
        ModelRegistry::LoadDirectory(dir_.string());
    EXPECT_TRUE(registry.ok()) << registry.status();
    return registry.ok() ? *std::move(registry) : nullptr;
  }
  static const StyleModel* ModelOf(const ModelRegistry& registry,
                                   const std::string& id) {
    const HostedModel* hosted = registry.Find(id);
    return hosted == nullptr ? nullptr : hosted->model.get();
  }

  fs::path dir_;
  std::string good_bytes_;
};

TEST_F(ModelRegistryTest, BadFilesAreSkippedAndTheGoodOnesServed) {
  Write("good.smm", good_bytes_);
  Write("truncated.smm", good_bytes_.substr(0, good_bytes_.size() / 2));
  std::string flipped = good_bytes_;
  flipped[flipped.size() / 2] ^= 0x5a;  // the CRC-32 trailer catches it
  Write("flipped.smm", flipped);
  Write("empty.smm", "");
  Write("text.smm", "not a model\r\n");
  Write("notes.txt", good_bytes_);  // a model, but not named *.smm
  fs::create_directories(dir_ / "folder.smm");

  absl::StatusOr<std::unique_ptr<ModelRegistry>> registry =
      ModelRegistry::LoadDirectory(dir_.string());
  ASSERT_TRUE(registry.ok()) << registry.status();
  ASSERT_EQ((*registry)->models().size(), 1u);
  EXPECT_EQ((*registry)->models()[0].id, "good");
  absl::StatusOr<const HostedModel*> found =
      (*registry)->Lookup("good", "model_id");
  ASSERT_TRUE(found.ok()) << found.status();
  EXPECT_EQ((*found)->model->style_names.size(), 8u);
}

TEST_F(ModelRegistryTest, ADirectoryWithNothingLoadableIsFailedPrecondition) {
  Write("truncated.smm", good_bytes_.substr(0, 100));
  absl::StatusOr<std::unique_ptr<ModelRegistry>> registry =
      ModelRegistry::LoadDirectory(dir_.string());
  ASSERT_FALSE(registry.ok());
  EXPECT_EQ(registry.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(absl::StrContains(registry.status().message(),
                                "holds no loadable *.smm model file"))
      << registry.status();

  fs::remove(dir_ / "truncated.smm");
  registry = ModelRegistry::LoadDirectory(dir_.string());
  ASSERT_FALSE(registry.ok());
  EXPECT_EQ(registry.status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST_F(ModelRegistryTest, AMissingDirectoryOrAFileIsNotFound) {
  for (const fs::path& path : {dir_ / "absent", dir_ / "file.smm"}) {
    if (path.filename() == "file.smm") Write("file.smm", good_bytes_);
    absl::StatusOr<std::unique_ptr<ModelRegistry>> registry =
        ModelRegistry::LoadDirectory(path.string());
    ASSERT_FALSE(registry.ok()) << path;
    EXPECT_EQ(registry.status().code(), absl::StatusCode::kNotFound);
    EXPECT_TRUE(
        absl::StrContains(registry.status().message(), "is not a directory"))
        << registry.status();
  }
}

TEST_F(ModelRegistryTest, LookupNamesTheFieldAndTheModelsThereAre) {
  Write("b_model.smm", good_bytes_);
  Write("a_model.smm", good_bytes_);
  absl::StatusOr<std::unique_ptr<ModelRegistry>> registry =
      ModelRegistry::LoadDirectory(dir_.string());
  ASSERT_TRUE(registry.ok()) << registry.status();
  ASSERT_EQ((*registry)->models().size(), 2u);
  EXPECT_EQ((*registry)->models()[0].id, "a_model");  // sorted by id

  absl::StatusOr<const HostedModel*> empty =
      (*registry)->Lookup("", "open.model_id");
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(
      absl::StrContains(empty.status().message(), "open.model_id is empty"))
      << empty.status();

  absl::StatusOr<const HostedModel*> unknown =
      (*registry)->Lookup("c_model", "model_id");
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(
      absl::StrContains(unknown.status().message(), "it has: a_model, b_model"))
      << unknown.status();
}

TEST_F(ModelRegistryTest, AReloadKeepsUnchangedModelsAndLoadsChangedOnes) {
  Write("kept.smm", good_bytes_);
  Write("changed.smm", good_bytes_);
  Write("gone.smm", good_bytes_);
  std::unique_ptr<ModelRegistry> before = Load();
  ASSERT_NE(before, nullptr);

  Replace("changed.smm", good_bytes_);  // same bytes, a new file
  fs::remove(dir_ / "gone.smm");
  Write("new.smm", good_bytes_);
  Write("broken.smm", "not a model");
  ModelLoadSummary summary;
  absl::StatusOr<std::unique_ptr<ModelRegistry>> after =
      ModelRegistry::Reload(*before, dir_.string(), /*max_fps=*/0, &summary);
  ASSERT_TRUE(after.ok()) << after.status();

  EXPECT_EQ(summary.added, std::vector<std::string>{"new"});
  EXPECT_EQ(summary.replaced, std::vector<std::string>{"changed"});
  EXPECT_EQ(summary.unchanged, std::vector<std::string>{"kept"});
  EXPECT_EQ(summary.removed, std::vector<std::string>{"gone"});
  EXPECT_EQ(summary.skipped, std::vector<std::string>{"broken"});
  EXPECT_TRUE(summary.kept_after_error.empty());
  EXPECT_EQ(summary.ToString(3),
            "3 models; added new; replaced changed; unchanged kept; removed "
            "gone; skipped broken");

  // The unchanged model is the same object, so its sessions batch with new
  // ones; the replaced one is new; the removed one is no longer found.
  EXPECT_EQ(ModelOf(**after, "kept"), ModelOf(*before, "kept"));
  EXPECT_TRUE((*after)->Hosts(ModelOf(*before, "kept")));
  ASSERT_NE(ModelOf(**after, "changed"), nullptr);
  EXPECT_NE(ModelOf(**after, "changed"), ModelOf(*before, "changed"));
  EXPECT_FALSE((*after)->Hosts(ModelOf(*before, "changed")));
  EXPECT_EQ(ModelOf(**after, "gone"), nullptr);
  EXPECT_FALSE((*after)->Hosts(ModelOf(*before, "gone")));
  EXPECT_NE(ModelOf(**after, "new"), nullptr);
  // The previous registry is untouched.
  EXPECT_EQ(before->models().size(), 3u);
  EXPECT_NE(ModelOf(*before, "gone"), nullptr);
}

TEST_F(ModelRegistryTest, ABrokenReplacementKeepsServingThePreviousVersion) {
  Write("model.smm", good_bytes_);
  std::unique_ptr<ModelRegistry> before = Load();
  ASSERT_NE(before, nullptr);
  // A copy caught half way, then a flipped byte.
  std::string flipped = good_bytes_;
  flipped[flipped.size() / 2] ^= 0x5a;
  for (const std::string& bad :
       {good_bytes_.substr(0, good_bytes_.size() / 3), flipped}) {
    Replace("model.smm", bad);
    ModelLoadSummary summary;
    absl::StatusOr<std::unique_ptr<ModelRegistry>> after =
        ModelRegistry::Reload(*before, dir_.string(), 0, &summary);
    ASSERT_TRUE(after.ok()) << after.status();
    EXPECT_EQ(summary.kept_after_error, std::vector<std::string>{"model"});
    EXPECT_TRUE(summary.replaced.empty());
    EXPECT_EQ(ModelOf(**after, "model"), ModelOf(*before, "model"));
  }
  // Once the file is whole again, the next reload loads it.
  Replace("model.smm", good_bytes_);
  ModelLoadSummary summary;
  absl::StatusOr<std::unique_ptr<ModelRegistry>> after =
      ModelRegistry::Reload(*before, dir_.string(), 0, &summary);
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(summary.replaced, std::vector<std::string>{"model"});
}

TEST_F(ModelRegistryTest, AnEditInPlaceThatKeepsSizeAndMtimeIsStillSeen) {
  Write("model.smm", good_bytes_);
  std::unique_ptr<ModelRegistry> before = Load();
  ASSERT_NE(before, nullptr);
  // As `cp -p` over the file does: same inode, same size, the old mtime.
  const fs::file_time_type mtime = fs::last_write_time(dir_ / "model.smm");
  absl::SleepFor(absl::Milliseconds(20));
  Write("model.smm", good_bytes_);
  fs::last_write_time(dir_ / "model.smm", mtime);
  ModelLoadSummary summary;
  absl::StatusOr<std::unique_ptr<ModelRegistry>> after =
      ModelRegistry::Reload(*before, dir_.string(), 0, &summary);
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(summary.replaced, std::vector<std::string>{"model"})
      << summary.ToString(1);
}

TEST_F(ModelRegistryTest, ADanglingLinkIsLeftOutNotAnError) {
  Write("model.smm", good_bytes_);
  fs::create_symlink(dir_ / "absent.smm", dir_ / "zz_dangling.smm");
  std::unique_ptr<ModelRegistry> before = Load();
  ASSERT_NE(before, nullptr);
  ModelLoadSummary summary;
  absl::StatusOr<std::unique_ptr<ModelRegistry>> after =
      ModelRegistry::Reload(*before, dir_.string(), 0, &summary);
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(summary.unchanged, std::vector<std::string>{"model"});
  EXPECT_TRUE(summary.skipped.empty());
}

TEST_F(ModelRegistryTest, AModelFasterThanTheSchedulerTickIsNotHosted) {
  Write("old.smm", good_bytes_);  // 30 fps
  std::unique_ptr<ModelRegistry> before = Load();
  ASSERT_NE(before, nullptr);
  Write("fast.smm", good_bytes_);
  ModelLoadSummary summary;
  // A server whose tick runs at 24 fps cannot pace a 30 fps model; the one it
  // already hosts stays.
  absl::StatusOr<std::unique_ptr<ModelRegistry>> after =
      ModelRegistry::Reload(*before, dir_.string(), /*max_fps=*/24, &summary);
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(summary.skipped, std::vector<std::string>{"fast"});
  EXPECT_EQ(summary.unchanged, std::vector<std::string>{"old"});
  EXPECT_EQ((*after)->Find("fast"), nullptr);
}

TEST_F(ModelRegistryTest, AReloadOfAnUnusableDirectoryFailsAndChangesNothing) {
  Write("model.smm", good_bytes_);
  std::unique_ptr<ModelRegistry> before = Load();
  ASSERT_NE(before, nullptr);
  fs::remove(dir_ / "model.smm");
  Write("broken.smm", "not a model");
  ModelLoadSummary summary;
  absl::StatusOr<std::unique_ptr<ModelRegistry>> after =
      ModelRegistry::Reload(*before, dir_.string(), 0, &summary);
  ASSERT_FALSE(after.ok());
  EXPECT_EQ(after.status().code(), absl::StatusCode::kFailedPrecondition);

  fs::remove_all(dir_);
  after = ModelRegistry::Reload(*before, dir_.string(), 0, &summary);
  ASSERT_FALSE(after.ok());
  EXPECT_EQ(after.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(before->models().size(), 1u);
}

}  // namespace
}  // namespace stylemotion::server

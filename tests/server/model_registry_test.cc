// The model directory an operator points the server at: broken, foreign and
// misnamed files are skipped with a warning and the good models are served;
// a directory with nothing loadable, or none at all, is a clear error; lookups
// say what was wrong.
#include "server/model_registry.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "gtest/gtest.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

namespace fs = std::filesystem;

class ModelRegistryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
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

}  // namespace
}  // namespace stylemotion::server

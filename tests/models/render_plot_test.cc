// The line plot behind docs/img's training curves and posterior plots.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "gtest/gtest.h"
#include "models/render/plot.h"

namespace stylemotion::render {
namespace {

std::string TempPng(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::current_path() / "render_plot_test";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

bool IsPng(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in.gcount() == 8 && magic[1] == 'P' && magic[2] == 'N' &&
         magic[3] == 'G';
}

TEST(WriteLinePlot, DrawsSeriesWithGapsInAFixedRange) {
  Series a{"P(march)", {1, 1, std::nan(""), 0, 0.5}};
  Series b{"P(quickwalk)", {0, 0, std::nan(""), 1, 0.5}};
  LinePlotOptions options;
  options.x_start = 0;
  options.x_step = 0.1;
  options.y_min = 0;
  options.y_max = 1;
  const std::string path = TempPng("posteriors.png");
  std::filesystem::remove(path);
  ASSERT_TRUE(WriteLinePlot(path, {a, b}, options).ok());
  EXPECT_TRUE(IsPng(path));
}

// A categorical axis (x_labels) draws its own labels in place of the numeric
// ticks: the picture differs from the numbered one.
TEST(WriteLinePlot, DrawsOneLabelPerValueOnACategoricalAxis) {
  const Series success{"success", {0, 20, 31, 34, 33}};
  LinePlotOptions numbered;
  LinePlotOptions labelled;
  labelled.x_labels = {"1", "2", "3", "5", "10"};
  const std::string a = TempPng("numbered.png"), b = TempPng("labelled.png");
  ASSERT_TRUE(WriteLinePlot(a, {success}, numbered).ok());
  ASSERT_TRUE(WriteLinePlot(b, {success}, labelled).ok());
  ASSERT_TRUE(IsPng(b));
  std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
  const std::string bytes_a((std::istreambuf_iterator<char>(fa)), {});
  const std::string bytes_b((std::istreambuf_iterator<char>(fb)), {});
  EXPECT_NE(bytes_a, bytes_b);
}

TEST(WriteLinePlot, RejectsAnInvertedRangeALogRangeFromZeroAndEmptySeries) {
  LinePlotOptions options;
  options.y_min = 1;
  options.y_max = 0;
  EXPECT_EQ(
      WriteLinePlot(TempPng("bad.png"), {{"x", {0.5, 0.6}}}, options).code(),
      absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteLinePlot(TempPng("empty.png"), {{"x", {}}}, {}).code(),
            absl::StatusCode::kInvalidArgument);
  LinePlotOptions log_options;
  log_options.log_y = true;
  log_options.y_min = 0;
  EXPECT_EQ(WriteLinePlot(TempPng("log.png"), {{"x", {0.5, 0.6}}}, log_options)
                .code(),
            absl::StatusCode::kInvalidArgument);
}

// The PNG goes through a temporary file: a failed write names the path and
// leaves nothing behind, and a written file replaces the old one whole.
TEST(WriteLinePlot, WritesAtomicallyAndNamesAPathItCannotWrite) {
  const absl::Status missing_dir =
      WriteLinePlot("/nonexistent/dir/plot.png", {{"x", {0.5, 0.6}}}, {});
  EXPECT_EQ(missing_dir.code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(missing_dir.message().find("/nonexistent/dir/plot.png"),
            std::string::npos)
      << missing_dir;

  const std::string path = TempPng("replaced.png");
  { std::ofstream(path) << "old contents"; }
  ASSERT_TRUE(WriteLinePlot(path, {{"x", {0.5, 0.6}}}, {}).ok());
  EXPECT_TRUE(IsPng(path));
  for (const auto& entry : std::filesystem::directory_iterator(
           std::filesystem::path(path).parent_path())) {
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos)
        << entry.path();
  }
}

}  // namespace
}  // namespace stylemotion::render

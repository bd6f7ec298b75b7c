// Generation is bit-identical to a recorded clip: the default models, fixed
// seeds, both model kinds and modes, a style change mid-clip, raw and served.
// It guards refactoring (issue 23: behaviour unchanged). Floats and doubles
// are stored as hex floats, so the comparison is exact.
//
// The recording is exact for the build that made it: -march=native code on
// another instruction set rounds differently (FMA contraction), and then only
// the first frames are compared, within 1e-4. Re-record after an intended
// change with STYLEMOTION_RECORD_CLIPS=1 (writes
// tests/data/recorded_clips.txt).
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "models/generate/generator.h"
#include "models/io/model_file.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

constexpr int kFrames = 24;
constexpr int kLooseFrames = 3;  // compared on another instruction set

// What the compiler targeted: the recording is exact only for the same.
std::string InstructionSet() {
  std::string isa = "x86-64";
#ifdef __AVX2__
  isa += "+avx2";
#endif
#ifdef __FMA__
  isa += "+fma";
#endif
#ifdef __AVX512F__
  isa += "+avx512f";
#endif
#ifdef __AVX512BF16__
  isa += "+avx512bf16";
#endif
  return isa + " gcc " + __VERSION__;
}

struct ClipSpec {
  const char* name;
  const char* model_file;
  InterpolationMode mode;
  std::vector<std::pair<const char*, float>> style;
  std::vector<std::pair<const char*, float>> later_style;  // at kFrames / 2
  const char* seed_clip;
  uint64_t rng_seed;
  bool served;
};

std::vector<ClipSpec> Specs() {
  return {
      {"hfcrbm_multipath_served",
       "default_hfcrbm.smm",
       InterpolationMode::kMultiPath,
       {{"march", 0.5f}, {"quickwalk", 0.5f}},
       {{"sadwalk", 1.0f}},
       "march",
       7,
       true},
      {"hfcrbm_label_raw",
       "default_hfcrbm.smm",
       InterpolationMode::kStyleLabel,
       {{"sexywalk", 0.6f}, {"shywalk", 0.4f}},
       {{"march", 1.0f}},
       "shywalk",
       5,
       false},
      {"fcrbm_multipath_raw",
       "default_fcrbm.smm",
       InterpolationMode::kMultiPath,
       {{"sadwalk", 0.3f}, {"march", 0.7f}},
       {{"quickwalk", 1.0f}},
       "sadwalk",
       3,
       false},
  };
}

std::vector<float> Weights(
    const StyleModel& model,
    const std::vector<std::pair<const char*, float>>& w) {
  std::vector<float> out(model.num_styles(), 0.0f);
  for (const auto& [name, weight] : w) out[model.FindStyle(name)] = weight;
  return out;
}

// The clip as text: one line per frame, features then pose, hex floats.
std::string Generate(const ClipSpec& spec) {
  auto model = ReadSharedModelFile(testing::SourceDir() + "/models/trained/" +
                                   spec.model_file);
  EXPECT_TRUE(model.ok()) << model.status();
  if (!model.ok()) return "";
  GeneratorOptions options;
  options.mode = spec.mode;
  options.style = Weights(**model, spec.style);
  options.seed_clip = spec.seed_clip;
  options.rng_seed = spec.rng_seed;
  options.gibbs_iterations = 30;
  options.foot_contact_cleanup = spec.served;
  auto generator = Generator::Create(*model, options);
  EXPECT_TRUE(generator.ok()) << generator.status();
  if (!generator.ok()) return "";
  std::ostringstream out;
  GeneratedFrame frame;
  char buffer[64];
  for (int t = 0; t < kFrames; ++t) {
    if (t == kFrames / 2) {
      EXPECT_TRUE((*generator)
                      ->SetStyle(Weights(**model, spec.later_style),
                                 /*ramp_seconds=*/0.2)
                      .ok());
    }
    (*generator)->Step(&frame);
    out << spec.name << " " << t;
    for (Eigen::Index c = 0; c < frame.features.size(); ++c) {
      std::snprintf(buffer, sizeof(buffer), " %a", frame.features[c]);
      out << buffer;
    }
    out << " |";
    for (double v : frame.pose) {
      std::snprintf(buffer, sizeof(buffer), " %a", v);
      out << buffer;
    }
    out << "\n";
  }
  return out.str();
}

std::string RecordingPath() {
  return testing::SourceDir() + "/tests/data/recorded_clips.txt";
}

std::vector<double> Numbers(const std::string& line) {
  std::istringstream in(line);
  std::string token;
  std::vector<double> numbers;
  in >> token >> token;  // name, frame
  while (in >> token) {
    if (token != "|") numbers.push_back(std::strtod(token.c_str(), nullptr));
  }
  return numbers;
}

TEST(RecordedClipTest, GenerationIsBitIdenticalToTheRecording) {
  std::string generated = "isa " + InstructionSet() + "\n";
  for (const ClipSpec& spec : Specs()) generated += Generate(spec);
  if (std::getenv("STYLEMOTION_RECORD_CLIPS") != nullptr) {
    std::ofstream(RecordingPath()) << generated;
    GTEST_SUCCEED() << "recorded " << RecordingPath();
    return;
  }
  std::ifstream file(RecordingPath());
  ASSERT_TRUE(file) << "cannot read " << RecordingPath();
  std::stringstream recorded;
  recorded << file.rdbuf();
  std::istringstream want(recorded.str()), got(generated);
  std::string want_line, got_line;
  std::getline(want, want_line);
  std::getline(got, got_line);
  const bool same_isa = want_line == got_line;
  if (!same_isa) {
    std::printf("recorded on '%s', running '%s': first %d frames within 1e-4\n",
                want_line.c_str(), got_line.c_str(), kLooseFrames);
  }
  int lines = 0;
  while (std::getline(want, want_line)) {
    ASSERT_TRUE(std::getline(got, got_line)) << "fewer frames than recorded";
    ++lines;
    if (same_isa) {
      ASSERT_EQ(got_line, want_line) << "line " << lines;
      continue;
    }
    std::istringstream w(want_line);
    std::string name;
    int frame = 0;
    w >> name >> frame;
    if (frame >= kLooseFrames) continue;
    const std::vector<double> a = Numbers(want_line), b = Numbers(got_line);
    ASSERT_EQ(a.size(), b.size()) << name << " frame " << frame;
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_NEAR(a[i], b[i], 1e-4) << name << " frame " << frame << " " << i;
    }
  }
  EXPECT_EQ(lines, kFrames * static_cast<int>(Specs().size()));
}

}  // namespace
}  // namespace stylemotion

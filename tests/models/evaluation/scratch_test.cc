#include <cstdio>
#include <algorithm>
#include "gtest/gtest.h"
#include "models/generator.h"
#include "models/model_file.h"
#include "tests/models/evaluation/eval_test_util.h"
namespace stylemotion::evaluation {
void Stats(const char* name, const MatrixD& poses, const Judge& j) {
  auto feet = FootPoints(j.clips().skeleton, poses);
  auto rest = j.measure_settings().foot_rest_heights;
  printf("%s rooty mean %.3f\n", name, poses.col(1).mean());
  for (int i = 0; i < 6; ++i) {
    std::vector<double> h; double sk = 0; int n = 0;
    for (size_t t = 0; t + 1 < feet.size(); ++t) { h.push_back(feet[t][i].y() - rest[i]);
      if (feet[t][i].y() - rest[i] < 0.03 && feet[t+1][i].y() - rest[i] < 0.03) { sk += std::hypot(feet[t+1][i].x()-feet[t][i].x(), feet[t+1][i].z()-feet[t][i].z())*30; ++n; } }
    std::sort(h.begin(), h.end());
    printf("  pt%d p5 %.3f p25 %.3f p50 %.3f p75 %.3f  contact frac %.2f skate %.3f\n", i, h[h.size()/20], h[h.size()/4], h[h.size()/2], h[h.size()*3/4], n/(double)h.size(), n? sk/n:0);
  }
}
TEST(Scratch, Skate) {
  const Judge& j = testing::DefaultJudge();
  auto model = std::make_shared<const StyleModel>(*ReadModelFile(stylemotion::testing::SourceDir() + "/models/trained/default_hfcrbm.smm"));
  GeneratorOptions o; o.mode = InterpolationMode::kMultiPath; o.style.assign(8, 0); o.style[0] = 1; o.seed_clip = "march";
  auto g = *Generator::Create(model, o);
  MatrixD poses(300, model->skeleton.pose_size()); GeneratedFrame f;
  for (int t = 0; t < 300; ++t) { g->Step(&f); for (int c = 0; c < poses.cols(); ++c) poses(t, c) = f.pose[c]; }
  Stats("generated march", poses, j);
  const auto& clip = j.clips().clips[0];
  Stats("real march walking", clip.poses().middleRows(clip.steady[0].begin, clip.steady[0].end - clip.steady[0].begin), j);
  // seed clip decoded
  const SeedClip* sc = model->FindSeedClip("march");
  MatrixD seedposes = BodyCentredToPoses(DenormalizeFeatures(model->features, sc->frames));
  Stats("seed clip decoded", seedposes, j);
}
}

// stylemotion-render: figures for docs/ (the commands are in
// docs/EVALUATION.md).
//
//   stylemotion-render curves --model=MODEL.smm --out=curves.png
//   stylemotion-render strip --hfcrbm=H.smm --fcrbm=F.smm
//       --blend=march,quickwalk --out=strip.png
//   stylemotion-render feet --hfcrbm=H.smm --blend=march,quickwalk
//       --out=feet.png
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "common/program_usage.h"
#include "models/motion/foot_contact.h"
#include "models/generate/generator.h"
#include "models/io/model_file.h"
#include "models/motion/preprocessing.h"
#include "models/render/plot.h"

ABSL_FLAG(std::string, model, "", "curves: model file");
ABSL_FLAG(std::string, hfcrbm, "", "strip, feet: HFCRBM model file");
ABSL_FLAG(std::string, fcrbm, "", "strip: FCRBM model file");
ABSL_FLAG(std::string, blend, "march,quickwalk",
          "strip, feet: the two styles blended 50/50");
ABSL_FLAG(double, seconds, 6, "strip, feet: seconds of motion (per row)");
ABSL_FLAG(uint64_t, seed, 1, "strip: RNG seed");
ABSL_FLAG(bool, served, false,
          "strip: draw the model rows as the server streams them (after the "
          "foot-contact cleanup)");
ABSL_FLAG(std::string, out, "", "PNG file to write");

namespace stylemotion {
namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "stylemotion-render: %s\n", message.c_str());
  return 1;
}

// The two styles of --blend, as indices into the model's styles.
absl::StatusOr<std::pair<int, int>> BlendStyles(const StyleModel& model) {
  const std::vector<std::string> styles =
      absl::StrSplit(absl::GetFlag(FLAGS_blend), ',');
  if (styles.size() != 2) {
    return absl::InvalidArgumentError(
        "--blend names two styles, e.g. march,quickwalk");
  }
  const int a = model.FindStyle(styles[0]), b = model.FindStyle(styles[1]);
  if (a < 0 || b < 0) {
    return absl::NotFoundError(
        absl::StrCat("unknown style in --blend=", absl::GetFlag(FLAGS_blend)));
  }
  if (a == b) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--blend=", absl::GetFlag(FLAGS_blend), " names one style twice"));
  }
  return std::make_pair(a, b);
}

// --seconds as a frame count at `fps`: a drawable length, not a huge buffer.
absl::StatusOr<int> FramesOfSeconds(double fps) {
  const double seconds = absl::GetFlag(FLAGS_seconds);
  if (!(seconds >= 0.5 && seconds <= 60)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--seconds=", seconds, " must be in [0.5, 60]"));
  }
  return static_cast<int>(seconds * fps);
}

int Curves() {
  auto model = ReadSharedModelFile(absl::GetFlag(FLAGS_model));
  if (!model.ok()) return Fail(std::string(model.status().message()));
  const Provenance& p = (*model)->provenance;
  std::vector<render::Series> series;
  if (!p.bottom_curve.empty())
    series.push_back({"reduced CRBM (bottom)", p.bottom_curve});
  series.push_back(
      {(*model)->kind == ModelKind::kHfcrbm ? "FCRBM (top)" : "FCRBM",
       p.top_curve});
  render::LinePlotOptions options;
  options.title =
      absl::StrCat("Training of ", ModelKindToString((*model)->kind),
                   ": reconstruction error per case");
  options.y_label = "sum (v - v1)^2";
  options.log_y = true;
  if (absl::Status s =
          render::WriteLinePlot(absl::GetFlag(FLAGS_out), series, options);
      !s.ok()) {
    return Fail(std::string(s.message()));
  }
  return 0;
}

absl::StatusOr<MatrixD> Generate(std::shared_ptr<const StyleModel> model,
                                 InterpolationMode mode,
                                 const std::vector<float>& style,
                                 const std::string& seed_clip, int frames) {
  GeneratorOptions options;
  options.mode = mode;
  options.style = style;
  options.seed_clip = seed_clip;
  options.rng_seed = absl::GetFlag(FLAGS_seed);
  options.foot_contact_cleanup =
      absl::GetFlag(FLAGS_served) && model->foot_contact != nullptr;
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      Generator::Create(model, options);
  if (!generator.ok()) return generator.status();
  MatrixD poses(frames, model->skeleton.pose_size());
  GeneratedFrame frame;
  for (int t = 0; t < frames; ++t) {
    (*generator)->Step(&frame);
    for (int c = 0; c < poses.cols(); ++c) poses(t, c) = frame.pose[c];
  }
  return poses;
}

int Strip() {
  auto hfcrbm = ReadSharedModelFile(absl::GetFlag(FLAGS_hfcrbm));
  if (!hfcrbm.ok()) return Fail(std::string(hfcrbm.status().message()));
  auto fcrbm = ReadSharedModelFile(absl::GetFlag(FLAGS_fcrbm));
  if (!fcrbm.ok()) return Fail(std::string(fcrbm.status().message()));
  const StyleModel& h = **hfcrbm;
  const absl::StatusOr<std::pair<int, int>> pair = BlendStyles(h);
  if (!pair.ok()) return Fail(std::string(pair.status().message()));
  const auto [a, b] = *pair;
  const std::vector<std::string> styles = {h.style_names[a], h.style_names[b]};
  const absl::StatusOr<int> frames = FramesOfSeconds(h.fps);
  if (!frames.ok()) return Fail(std::string(frames.status().message()));
  // The FCRBM rows use the HFCRBM's style indices.
  const StyleModel& f = **fcrbm;
  if (h.kind != ModelKind::kHfcrbm || f.kind != ModelKind::kFcrbm) {
    return Fail(absl::StrCat("--hfcrbm is a ", ModelKindToString(h.kind),
                             " and --fcrbm a ", ModelKindToString(f.kind),
                             " model; pass one of each"));
  }
  if (f.style_names != h.style_names) {
    return Fail("the two models have different styles (names or order)");
  }

  std::vector<render::StripRow> rows;
  for (int s : {a, b}) {
    const SeedClip* clip = h.FindSeedClip(h.style_names[s]);
    if (clip == nullptr) {
      return Fail(absl::StrCat("the HFCRBM has no seed clip named '",
                               h.style_names[s], "'"));
    }
    const int n = std::min<int>(*frames, clip->frames.rows());
    rows.push_back({absl::StrCat(h.style_names[s], " (data)"),
                    BodyCentredToPoses(DenormalizeFeatures(
                        h.features, clip->frames.topRows(n)))});
  }
  std::vector<float> blend(h.num_styles(), 0.0f);
  blend[a] = blend[b] = 0.5f;
  const struct {
    std::shared_ptr<const StyleModel> model;
    InterpolationMode mode;
    const char* label;
  } approaches[] = {
      {*fcrbm, InterpolationMode::kStyleLabel, "FCRBM label"},
      {*fcrbm, InterpolationMode::kMultiPath, "FCRBM multi-path"},
      {*hfcrbm, InterpolationMode::kStyleLabel, "HFCRBM label"},
      {*hfcrbm, InterpolationMode::kMultiPath, "HFCRBM multi-path"}};
  for (const auto& approach : approaches) {
    auto poses = Generate(approach.model, approach.mode, blend,
                          h.style_names[a], *frames);
    if (!poses.ok()) return Fail(std::string(poses.status().message()));
    rows.push_back({approach.label, *std::move(poses)});
  }
  render::StripOptions options;
  options.title = absl::StrCat(
      "50/50 ", styles[0], " x ", styles[1], ", seeded by ", styles[0],
      absl::GetFlag(FLAGS_served) ? ", served" : "", ": one frame every 0.2 s");
  if (absl::Status s = render::WriteStickFigureStrip(absl::GetFlag(FLAGS_out),
                                                     h.skeleton, rows, options);
      !s.ok()) {
    return Fail(std::string(s.message()));
  }
  return 0;
}

// The ground speed of one foot point of an HFCRBM multi-path blend, raw and
// after each stage of the foot-contact cleanup: a planted foot should
// read 0 while it stands.
int Feet() {
  auto hfcrbm = ReadSharedModelFile(absl::GetFlag(FLAGS_hfcrbm));
  if (!hfcrbm.ok()) return Fail(std::string(hfcrbm.status().message()));
  const StyleModel& h = **hfcrbm;
  if (h.foot_contact == nullptr) {
    return Fail(
        "the model has no foot-contact calibration (it needs foot bones and "
        "seed clips to calibrate on)");
  }
  const absl::StatusOr<std::pair<int, int>> pair = BlendStyles(h);
  if (!pair.ok()) return Fail(std::string(pair.status().message()));
  const auto [a, b] = *pair;
  const std::vector<std::string> styles = {h.style_names[a], h.style_names[b]};
  std::vector<float> blend(h.num_styles(), 0.0f);
  blend[a] = blend[b] = 0.5f;
  const absl::StatusOr<int> frames_or = FramesOfSeconds(h.fps);
  if (!frames_or.ok()) return Fail(std::string(frames_or.status().message()));
  const int frames = *frames_or;
  auto raw = Generate(*hfcrbm, InterpolationMode::kMultiPath, blend, styles[0],
                      frames);
  if (!raw.ok()) return Fail(std::string(raw.status().message()));
  FootContactOptions holding;
  holding.hold_planted_feet = true;
  const struct {
    const char* name;
    MatrixD poses;
  } versions[] = {
      {"raw model output", *raw},
      {"served (heading hold, root stage)",
       CleanFootContact(h.skeleton, *h.foot_contact, *raw)},
      {"root and leg stages (opt-in)",
       CleanFootContact(h.skeleton, *h.foot_contact, *raw, holding)}};
  const int bone = h.foot_contact->bones[4];  // right toe base
  std::vector<render::Series> series;
  for (const auto& version : versions) {
    render::Series s{version.name, {}};
    for (int t = 1; t < frames; ++t) {
      const Vec3 p = mocap::JointWorldPositions(
          h.skeleton, version.poses.row(t - 1).data())[bone];
      const Vec3 q = mocap::JointWorldPositions(
          h.skeleton, version.poses.row(t).data())[bone];
      s.values.push_back(std::hypot(q.x() - p.x(), q.z() - p.z()) * h.fps);
    }
    series.push_back(std::move(s));
  }
  render::LinePlotOptions options;
  options.title = absl::StrCat("Right toe base of a 50/50 ", styles[0], " x ",
                               styles[1], " HFCRBM multi-path blend");
  options.x_label = "seconds";
  options.x_start = 0;
  options.x_step = 1.0 / h.fps;
  options.y_label = "ground speed (m/s)";
  options.y_min = 0;
  if (absl::Status s =
          render::WriteLinePlot(absl::GetFlag(FLAGS_out), series, options);
      !s.ok()) {
    return Fail(std::string(s.message()));
  }
  return 0;
}

}  // namespace
}  // namespace stylemotion

int main(int argc, char** argv) {
  stylemotion::SetProgramUsage(
      "Draws StyleMotion figures: `curves`, `strip` or `feet`.", __FILE__);
  std::vector<char*> positional = stylemotion::ParseCommandLine(argc, argv);
  if (absl::GetFlag(FLAGS_out).empty())
    return stylemotion::Fail("--out is required");
  const std::string command = positional.size() > 1 ? positional[1] : "";
  if (command == "curves") return stylemotion::Curves();
  if (command == "strip") return stylemotion::Strip();
  if (command == "feet") return stylemotion::Feet();
  return stylemotion::Fail("give a command: curves, strip or feet");
}

// stylemotion-generate: a model, a style spec and a mode in; BVH (and CSV) out.
//
//   stylemotion-generate --model=models/trained/default_hfcrbm.smm
//     --style=march=0.5,quickwalk=0.5 --mode=multipath --seconds=10
//     --bvh=out.bvh [--foot_contact_cleanup [--hold_planted_feet]]
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>

#include "absl/flags/flag.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/file_util.h"
#include "common/program_usage.h"
#include "models/generate/generator.h"
#include "models/mocap/bvh.h"
#include "models/io/model_file.h"
#include "models/model/style_spec.h"

ABSL_FLAG(std::string, model, "", "model file");
ABSL_FLAG(std::string, style, "",
          "style weights, e.g. march=0.5,quickwalk=0.5");
ABSL_FLAG(std::string, mode, "multipath", "label or multipath");
ABSL_FLAG(double, seconds, 10, "seconds of motion to generate");
ABSL_FLAG(uint64_t, seed, 1, "RNG seed; the same seed gives the same frames");
ABSL_FLAG(std::string, seed_clip, "",
          "seed clip name (default: the first style in --style)");
ABSL_FLAG(int, seed_offset, 0,
          "first frame of the seed window in the seed clip");
ABSL_FLAG(int, gibbs, 0, "Gibbs iterations per frame (0: the model's default)");
ABSL_FLAG(bool, mean_field, false,
          "use hidden probabilities instead of samples");
ABSL_FLAG(bool, foot_contact_cleanup, false,
          "move the root by the planted feet so they do not slide, as the "
          "server streams it by default (models/motion/foot_contact.h)");
ABSL_FLAG(bool, hold_planted_feet, false,
          "with --foot_contact_cleanup, also bend planted legs (leg IK) to "
          "hold each foot where it touched down; changes the legs' pose");
ABSL_FLAG(std::string, bvh, "", "BVH file to write");
ABSL_FLAG(std::string, csv, "", "CSV of pose channels to write");

namespace stylemotion {
namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "stylemotion-generate: %s\n", message.c_str());
  return 1;
}

std::string PoseChannelName(const mocap::Skeleton& skeleton, int channel) {
  static const char* kAxes[] = {"x", "y", "z"};
  if (channel < 3) return absl::StrCat("root_position_", kAxes[channel]);
  const int bone = (channel - 3) / 3;
  return absl::StrCat(skeleton.bones[bone].name, "_expmap_",
                      kAxes[(channel - 3) % 3]);
}

absl::Status WriteCsv(const std::string& path, const StyleModel& model,
                      const MatrixD& poses) {
  std::ostringstream out;
  out << "frame,time";
  for (int c = 0; c < poses.cols(); ++c)
    out << ',' << PoseChannelName(model.skeleton, c);
  out << '\n';
  for (int t = 0; t < poses.rows(); ++t) {
    out << t << ',' << t / model.fps;
    for (int c = 0; c < poses.cols(); ++c) out << ',' << poses(t, c);
    out << '\n';
  }
  return WriteFileAtomically(path, out.str());
}

int Run() {
  if (absl::GetFlag(FLAGS_model).empty()) return Fail("--model is required");
  if (absl::GetFlag(FLAGS_style).empty()) return Fail("--style is required");
  if (absl::GetFlag(FLAGS_bvh).empty() && absl::GetFlag(FLAGS_csv).empty()) {
    return Fail("give --bvh and/or --csv to say where the motion goes");
  }
  const double seconds = absl::GetFlag(FLAGS_seconds);
  if (!(seconds > 0) || seconds > 3600)
    return Fail("--seconds must be in (0, 3600]");
  absl::StatusOr<std::shared_ptr<const StyleModel>> loaded =
      ReadSharedModelFile(absl::GetFlag(FLAGS_model));
  if (!loaded.ok()) return Fail(std::string(loaded.status().message()));
  std::shared_ptr<const StyleModel> model = *std::move(loaded);

  const std::optional<InterpolationMode> mode =
      StringToInterpolationMode(absl::GetFlag(FLAGS_mode));
  if (!mode)
    return Fail(absl::StrCat("--mode=", absl::GetFlag(FLAGS_mode),
                             " is not label or multipath"));
  absl::StatusOr<std::vector<float>> style =
      ParseStyleSpec(*model, absl::GetFlag(FLAGS_style));
  if (!style.ok()) return Fail(std::string(style.status().message()));

  GeneratorOptions options;
  options.mode = *mode;
  options.style = *style;
  options.rng_seed = absl::GetFlag(FLAGS_seed);
  options.seed_offset = absl::GetFlag(FLAGS_seed_offset);
  options.gibbs_iterations = absl::GetFlag(FLAGS_gibbs);
  options.mean_field = absl::GetFlag(FLAGS_mean_field);
  options.foot_contact_cleanup = absl::GetFlag(FLAGS_foot_contact_cleanup);
  options.hold_planted_feet = absl::GetFlag(FLAGS_hold_planted_feet);
  options.seed_clip = absl::GetFlag(FLAGS_seed_clip);
  if (options.seed_clip.empty()) {
    const SeedClip* clip = model->DefaultSeedClip(*style);
    if (clip == nullptr) {
      return Fail("the model has no seed clips to start from");
    }
    options.seed_clip = clip->name;
  }
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      Generator::Create(model, options);
  if (!generator.ok()) return Fail(std::string(generator.status().message()));

  const int frames = static_cast<int>(seconds * model->fps);
  if (frames < 1) {
    return Fail(absl::StrCat("--seconds=", seconds,
                             " is less than one frame at the model's ",
                             model->fps, " fps"));
  }
  MatrixD poses(frames, model->skeleton.pose_size());
  GeneratedFrame frame;
  for (int t = 0; t < frames; ++t) {
    (*generator)->Step(&frame);
    for (int c = 0; c < poses.cols(); ++c) poses(t, c) = frame.pose[c];
  }
  if (!poses.allFinite()) return Fail("the model produced non-finite motion");
  if (const std::string bvh = absl::GetFlag(FLAGS_bvh); !bvh.empty()) {
    if (absl::Status s =
            mocap::WriteBvh(bvh, model->skeleton, poses, model->fps);
        !s.ok()) {
      return Fail(std::string(s.message()));
    }
    std::printf("wrote %s (%d frames, %.1f s at %.0f fps, %s %s, style %s)\n",
                bvh.c_str(), frames, seconds, model->fps,
                ModelKindToString(model->kind),
                InterpolationModeToString(*mode),
                FormatStyleVector(*model, *style).c_str());
  }
  if (const std::string csv = absl::GetFlag(FLAGS_csv); !csv.empty()) {
    if (absl::Status s = WriteCsv(csv, *model, poses); !s.ok())
      return Fail(std::string(s.message()));
    std::printf("wrote %s\n", csv.c_str());
  }
  return 0;
}

}  // namespace
}  // namespace stylemotion

int main(int argc, char** argv) {
  stylemotion::SetProgramUsage(
      "Generates styled walking from a StyleMotion model.", __FILE__);
  stylemotion::ParseCommandLine(argc, argv);
  return stylemotion::Run();
}

// stylemotion-train: CMU clips + a trial -> style list in, a model file out.
//
//   stylemotion-train --data_dir=../shared/data/cmu-subject105
//     --styles=105_19=march,105_17=quickwalk --kind=hfcrbm
//     --out=/tmp/model.smm   (one command line, wrapped here)
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "common/program_usage.h"
#include "models/io/model_file.h"
#include "models/math/crbm_math.h"
#include "models/train/training.h"
#include "models/train/training_data.h"

ABSL_FLAG(std::string, data_dir, "", "folder with the ASF and AMC files");
ABSL_FLAG(std::string, styles, "",
          "trial=style list, e.g. 105_19=march,105_17=quickwalk");
ABSL_FLAG(std::string, kind, "hfcrbm", "fcrbm or hfcrbm");
ABSL_FLAG(std::string, out, "", "model file to write");
ABSL_FLAG(std::string, add_locomotion_to, "",
          "instead of training: measure the styles' standing poses and turn "
          "rates on --data_dir's clips and write them into this model file "
          "(trained on the same --styles), so it serves stops and turns at "
          "each style's pace");
ABSL_FLAG(uint64_t, seed, 1,
          "RNG seed for initialisation, batching and sampling");
ABSL_FLAG(int, threads, 2, "cores used by training");
ABSL_FLAG(int, drop_rate, 4, "keep every n-th frame of the 120 fps clips");
ABSL_FLAG(double, root_velocity_weight, 1,
          "scale of the root velocity features (heading change, forward and "
          "lateral speed) against the others in training");
// FCRBM (or HFCRBM top layer).
ABSL_FLAG(int, hidden, 600,
          "FCRBM hidden units (top layer of an HFCRBM: --top_hidden)");
ABSL_FLAG(int, top_hidden, 360, "HFCRBM top-layer hidden units");
ABSL_FLAG(int, order, 12, "FCRBM / top-layer order (frames of history)");
ABSL_FLAG(int, factors, 200, "factors per factor set");
ABSL_FLAG(int, features, 100, "style feature units");
ABSL_FLAG(int, epochs, 200, "FCRBM / top-layer epochs");
ABSL_FLAG(int, cd_steps, 10, "CD steps of the FCRBM / top layer");
ABSL_FLAG(int, batch_size, 100, "mini-batch size (both layers)");
ABSL_FLAG(double, gate_init_scale, 0.3,
          "initial scale of label->feature and feature->factor weights");
ABSL_FLAG(double, past_noise, -1,
          "std of noise added to the past; <0: 1 for Gaussian, 0 for binary");
ABSL_FLAG(double, past_mix, 0,
          "FCRBM / top layer: mix up to this fraction of another case's past "
          "into each case's (0: off)");
ABSL_FLAG(double, lr_factors, 1e-2, "learning rate of visfac, featfac, hidfac");
ABSL_FLAG(double, lr_past_a, 1e-3, "learning rate of pastfacA, visfacA");
ABSL_FLAG(double, lr_past_b, 1e-2, "learning rate of pastfacB, hidfacB");
ABSL_FLAG(double, lr_labels, 1e-3, "learning rate of labelfeat");
ABSL_FLAG(double, lr_biases, 1e-2, "learning rate of the FCRBM biases");
ABSL_FLAG(double, weight_decay, 2e-4,
          "weight decay (weights only, both layers)");
ABSL_FLAG(double, momentum, 0.9, "momentum after epoch 5 (both layers)");
// HFCRBM bottom layer.
ABSL_FLAG(int, bottom_hidden, 360, "reduced-CRBM hidden units (HFCRBM)");
ABSL_FLAG(int, bottom_order, 12, "reduced-CRBM order (HFCRBM)");
ABSL_FLAG(int, bottom_epochs, 300, "reduced-CRBM epochs (HFCRBM)");
ABSL_FLAG(int, bottom_cd_steps, 1, "reduced-CRBM CD steps");
ABSL_FLAG(double, bottom_lr, 1e-3, "reduced-CRBM learning rate");
// Generation defaults stored in the model.
ABSL_FLAG(int, gibbs, 100, "default Gibbs iterations per generated frame");
ABSL_FLAG(double, init_noise, 0.05,
          "default noise on v_{t-1} that starts each frame's chain");

namespace stylemotion {
namespace {

std::atomic<bool> interrupted{false};
void OnSignal(int) { interrupted = true; }

// "[=====>     ] layer epoch 12/200  recon 0.4123  ETA 1m02s"
class ProgressBar {
 public:
  explicit ProgressBar(std::string layer) : layer_(std::move(layer)) {}
  bool Update(const EpochReport& r) {
    total_seconds_ += r.seconds;
    curve_.push_back(r.reconstruction_error);
    const double eta = total_seconds_ / r.epoch * (r.total_epochs - r.epoch);
    const int width = 30, filled = width * r.epoch / r.total_epochs;
    std::fprintf(
        stderr, "\r[%s%s] %s epoch %d/%d  recon %.4f  ETA %s   ",
        std::string(filled, '=').c_str(),
        std::string(width - filled, ' ').c_str(), layer_.c_str(), r.epoch,
        r.total_epochs, r.reconstruction_error,
        absl::FormatDuration(absl::Seconds(static_cast<int>(eta))).c_str());
    if (r.epoch == r.total_epochs) std::fprintf(stderr, "\n");
    return !interrupted;
  }
  std::vector<double> curve_;

 private:
  std::string layer_;
  double total_seconds_ = 0;
};

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "\nstylemotion-train: %s\n",
               std::string(status.message()).c_str());
  return 1;
}

// What can be checked before any data is read or any epoch runs, so a bad flag
// fails in a second rather than after an hour of training.
absl::Status CheckFlagsBeforeTraining(const std::string& out) {
  if (absl::StatusOr<GibbsCount> gibbs =
          GibbsCount::Create(absl::GetFlag(FLAGS_gibbs), "--gibbs");
      !gibbs.ok()) {
    return gibbs.status();
  }
  const double init_noise = absl::GetFlag(FLAGS_init_noise);
  if (!(init_noise >= 0 && init_noise <= 10)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--init_noise=", init_noise, " must be in [0, 10]"));
  }
  if (std::isnan(absl::GetFlag(FLAGS_past_noise))) {
    return absl::InvalidArgumentError(
        "--past_noise=nan; give a value >= 0, or < 0 for the default");
  }
  const int drop_rate = absl::GetFlag(FLAGS_drop_rate);
  if (drop_rate < 1 || drop_rate > 120) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--drop_rate=", drop_rate, " must be in [1, 120] (the clips' fps)"));
  }
  // The model is written through a temporary next to --out.
  const size_t slash = out.find_last_of('/');
  const std::string dir =
      slash == std::string::npos ? "." : out.substr(0, slash + 1);
  if (::access(dir.c_str(), W_OK) != 0) {
    return absl::ErrnoToStatus(
        errno, absl::StrCat("--out=", out, ": cannot write in '", dir, "'"));
  }
  return absl::OkStatus();
}

std::string CommandLine(int argc, char** argv) {
  std::vector<std::string> args(argv, argv + argc);
  return absl::StrJoin(args, " ");
}

// The bottom layer's training options, from the flags.
CrbmTrainingOptions BottomOptionsFromFlags() {
  CrbmTrainingOptions bottom;
  bottom.reduced = true;
  bottom.num_hidden = absl::GetFlag(FLAGS_bottom_hidden);
  bottom.order = absl::GetFlag(FLAGS_bottom_order);
  bottom.epochs = absl::GetFlag(FLAGS_bottom_epochs);
  bottom.cd_steps = absl::GetFlag(FLAGS_bottom_cd_steps);
  bottom.batch_size = absl::GetFlag(FLAGS_batch_size);
  bottom.learning_rate = static_cast<float>(absl::GetFlag(FLAGS_bottom_lr));
  bottom.weight_decay = static_cast<float>(absl::GetFlag(FLAGS_weight_decay));
  bottom.momentum = static_cast<float>(absl::GetFlag(FLAGS_momentum));
  bottom.seed = absl::GetFlag(FLAGS_seed);
  bottom.threads = absl::GetFlag(FLAGS_threads);
  return bottom;
}

// The FCRBM's (or the HFCRBM top layer's) training options, from the flags.
FcrbmTrainingOptions TopOptionsFromFlags(ModelKind kind) {
  FcrbmTrainingOptions top;
  top.binary_visible = kind == ModelKind::kHfcrbm;
  top.num_hidden = kind == ModelKind::kHfcrbm ? absl::GetFlag(FLAGS_top_hidden)
                                              : absl::GetFlag(FLAGS_hidden);
  top.order = absl::GetFlag(FLAGS_order);
  top.num_factors = absl::GetFlag(FLAGS_factors);
  top.num_features = absl::GetFlag(FLAGS_features);
  top.epochs = absl::GetFlag(FLAGS_epochs);
  top.cd_steps = absl::GetFlag(FLAGS_cd_steps);
  top.batch_size = absl::GetFlag(FLAGS_batch_size);
  const double past_noise = absl::GetFlag(FLAGS_past_noise);
  top.past_noise = static_cast<float>(
      past_noise >= 0 ? past_noise : (top.binary_visible ? 0 : 1));
  top.past_mix = static_cast<float>(absl::GetFlag(FLAGS_past_mix));
  top.gate_init_scale =
      static_cast<float>(absl::GetFlag(FLAGS_gate_init_scale));
  top.learning_rate_factors =
      static_cast<float>(absl::GetFlag(FLAGS_lr_factors));
  top.learning_rate_past_a = static_cast<float>(absl::GetFlag(FLAGS_lr_past_a));
  top.learning_rate_past_b = static_cast<float>(absl::GetFlag(FLAGS_lr_past_b));
  top.learning_rate_labels = static_cast<float>(absl::GetFlag(FLAGS_lr_labels));
  top.learning_rate_biases = static_cast<float>(absl::GetFlag(FLAGS_lr_biases));
  top.weight_decay = static_cast<float>(absl::GetFlag(FLAGS_weight_decay));
  top.momentum = static_cast<float>(absl::GetFlag(FLAGS_momentum));
  top.seed = absl::GetFlag(FLAGS_seed) + 1;
  top.threads = absl::GetFlag(FLAGS_threads);
  return top;
}

// The top layer's settings the model file records.
void RecordTopHyperparameters(const FcrbmTrainingOptions& top,
                              Provenance* provenance) {
  Provenance& p = *provenance;
  p.hyperparameters["top.hidden"] = absl::StrCat(top.num_hidden);
  p.hyperparameters["top.order"] = absl::StrCat(top.order);
  p.hyperparameters["top.factors"] = absl::StrCat(top.num_factors);
  p.hyperparameters["top.features"] = absl::StrCat(top.num_features);
  p.hyperparameters["top.epochs"] = absl::StrCat(top.epochs);
  p.hyperparameters["top.cd_steps"] = absl::StrCat(top.cd_steps);
  p.hyperparameters["top.past_noise"] = absl::StrCat(top.past_noise);
  if (top.past_mix > 0)
    p.hyperparameters["top.past_mix"] = absl::StrCat(top.past_mix);
  p.hyperparameters["top.gate_init_scale"] = absl::StrCat(top.gate_init_scale);
  p.hyperparameters["batch_size"] = absl::StrCat(top.batch_size);
  p.hyperparameters["seed"] = absl::StrCat(absl::GetFlag(FLAGS_seed));
}

// --add_locomotion_to: the parts of a model that are measured, not trained,
// added to a file trained before stops were served. Its weights and
// everything else stay as they are.
int AddLocomotion(const std::string& data_dir, const std::string& path,
                  const std::string& command) {
  absl::StatusOr<std::vector<StyleClip>> clips =
      ParseStyleClips(absl::GetFlag(FLAGS_styles));
  if (!clips.ok()) return Fail(clips.status());
  absl::StatusOr<StyleModel> model = ReadModelFile(path);
  if (!model.ok()) return Fail(model.status());
  TrainingDataOptions data_options;
  data_options.drop_rate = absl::GetFlag(FLAGS_drop_rate);
  absl::StatusOr<TrainingData> data =
      LoadTrainingData(data_dir, *clips, data_options);
  if (!data.ok()) return Fail(data.status());
  if (data->style_names != model->style_names ||
      data->features.channel_count != model->features.channel_count) {
    return Fail(absl::InvalidArgumentError(absl::StrCat(
        path, " has styles ", absl::StrJoin(model->style_names, ","),
        "; --styles names ", absl::StrJoin(data->style_names, ","),
        ": name the clips it was trained on, in its order")));
  }
  if (data->standing_poses.empty()) {
    return Fail(absl::InvalidArgumentError(
        "no clip of --styles stands still before or after its walk"));
  }
  model->standing_poses = data->standing_poses;
  model->turn_degrees_per_second = data->turn_degrees_per_second;
  model->provenance.hyperparameters.erase("standing_poses_added_by");
  model->provenance.hyperparameters["locomotion_added_by"] = command;
  if (absl::Status s = WriteModelFile(*model, path); !s.ok()) return Fail(s);
  std::fprintf(stderr,
               "stylemotion-train: added %zu styles' standing poses and turn "
               "rates (%s deg/s) to %s\n",
               model->standing_poses.size(),
               absl::StrJoin(model->turn_degrees_per_second, ",",
                             [](std::string* out, double rate) {
                               absl::StrAppendFormat(out, "%.0f", rate);
                             })
                   .c_str(),
               path.c_str());
  return 0;
}

int Run(int argc, char** argv, const std::string& command) {
  // Ctrl-C stops after the current epoch; nothing is written (the model file is
  // only ever written whole, through a renamed temporary).
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const std::string data_dir = absl::GetFlag(FLAGS_data_dir);
  const std::string out = absl::GetFlag(FLAGS_out);
  if (data_dir.empty())
    return Fail(absl::InvalidArgumentError("--data_dir is required"));
  if (const std::string target = absl::GetFlag(FLAGS_add_locomotion_to);
      !target.empty()) {
    return AddLocomotion(data_dir, target, command);
  }
  if (out.empty()) return Fail(absl::InvalidArgumentError("--out is required"));
  if (absl::Status s = CheckFlagsBeforeTraining(out); !s.ok()) return Fail(s);
  const std::optional<ModelKind> kind =
      StringToModelKind(absl::GetFlag(FLAGS_kind));
  if (!kind) {
    return Fail(absl::InvalidArgumentError(absl::StrCat(
        "--kind=", absl::GetFlag(FLAGS_kind), " is not fcrbm or hfcrbm")));
  }
  absl::StatusOr<std::vector<StyleClip>> clips =
      ParseStyleClips(absl::GetFlag(FLAGS_styles));
  if (!clips.ok()) return Fail(clips.status());

  TrainingDataOptions data_options;
  data_options.drop_rate = absl::GetFlag(FLAGS_drop_rate);
  data_options.root_velocity_weight = absl::GetFlag(FLAGS_root_velocity_weight);
  absl::StatusOr<TrainingData> data =
      LoadTrainingData(data_dir, *clips, data_options);
  if (!data.ok()) return Fail(data.status());
  // Generation starts from a window of each seed clip as long as the model's
  // history (StyleModel::seed_frames()).
  const int history =
      absl::GetFlag(FLAGS_order) +
      (*kind == ModelKind::kHfcrbm ? absl::GetFlag(FLAGS_bottom_order) : 0);
  for (const SeedClip& clip : data->seed_clips) {
    if (clip.frames.rows() < history) {
      return Fail(absl::InvalidArgumentError(
          absl::StrCat("seed clip '", clip.name, "' has ", clip.frames.rows(),
                       " frames; the model's history (--order",
                       *kind == ModelKind::kHfcrbm ? " + --bottom_order" : "",
                       ") needs ", history)));
    }
  }
  int frames = 0;
  for (const Matrix& s : data->sequences.sequences) frames += s.rows();
  std::fprintf(stderr,
               "stylemotion-train: %zu styles, %zu sequences, %d frames at "
               "%.0f fps, %d features\n",
               clips->size(), data->sequences.sequences.size(), frames,
               data->fps, data->features.num_features());

  const auto start = std::chrono::steady_clock::now();

  StyleModel model;
  model.kind = *kind;
  model.features = data->features;
  model.skeleton = data->skeleton;
  model.style_names = data->style_names;
  model.seed_clips = data->seed_clips;
  model.standing_poses = data->standing_poses;
  model.turn_degrees_per_second = data->turn_degrees_per_second;
  model.fps = data->fps;
  // Checked by CheckFlagsBeforeTraining.
  model.defaults.gibbs_iterations =
      *GibbsCount::Create(absl::GetFlag(FLAGS_gibbs), "--gibbs");
  model.defaults.init_noise =
      static_cast<float>(absl::GetFlag(FLAGS_init_noise));
  Provenance& p = model.provenance;
  p.trainer_command = command;
  p.created_utc =
      absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", absl::Now(), absl::UTCTimeZone());
  p.data_files = data->data_files;
  p.data_treatment = data->treatment;

  SequenceSet top_data = data->sequences;
  if (*kind == ModelKind::kHfcrbm) {
    const CrbmTrainingOptions bottom = BottomOptionsFromFlags();
    ProgressBar bar("bottom");
    absl::StatusOr<CrbmWeights> w =
        TrainCrbm(data->sequences, bottom,
                  [&](const EpochReport& r) { return bar.Update(r); });
    if (!w.ok()) return Fail(w.status());
    model.bottom = *std::move(w);
    p.bottom_curve = bar.curve_;
    p.hyperparameters["bottom.hidden"] = absl::StrCat(bottom.num_hidden);
    p.hyperparameters["bottom.order"] = absl::StrCat(bottom.order);
    p.hyperparameters["bottom.epochs"] = absl::StrCat(bottom.epochs);
    p.hyperparameters["bottom.cd_steps"] = absl::StrCat(bottom.cd_steps);
    p.hyperparameters["bottom.learning_rate"] =
        absl::StrCat(bottom.learning_rate);
    // The top layer learns the filtering distribution, sequence by sequence.
    for (Matrix& sequence : top_data.sequences) {
      sequence = CrbmFilteringDistribution(model.bottom, sequence);
    }
  }

  const FcrbmTrainingOptions top = TopOptionsFromFlags(*kind);
  ProgressBar bar(*kind == ModelKind::kHfcrbm ? "top" : "fcrbm");
  absl::StatusOr<FcrbmWeights> w = TrainFcrbm(
      top_data, top, [&](const EpochReport& r) { return bar.Update(r); });
  if (!w.ok()) return Fail(w.status());
  model.fcrbm = *std::move(w);
  p.top_curve = bar.curve_;
  RecordTopHyperparameters(top, &p);
  p.training_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();

  if (absl::Status s = ValidateModel(model); !s.ok()) return Fail(s);
  if (absl::Status s = WriteModelFile(model, out); !s.ok()) return Fail(s);
  std::fprintf(
      stderr, "stylemotion-train: wrote %s (%s, styles %s) in %.0f s\n",
      out.c_str(), ModelKindToString(model.kind),
      absl::StrJoin(model.style_names, ",").c_str(), p.training_seconds);
  return 0;
}

}  // namespace
}  // namespace stylemotion

int main(int argc, char** argv) {
  // OpenMP's default busy-waiting collapses when the cores are shared (a build
  // or a server next to training): sleep instead of spinning. Set before OpenMP
  // starts.
  setenv("OMP_WAIT_POLICY", "PASSIVE", /*overwrite=*/0);
  stylemotion::SetProgramUsage("Trains an FCRBM or HFCRBM on styled CMU walks.",
                               __FILE__);
  const std::string command = stylemotion::CommandLine(argc, argv);
  stylemotion::ParseCommandLine(argc, argv);
  return stylemotion::Run(argc, argv, command);
}

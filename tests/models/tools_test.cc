// End-to-end checks of stylemotion-train, stylemotion-generate and
// stylemotion-render as a user runs them.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include "gtest/gtest.h"
#include "models/io/model_file.h"
#include "models/mocap/bvh.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

struct Result {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

Result RunCommand(const std::string& command) {
  Result result;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

std::string TrainCommand(const std::string& out, int epochs) {
  return std::string(STYLEMOTION_TRAIN_BINARY) +
         " --data_dir=" + testing::DataDir() +
         " --styles=105_19=march,105_17=quickwalk --kind=hfcrbm "
         "--bottom_hidden=30 "
         "--top_hidden=30 --factors=20 --features=8 --order=4 --bottom_order=4 "
         "--epochs=" +
         std::to_string(epochs) +
         " --bottom_epochs=2 --cd_steps=2 --gibbs=10 --out=" + out;
}

class ToolsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::current_path() / "tools_test";
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  std::filesystem::path dir_;
};

TEST_F(ToolsTest, TrainThenGenerateWritesAModelAndABvhThatParses) {
  const std::string model = (dir_ / "tiny.smm").string();
  Result train = RunCommand(TrainCommand(model, 2));
  ASSERT_EQ(train.exit_code, 0) << train.output;
  EXPECT_NE(train.output.find("epoch 2/2"), std::string::npos) << train.output;
  auto loaded = ReadModelFile(model);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->style_names,
            (std::vector<std::string>{"march", "quickwalk"}));
  EXPECT_NE(loaded->provenance.trainer_command.find("--kind=hfcrbm"),
            std::string::npos);

  const std::string bvh = (dir_ / "blend.bvh").string(),
                    csv = (dir_ / "blend.csv").string();
  Result gen = RunCommand(
      std::string(STYLEMOTION_GENERATE_BINARY) + " --model=" + model +
      " --style=march=0.5,quickwalk=0.5 --mode=multipath --seconds=2 --bvh=" +
      bvh + " --csv=" + csv);
  ASSERT_EQ(gen.exit_code, 0) << gen.output;
  auto clip = mocap::ReadBvh(bvh);
  ASSERT_TRUE(clip.ok()) << clip.status();
  EXPECT_EQ(clip->frames.rows(), 60);
  EXPECT_NEAR(clip->frame_time, 1.0 / 30, 1e-6);
  EXPECT_TRUE(std::filesystem::exists(csv));
}

TEST_F(ToolsTest, EveryBadArgumentGetsOneClearLineAndANonZeroExit) {
  const std::string model = (dir_ / "tiny.smm").string();
  ASSERT_EQ(RunCommand(TrainCommand(model, 1)).exit_code, 0);
  const std::string generate =
      std::string(STYLEMOTION_GENERATE_BINARY) + " --model=" + model +
      " --seconds=1 --bvh=" + (dir_ / "x.bvh").string();
  const std::pair<std::string, std::string> cases[] = {
      {" --style=tango=1", "unknown style 'tango'"},
      {" --style=march=-1", "negative"},
      {" --style=march=nan", "not finite"},
      {" --style=march=0,quickwalk=0", "all zero"},
      {" --style=march=1 --mode=blend", "--mode=blend"},
      {" --style=march=1 --seed_clip=nowhere", "unknown seed clip"},
      // An offset whose sum with the history overflows an int.
      {" --style=march=1 --seed_offset=2147483647", "seed offset 2147483647"},
      {" --style=march=1 --seconds=0.01", "less than one frame"},
  };
  for (const auto& [args, expected] : cases) {
    Result r = RunCommand(generate + args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.output.find(expected), std::string::npos)
        << args << " -> " << r.output;
  }
  Result missing =
      RunCommand(std::string(STYLEMOTION_GENERATE_BINARY) +
                 " --model=/nonexistent.smm --style=march=1 --bvh=x.bvh");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("/nonexistent.smm"), std::string::npos)
      << missing.output;
  Result bad_train = RunCommand(std::string(STYLEMOTION_TRAIN_BINARY) +
                                " --data_dir=" + testing::DataDir() +
                                " --styles=105_19 --out=x.smm");
  EXPECT_NE(bad_train.exit_code, 0);
  EXPECT_NE(bad_train.output.find("trial=style"), std::string::npos)
      << bad_train.output;
  // Flags the trainer can check up front fail before any data is read.
  const std::pair<std::string, std::string> train_cases[] = {
      {" --gibbs=2000000000 --out=" + (dir_ / "y.smm").string(),
       "--gibbs = 2000000000; must be in [1, 10000]"},
      {" --init_noise=nan --out=" + (dir_ / "y.smm").string(),
       "--init_noise=nan"},
      {" --drop_rate=2147483647 --out=" + (dir_ / "y.smm").string(),
       "--drop_rate=2147483647"},
      {" --out=/nonexistent/dir/y.smm", "cannot write in '/nonexistent/dir/'"},
      {" --hidden=2000000000 --kind=fcrbm --out=" + (dir_ / "y.smm").string(),
       "num_hidden = 2000000000"},
  };
  for (const auto& [args, expected] : train_cases) {
    Result r = RunCommand(std::string(STYLEMOTION_TRAIN_BINARY) +
                          " --data_dir=" + testing::DataDir() +
                          " --styles=105_19=march,105_17=quickwalk" + args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.output.find(expected), std::string::npos)
        << args << " -> " << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir_ / "y.smm")) << args;
  }
}

bool IsPng(const std::filesystem::path& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return false;
  std::array<unsigned char, 8> head = {};
  const size_t n = std::fread(head.data(), 1, head.size(), f);
  std::fclose(f);
  const std::array<unsigned char, 8> png = {0x89, 'P',  'N',  'G',
                                            '\r', '\n', 0x1a, '\n'};
  return n == head.size() && head == png;
}

TEST_F(ToolsTest, RenderDrawsEachFigureAndNamesBadArguments) {
  const std::string models = testing::SourceDir() + "/models/trained";
  const std::string render = std::string(STYLEMOTION_RENDER_BINARY);
  const std::string hfcrbm = " --hfcrbm=" + models + "/default_hfcrbm.smm";
  const std::string fcrbm = " --fcrbm=" + models + "/default_fcrbm.smm";
  const std::pair<std::string, std::string> figures[] = {
      {"feet.png", " feet" + hfcrbm + " --blend=march,quickwalk --seconds=1"},
      {"strip.png", " strip" + hfcrbm + fcrbm + " --seconds=1"},
      {"served.png", " strip" + hfcrbm + fcrbm + " --seconds=1 --served"},
      {"curves.png", " curves --model=" + models + "/default_fcrbm.smm"},
  };
  for (const auto& [file, args] : figures) {
    Result r = RunCommand(render + args + " --out=" + (dir_ / file).string());
    EXPECT_EQ(r.exit_code, 0) << args << " -> " << r.output;
    EXPECT_TRUE(IsPng(dir_ / file)) << file;
  }
  const std::string out = " --out=" + (dir_ / "bad.png").string();
  const std::pair<std::string, std::string> bad[] = {
      {" feet" + hfcrbm + " --blend=march,tango" + out, "unknown style"},
      {" feet" + hfcrbm + " --blend=march" + out, "names two styles"},
      {" feet --hfcrbm=/nonexistent.smm" + out, "/nonexistent.smm"},
      {" feet" + hfcrbm, "--out is required"},
      {" dance" + hfcrbm + out, "give a command"},
      {" feet" + hfcrbm + " --blend=march,march" + out, "one style twice"},
      {" feet" + hfcrbm + " --seconds=-1" + out, "--seconds=-1"},
      {" strip" + hfcrbm + fcrbm + " --seconds=nan" + out, "--seconds=nan"},
      {" strip --hfcrbm=" + models + "/default_fcrbm.smm --fcrbm=" + models +
           "/default_hfcrbm.smm" + out,
       "pass one of each"},
      {" curves" + out, "no model file given"},
  };
  for (const auto& [args, expected] : bad) {
    Result r = RunCommand(render + args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.output.find(expected), std::string::npos)
        << args << " -> " << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "bad.png"));
}

TEST_F(ToolsTest, InterruptedTrainingLeavesNoModelFile) {
  const std::string model = (dir_ / "interrupted.smm").string();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c",
          ("exec " + TrainCommand(model, 100000) + " >/dev/null 2>&1").c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Let it load data and start epochs, then Ctrl-C it.
  sleep(2);
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  EXPECT_FALSE(std::filesystem::exists(model));
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    ADD_FAILURE() << "left behind: " << entry.path();
  }
}

}  // namespace
}  // namespace stylemotion

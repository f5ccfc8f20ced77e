// Offline generation and the live CLI: `generate` (file and folder) writes the stream's frames,
// `stream` works in a pipe, emits frames before end of input, and errors name the file.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "infer/impl.hpp"  // the umbrella header (includes generate.hpp)
#include "motion/genea.hpp"
#include "motion/skeleton.hpp"
#include "transgesture/error.hpp"
#include "transgesture/transgesture.hpp"
#include "util/npy.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace transgesture;

namespace {

fs::path dir() {
  static const fs::path d = [] {
    fs::path p = transgesture::test::scratch_root("tg_generate");
    fs::create_directories(p);
    return p;
  }();
  return d;
}

// A small random model saved to disk once.
const fs::path& model_path() {
  static const fs::path p = [] {
    ModelConfig c;
    c.hidden = 32;
    ModelBundle m = untrained_model(c, 9);
    m.output_stats.mean.assign(54, 0.02);
    const fs::path f = dir() / "model.safetensors";
    save_model(f, m);
    return f;
  }();
  return p;
}

Audio tone(double seconds, int seed) {
  Audio a;
  a.sample_rate = 16000;
  std::mt19937 rng(seed);
  std::normal_distribution<float> nd(0.f, 0.05f);
  for (size_t i = 0; i < size_t(seconds * 16000); ++i) {
    const double t = i / 16000.0;
    a.samples.push_back(float(0.4 * std::sin(2 * M_PI * (150 + 40 * seed) * t) * std::max(0.0, std::sin(2 * M_PI * 3 * t))) + nd(rng));
  }
  return a;
}

int run_cli(const std::string& args, std::string* err = nullptr) {
  const fs::path e = dir() / "stderr.txt";
  const int rc = std::system((std::string(TG_CLI_PATH) + " " + args + " >/dev/null 2>" + e.string()).c_str());
  if (err) {
    std::ifstream in(e);
    std::stringstream ss;
    ss << in.rdbuf();
    *err = ss.str();
  }
  return rc;
}

// The same generation in the library, from the WAV as written (16-bit).
Generated expected(const fs::path& wav) { return generate(Generator::Load(model_path()), read_audio(wav)); }

}  // namespace

TEST(Generate, CliWritesTheStreamFramesAndRawOutputs) {
  const fs::path wav = dir() / "a.wav", bvh = dir() / "a.bvh", npy = dir() / "a.npy";
  write_wav(wav, tone(2.0, 1));
  ASSERT_EQ(run_cli("generate --model " + model_path().string() + " --audio " + wav.string() + " --out " + bvh.string() +
                    " --raw-out " + npy.string()),
            0);
  const Generated g = expected(wav);
  const Motion m = read_bvh(bvh);
  ASSERT_EQ(m.num_frames, g.motion.num_frames);
  EXPECT_NEAR(m.frame_time, 1.0 / 30, 1e-6);
  ASSERT_EQ(m.values.size(), g.motion.values.size());
  for (size_t i = 0; i < m.values.size(); ++i) ASSERT_NEAR(m.values[i], g.motion.values[i], 1e-6) << i;
  const NpyArray raw = read_npy(npy);
  ASSERT_EQ(raw.shape, (std::vector<size_t>{size_t(g.motion.num_frames), 54}));
  for (size_t i = 0; i < raw.data.size(); ++i) ASSERT_EQ(float(raw.data[i]), g.raw[i]);
  // --no-smoothing changes the curves; the raw output stays the same.
  ASSERT_EQ(run_cli("generate -m " + model_path().string() + " -a " + wav.string() + " -o " + bvh.string() +
                    " --no-smoothing --raw-out " + npy.string()),
            0);
  EXPECT_EQ(read_npy(npy).data, raw.data);
  EXPECT_NE(read_bvh(bvh).values, m.values);
}

TEST(Generate, FolderModeDoesEveryWav) {
  const fs::path in = dir() / "wavs", out = dir() / "bvhs";
  fs::create_directories(in);
  for (int i = 0; i < 3; ++i) write_wav(in / ("clip" + std::to_string(i) + ".wav"), tone(0.7 + 0.3 * i, i));
  std::ofstream(in / "notes.txt") << "not audio";
  std::string err;
  ASSERT_EQ(run_cli("generate -m " + model_path().string() + " -a " + in.string() + " -o " + out.string() + " -j 2", &err), 0) << err;
  int n = 0;
  for (const auto& e : fs::directory_iterator(out)) n += e.path().extension() == ".bvh";
  EXPECT_EQ(n, 3);
  for (int i = 0; i < 3; ++i) {
    const std::string s = "clip" + std::to_string(i);
    const Motion m = read_bvh(out / (s + ".bvh"));
    const Generated g = expected(in / (s + ".wav"));
    ASSERT_EQ(m.num_frames, g.motion.num_frames);
    for (size_t k = 0; k < m.values.size(); ++k) ASSERT_NEAR(m.values[k], g.motion.values[k], 1e-6);
  }
}

TEST(Generate, EmptyOrUnreadableWavIsAnErrorNamingIt) {
  const fs::path empty = dir() / "empty.wav", junk = dir() / "junk.wav";
  std::ofstream(empty).close();
  std::ofstream(junk) << "RIFF this is not a wave file at all";
  for (const fs::path& p : {empty, junk}) {
    std::string err;
    EXPECT_NE(run_cli("generate -m " + model_path().string() + " -a " + p.string() + " -o " + (dir() / "x.bvh").string(), &err), 0);
    EXPECT_NE(err.find(p.filename().string()), std::string::npos) << err;
  }
  EXPECT_FALSE(fs::exists(dir() / "x.bvh"));
  std::string err;
  EXPECT_NE(run_cli("generate -m " + (dir() / "nope.safetensors").string() + " -a " + empty.string() + " -o x.bvh", &err), 0);
  EXPECT_NE(err.find("nope.safetensors"), std::string::npos) << err;
}

// A 30 fps model trained on a 60 fps capture writes 60 fps BVH by default (slerp between the
// model's frames), the model rate with --fps 30 or --fps model; --raw-out stays at 30 fps.
TEST(Generate, BvhIsAtTheCaptureFrameRateUnlessFpsSaysOtherwise) {
  ModelConfig c;
  c.hidden = 32;
  ModelBundle m = untrained_model(c, 9);
  m.source_fps = 60;
  const fs::path model = dir() / "model60.safetensors", wav = dir() / "r.wav", bvh = dir() / "r.bvh",
                 npy = dir() / "r.npy";
  save_model(model, m);
  write_wav(wav, tone(1.5, 2));
  const std::string base = "generate -m " + model.string() + " -a " + wav.string() + " -o " + bvh.string();
  ASSERT_EQ(run_cli(base + " --raw-out " + npy.string()), 0);
  const Generated g = generate(Generator::Load(model), read_audio(wav));
  const Motion m60 = read_bvh(bvh);
  EXPECT_NEAR(m60.frame_time, 1.0 / 60, 1e-9);
  EXPECT_EQ(m60.num_frames, 2 * g.motion.num_frames - 1);
  EXPECT_EQ(read_npy(npy).shape[0], size_t(g.motion.num_frames));
  // Every other 60 fps frame is a model frame; those between differ from both neighbours.
  const size_t nc = size_t(g.motion.skeleton.NumChannels());
  for (int f = 0; f < g.motion.num_frames; ++f)
    for (size_t k = 0; k < nc; ++k) ASSERT_NEAR(m60.Frame(2 * f)[k], g.motion.Frame(f)[k], 1e-5) << f << " " << k;
  auto frame = [&](int f) { return std::vector<double>(m60.Frame(f), m60.Frame(f) + nc); };
  EXPECT_NE(frame(21), frame(20));
  EXPECT_NE(frame(21), frame(22));
  for (const char* fps : {" --fps 30", " --fps model"}) {
    ASSERT_EQ(run_cli(base + fps), 0) << fps;
    const Motion m30 = read_bvh(bvh);
    EXPECT_NEAR(m30.frame_time, 1.0 / 30, 1e-9) << fps;
    ASSERT_EQ(m30.values.size(), g.motion.values.size()) << fps;
    for (size_t i = 0; i < m30.values.size(); ++i) ASSERT_NEAR(m30.values[i], g.motion.values[i], 1e-6) << fps;
  }
  ASSERT_EQ(run_cli(base + " --fps 45"), 0);
  EXPECT_NEAR(read_bvh(bvh).frame_time, 1.0 / 45, 1e-9);
  // Folder mode takes the same option.
  const fs::path in = dir() / "wavs60", out = dir() / "bvhs60";
  fs::create_directories(in);
  fs::copy_file(wav, in / "r.wav", fs::copy_options::overwrite_existing);
  ASSERT_EQ(run_cli("generate -m " + model.string() + " -a " + in.string() + " -o " + out.string()), 0);
  EXPECT_EQ(read_bvh(out / "r.bvh").num_frames, m60.num_frames);
  ASSERT_EQ(run_cli("generate -m " + model.string() + " -a " + in.string() + " -o " + out.string() + " --fps 30"), 0);
  EXPECT_EQ(read_bvh(out / "r.bvh").num_frames, g.motion.num_frames);
  // A bad rate is a usage error on the command line, an Error in the library; nothing written.
  for (const char* bad : {"0", "-30", "nan", "inf", "1001", "abc", "30fps", ""}) {
    std::string err;
    EXPECT_EQ(WEXITSTATUS(run_cli(base + " --fps '" + bad + "'", &err)), 2) << bad << ": " << err;
    EXPECT_NE(err.find("--fps"), std::string::npos) << err;
  }
  const Generator gen = Generator::Load(model);
  EXPECT_DOUBLE_EQ(gen.CaptureFrameRate(), 60);
  EXPECT_DOUBLE_EQ(gen.FrameRate(), 30);
  EXPECT_THROW(generate_file(gen, wav, dir() / "bad.bvh", {}, -1), Error);
  EXPECT_THROW(output_motion(gen, g.motion, 5000), Error);
  EXPECT_FALSE(fs::exists(dir() / "bad.bvh"));
}

namespace {

// Runs `transgesture stream` with pipes; writes pcm[0, half), reads until `want_early` lines
// arrived (or 20 s passed), then writes the rest, closes stdin and reads everything.
struct PipeRun {
  std::vector<std::string> lines;
  size_t early = 0;
  std::string err;
};

PipeRun pipe_stream(const std::string& format, const std::vector<int16_t>& pcm, size_t half, size_t want_early,
                    const std::vector<std::string>& extra = {}) {
  int in[2], out[2];
  EXPECT_EQ(::pipe(in), 0);
  EXPECT_EQ(::pipe(out), 0);
  const fs::path errf = dir() / ("stream_err_" + format + ".txt");
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(in[0], 0);
    ::dup2(out[1], 1);
    ::close(in[1]);
    ::close(out[0]);
    const std::string cli = TG_CLI_PATH, m = model_path().string(), e = errf.string();
    std::freopen(e.c_str(), "w", stderr);
    std::vector<std::string> args{cli, "stream", "--model", m, "--format", format};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(cli.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(in[0]);
  ::close(out[1]);
  ::signal(SIGPIPE, SIG_IGN);
  PipeRun r;
  std::string buf;
  auto read_some = [&](int timeout_ms) {
    pollfd p{out[0], POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return false;
    char tmp[65536];
    const ssize_t n = ::read(out[0], tmp, sizeof tmp);
    if (n <= 0) return false;
    buf.append(tmp, size_t(n));
    for (size_t nl; (nl = buf.find('\n')) != std::string::npos; buf.erase(0, nl + 1)) r.lines.push_back(buf.substr(0, nl));
    return true;
  };
  auto write_all = [&](const int16_t* p, size_t n) {
    const char* c = reinterpret_cast<const char*>(p);
    for (size_t left = n * 2; left;) {
      const ssize_t w = ::write(in[1], c, left);
      if (w <= 0) return;
      c += w, left -= size_t(w);
    }
  };
  write_all(pcm.data(), half);
  for (int i = 0; i < 200 && r.lines.size() < want_early; ++i) read_some(100);
  r.early = r.lines.size();
  write_all(pcm.data() + half, pcm.size() - half);
  ::close(in[1]);
  while (read_some(20000)) {
  }
  ::close(out[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  std::ifstream ef(errf);
  std::stringstream ss;
  ss << ef.rdbuf();
  r.err = ss.str();
  return r;
}

}  // namespace

TEST(Generate, StreamCliInAPipeEmitsFramesBeforeEndOfInput) {
  const fs::path wav = dir() / "s.wav";
  write_wav(wav, tone(3.0, 2));
  const Audio a = read_audio(wav);
  std::vector<int16_t> pcm;
  for (float v : a.samples) pcm.push_back(int16_t(std::lrint(v * 32768.f)));
  const Generated g = expected(wav);
  const Generator gen = Generator::Load(model_path());
  // After half the audio, every frame whose look-ahead is covered must already be out.
  const size_t half = pcm.size() / 2;
  size_t ready = 0;
  while (detail::Access::model(gen).mfcc.FrameCentre(int64_t(ready) + 6) + 200 <= int64_t(half)) ++ready;
  const PipeRun r = pipe_stream("jsonl", pcm, half, ready);
  EXPECT_EQ(r.early, ready);  // exactly those: nothing is held back, nothing is early
  ASSERT_EQ(int(r.lines.size()), g.motion.num_frames);
  for (int k = 0; k < g.motion.num_frames; ++k) {
    const auto j = nlohmann::json::parse(r.lines[k]);
    EXPECT_EQ(j["frame"], k);
    EXPECT_NEAR(j["time"].get<double>(), k / 30.0, 1e-6);
    const auto& rot = j["rotations"];
    ASSERT_EQ(rot.size(), 18u);
    for (int jt : gen.PredictedJoints()) {
      const Joint& joint = gen.GetSkeleton().joints[jt];
      const ChannelLayout l = channel_layout(joint);
      for (int i = 0; i < 3; ++i) ASSERT_NEAR(rot[joint.name][i].get<double>(), g.motion.Frame(k)[l.rot_col[i]], 1e-6);
    }
  }
  EXPECT_NE(r.err.find("latency 212.5 ms"), std::string::npos) << r.err;
}

TEST(Generate, StreamCliBvhFramesAreMotionLines) {
  const fs::path wav = dir() / "b.wav";
  write_wav(wav, tone(1.0, 3));
  const Audio a = read_audio(wav);
  std::vector<int16_t> pcm;
  for (float v : a.samples) pcm.push_back(int16_t(std::lrint(v * 32768.f)));
  const Generated g = expected(wav);
  const PipeRun r = pipe_stream("bvh-frames", pcm, pcm.size(), 0);
  ASSERT_EQ(int(r.lines.size()), g.motion.num_frames);
  const int channels = g.motion.skeleton.NumChannels();
  for (int k = 0; k < g.motion.num_frames; ++k) {
    std::istringstream in(r.lines[k]);
    double v;
    int c = 0;
    for (; in >> v; ++c) ASSERT_NEAR(v, g.motion.Frame(k)[c], 1e-6);
    EXPECT_EQ(c, channels);
  }
}

TEST(Generate, StreamCliOnTwoThreadsPrintsTheSameLines) {
  const fs::path wav = dir() / "t.wav";
  write_wav(wav, tone(1.5, 4));
  std::vector<int16_t> pcm;
  for (float v : read_audio(wav).samples) pcm.push_back(int16_t(std::lrint(v * 32768.f)));
  const PipeRun one = pipe_stream("bvh-frames", pcm, pcm.size() / 3, 0);
  const PipeRun two = pipe_stream("bvh-frames", pcm, pcm.size() / 3, 0, {"--threads", "2"});
  ASSERT_EQ(int(one.lines.size()), expected(wav).motion.num_frames);
  EXPECT_EQ(one.lines, two.lines);
  std::string err;
  const int bad = run_cli("stream --model '" + model_path().string() + "' --threads 3 </dev/null", &err);
  EXPECT_EQ(WEXITSTATUS(bad), 2) << err;
}

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "transgesture/bvh.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"

using namespace transgesture;
namespace fs = std::filesystem;

namespace {
const std::string kData = TG_TEST_DATA;
const std::string kGenea = std::string(TG_SOURCE_DIR) + "/src/motion/genea2022.bvh";  // the embedded skeleton

// Two joints and an end site: root with 6 channels (XYZ pos, ZXY rot), child with 3 (YXZ).
const char* kSmall =
    "HIERARCHY\n"
    "ROOT hip\n"
    "{\n"
    "\tOFFSET 1 2 3\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\tJOINT arm\n"
    "\t{\n"
    "\t\tOFFSET 0 10 0\n"
    "\t\tCHANNELS 3 Yrotation Xrotation Zrotation\n"
    "\t\tEnd Site\n"
    "\t\t{\n"
    "\t\t\tOFFSET 0 5 0\n"
    "\t\t}\n"
    "\t}\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.04\n"
    "0 0 0 0 0 0 10 20 30\n"
    "1.5 -2 3e1 -45 90 180 -0.25 0 1\n";

std::string error_of(const std::string& text) {
  try {
    parse_bvh(text, "t.bvh");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  return s.replace(p, from.size(), to);
}

void expect_same(const Motion& a, const Motion& b, double tol) {
  ASSERT_EQ(a.skeleton.joints.size(), b.skeleton.joints.size());
  for (size_t j = 0; j < a.skeleton.joints.size(); ++j) {
    const Joint &x = a.skeleton.joints[j], &y = b.skeleton.joints[j];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.channels, y.channels);
    EXPECT_EQ(x.end_site, y.end_site);
    EXPECT_EQ(x.first_channel, y.first_channel);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(x.offset[k], y.offset[k], tol);
  }
  EXPECT_DOUBLE_EQ(a.frame_time, b.frame_time);
  ASSERT_EQ(a.num_frames, b.num_frames);
  ASSERT_EQ(a.values.size(), b.values.size());
  for (size_t i = 0; i < a.values.size(); ++i) ASSERT_NEAR(a.values[i], b.values[i], tol) << i;
}
}  // namespace

TEST(Bvh, ParsesSmallFileStructure) {
  const Motion m = parse_bvh(kSmall);
  ASSERT_EQ(m.skeleton.joints.size(), 3u);
  const Joint& hip = m.skeleton.joints[0];
  EXPECT_EQ(hip.name, "hip");
  EXPECT_EQ(hip.parent, -1);
  EXPECT_EQ(hip.offset, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(hip.channels, (std::vector<Channel>{Channel::Xposition, Channel::Yposition, Channel::Zposition,
                                                 Channel::Zrotation, Channel::Xrotation, Channel::Yrotation}));
  const Joint& arm = m.skeleton.joints[1];
  EXPECT_EQ(arm.parent, 0);
  EXPECT_EQ(arm.first_channel, 6);
  EXPECT_EQ(arm.channels, (std::vector<Channel>{Channel::Yrotation, Channel::Xrotation, Channel::Zrotation}));
  const Joint& nub = m.skeleton.joints[2];
  EXPECT_TRUE(nub.end_site);
  EXPECT_EQ(nub.name, "arm_Nub");
  EXPECT_EQ(nub.parent, 1);
  EXPECT_TRUE(nub.channels.empty());
  EXPECT_EQ(nub.offset[1], 5);
  EXPECT_EQ(m.skeleton.NumChannels(), 9);
  EXPECT_EQ(m.num_frames, 2);
  EXPECT_DOUBLE_EQ(m.frame_time, 0.04);
  EXPECT_DOUBLE_EQ(m.FrameRate(), 25);
  EXPECT_EQ(m.Frame(1)[2], 30);
  EXPECT_EQ(m.Frame(1)[6], -0.25);
  EXPECT_EQ(m.Frame(0)[8], 30);
}

TEST(Bvh, CrlfTabsAndSpacesParseTheSame) {
  std::string crlf;
  for (char c : std::string(kSmall)) {
    if (c == '\n') crlf += "\r\n";
    else if (c == '\t') crlf += "  ";
    else crlf += c;
  }
  crlf = replace(crlf, "10 20 30", "10\t 20  30  ");  // mixed separators, trailing blanks
  expect_same(parse_bvh(kSmall), parse_bvh(crlf), 0);
}

TEST(Bvh, RealFilesParse) {
  const Motion g = read_bvh(kGenea);
  int joints = 0, ends = 0;
  for (const Joint& j : g.skeleton.joints) (j.end_site ? ends : joints)++;
  EXPECT_EQ(joints, 83);
  EXPECT_EQ(ends, 27);
  EXPECT_EQ(g.skeleton.joints[0].name, "body_world");
  EXPECT_EQ(g.skeleton.NumChannels(), 83 * 6);
  EXPECT_EQ(g.num_frames, 1);
  EXPECT_NEAR(g.FrameRate(), 30, 1e-3);
  EXPECT_GE(g.skeleton.Find("b_l_wrist"), 0);
  EXPECT_EQ(g.skeleton.Find("b_l_wris"), -1);  // exact names only

  const Motion w = read_bvh(kData + "/walk_120fps.bvh");
  EXPECT_EQ(w.skeleton.joints[0].name, "Hips");
  EXPECT_EQ(w.num_frames, 1064);
  EXPECT_NEAR(w.FrameRate(), 120, 0.01);
  EXPECT_EQ(w.skeleton.joints[1].channels.size(), 3u);
  EXPECT_EQ(w.Frame(0)[0], -6.5115);
}

TEST(Bvh, RoundTripsRealFiles) {
  for (const std::string& name : {kGenea, kData + "/walk_120fps.bvh"}) {
    const Motion a = read_bvh(name);
    const std::string text = format_bvh(a);
    const Motion b = parse_bvh(text);
    expect_same(a, b, 0);  // numbers from a file are written exactly
    EXPECT_EQ(format_bvh(b), text) << "writing is not idempotent for " << name;
  }
}

TEST(Bvh, RoundTripKeepsSixDecimals) {
  Motion m = parse_bvh(kSmall);
  m.values[3] = 1.0 / 3.0;
  m.values[4] = -123.45678943;  // 13 characters: written with 6 decimals
  m.frame_time = 1.0 / 30.0;
  const Motion b = parse_bvh(format_bvh(m));
  EXPECT_NEAR(b.values[3], 1.0 / 3.0, 5e-7);
  EXPECT_NEAR(b.values[4], -123.456789, 1e-9);
  EXPECT_EQ(b.frame_time, 1.0 / 30.0);  // frame time is written exactly
  m.values[5] = 1.234567891e300;
  m.values[6] = -3.5e-9;
  const Motion c = parse_bvh(format_bvh(m));
  EXPECT_EQ(c.values[5], 1.234567891e300);
  EXPECT_EQ(c.values[6], 0);
}

TEST(Bvh, WriterUsesStandardLayout) {
  const std::string t = format_bvh(parse_bvh(kSmall));
  EXPECT_EQ(t.rfind("HIERARCHY\nROOT hip\n{\n\tOFFSET 1 2 3\n\tCHANNELS 6 Xposition", 0), 0u);
  EXPECT_NE(t.find("\tJOINT arm\n\t{\n\t\tOFFSET 0 10 0\n\t\tCHANNELS 3 Yrotation Xrotation Zrotation\n"),
            std::string::npos);
  EXPECT_NE(t.find("\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 5 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: 0.04\n"),
            std::string::npos);
  EXPECT_NE(t.find("\n1.5 -2 30 -45 90 180 -0.25 0 1\n"), std::string::npos);
}

TEST(Bvh, WriteIsAtomicFile) {
  const fs::path p = fs::temp_directory_path() / ("tg_bvh_" + std::to_string(::getpid()) + ".bvh");
  const Motion m = parse_bvh(kSmall);
  write_bvh(p, m);
  expect_same(m, read_bvh(p), 0);
  fs::remove(p);
}

TEST(Bvh, DeepHierarchyAndPositionChannelsOnChildren) {
  std::string h = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n";
  const int depth = 200;
  for (int i = 1; i < depth; ++i)
    h += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\nCHANNELS 6 Yrotation Xposition Zrotation Yposition Xrotation Zposition\n";
  h += "End Site\n{\nOFFSET 0 1 0\n}\n";
  for (int i = 0; i < depth; ++i) h += "}\n";
  h += "MOTION\nFrames: 1\nFrame Time: 0.1\n";
  for (int c = 0; c < 3 + 6 * (depth - 1); ++c) h += std::to_string(c % 7) + " ";
  h += "\n";
  const Motion m = parse_bvh(h);
  EXPECT_EQ(m.skeleton.joints.size(), static_cast<size_t>(depth + 1));
  EXPECT_EQ(m.skeleton.joints[depth - 1].parent, depth - 2);
  EXPECT_EQ(m.skeleton.joints[5].first_channel, 3 + 6 * 4);
  expect_same(m, parse_bvh(format_bvh(m)), 0);
}

TEST(Bvh, ErrorsNameTheLine) {
  const std::string s = kSmall;
  // Channel count mismatch: frame line 19 has 8 values.
  EXPECT_NE(error_of(replace(s, "10 20 30\n", "10 20\n")).find("t.bvh:19: frame has 8 values, expected 9"),
            std::string::npos);
  EXPECT_NE(error_of(replace(s, "10 20 30\n", "10 20 30 40\n")).find("t.bvh:19: frame has more than 9"),
            std::string::npos);
  // Non-numeric value on line 20.
  EXPECT_NE(error_of(replace(s, "-0.25", "abc")).find("t.bvh:20: value 7 is not a finite number: 'abc'"),
            std::string::npos);
  EXPECT_NE(error_of(replace(s, "-0.25", "1.5x")).find("t.bvh:20:"), std::string::npos);
  EXPECT_NE(error_of(replace(s, "-0.25", "nan")).find("t.bvh:20:"), std::string::npos);
  // Zero frames.
  EXPECT_NE(error_of(replace(s, "Frames: 2", "Frames: 0")).find("t.bvh:17:"), std::string::npos);
  // Huge declared count with no data: an error about the end of the file, not bad_alloc.
  const std::string huge = error_of(replace(s, "Frames: 2", "Frames: 99999999"));
  EXPECT_NE(huge.find("t.bvh:"), std::string::npos);
  EXPECT_NE(huge.find("file ends after 2 frames"), std::string::npos);
  // Frames missing at the end.
  EXPECT_NE(error_of(s.substr(0, s.find("1.5 -2"))).find("file ends after 1 frames"), std::string::npos);
  // Bad OFFSET value, line 4.
  EXPECT_NE(error_of(replace(s, "OFFSET 1 2 3", "OFFSET 1 x 3")).find("t.bvh:4:"), std::string::npos);
  // Unknown channel, line 5.
  EXPECT_NE(error_of(replace(s, "Zrotation Xrotation Yrotation", "Zrotation Xrotation Wrotation")).find("t.bvh:5:"),
            std::string::npos);
  // Non-positive frame time, line 18.
  EXPECT_NE(error_of(replace(s, "Frame Time: 0.04", "Frame Time: 0")).find("t.bvh:18:"), std::string::npos);
}

TEST(Bvh, TruncatedAndUnbalancedHierarchies) {
  const std::string s = kSmall;
  const std::string h = s.substr(0, s.find("MOTION"));
  // Cut after whole lines 3, 7 and 13.
  for (int lines : {3, 7, 13}) {
    size_t cut = 0;
    for (int i = 0; i < lines; ++i) cut = h.find('\n', cut) + 1;
    const std::string e = error_of(h.substr(0, cut));
    EXPECT_NE(e.find("t.bvh:"), std::string::npos) << e;
    EXPECT_NE(e.find("unexpected end of file"), std::string::npos) << e;
  }
  // Missing closing brace: MOTION appears where '}' was expected.
  EXPECT_NE(error_of(replace(s, "}\nMOTION", "MOTION")).find("t.bvh:15:"), std::string::npos);
  // Extra closing brace.
  EXPECT_NE(error_of(replace(s, "}\nMOTION", "}\n}\nMOTION")).find("t.bvh:16: unbalanced braces"), std::string::npos);
  EXPECT_NE(error_of("").find("HIERARCHY"), std::string::npos);
  EXPECT_NE(error_of("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 1\nFrame Time: 1\n\n")
                .find("no channels"),
            std::string::npos);
  EXPECT_THROW(read_bvh(kData + "/does_not_exist.bvh"), Error);
}

TEST(BvhCli, InfoPrintsSummary) {
  const fs::path out = fs::temp_directory_path() / ("tg_bvh_info_" + std::to_string(::getpid()) + ".txt");
  const std::string cmd = std::string(TG_CLI_PATH) + " bvh info " + kData + "/walk_120fps.bvh > " + out.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string text = read_file(out);
  for (const char* want : {"root: Hips", "joints: 23 (+7 end sites)", "channels: 72", "frames: 1064", "fps: 120.005",
                           "duration: 8.866 s"})
    EXPECT_NE(text.find(want), std::string::npos) << want << "\n" << text;
  const std::string bad = std::string(TG_CLI_PATH) + " bvh info " + kData + "/missing.bvh 2>/dev/null";
  EXPECT_NE(std::system(bad.c_str()), 0);
  fs::remove(out);
}

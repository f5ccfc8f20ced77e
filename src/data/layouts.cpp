// Layout detection, pairing by stem and the split of beat/zeggs/flat datasets (layouts.hpp).
#include "data/layouts.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <tuple>

#include "transgesture/error.hpp"
#include "util/fileio.hpp"

namespace transgesture {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

struct Found {
  fs::path path;
  std::string group;  // top folder under the root ("" for files in the root)
};

// Every .wav and .bvh under `root` by stem; a stem found twice is reported and its later
// copies (in path order) ignored.
struct Files {
  std::map<std::string, Found> wav, bvh;
  int in_root = 0;
};

Files collect(const fs::path& root, std::vector<std::string>& problems) {
  std::vector<fs::path> paths;
  // Speaker folders are often symlinks; the depth limit keeps a symlink loop finite.
  constexpr auto opts = fs::directory_options::skip_permission_denied | fs::directory_options::follow_directory_symlink;
  for (auto it = fs::recursive_directory_iterator(root, opts); it != fs::recursive_directory_iterator(); ++it) {
    if (it.depth() >= 8) it.disable_recursion_pending();
    const std::string ext = lower(it->path().extension().string());
    if (it->is_regular_file() && (ext == ".wav" || ext == ".bvh")) paths.push_back(it->path());
  }
  std::sort(paths.begin(), paths.end());
  Files f;
  for (const fs::path& p : paths) {
    const fs::path rel = p.lexically_relative(root);  // not fs::relative: it resolves symlinked folders
    const std::string group = rel.has_parent_path() ? rel.begin()->string() : "";
    if (group.empty()) ++f.in_root;
    auto& by_stem = lower(p.extension().string()) == ".wav" ? f.wav : f.bvh;
    const auto [it, fresh] = by_stem.emplace(p.stem().string(), Found{p, group});
    if (!fresh) problems.push_back(p.string() + ": same name as " + it->second.path.string() + "; ignored");
  }
  return f;
}

bool starts_with(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }

// ZEGGS takes are named <digits>_<Style>_..., e.g. 001_Neutral_0_x_1_0.
std::string zeggs_style(const std::string& stem) {
  size_t i = 0;
  while (i < stem.size() && std::isdigit(static_cast<unsigned char>(stem[i]))) ++i;
  if (i == 0 || i >= stem.size() || stem[i] != '_') return "";
  const size_t e = stem.find('_', i + 1);
  const std::string style = stem.substr(i + 1, e == std::string::npos ? std::string::npos : e - i - 1);
  return !style.empty() && std::all_of(style.begin(), style.end(), [](unsigned char c) { return std::isalpha(c); })
             ? style : "";
}

// Picks the layout from what the folder holds, and says why.
std::string detect(const fs::path& dir, const Files& f, std::string* why) {
  if (f.wav.empty() && f.bvh.empty()) fail(dir.string(), "holds no .wav or .bvh files (and no trn/ folder of the GENEA layout)");
  int zeggs = 0, beat = 0;
  std::set<std::string> speakers;
  for (const auto& [stem, b] : f.bvh) {
    zeggs += !zeggs_style(stem).empty();
    if (!b.group.empty() && starts_with(stem, b.group + "_")) { ++beat; speakers.insert(b.group); }
  }
  const int n = static_cast<int>(f.bvh.size());
  if (f.in_root > 0 && n > 0 && 2 * zeggs > n) {
    *why = "detected zeggs: " + std::to_string(n) + " BVH takes named NNN_Style_...";
    return "zeggs";
  }
  if (f.in_root == 0 && n > 0 && 2 * beat > n) {
    *why = "detected beat: " + std::to_string(speakers.size()) + " speaker folder(s) of <speaker>_*.bvh takes";
    return "beat";
  }
  *why = "detected flat: " + std::to_string(f.wav.size()) + " WAV and " + std::to_string(n) + " BVH files paired by name";
  return "flat";
}

std::string group_of(const std::string& layout, const std::string& stem, const Found& f) {
  if (layout == "beat") return f.group;
  if (layout == "zeggs") return zeggs_style(stem);
  return "";
}

std::string set_name(std::string s) {
  s = lower(s);
  if (s == "trn" || s == "train" || s == "training") return "trn";
  if (s == "val" || s == "valid" || s == "validation" || s == "dev") return "val";
  if (s == "tst" || s == "test") return "tst";
  return "";
}

std::string trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r\"");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\"") - b + 1);
}

// stem -> set from "stem,set" lines; a first line "stem,set" (or name,split) is a header.
std::map<std::string, std::string> read_split_file(const fs::path& path) {
  std::string text = read_file(path);
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // a UTF-8 byte order mark (spreadsheet exports)
  std::istringstream in(text);
  std::map<std::string, std::string> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::string where = path.string() + ":" + std::to_string(n);
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    const size_t comma = line.find(',');
    if (comma == std::string::npos || line.find(',', comma + 1) != std::string::npos)
      fail(where, "expected 'stem,set', got '" + trim(line) + "'");
    const std::string stem = trim(line.substr(0, comma)), set = trim(line.substr(comma + 1));
    if (out.empty() && n == 1 && (lower(set) == "set" || lower(set) == "split")) continue;
    if (stem.empty()) fail(where, "empty stem");
    const std::string s = set_name(set);
    if (s.empty()) fail(where, "set '" + set + "' is not trn, val or tst (or train, validation, test)");
    if (!out.emplace(stem, s).second) fail(where, "take '" + stem + "' listed twice");
  }
  if (out.empty()) fail(path.string(), "lists no take");
  return out;
}

struct Pending {
  std::string stem, group;
  DatasetTake take;
};

void split_by_file(const fs::path& file, std::vector<Pending>& takes, LayoutScan& scan) {
  std::map<std::string, std::string> sets = read_split_file(file);
  std::vector<Pending> kept;
  for (Pending& p : takes) {
    auto it = sets.find(p.stem);
    if (it == sets.end()) {
      scan.layout.problems.push_back(p.stem + ": not in " + file.string() + "; take left out");
      continue;
    }
    p.take.split = it->second;
    if (p.take.split == "tst") p.take.bvh.clear();  // test takes are audio only, as in GENEA
    sets.erase(it);
    kept.push_back(std::move(p));
  }
  for (const auto& [stem, set] : sets)
    scan.layout.problems.push_back(file.string() + ": take '" + stem + "' has no WAV and BVH pair in the data");
  takes = std::move(kept);
  scan.split = {{"method", "split-file"}, {"file", fs::absolute(file).string()}};
}

// Seeded shuffle of each group, groups interleaved, the first round(F·n) takes to val: the
// validation takes spread over speakers/styles.
void split_by_fraction(double fraction, uint64_t seed, std::vector<Pending>& takes, LayoutScan& scan) {
  if (!(fraction >= 0 && fraction < 1)) fail("prepare.val_fraction", "must be in [0, 1), got " + std::to_string(fraction));
  std::map<std::string, std::vector<size_t>> groups;
  for (size_t i = 0; i < takes.size(); ++i) groups[takes[i].group].push_back(i);
  std::mt19937_64 rng(seed);
  for (auto& [name, g] : groups)
    for (size_t i = g.size(); i > 1; --i) std::swap(g[i - 1], g[rng() % i]);  // Fisher-Yates, portable
  std::vector<size_t> order;
  for (size_t round = 0; order.size() < takes.size(); ++round)
    for (auto& [name, g] : groups)
      if (round < g.size()) order.push_back(g[round]);
  const size_t n = takes.size();
  size_t n_val = static_cast<size_t>(std::lround(fraction * n));
  if (fraction > 0 && n_val == 0 && n >= 2) n_val = 1;
  n_val = std::min(n_val, n - 1);
  for (size_t k = 0; k < n; ++k) takes[order[k]].take.split = k < n_val ? "val" : "trn";
  scan.split = {{"method", "val-fraction"}, {"val_fraction", fraction}, {"seed", seed}, {"val_takes", n_val}};
}

void scan_pairs(const fs::path& dir, const LayoutOptions& opt, const Files& files, LayoutScan& scan) {
  std::vector<Pending> takes;
  for (const auto& [stem, w] : files.wav) {
    auto b = files.bvh.find(stem);
    if (b == files.bvh.end()) scan.layout.problems.push_back(w.path.string() + ": no BVH named " + stem + ".bvh; take left out");
    else takes.push_back({stem, group_of(scan.name, stem, b->second), DatasetTake{"trn", stem, w.path, b->second.path}});
  }
  for (const auto& [stem, b] : files.bvh)
    if (!files.wav.count(stem)) scan.layout.problems.push_back(b.path.string() + ": no WAV named " + stem + ".wav; take left out");
  if (takes.empty()) fail(dir.string(), "no take with both a WAV and a BVH file of the same name");
  if (!opt.split_file.empty()) split_by_file(opt.split_file, takes, scan);
  else split_by_fraction(opt.val_fraction.value_or(0.1), opt.seed, takes, scan);
  for (Pending& p : takes) scan.layout.takes.push_back(std::move(p.take));
  std::sort(scan.layout.takes.begin(), scan.layout.takes.end(), [](const DatasetTake& a, const DatasetTake& b) {
    return std::tie(a.split, a.name) < std::tie(b.split, b.name);
  });
  if (std::none_of(scan.layout.takes.begin(), scan.layout.takes.end(), [](const DatasetTake& t) { return t.split == "trn"; }))
    fail(dir.string(), "the split leaves no training take");
}

}  // namespace

LayoutScan scan_layout(const fs::path& dir, const LayoutOptions& opt) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail(dir.string(), "dataset folder does not exist");
  static const std::vector<std::string> known = {"genea", "beat", "zeggs", "flat"};
  if (!opt.layout.empty() && std::find(known.begin(), known.end(), opt.layout) == known.end())
    fail("prepare.layout", "'" + opt.layout + "' is not genea, beat, zeggs or flat");
  LayoutScan scan;
  const bool genea = opt.layout == "genea" || (opt.layout.empty() && fs::is_directory(dir / "trn", ec));
  if (genea) {
    if (!opt.split_file.empty() || opt.val_fraction)
      fail("prepare", "the genea layout has its own split (trn/, val/, tst/); --split-file and --val-fraction "
                      "apply to the beat, zeggs and flat layouts");
    scan.name = "genea";
    scan.detection = opt.layout.empty() ? "detected genea: " + (dir / "trn").string() + " exists" : "layout genea (given)";
    scan.layout = scan_dataset(dir);
    scan.split = {{"method", "folders"}};
    return scan;
  }
  const Files files = collect(dir, scan.layout.problems);
  scan.layout.root = dir;
  if (opt.layout.empty()) {
    scan.name = detect(dir, files, &scan.detection);
  } else {
    scan.name = opt.layout;
    scan.detection = "layout " + opt.layout + " (given)";
  }
  scan_pairs(dir, opt, files, scan);
  return scan;
}

std::string split_csv(const DatasetLayout& layout) {
  std::string out = "stem,set\n";
  for (const DatasetTake& t : layout.takes) out += t.name + "," + t.split + "\n";
  return out;
}

std::string skeleton_difference(const Skeleton& take, const Skeleton& first) {
  const size_t n = std::min(take.joints.size(), first.joints.size());
  auto parent = [](const Skeleton& s, const Joint& j) { return j.parent < 0 ? std::string("(root)") : s.joints[j.parent].name; };
  auto channels = [](const Joint& j) {
    std::string s;
    for (Channel c : j.channels) s += (s.empty() ? "" : " ") + std::string(channel_name(c));
    return s.empty() ? std::string("none") : s;
  };
  for (size_t i = 0; i < n; ++i) {
    const Joint &a = take.joints[i], &b = first.joints[i];
    const std::string at = "joint " + std::to_string(i) + " ";
    if (a.name != b.name) return at + "is '" + a.name + "', the first take has '" + b.name + "'";
    if (parent(take, a) != parent(first, b))
      return at + "'" + a.name + "' has parent '" + parent(take, a) + "', in the first take '" + parent(first, b) + "'";
    if (a.channels != b.channels)
      return at + "'" + a.name + "' has channels " + channels(a) + ", in the first take " + channels(b);
  }
  if (take.joints.size() > n) return "joint '" + take.joints[n].name + "' is not in the first take";
  if (first.joints.size() > n) return "joint '" + first.joints[n].name + "' of the first take is missing";
  return "";
}

}  // namespace transgesture

// Motion features and their inverse. See motion_features.hpp for the conventions.
#include "motion/motion_features.hpp"

#include <cmath>

#include "transgesture/error.hpp"

namespace transgesture {

namespace {

Eigen::Vector3d euler_at(const ChannelLayout& l, const double* frame) {
  return Eigen::Vector3d(frame[l.rot_col[0]], frame[l.rot_col[1]], frame[l.rot_col[2]]);
}

// The angle + 360k closest to `ref`.
double unwrap_degrees(double angle, double ref) { return angle - 360.0 * std::round((angle - ref) / 360.0); }

void interpolate_frame(const Skeleton& sk, const std::vector<ChannelLayout>& layouts, const double* a,
                       const double* b, double w, double* out) {
  const int n = sk.NumChannels();
  for (int c = 0; c < n; ++c) out[c] = a[c] + w * (b[c] - a[c]);  // positions and partial rotations
  for (size_t j = 0; j < sk.joints.size(); ++j) {
    const ChannelLayout& l = layouts[j];
    if (l.num_rot != 3) continue;
    const Eigen::Quaterniond qa(euler_to_matrix(euler_at(l, a), l.order));
    const Eigen::Quaterniond qb(euler_to_matrix(euler_at(l, b), l.order));
    const Eigen::Vector3d e = matrix_to_euler(qa.slerp(w, qb).toRotationMatrix(), l.order);
    for (int i = 0; i < 3; ++i) out[l.rot_col[i]] = unwrap_degrees(e[i], a[l.rot_col[i]]);
  }
}

}  // namespace

FrameMatrix motion_expmaps(const Motion& motion, const std::vector<int>& joints) {
  const int nj = static_cast<int>(joints.size());
  std::vector<ChannelLayout> layouts;
  for (int j : joints) layouts.push_back(channel_layout(motion.skeleton.joints.at(j)));
  FrameMatrix out(motion.num_frames, 3 * nj);
  for (int f = 0; f < motion.num_frames; ++f)
    for (int k = 0; k < nj; ++k)
      out.block<1, 3>(f, 3 * k) = matrix_to_expmap(local_rotation(layouts[k], motion.Frame(f))).transpose();
  for (int k = 0; k < nj; ++k) fix_expmap_continuity(out.data() + 3 * k, motion.num_frames, 3 * nj);
  return out;
}

Motion resample_motion(const Motion& motion, double target_fps) {
  if (!(target_fps > 0) || !std::isfinite(target_fps))
    fail("resample", "target fps must be positive, got " + std::to_string(target_fps));
  Motion out;
  out.skeleton = motion.skeleton;
  const int n = motion.skeleton.NumChannels();
  const double ratio = motion.FrameRate() / target_fps;
  const double k = std::round(ratio);
  if (k >= 1 && std::fabs(ratio - k) <= 1e-3 * k) {
    const int step = static_cast<int>(k);
    out.frame_time = motion.frame_time * step;
    out.num_frames = (motion.num_frames - 1) / step + 1;
    out.values.resize(static_cast<size_t>(out.num_frames) * n);
    for (int f = 0; f < out.num_frames; ++f) std::copy_n(motion.Frame(f * step), n, out.Frame(f));
    return out;
  }
  std::vector<ChannelLayout> layouts;
  for (const Joint& j : motion.skeleton.joints) layouts.push_back(channel_layout(j));
  out.frame_time = 1.0 / target_fps;
  const double last = motion.num_frames - 1;  // in source frames
  out.num_frames = static_cast<int>(std::floor(last / ratio + 1e-9)) + 1;
  out.values.resize(static_cast<size_t>(out.num_frames) * n);
  for (int f = 0; f < out.num_frames; ++f) {
    const double u = std::min(f * ratio, last);
    const int i0 = static_cast<int>(std::floor(u));
    const int i1 = std::min(i0 + 1, motion.num_frames - 1);
    interpolate_frame(motion.skeleton, layouts, motion.Frame(i0), motion.Frame(i1), u - i0, out.Frame(f));
  }
  return out;
}

void NormStats::Validate() const {
  if (mean.size() != scale.size())
    fail("norm stats", "'mean' has " + std::to_string(mean.size()) + " values but 'scale' has " +
                std::to_string(scale.size()));
  for (size_t d = 0; d < mean.size(); ++d) {
    if (!std::isfinite(mean[d])) fail("norm stats", "'mean'[" + std::to_string(d) + "] is not finite");
    if (!(scale[d] > 0) || !std::isfinite(scale[d]))
      fail("norm stats", "'scale'[" + std::to_string(d) + "] must be positive and finite");
  }
}

FrameMatrix NormStats::normalize(const FrameMatrix& y) const {
  if (static_cast<size_t>(y.cols()) != dims())
    fail("normalize", "data has " + std::to_string(y.cols()) + " dims, stats have " + std::to_string(dims()));
  FrameMatrix z(y.rows(), y.cols());
  for (Eigen::Index r = 0; r < y.rows(); ++r)
    for (Eigen::Index c = 0; c < y.cols(); ++c) z(r, c) = (y(r, c) - mean[c]) / scale[c];
  return z;
}

FrameMatrix NormStats::denormalize(const FrameMatrix& z) const {
  if (static_cast<size_t>(z.cols()) != dims())
    fail("denormalize", "data has " + std::to_string(z.cols()) + " dims, stats have " + std::to_string(dims()));
  FrameMatrix y(z.rows(), z.cols());
  for (Eigen::Index r = 0; r < z.rows(); ++r)
    for (Eigen::Index c = 0; c < z.cols(); ++c) y(r, c) = z(r, c) * scale[c] + mean[c];
  return y;
}

nlohmann::json NormStats::to_json() const { return {{"mean", mean}, {"scale", scale}}; }

NormStats NormStats::from_json(const nlohmann::json& j, const std::string& where) {
  NormStats s;
  for (const char* field : {"mean", "scale"}) {
    if (!j.is_object() || !j.contains(field) || !j[field].is_array())
      fail(where, std::string("field '") + field + "' must be an array of numbers");
    auto& v = std::string(field) == "mean" ? s.mean : s.scale;
    for (const auto& x : j[field]) {
      if (!x.is_number()) fail(where, std::string("field '") + field + "' holds a non-number");
      v.push_back(x.get<double>());
    }
  }
  try {
    s.Validate();
  } catch (const Error& e) {
    fail(where, e.what());
  }
  return s;
}

NormStats fit_norm_stats(const std::vector<FrameMatrix>& data) {
  if (data.empty()) fail("fit_norm_stats", "no training data");
  const Eigen::Index d = data[0].cols();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(d);
  double rows = 0;
  for (const FrameMatrix& m : data) {
    if (m.cols() != d) fail("fit_norm_stats", "matrices have different numbers of columns");
    sum += m.colwise().sum().transpose();
    rows += static_cast<double>(m.rows());
  }
  if (rows == 0) fail("fit_norm_stats", "training data has no frames");
  NormStats s;
  s.mean.resize(d);
  s.scale.assign(d, 0.0);
  for (Eigen::Index c = 0; c < d; ++c) s.mean[c] = sum[c] / rows;
  for (const FrameMatrix& m : data)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      for (Eigen::Index c = 0; c < d; ++c) s.scale[c] = std::max(s.scale[c], std::fabs(m(r, c) - s.mean[c]));
  // A (near-)constant dimension gets a tiny scale, not 1: the network's small errors on it
  // would otherwise come back as visible motion of a joint that never moves in training.
  for (double& v : s.scale) v = std::max(v, kMinNormScale);
  return s;
}

std::vector<double> template_frame(const Motion& motion, TemplatePose pose) {
  const int n = motion.skeleton.NumChannels();
  if (motion.num_frames < 1) fail("template_frame", "motion has no frames");
  if (pose == TemplatePose::RestFrame) return std::vector<double>(motion.Frame(0), motion.Frame(0) + n);
  std::vector<double> mean(n, 0.0);
  for (int f = 0; f < motion.num_frames; ++f)
    for (int c = 0; c < n; ++c) mean[c] += motion.Frame(f)[c];
  for (double& v : mean) v /= motion.num_frames;
  return mean;
}

Motion motion_from_expmaps(const Skeleton& skeleton, const std::vector<double>& template_values,
                           const std::vector<int>& joints, const FrameMatrix& expmaps, double frame_time) {
  const int n = skeleton.NumChannels();
  if (static_cast<int>(template_values.size()) != n)
    fail("motion_from_expmaps", "template has " + std::to_string(template_values.size()) +
                " values, skeleton has " + std::to_string(n) + " channels");
  if (expmaps.cols() != 3 * static_cast<Eigen::Index>(joints.size()))
    fail("motion_from_expmaps", std::to_string(expmaps.cols()) + " columns, expected 3 x " +
                std::to_string(joints.size()) + " joints");
  if (expmaps.rows() < 1) fail("motion_from_expmaps", "no frames");
  std::vector<ChannelLayout> layouts;
  for (int j : joints) {
    layouts.push_back(channel_layout(skeleton.joints.at(j)));
    if (layouts.back().num_rot != 3)
      fail("motion_from_expmaps", "joint '" + skeleton.joints[j].name + "' needs 3 rotation channels");
  }
  Motion m;
  m.skeleton = skeleton;
  m.frame_time = frame_time;
  m.num_frames = static_cast<int>(expmaps.rows());
  m.values.resize(static_cast<size_t>(m.num_frames) * n);
  for (int f = 0; f < m.num_frames; ++f) {
    double* out = m.Frame(f);
    const double* prev = f ? m.Frame(f - 1) : template_values.data();
    std::copy(template_values.begin(), template_values.end(), out);
    for (size_t k = 0; k < joints.size(); ++k) {
      const ChannelLayout& l = layouts[k];
      const Eigen::Vector3d r = expmaps.block<1, 3>(f, 3 * k).transpose();
      const Eigen::Vector3d e = matrix_to_euler(expmap_to_matrix(r), l.order);
      for (int i = 0; i < 3; ++i) out[l.rot_col[i]] = unwrap_degrees(e[i], prev[l.rot_col[i]]);
    }
  }
  return m;
}

}  // namespace transgesture

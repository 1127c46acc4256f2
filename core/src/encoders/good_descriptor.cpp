#include "orthonet/core/encoders/good_descriptor.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace orthonet {
namespace {

// View list in the author's natural order; index into it throughout.
enum : int { kYoZ = 0, kXoZ = 1, kXoY = 2 };
constexpr const char* kViewNames[3] = {"YoZ", "XoZ", "XoY"};

// The author's sign of one axis from point counts: -1 only when the negative side wins by a margin.
int AuthorSign(const std::vector<Eigen::Vector3f>& q, int axis, float t) {
  long pos = 0, neg = 0;
  for (const auto& p : q) {
    if (p(axis) > t) ++pos;
    if (p(axis) < -t) ++neg;
  }
  const long margin = std::max<long>(1, static_cast<long>(q.size()) / 10);
  return (neg - pos >= margin) ? -1 : 1;
}

// orthonet's per-axis sign: the side holding more points is positive; a tie falls back to the
// third moment. Flipping the axis flips both, so the result does not depend on the solver.
int MajoritySign(const std::vector<Eigen::Vector3f>& q, int axis, float t) {
  long pos = 0, neg = 0;
  double m3 = 0;
  for (const auto& p : q) {
    if (p(axis) > t) ++pos;
    if (p(axis) < -t) ++neg;
    m3 += static_cast<double>(p(axis)) * p(axis) * p(axis);
  }
  if (neg != pos) return neg > pos ? -1 : 1;
  return m3 < 0 ? -1 : 1;
}

double Entropy(const std::vector<float>& h) {
  double e = 0;
  for (float v : h) {
    if (v > 0) e -= v * std::log2(static_cast<double>(v));
  }
  return e;
}

// The PR's ordering statistic: sum over bins of ((k + 1) - mean bin value)^2 * h_k.
double AuthorVariance(const std::vector<float>& h) {
  double mean = 0;
  for (float v : h) mean += v;
  mean /= static_cast<double>(h.size());
  double var = 0;
  for (std::size_t k = 0; k < h.size(); ++k) {
    const double d = static_cast<double>(k + 1) - mean;
    var += d * d * h[k];
  }
  return var;
}

}  // namespace

GoodResult ComputeGood(const PointCloud& cloud, const GoodOptions& o) {
  const std::size_t n_points = cloud.size();
  const int n = o.bins;

  // 1-2. Centroid and normalised covariance in float32, accumulated in point order (as PCL does).
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (const auto& p : cloud.points) c += p;
  c /= static_cast<float>(n_points);
  Eigen::Matrix3f cov = Eigen::Matrix3f::Zero();
  for (const auto& p : cloud.points) {
    const Eigen::Vector3f d = p - c;
    cov(1, 1) += d.y() * d.y();
    cov(1, 2) += d.y() * d.z();
    cov(2, 2) += d.z() * d.z();
    cov(0, 0) += d.x() * d.x();
    cov(0, 1) += d.y() * d.x();
    cov(0, 2) += d.z() * d.x();
  }
  cov(1, 0) = cov(0, 1);
  cov(2, 0) = cov(0, 2);
  cov(2, 1) = cov(1, 2);
  cov /= static_cast<float>(n_points);

  // 3-4. GOOD's frame: X = e0 x e1, Y = e1, Z = X x Y (rows of R).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> solver(cov);
  const Eigen::Vector3f e0 = solver.eigenvectors().col(0);
  const Eigen::Vector3f e1 = solver.eigenvectors().col(1);
  Eigen::Matrix3f r;
  r.row(0) = e0.cross(e1);
  r.row(1) = e1;
  r.row(2) = Eigen::Vector3f(r.row(0)).cross(Eigen::Vector3f(r.row(1)));

  auto to_local = [&](const Eigen::Matrix3f& rot) {
    const Eigen::Vector3f t = -1.0f * (rot * c);
    std::vector<Eigen::Vector3f> q;
    q.reserve(n_points);
    for (const auto& p : cloud.points) q.push_back(rot * p + t);
    return q;
  };
  std::vector<Eigen::Vector3f> q = to_local(r);

  int s = 1;
  if (o.sign_rule == GoodSignRule::kAuthor) {
    s = AuthorSign(q, 0, o.sign_threshold) * AuthorSign(q, 1, o.sign_threshold);
  } else {
    const int sx = MajoritySign(q, 0, o.sign_threshold);
    const int sy = MajoritySign(q, 1, o.sign_threshold);
    if (sx < 0 || sy < 0) {
      r.row(0) *= static_cast<float>(sx);
      r.row(1) *= static_cast<float>(sy);
      r.row(2) = Eigen::Vector3f(r.row(0)).cross(Eigen::Vector3f(r.row(1)));
      q = to_local(r);
    }
  }

  GoodResult result;
  result.transform.setIdentity();
  result.transform.block<3, 3>(0, 0) = r;
  result.transform.block<3, 1>(0, 3) = -1.0f * (r * c);

  // 5. Bounding box in the local frame.
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const auto& p : q) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  result.bbox_dimensions = hi - lo;
  result.bbox_center = r.transpose() * (0.5f * (lo + hi)) + c;

  // 6-9. Grid centred on the centroid; three histograms.
  const float side = result.bbox_dimensions.maxCoeff() + o.margin;
  const float half = side / 2.0f;
  const float width = side / static_cast<float>(n);
  const float sf = static_cast<float>(s);
  std::array<std::vector<float>, 3> views;
  std::array<long, 3> kept{0, 0, 0};
  for (auto& v : views) v.assign(static_cast<std::size_t>(n * n), 0.0f);
  auto add = [&](int view, float a, float b) {
    const float fa = a / width, fb = b / width;
    // Truncation toward zero, as the author's code: (-1, 0) still lands in bin 0.
    if (!(fa > -1.0f && fa < static_cast<float>(n) && fb > -1.0f && fb < static_cast<float>(n))) {
      return;
    }
    const int ia = static_cast<int>(fa), ib = static_cast<int>(fb);
    views[view][static_cast<std::size_t>(n * ia + ib)] += 1.0f;
    ++kept[view];
  };
  for (const auto& p : q) {
    add(kYoZ, sf * p.y() + half, sf * p.z() + half);
    add(kXoZ, p.x() + half, sf * p.z() + half);
    add(kXoY, p.x() + half, sf * p.y() + half);
  }
  // 10. Per-view normalisation (a view that keeps no point stays all zero).
  for (int v = 0; v < 3; ++v) {
    if (kept[v] == 0) continue;
    const float inv = 1.0f / static_cast<float>(kept[v]);
    for (float& b : views[v]) b *= inv;
  }

  // 11-12. Order: highest entropy first (ties: natural order), then the other two by variance.
  int first = 0;
  double best = Entropy(views[0]);
  for (int v = 1; v < 3; ++v) {
    const double e = Entropy(views[v]);
    if (e > best) {
      best = e;
      first = v;
    }
  }
  std::array<int, 2> rest{};
  for (int v = 0, k = 0; v < 3; ++v) {
    if (v != first) rest[k++] = v;
  }
  if (AuthorVariance(views[rest[0]]) > AuthorVariance(views[rest[1]])) std::swap(rest[0], rest[1]);
  const std::array<int, 3> order{first, rest[0], rest[1]};

  // 13. Concatenate.
  result.descriptor.reserve(static_cast<std::size_t>(3 * n * n));
  for (int k = 0; k < 3; ++k) {
    result.view_order[k] = kViewNames[order[k]];
    const auto& v = views[order[k]];
    result.descriptor.insert(result.descriptor.end(), v.begin(), v.end());
  }
  return result;
}

GoodEncoder::GoodEncoder(GoodOptions options) : options_(options) {}

std::string GoodEncoder::fingerprint() const {
  std::ostringstream os;
  os << "good/v1/bins=" << options_.bins << "/threshold=" << options_.sign_threshold
     << "/margin=" << options_.margin
     << "/sign=" << (options_.sign_rule == GoodSignRule::kAuthor ? "author" : "per-axis");
  return os.str();
}

std::size_t GoodEncoder::dimension() const {
  return static_cast<std::size_t>(3 * options_.bins * options_.bins);
}

StatusOr<Descriptor> GoodEncoder::Encode(const PreparedObject& object) const {
  if (object.cloud.empty()) return InvalidArgument("GOOD needs at least one point");
  GoodResult r = ComputeGood(object.cloud, options_);
  for (float v : r.descriptor) {
    if (!std::isfinite(v)) return Internal("GOOD produced a non-finite value");
  }
  return std::move(r.descriptor);
}

Status GoodOptions::Validate() const {
  if (bins < 1 || bins > 64) return InvalidArgument("good_bins must be between 1 and 64");
  if (!(std::isfinite(sign_threshold) && sign_threshold >= 0)) {
    return InvalidArgument("good_threshold must be a number >= 0 (cloud units)");
  }
  if (!(std::isfinite(margin) && margin >= 0)) {
    return InvalidArgument("good_margin must be a number >= 0 (cloud units)");
  }
  return Status::Ok();
}

}  // namespace orthonet

#include "orthonet/core/geometry/reference_frame.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <sstream>

namespace orthonet {
namespace {

// Correlations weaker than this are treated as "no direction": the sign then comes from the third
// moment (skewness) along the axis, which is also independent of the solver's sign choice.
constexpr double kMinCorrelation = 0.02;

double Pearson(const std::vector<Eigen::Vector3d>& q, int a, int b) {
  const double n = static_cast<double>(q.size());
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  for (const auto& p : q) {
    sa += p(a);
    sb += p(b);
    saa += p(a) * p(a);
    sbb += p(b) * p(b);
    sab += p(a) * p(b);
  }
  const double va = saa - sa * sa / n, vb = sbb - sb * sb / n;
  if (va <= 0 || vb <= 0) return 0;
  return (sab - sa * sb / n) / std::sqrt(va * vb);
}

double ThirdMoment(const std::vector<Eigen::Vector3d>& q, int a) {
  double m = 0;
  for (const auto& p : q) m += p(a) * p(a) * p(a);
  return m;
}

double SignOf(double primary, double fallback) {
  if (std::abs(primary) >= kMinCorrelation) return primary < 0 ? -1.0 : 1.0;
  return fallback < 0 ? -1.0 : 1.0;
}

// The points around their centroid, which goes to `origin`.
std::vector<Eigen::Vector3d> Centred(const PointCloud& cloud, Eigen::Vector3d& origin) {
  origin = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) origin += p.cast<double>();
  origin /= static_cast<double>(cloud.size());
  std::vector<Eigen::Vector3d> centred;
  centred.reserve(cloud.size());
  for (const auto& p : cloud.points) centred.push_back(p.cast<double>() - origin);
  return centred;
}

// The tight box of the centred points in the frame's axes.
void SetBox(const std::vector<Eigen::Vector3d>& centred, ReferenceFrame& frame) {
  frame.box_min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  frame.box_max = -frame.box_min;
  const Eigen::Matrix3d rt = frame.axes.transpose();
  for (const auto& d : centred) {
    const Eigen::Vector3d q = rt * d;
    frame.box_min = frame.box_min.cwiseMin(q);
    frame.box_max = frame.box_max.cwiseMax(q);
  }
}

}  // namespace

// Why the signs come out this way. With solver signs a, b in {-1, +1} the provisional axes are
// (a v1, b v2, ab v1 x v2), so the provisional coordinates of a point are (a x, b y, ab z) in terms
// of a fixed canonical frame. The XoZ correlation r_x = corr(a x, ab z) = b corr(x, z) flips with b
// and the YoZ correlation r_y = a corr(y, z) flips with a. Setting Y's sign to sign(r_x) and X's
// sign to sign(r_y) therefore cancels a and b: X = sign(corr(y, z)) v1, Y = sign(corr(x, z)) v2.
// This is the paper's Pearson-correlation rule (s = r_x r_y is exactly the sign X and Y change by
// together) written so that each axis gets its own sign.
Eigen::Matrix3d DisambiguateAxes(const std::vector<Eigen::Vector3d>& centred,
                                 const Eigen::Vector3d& v1, const Eigen::Vector3d& v2) {
  const Eigen::Vector3d v3 = v1.cross(v2);
  std::vector<Eigen::Vector3d> q;
  q.reserve(centred.size());
  for (const auto& d : centred) q.emplace_back(d.dot(v1), d.dot(v2), d.dot(v3));
  const double rx = Pearson(q, 0, 2);  // XoZ plane
  const double ry = Pearson(q, 1, 2);  // YoZ plane
  const double sign_x = SignOf(ry, ThirdMoment(q, 0));
  const double sign_y = SignOf(rx, ThirdMoment(q, 1));
  Eigen::Matrix3d axes;
  axes.col(0) = sign_x * v1;
  axes.col(1) = sign_y * v2;
  axes.col(2) = axes.col(0).cross(axes.col(1));
  return axes;
}

const char* AxisSignRuleName(AxisSignRule rule) {
  switch (rule) {
    case AxisSignRule::kPearsonPerAxis:
      return "pearson-per-axis";
    case AxisSignRule::kPaperProduct:
      return "paper-product";
    case AxisSignRule::kSolver:
      return "solver";
  }
  return "?";
}

StatusOr<AxisSignRule> ParseAxisSignRule(const std::string& name) {
  for (AxisSignRule r :
       {AxisSignRule::kPearsonPerAxis, AxisSignRule::kPaperProduct, AxisSignRule::kSolver}) {
    if (name == AxisSignRuleName(r)) return r;
  }
  return InvalidArgument("unknown axis sign rule '" + name +
                         "' (pearson-per-axis, paper-product or solver)");
}

StatusOr<ReferenceFrame> ComputeReferenceFrame(const PointCloud& cloud, AxisSignRule rule) {
  if (cloud.size() < 3) return InvalidArgument("a reference frame needs at least 3 points");
  ReferenceFrame frame;
  const std::vector<Eigen::Vector3d> centred = Centred(cloud, frame.origin);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& d : centred) cov.noalias() += d * d.transpose();
  cov /= static_cast<double>(centred.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  if (solver.info() != Eigen::Success) {
    return InvalidArgument("the covariance of the cloud has no eigen-decomposition");
  }
  const Eigen::Vector3d ev = solver.eigenvalues();  // ascending
  frame.eigenvalues = Eigen::Vector3d(ev(2), ev(1), ev(0));
  if (!(ev(1) > 0)) return InvalidArgument("the cloud has no spread in two directions");

  const Eigen::Vector3d v1 = solver.eigenvectors().col(2), v2 = solver.eigenvectors().col(1);
  switch (rule) {
    case AxisSignRule::kPearsonPerAxis:
      frame.axes = DisambiguateAxes(centred, v1, v2);
      break;
    case AxisSignRule::kPaperProduct: {
      std::vector<Eigen::Vector3d> q;
      q.reserve(centred.size());
      const Eigen::Vector3d v3 = v1.cross(v2);
      for (const auto& d : centred) q.emplace_back(d.dot(v1), d.dot(v2), d.dot(v3));
      const double s = Pearson(q, 0, 2) * Pearson(q, 1, 2) < 0 ? -1.0 : 1.0;
      frame.axes.col(0) = s * v1;
      frame.axes.col(1) = s * v2;
      frame.axes.col(2) = v3;
      break;
    }
    case AxisSignRule::kSolver:
      frame.axes.col(0) = v1;
      frame.axes.col(1) = v2;
      frame.axes.col(2) = v1.cross(v2);
      break;
  }

  SetBox(centred, frame);
  return frame;
}

StatusOr<ReferenceFrame> ComputeUprightFrame(const PointCloud& cloud, const Eigen::Vector3d& up) {
  if (cloud.size() < 3) return InvalidArgument("a reference frame needs at least 3 points");
  if (!(up.norm() > 0) || !up.allFinite()) {
    return InvalidArgument("the up direction must be a non-zero vector");
  }
  ReferenceFrame frame;
  frame.upright = true;
  std::vector<Eigen::Vector3d> centred = Centred(cloud, frame.origin);
  const Eigen::Vector3d z = up.normalized();
  // Any orthonormal basis (a, b) of the plane across up; the 2x2 covariance there gives X.
  const Eigen::Vector3d a = z.unitOrthogonal(), b = z.cross(a);
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  double spread = 0;  // the whole variance
  for (const auto& d : centred) {
    const Eigen::Vector2d h(d.dot(a), d.dot(b));
    cov.noalias() += h * h.transpose();
    spread += d.squaredNorm();
  }
  cov /= static_cast<double>(centred.size());
  spread /= static_cast<double>(centred.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(cov);
  // Relative to the whole spread: a line along a tilted up has a rounding error's width across it.
  if (solver.info() != Eigen::Success || !(solver.eigenvalues()(1) > 1e-12 * spread)) {
    return InvalidArgument("the cloud has no spread across the up direction");
  }
  const Eigen::Vector2d e = solver.eigenvectors().col(1);  // largest
  Eigen::Vector3d x = (e(0) * a + e(1) * b).normalized();
  const Eigen::Vector3d y = z.cross(x);
  std::vector<Eigen::Vector3d> q;
  q.reserve(centred.size());
  for (const auto& d : centred) q.emplace_back(d.dot(x), d.dot(y), d.dot(z));
  const double sign = SignOf(Pearson(q, 0, 2), ThirdMoment(q, 0));
  frame.axes.col(0) = sign * x;  // turning X over turns Y with it, about the fixed Z
  frame.axes.col(1) = sign * y;
  frame.axes.col(2) = z;
  Eigen::Vector3d var = Eigen::Vector3d::Zero();
  for (const auto& d : centred) var += (frame.axes.transpose() * d).cwiseAbs2();
  frame.eigenvalues = var / static_cast<double>(centred.size());
  SetBox(centred, frame);
  return frame;
}

StatusOr<ReferenceFrame> ComputeReferenceFrame(const PointCloud& cloud,
                                               const FrameOptions& options) {
  if (Status s = options.Validate(); !s.ok()) return s;
  if (options.up) return ComputeUprightFrame(cloud, *options.up);
  return ComputeReferenceFrame(cloud, options.signs);
}

StatusOr<std::optional<Eigen::Vector3d>> ParseUpDirection(const std::string& text) {
  if (text == "none" || text.empty()) return std::optional<Eigen::Vector3d>();
  std::istringstream is(text);
  Eigen::Vector3d up;
  char c1 = 0, c2 = 0;
  if (!(is >> up(0) >> c1 >> up(1) >> c2 >> up(2)) || c1 != ',' || c2 != ',' ||
      !(is >> std::ws).eof() || !up.allFinite() || !(up.norm() > 0)) {
    return InvalidArgument("an up direction is 'none' or three numbers x,y,z, not all zero (got '" +
                           text + "')");
  }
  return std::optional<Eigen::Vector3d>(up);
}

std::string UpDirectionText(const std::optional<Eigen::Vector3d>& up) {
  if (!up) return "none";
  std::ostringstream os;
  os << (*up)(0) << ',' << (*up)(1) << ',' << (*up)(2);
  return os.str();
}

std::vector<Eigen::Vector3f> ToLocalPoints(const PointCloud& cloud, const ReferenceFrame& frame) {
  std::vector<Eigen::Vector3f> local;
  local.reserve(cloud.size());
  for (const auto& p : cloud.points) local.push_back(frame.ToLocal(p).cast<float>());
  return local;
}

Status FrameOptions::Validate() const {
  if (up && !(up->allFinite() && up->norm() > 0)) {
    return InvalidArgument("frame_up must be a finite, non-zero vector (x,y,z), or none");
  }
  return Status::Ok();
}

}  // namespace orthonet

#include "core/hole_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/fill_calibration.h"
#include "core/hole_fill.h"
#include "core/status_macros.h"

namespace geodesic {

namespace {

constexpr double kPi = std::numbers::pi;
// Crossing a loop costs O(n^2) offers; loops longer than this (the outer border of a large scan
// rather than a hole) are not crossed.
constexpr std::size_t kMaxCrossedLoopVertices = 4096;
// Loops up to this size keep a table of the default model's crossing distances (n^2 doubles).
constexpr std::size_t kMaxTabulatedLoopVertices = 1024;
// Below this |total curvature| the intrinsic patch is flat.
constexpr double kFlatCurvature = 1e-6;

// Area-weighted normal of the faces around v.
Vec3 VertexNormal(const TriangleMesh& mesh, VertexId v) {
  Vec3 sum;
  for (HalfedgeId corner : mesh.vertex_corners(v)) {
    const Triangle& t = mesh.triangle(TriangleMesh::face_of(corner));
    sum = sum + Cross(mesh.position(t[1]) - mesh.position(t[0]),
                      mesh.position(t[2]) - mesh.position(t[0]));
  }
  const double length = Norm(sum);
  return length > 0 ? (1 / length) * sum : Vec3{};
}

}  // namespace

HoleModel::HoleModel(const TriangleMesh& mesh, const BoundaryLoop& loop)
    : vertices_(loop.vertices), perimeter_(loop.perimeter), mesh_(&mesh) {
  const std::size_t n = vertices_.size();
  if (n < 3 || n > kMaxCrossedLoopVertices) return;
  const std::vector<double> turning = RimTurningAngles(mesh, vertices_);
  std::vector<double> length(n);
  double total_turning = 0;
  positions_.reserve(n);
  normals_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const VertexId v = vertices_[i];
    total_turning += turning[i];
    length[i] = Distance(mesh.position(v), mesh.position(vertices_[(i + 1) % n]));
    positions_.push_back(mesh.position(v));
    normals_.push_back(VertexNormal(mesh, v));
  }
  total_curvature_ = 2 * kPi - total_turning;
  if (!BoundsDiskLikeHole(total_turning)) return;

  // Lay the loop out in the plane with the turning scaled to close the direction, then close
  // the position gap by spreading it along the arc length.
  const double scale = 2 * kPi / total_turning;
  layout_x_.resize(n);
  layout_y_.resize(n);
  double x = 0, y = 0, heading = 0, perimeter = 0;
  std::vector<double> arc(n);
  for (std::size_t i = 0; i < n; ++i) {
    layout_x_[i] = x;
    layout_y_[i] = y;
    arc[i] = perimeter;
    x += length[i] * std::cos(heading);
    y += length[i] * std::sin(heading);
    perimeter += length[i];
    heading += scale * turning[(i + 1) % n];
  }
  for (std::size_t i = 0; i < n; ++i) {
    layout_x_[i] -= x * arc[i] / perimeter;
    layout_y_[i] -= y * arc[i] / perimeter;
  }

  // Cap of constant curvature with the loop's perimeter and total curvature K:
  // sphere: K = 2 pi (1 - cos a), perimeter = 2 pi R sin a; hyperbolic: cosh b = 1 - K / 2 pi.
  const double K = total_curvature_;
  if (K > kFlatCurvature) {
    const double cos_a = std::max(-1.0, 1 - K / (2 * kPi));
    cap_radius_ = perimeter / (2 * kPi * std::sqrt(std::max(1e-12, 1 - cos_a * cos_a)));
  } else if (K < -kFlatCurvature) {
    const double cosh_b = 1 - K / (2 * kPi);
    cap_radius_ = perimeter / (2 * kPi * std::sqrt(cosh_b * cosh_b - 1));
  }
  usable_ = true;

  tabulated_ = n <= kMaxTabulatedLoopVertices;
}

const HoleModel::Table* HoleModel::TableOf(PatchModel model) const {
  if (!tabulated_) return nullptr;
  if (model == PatchModel::kConservative) return &conservative_table_;
  if (model == PatchModel::kFairedFill) return &faired_fill_table_;
  return nullptr;
}

bool HoleModel::HasTable(PatchModel model) const {
  const Table* table = TableOf(model);
  return table != nullptr && table->get() != nullptr;
}

const double* HoleModel::TableRow(std::size_t i, PatchModel model) const {
  return HasTable(model) ? TableOf(model)->get()->data() + i * vertices_.size() : nullptr;
}

absl::Status HoleModel::BuildTable(PatchModel model, const ExecutionContext& execution) const {
  const Table* table = TableOf(model);
  if (table == nullptr) return absl::OkStatus();
  return table
      ->GetOrBuild(execution,
                   [&]() -> absl::StatusOr<std::unique_ptr<const std::vector<double>>> {
                     ASSIGN_OR_RETURN(
                         std::vector<double> values,
                         model == PatchModel::kFairedFill
                             ? FairedFillTable(execution)
                             : absl::StatusOr<std::vector<double>>(ConservativeTable()));
                     return std::make_unique<const std::vector<double>>(std::move(values));
                   })
      .status();
}

std::size_t HoleModel::TableCount() const {
  const int ready = (conservative_table_.get() != nullptr ? 1 : 0) +
                    (faired_fill_table_.get() != nullptr ? 1 : 0);
  return std::max(ready, 1);
}

std::vector<double> HoleModel::ConservativeTable() const {
  const std::size_t n = vertices_.size();
  std::vector<double> table(n * n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) table[i * n + j] = ConservativeDistance(i, j);
  }
  return table;
}

absl::StatusOr<std::vector<double>> HoleModel::FairedFillTable(
    const ExecutionContext& execution) const {
  const BoundaryLoop loop{vertices_, perimeter_};
  HoleFillOptions fill_options;
  fill_options.execution = execution;
  absl::StatusOr<std::vector<double>> table = FillCrossingDistances(*mesh_, loop, fill_options);
  if (absl::IsCancelled(table.status())) return table.status();
  // A fill that fails (a degenerate triangle) measures nothing reliable.
  if (!table.ok()) return ConservativeTable();
  // The fill is smoother than the surface it stands in for; lengthen it by the shortfall
  // measured on the visible surface beside the hole.
  FillStretchOptions stretch_options;
  stretch_options.execution = execution;
  ASSIGN_OR_RETURN(const FillStretch stretch, MeasureFillStretch(*mesh_, loop, stretch_options));
  fill_stretch_.store(stretch.factor, std::memory_order_relaxed);
  fill_sites_.store(stretch.sites, std::memory_order_relaxed);
  for (double& d : *table) d *= stretch.factor;
  return table;
}

std::size_t HoleModel::PositionOf(VertexId v) const {
  return static_cast<std::size_t>(std::find(vertices_.begin(), vertices_.end(), v) -
                                  vertices_.begin());
}

double HoleModel::PatchDistance(std::size_t i, std::size_t j, PatchModel model) const {
  if (!usable_) return std::numeric_limits<double>::infinity();
  switch (model) {
    case PatchModel::kNone:
    case PatchModel::kMarchedFill:  // crossed by marching the fill, not by a pairwise distance
      break;
    case PatchModel::kIntrinsicCap:
      return IntrinsicCapDistance(i, j);
    case PatchModel::kNormalArc:
      return NormalArcDistance(i, j);
    case PatchModel::kTangentHinge:
      return TangentHingeDistance(i, j);
    case PatchModel::kConservative:
    case PatchModel::kFairedFill:
      if (!tabulated_) return ConservativeDistance(i, j);
      if (!HasTable(model)) (void)BuildTable(model);  // cannot fail without a cancel callback
      return (*TableOf(model)->get())[i * vertices_.size() + j];
  }
  return std::numeric_limits<double>::infinity();
}

double HoleModel::ConservativeDistance(std::size_t i, std::size_t j) const {
  return std::max(IntrinsicCapDistance(i, j), TangentHingeDistance(i, j));
}

double HoleModel::IntrinsicCapDistance(std::size_t i, std::size_t j) const {
  const double chord = std::hypot(layout_x_[i] - layout_x_[j], layout_y_[i] - layout_y_[j]);
  if (cap_radius_ == 0) return chord;
  // On a cap of curvature +-1/R whose boundary circle has the layout's perimeter, the distance
  // between boundary points relates to their chord in the flat layout by
  // sin(d / 2R) = chord / 2R (sphere) or sinh(d / 2R) = chord / 2R (hyperbolic plane).
  const double ratio = chord / (2 * cap_radius_);
  if (total_curvature_ > 0) return 2 * cap_radius_ * std::asin(std::min(1.0, ratio));
  return 2 * cap_radius_ * std::asinh(ratio);
}

double HoleModel::NormalArcDistance(std::size_t i, std::size_t j) const {
  const Vec3 d = positions_[j] - positions_[i];
  const double chord = Norm(d);
  if (!(chord > 0)) return 0;
  const Vec3 u = (1 / chord) * d;
  // A circular arc leaves its chord at angle beta at both ends and has length
  // chord * beta / sin(beta). The angle between the chord and each end's tangent plane estimates
  // beta; the absolute values make it independent of the normals' orientation.
  const double beta_i = std::asin(std::min(1.0, std::abs(Dot(normals_[i], u))));
  const double beta_j = std::asin(std::min(1.0, std::abs(Dot(normals_[j], u))));
  const double beta = 0.5 * (beta_i + beta_j);
  return beta > 1e-9 ? chord * beta / std::sin(beta) : chord;
}

double HoleModel::TangentHingeDistance(std::size_t i, std::size_t j) const {
  const double arc = NormalArcDistance(i, j);
  const Vec3& p = positions_[i];
  const Vec3& q = positions_[j];
  const Vec3 u = Cross(normals_[i], normals_[j]);
  const double uu = Dot(u, u);
  if (uu < 1e-6) return arc;  // tangent planes (nearly) parallel
  // The line where the planes n_i . x = h_i and n_j . x = h_j meet: x0 + t u.
  const double hi = Dot(normals_[i], p), hj = Dot(normals_[j], q);
  const Vec3 x0 = (1 / uu) * (hi * Cross(normals_[j], u) + hj * Cross(u, normals_[i]));
  const double length = std::sqrt(uu);
  const Vec3 e = (1 / length) * u;
  const double tp = Dot(p - x0, e), tq = Dot(q - x0, e);
  const double ap = Norm(p - (x0 + tp * e)), aq = Norm(q - (x0 + tq * e));
  // Unfold one plane onto the other about the line.
  const double hinge = std::hypot(ap + aq, tp - tq);
  // A meeting line far outside the hole (planes almost parallel, a step) says nothing about the
  // patch: keep the arc there.
  return hinge <= 2 * arc ? std::max(hinge, arc) : arc;
}

std::size_t HoleModel::memory_bytes() const {
  return sizeof(*this) + vertices_.capacity() * sizeof(VertexId) +
         (layout_x_.capacity() + layout_y_.capacity()) * sizeof(double) +
         (positions_.capacity() + normals_.capacity()) * sizeof(Vec3) +
         (tabulated_ ? TableCount() * vertices_.size() * vertices_.size() * sizeof(double) : 0);
}

}  // namespace geodesic

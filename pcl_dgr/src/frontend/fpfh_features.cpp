#include <pcl_dgr/frontend/fpfh_features.h>

#include <pcl_dgr/omp_threads.h>

#include <pcl_dgr/frontend/surface_normals.h>

#include "../cpu_features.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>


namespace pcl_dgr {
namespace frontend {

const char* toString(NormalOrientation orientation)
{
  switch (orientation) {
  case NormalOrientation::Neighbourhood: return "neighbourhood";
  case NormalOrientation::SensorOrigin: return "sensor_origin";
  }
  return "unknown";
}

namespace {

constexpr int kBins = 11;
constexpr int kDims = 3 * kBins;

// A strictly increasing function of atan2(y, x) on (-pi, pi] without trigonometry (the angle's
// position on the unit diamond, in (-2, 2]); binning it against the images of the bin edges gives
// atan2's bin up to the rounding of the edges themselves.
inline float pseudoAngle(float y, float x)
{
  const float sum = std::fabs(x) + std::fabs(y);
  const float p = sum > 0.0f ? 1.0f - x / sum : 0.0f;
  return std::copysign(p, y);
}

struct ThetaEdges {
  float edge[kBins - 1];
  ThetaEdges()
  {
    for (int b = 1; b < kBins; ++b) {
      const double angle = -M_PI + 2.0 * M_PI * b / kBins;
      edge[b - 1] = pseudoAngle(static_cast<float>(std::sin(angle)), static_cast<float>(std::cos(angle)));
    }
  }
  int bin(float theta_y, float theta_x) const
  {
    const float p = pseudoAngle(theta_y, theta_x);
    int b = 0;
    for (int e = 0; e < kBins - 1; ++e)
      b += p >= edge[e] ? 1 : 0;
    return b;
  }
};

inline int binOf(float scaled)
{
  const int b = static_cast<int>(std::floor(scaled));
  return b < 0 ? 0 : (b >= kBins ? kBins - 1 : b);
}

// The neighbours of one point, gathered: offsets d = p_j - p_i and normals n_j; then, per pair,
// the features (theta = atan2(theta_y, theta_x), alpha, phi), whether the pair is degenerate, and
// the three bins.
struct NeighbourBatch {
  std::vector<float> dx, dy, dz, nx, ny, nz;
  std::vector<float> theta_y, theta_x, alpha, phi;
  std::vector<int> degenerate, theta_bin, alpha_bin, phi_bin; // 32-bit like the floats: one lane width
  void resize(std::size_t k)
  {
    for (auto* v : {&dx, &dy, &dz, &nx, &ny, &nz, &theta_y, &theta_x, &alpha, &phi})
      v->resize(k);
    for (auto* v : {&degenerate, &theta_bin, &alpha_bin, &phi_bin})
      v->resize(k);
  }
};

// PCL's pair features (computePairFeatures: the source of a pair is the point whose normal makes
// the smaller angle with the line) and their bins for every gathered neighbour of a point with
// normal n1. Written without branches (the pair's order, the coplanar flip and the degenerate
// case are selects) so that it runs in SIMD lanes.
// With `kFeatures` it also stores the features themselves (for fpfhPairFeatures; the extra stores
// keep GCC from vectorising the loop, so the SPFH pass goes without).
template <bool kFeatures>
inline __attribute__((always_inline)) void binPairs(const Eigen::Vector3f& n1, NeighbourBatch& b, int k,
                                                    bool coplanar_rule, const ThetaEdges& edges)
{
  const float n1x = n1.x(), n1y = n1.y(), n1z = n1.z();
  const float* __restrict dx = b.dx.data();
  const float* __restrict dy = b.dy.data();
  const float* __restrict dz = b.dz.data();
  const float* __restrict nx = b.nx.data();
  const float* __restrict ny = b.ny.data();
  const float* __restrict nz = b.nz.data();
  float* __restrict out_theta_y = b.theta_y.data();
  float* __restrict out_theta_x = b.theta_x.data();
  float* __restrict out_alpha = b.alpha.data();
  float* __restrict out_phi = b.phi.data();
  int* __restrict out_degenerate = b.degenerate.data();
  int* __restrict theta_bin = b.theta_bin.data();
  int* __restrict alpha_bin = b.alpha_bin.data();
  int* __restrict phi_bin = b.phi_bin.data();
  const float half_bins = 0.5f * kBins;
#pragma omp simd
  for (int m = 0; m < k; ++m) {
    const float ex = dx[m], ey = dy[m], ez = dz[m];
    const float length = std::sqrt(ex * ex + ey * ey + ez * ez);
    const bool coincident = length == 0.0f;
    const float safe_length = coincident ? 1.0f : length;
    const float angle1 = (n1x * ex + n1y * ey + n1z * ez) / safe_length;
    float n2x = nx[m], n2y = ny[m], n2z = nz[m];
    float angle2 = (n2x * ex + n2y * ey + n2z * ez) / safe_length;
    const bool flip = coplanar_rule & (std::fabs(angle1) < kCoplanarCosine) & (std::fabs(angle2) < kCoplanarCosine) &
                      ((n1x * n2x + n1y * n2y + n1z * n2z) < 0.0f);
    n2x = flip ? -n2x : n2x;
    n2y = flip ? -n2y : n2y;
    n2z = flip ? -n2z : n2z;
    angle2 = flip ? -angle2 : angle2;
    const bool swap = std::fabs(angle1) < std::fabs(angle2);
    const float ux = swap ? n2x : n1x, uy = swap ? n2y : n1y, uz = swap ? n2z : n1z;
    const float tx = swap ? n1x : n2x, ty = swap ? n1y : n2y, tz = swap ? n1z : n2z;
    const float lx = swap ? -ex : ex, ly = swap ? -ey : ey, lz = swap ? -ez : ez;
    const float phi = swap ? -angle2 : angle1;
    float vx = ly * uz - lz * uy, vy = lz * ux - lx * uz, vz = lx * uy - ly * ux;
    const float v_norm = std::sqrt(vx * vx + vy * vy + vz * vz);
    const bool degenerate = coincident | (v_norm == 0.0f);
    const float safe_norm = v_norm == 0.0f ? 1.0f : v_norm;
    vx /= safe_norm;
    vy /= safe_norm;
    vz /= safe_norm;
    const float wx = uy * vz - uz * vy, wy = uz * vx - ux * vz, wz = ux * vy - uy * vx;
    const float alpha = vx * tx + vy * ty + vz * tz;
    const float theta_y = wx * tx + wy * ty + wz * tz;
    const float theta_x = ux * tx + uy * ty + uz * tz;
    const float sum = std::fabs(theta_x) + std::fabs(theta_y);
    const float ratio = theta_x / (sum > 0.0f ? sum : 1.0f);
    const float pseudo = std::copysign(sum > 0.0f ? 1.0f - ratio : 0.0f, theta_y);
    int bin = 0;
    for (int e = 0; e < kBins - 1; ++e)
      bin += pseudo >= edges.edge[e] ? 1 : 0;
    // Truncation instead of floor: they differ only below 0, which the clamp maps to bin 0 either way.
    const int a = static_cast<int>((alpha + 1.0f) * half_bins);
    const int f = static_cast<int>((phi + 1.0f) * half_bins);
    if constexpr (kFeatures) {
      out_theta_y[m] = theta_y;
      out_theta_x[m] = theta_x;
      out_alpha[m] = alpha;
      out_phi[m] = phi;
      out_degenerate[m] = degenerate ? 1 : 0;
    }
    // PCL bins a degenerate pair as (0, 0, 0): the middle bin of each feature.
    theta_bin[m] = degenerate ? kBins / 2 : bin;
    alpha_bin[m] = degenerate ? kBins / 2 : (a < 0 ? 0 : (a >= kBins ? kBins - 1 : a));
    phi_bin[m] = degenerate ? kBins / 2 : (f < 0 ? 0 : (f >= kBins ? kBins - 1 : f));
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2,fma"))) void binPairsAvx2(const Eigen::Vector3f& n1, NeighbourBatch& b, int k,
                                                      bool coplanar_rule, const ThetaEdges& edges)
{
  binPairs<false>(n1, b, k, coplanar_rule, edges);
}
#endif

void binPairsGeneric(const Eigen::Vector3f& n1, NeighbourBatch& b, int k, bool coplanar_rule, const ThetaEdges& edges)
{
  binPairs<false>(n1, b, k, coplanar_rule, edges);
}

} // namespace

void fpfhPairFeatures(const Eigen::Vector3f& p1, Eigen::Vector3f n1, const Eigen::Vector3f& p2, Eigen::Vector3f n2,
                      bool coplanar_rule, float& f1, float& f2, float& f3)
{
  static const ThetaEdges edges;
  NeighbourBatch batch;
  batch.resize(1);
  const Eigen::Vector3f d = p2 - p1;
  batch.dx[0] = d.x();
  batch.dy[0] = d.y();
  batch.dz[0] = d.z();
  batch.nx[0] = n2.x();
  batch.ny[0] = n2.y();
  batch.nz[0] = n2.z();
  binPairs<true>(n1, batch, 1, coplanar_rule, edges);
  if (batch.degenerate[0]) {
    f1 = f2 = f3 = 0.0f;
    return;
  }
  f1 = std::atan2(batch.theta_y[0], batch.theta_x[0]);
  f2 = batch.alpha[0];
  f3 = batch.phi[0];
}

int fpfhThetaBin(float theta_y, float theta_x)
{
  static const ThetaEdges edges;
  return edges.bin(theta_y, theta_x);
}

void orientTowardNeighbourhood(const std::vector<Eigen::Vector3f>& points, std::vector<Eigen::Vector3f>& normals,
                               const RadiusNeighbourhoods& neighbourhoods)
{
  const std::size_t n = points.size();
  // Measured on the redkitchen pairs and 40 synthetic pairs (matching inlier ratio): 0 (vote
  // alone) 0.108 / 0.0245, 0.1 0.112 / 0.0251, 0.3 0.113 / 0.0239.
  constexpr double tau = 0.1;
  // The vote of each point: how decidedly its neighbours lie on one side of its tangent plane.
  std::vector<double> clarity(n, 0.0);
#pragma omp parallel for schedule(static)
  for (std::int64_t s = 0; s < static_cast<std::int64_t>(n); ++s) {
    const std::size_t i = static_cast<std::size_t>(s);
    if (!normals[i].allFinite())
      continue;
    const Eigen::Vector3d normal = normals[i].cast<double>();
    const int* nb = neighbourhoods.indices(i);
    double vote = 0.0, magnitude = 0.0;
    for (int m = 0; m < neighbourhoods.size(i); ++m) {
      const double h = normal.dot((points[static_cast<std::size_t>(nb[m])] - points[i]).cast<double>());
      vote += h;
      magnitude += std::abs(h);
    }
    if (vote < 0.0)
      normals[i] = -normals[i];
    clarity[i] = magnitude > 0.0 ? std::abs(vote) / magnitude : 0.0;
  }
  // Where the vote is close to a tie (a plane, where float noise could decide it), agree with the
  // neighbours whose vote was clear instead.
  std::vector<Eigen::Vector3f> decided = normals;
#pragma omp parallel for schedule(static)
  for (std::int64_t s = 0; s < static_cast<std::int64_t>(n); ++s) {
    const std::size_t i = static_cast<std::size_t>(s);
    if (clarity[i] >= tau || !normals[i].allFinite())
      continue;
    const int* nb = neighbourhoods.indices(i);
    double agreement = 0.0;
    for (int m = 0; m < neighbourhoods.size(i); ++m) {
      const std::size_t j = static_cast<std::size_t>(nb[m]);
      if (j != i && clarity[j] >= tau)
        agreement += clarity[j] * static_cast<double>(normals[i].dot(normals[j]));
    }
    if (agreement < 0.0)
      decided[i] = -normals[i];
  }
  normals = std::move(decided);
}

namespace {} // namespace

namespace {

// SPFH rows padded from 33 to 40 floats, so that the weighted sums run in whole SIMD registers.
constexpr int kStride = 40;

// h[0..kStride) = sum over the neighbours j of spfh_j / d_ij^2 (PCL's FPFH weights); the point's
// own SPFH is not added (d = 0).
inline __attribute__((always_inline)) void weightedSpfhSum(const float* spfh, const int* nb, const float* d2, int k,
                                                           float* h)
{
  for (int b = 0; b < kStride; ++b)
    h[b] = 0.0f;
  for (int m = 0; m < k; ++m) {
    if (d2[m] == 0.0f)
      continue;
    const float weight = 1.0f / d2[m];
    const float* row = spfh + static_cast<std::size_t>(nb[m]) * kStride;
    for (int b = 0; b < kStride; ++b)
      h[b] += row[b] * weight;
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2,fma"))) void weightedSpfhSumAvx2(const float* spfh, const int* nb, const float* d2, int k,
                                                             float* h)
{
  weightedSpfhSum(spfh, nb, d2, k, h);
}
#endif

void weightedSpfhSumGeneric(const float* spfh, const int* nb, const float* d2, int k, float* h)
{
  weightedSpfhSum(spfh, nb, d2, k, h);
}

} // namespace

FeatureMatrix fpfhDescriptors(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                              const RadiusNeighbourhoods& neighbourhoods, bool coplanar_rule, std::vector<char>* valid)
{
  const std::size_t n = points.size();
  if (normals.size() != n || neighbourhoods.numPoints() != n)
    throw std::invalid_argument("fpfhDescriptors: points, normals and neighbourhoods differ in size");
  const ThetaEdges edges;
  // SPFH of every point with a normal (a point without one contributes nothing).
  std::vector<float> spfh(n * kStride, 0.0f);
#if defined(__x86_64__) && defined(__GNUC__)
  const auto bin_pairs = pcl_dgr::detail::cpuHasAvx2Fma() ? binPairsAvx2 : binPairsGeneric;
#else
  const auto bin_pairs = binPairsGeneric;
#endif
#pragma omp parallel
  {
    NeighbourBatch batch;
#pragma omp for schedule(dynamic, 64)
    for (std::int64_t s = 0; s < static_cast<std::int64_t>(n); ++s) {
      const std::size_t i = static_cast<std::size_t>(s);
      const int k = neighbourhoods.size(i);
      if (k < 2 || !normals[i].allFinite())
        continue;
      const int* nb = neighbourhoods.indices(i);
      batch.resize(static_cast<std::size_t>(k));
      int used = 0;
      for (int m = 0; m < k; ++m) {
        const std::size_t j = static_cast<std::size_t>(nb[m]);
        if (j == i || !normals[j].allFinite())
          continue;
        const Eigen::Vector3f d = points[j] - points[i];
        batch.dx[used] = d.x();
        batch.dy[used] = d.y();
        batch.dz[used] = d.z();
        batch.nx[used] = normals[j].x();
        batch.ny[used] = normals[j].y();
        batch.nz[used] = normals[j].z();
        ++used;
      }
      bin_pairs(normals[i], batch, used, coplanar_rule, edges);
      const float increment = 100.0f / static_cast<float>(k - 1);
      float* row = spfh.data() + i * kStride;
      for (int m = 0; m < used; ++m) {
        row[batch.theta_bin[m]] += increment;
        row[kBins + batch.alpha_bin[m]] += increment;
        row[2 * kBins + batch.phi_bin[m]] += increment;
      }
    }
  }

  const float nan = std::numeric_limits<float>::quiet_NaN();
#if defined(__x86_64__) && defined(__GNUC__)
  const auto weighted_sum = pcl_dgr::detail::cpuHasAvx2Fma() ? weightedSpfhSumAvx2 : weightedSpfhSumGeneric;
#else
  const auto weighted_sum = weightedSpfhSumGeneric;
#endif
  FeatureMatrix out(static_cast<Eigen::Index>(n), kDims);
  if (valid)
    valid->assign(n, 0);
#pragma omp parallel for schedule(dynamic, 64)
  for (std::int64_t s = 0; s < static_cast<std::int64_t>(n); ++s) {
    const std::size_t i = static_cast<std::size_t>(s);
    alignas(32) float h[kStride];
    if (normals[i].allFinite())
      weighted_sum(spfh.data(), neighbourhoods.indices(i), neighbourhoods.squaredDistances(i), neighbourhoods.size(i),
                   h);
    else
      std::fill(h, h + kStride, 0.0f);
    float sum[3] = {0.0f, 0.0f, 0.0f};
    for (int third = 0; third < 3; ++third)
      for (int b = 0; b < kBins; ++b)
        sum[third] += h[third * kBins + b];
    float* row = out.row(s).data();
    if (!(sum[0] > 0.0f && sum[1] > 0.0f && sum[2] > 0.0f)) {
      std::fill(row, row + kDims, nan);
      continue;
    }
    for (int third = 0; third < 3; ++third) {
      const float scale = 100.0f / sum[third];
      for (int b = 0; b < kBins; ++b)
        row[third * kBins + b] = h[third * kBins + b] * scale;
    }
    if (valid)
      (*valid)[i] = 1;
  }
  return out;
}

FeatureMatrix describeFpfh(const std::vector<Eigen::Vector3f>& points,
                           const std::vector<Eigen::Vector3f>* input_normals, const Eigen::Vector3f& sensor_origin,
                           const FpfhOptions& options, std::vector<char>* valid,
                           std::vector<Eigen::Vector3f>* normals_out)
{
  if (!(options.normal_radius > 0.0) || !(options.feature_radius > 0.0) || !std::isfinite(options.normal_radius) ||
      !std::isfinite(options.feature_radius))
    throw std::invalid_argument("computeFpfh: radii must be positive");
  const ScopedOmpThreads threads(static_cast<int>(options.threads));
  // One search at the larger radius; the normals read its inner prefix.
  const float feature_radius = static_cast<float>(options.feature_radius);
  const float normal_radius = static_cast<float>(std::min(options.normal_radius, options.feature_radius));
  const RadiusNeighbourhoods neighbourhoods(points, feature_radius, normal_radius);

  std::vector<Eigen::Vector3f> normals;
  bool coplanar_rule = false;
  bool given = false;
  if (options.use_input_normals && input_normals && input_normals->size() == points.size()) {
    normals.resize(points.size());
    given = true;
    for (std::size_t i = 0; i < points.size() && given; ++i) {
      const Eigen::Vector3f& n = (*input_normals)[i];
      given = n.allFinite() && n.squaredNorm() > 0.0f;
      if (given)
        normals[i] = n.normalized();
    }
  }
  if (!given) {
    normals = estimateNormals(points, neighbourhoods);
    switch (options.orientation) {
    case NormalOrientation::Neighbourhood:
      orientTowardNeighbourhood(points, normals, neighbourhoods);
      coplanar_rule = true;
      break;
    case NormalOrientation::SensorOrigin: orientTowardViewpoint(points, normals, sensor_origin); break;
    }
  }
  std::vector<char> ok;
  FeatureMatrix m = fpfhDescriptors(points, normals, neighbourhoods, coplanar_rule, &ok);
  if (valid)
    *valid = std::move(ok);
  if (normals_out)
    *normals_out = std::move(normals);
  return m;
}

template <typename PointT>
pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh(const typename pcl::PointCloud<PointT>::ConstPtr& cloud, const FpfhOptions& options,
            std::vector<char>* valid, FeatureMatrix* descriptors, std::vector<Eigen::Vector3f>* normals_out)
{
  if (!cloud)
    throw std::invalid_argument("computeFpfh: null cloud");
  const std::vector<Eigen::Vector3f> points = gather(pointsOf(*cloud));
  const PointView normal_view = normalsOf(*cloud);
  const std::vector<Eigen::Vector3f> input_normals =
      options.use_input_normals ? gather(normal_view) : std::vector<Eigen::Vector3f>{};
  std::vector<char> ok;
  FeatureMatrix m = describeFpfh(points, normal_view.empty() ? nullptr : &input_normals,
                                 cloud->sensor_origin_.template head<3>(), options, &ok, normals_out);
  auto features = pcl::make_shared<pcl::PointCloud<pcl::FPFHSignature33>>();
  features->resize(cloud->size());
  for (std::size_t i = 0; i < cloud->size(); ++i)
    std::copy_n(m.row(static_cast<Eigen::Index>(i)).data(), kDims, (*features)[i].histogram);
  features->is_dense = std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
  if (valid)
    *valid = std::move(ok);
  if (descriptors)
    *descriptors = std::move(m);
  return features;
}

std::vector<Eigen::Vector3f> voxelNormals(const std::vector<Eigen::Vector3f>& points, double radius)
{
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw std::invalid_argument("voxelNormals: the radius must be positive");
  const RadiusNeighbourhoods neighbourhoods(points, static_cast<float>(radius), static_cast<float>(radius));
  return estimateNormals(points, neighbourhoods);
}

template <typename PointT>
std::vector<Eigen::Vector3f> voxelNormals(const pcl::PointCloud<PointT>& cloud, double radius)
{
  return voxelNormals(gather(pointsOf(cloud)), radius);
}

template PCL_DGR_INSTANTIATION pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr&, const FpfhOptions&, std::vector<char>*,
                           FeatureMatrix*, std::vector<Eigen::Vector3f>*);
template PCL_DGR_INSTANTIATION pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointXYZI>(const pcl::PointCloud<pcl::PointXYZI>::ConstPtr&, const FpfhOptions&, std::vector<char>*,
                            FeatureMatrix*, std::vector<Eigen::Vector3f>*);
template PCL_DGR_INSTANTIATION pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>::ConstPtr&, const FpfhOptions&,
                              std::vector<char>*, FeatureMatrix*, std::vector<Eigen::Vector3f>*);
template PCL_DGR_INSTANTIATION pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointNormal>(const pcl::PointCloud<pcl::PointNormal>::ConstPtr&, const FpfhOptions&,
                              std::vector<char>*, FeatureMatrix*, std::vector<Eigen::Vector3f>*);
template PCL_DGR_INSTANTIATION std::vector<Eigen::Vector3f>
voxelNormals<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>&, double);
template PCL_DGR_INSTANTIATION std::vector<Eigen::Vector3f>
voxelNormals<pcl::PointXYZI>(const pcl::PointCloud<pcl::PointXYZI>&, double);
template PCL_DGR_INSTANTIATION std::vector<Eigen::Vector3f>
voxelNormals<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>&, double);
template PCL_DGR_INSTANTIATION std::vector<Eigen::Vector3f>
voxelNormals<pcl::PointNormal>(const pcl::PointCloud<pcl::PointNormal>&, double);

} // namespace frontend
} // namespace pcl_dgr

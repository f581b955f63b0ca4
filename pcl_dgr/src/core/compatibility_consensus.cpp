#include <pcl_dgr/core/compatibility_consensus.h>
#include <pcl_dgr/core/weighted_procrustes.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

namespace pcl_dgr {
namespace core {

namespace {

// Rows of the compatibility graph as bit sets, so that the neighbours two correspondences share
// are a popcount of an AND.
class CompatibilityGraph {
public:
  CompatibilityGraph(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const std::vector<int>& nodes,
                     double tolerance)
      : n_(static_cast<int>(nodes.size())), words_((n_ + 63) / 64), bits_(static_cast<std::size_t>(n_) * words_, 0)
  {
#pragma omp parallel for schedule(dynamic, 16)
    for (int a = 0; a < n_; ++a) {
      const Eigen::Vector3d xa = source.col(nodes[static_cast<std::size_t>(a)]);
      const Eigen::Vector3d ya = target.col(nodes[static_cast<std::size_t>(a)]);
      std::uint64_t* row = &bits_[static_cast<std::size_t>(a) * words_];
      for (int b = 0; b < n_; ++b) {
        if (b == a)
          continue;
        const double ds = (source.col(nodes[static_cast<std::size_t>(b)]) - xa).norm();
        const double dt = (target.col(nodes[static_cast<std::size_t>(b)]) - ya).norm();
        if (std::abs(ds - dt) < tolerance)
          row[b / 64] |= std::uint64_t{1} << (b % 64);
      }
    }
  }
  int size() const { return n_; }
  int shared(int a, int b) const
  {
    int n = 0;
    const std::uint64_t *ra = row(a), *rb = row(b);
    for (int w = 0; w < words_; ++w)
      n += __builtin_popcountll(ra[w] & rb[w]);
    return n;
  }
  std::vector<int> neighbours(int a) const
  {
    std::vector<int> out;
    const std::uint64_t* r = row(a);
    for (int w = 0; w < words_; ++w)
      for (std::uint64_t bits = r[w]; bits; bits &= bits - 1)
        out.push_back(w * 64 + __builtin_ctzll(bits));
    return out;
  }

private:
  const std::uint64_t* row(int a) const { return &bits_[static_cast<std::size_t>(a) * words_]; }
  int n_;
  int words_;
  std::vector<std::uint64_t> bits_;
};

std::vector<int> chooseCandidates(Eigen::Index n, int max_candidates, const std::vector<float>* weights)
{
  const int k = static_cast<int>(std::min<Eigen::Index>(n, max_candidates));
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  if (weights && static_cast<Eigen::Index>(weights->size()) == n) {
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return (*weights)[a] > (*weights)[b]; });
    order.resize(static_cast<std::size_t>(k));
    std::sort(order.begin(), order.end());
    return order;
  }
  std::vector<int> out(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i)
    out[static_cast<std::size_t>(i)] = static_cast<int>(static_cast<std::int64_t>(i) * n / k);
  return out;
}

RigidTransform fit(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const std::vector<int>& cols,
                   bool& ok)
{
  Eigen::Matrix3Xd s(3, static_cast<Eigen::Index>(cols.size())), t(3, s.cols());
  for (std::size_t k = 0; k < cols.size(); ++k) {
    s.col(static_cast<Eigen::Index>(k)) = source.col(cols[k]);
    t.col(static_cast<Eigen::Index>(k)) = target.col(cols[k]);
  }
  const ProcrustesResult r = weightedProcrustes(s, t, Eigen::VectorXd::Ones(s.cols()));
  ok = r.ok();
  return r.transform;
}

std::vector<int> inliersOf(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const RigidTransform& T,
                           double threshold)
{
  std::vector<int> out;
  const double t2 = threshold * threshold;
  for (Eigen::Index k = 0; k < source.cols(); ++k)
    if ((T.apply(source.col(k)) - target.col(k)).squaredNorm() < t2)
      out.push_back(static_cast<int>(k));
  return out;
}

} // namespace

double truncatedScore(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const RigidTransform& transform,
                      double threshold, int* num_inliers)
{
  const double t2 = threshold * threshold;
  double score = 0.0;
  int n = 0;
  for (Eigen::Index k = 0; k < source.cols(); ++k) {
    const double r2 = (transform.apply(source.col(k)) - target.col(k)).squaredNorm();
    if (r2 < t2) {
      score += 1.0 - r2 / t2;
      ++n;
    }
  }
  if (num_inliers)
    *num_inliers = n;
  return score;
}

RigidTransform refineOnInliers(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                               const RigidTransform& transform, double threshold, int iterations, double* score,
                               int* num_inliers)
{
  RigidTransform best = transform;
  int best_inliers = 0;
  double best_score = truncatedScore(source, target, best, threshold, &best_inliers);
  for (int it = 0; it < iterations; ++it) {
    const std::vector<int> in = inliersOf(source, target, best, threshold);
    if (in.size() < 3)
      break;
    bool ok = false;
    const RigidTransform refit = fit(source, target, in, ok);
    if (!ok)
      break;
    int count = 0;
    const double s = truncatedScore(source, target, refit, threshold, &count);
    if (!(s > best_score))
      break;
    best = refit;
    best_score = s;
    best_inliers = count;
  }
  if (score)
    *score = best_score;
  if (num_inliers)
    *num_inliers = best_inliers;
  return best;
}

CompatibilityConsensusResult compatibilityConsensus(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                                    const CompatibilityConsensusOptions& options,
                                                    const std::vector<float>* weights)
{
  CompatibilityConsensusResult result;
  if (source.cols() != target.cols() || source.cols() < 3)
    return result;
  const std::vector<int> nodes = chooseCandidates(source.cols(), std::max(3, options.max_candidates), weights);
  const CompatibilityGraph graph(source, target, nodes,
                                 options.compatibility_tolerance > 0.0 ? options.compatibility_tolerance
                                                                       : options.inlier_threshold);
  const int n = graph.size();
  result.candidates = n;

  // A true inlier closes a triangle with every pair of other inliers; an outlier only by chance.
  std::vector<long> triangles(static_cast<std::size_t>(n), 0);
#pragma omp parallel for schedule(dynamic, 16)
  for (int a = 0; a < n; ++a)
    for (const int b : graph.neighbours(a))
      triangles[static_cast<std::size_t>(a)] += graph.shared(a, b);
  std::vector<int> by_triangles(static_cast<std::size_t>(n));
  std::iota(by_triangles.begin(), by_triangles.end(), 0);
  std::stable_sort(by_triangles.begin(), by_triangles.end(), [&](int a, int b) {
    return triangles[static_cast<std::size_t>(a)] > triangles[static_cast<std::size_t>(b)];
  });

  const int group_size = std::max(2, options.group_size);
  const auto groupOf = [&](int seed) {
    std::vector<std::pair<int, int>> ranked; // (-shared, node)
    for (const int b : graph.neighbours(seed))
      ranked.emplace_back(-graph.shared(seed, b), b);
    const std::size_t keep = std::min<std::size_t>(ranked.size(), static_cast<std::size_t>(group_size));
    std::partial_sort(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(keep), ranked.end());
    std::vector<int> group{seed};
    for (std::size_t k = 0; k < keep; ++k)
      group.push_back(ranked[k].second);
    return group;
  };

  std::vector<int> seeds;
  std::vector<std::vector<int>> groups;
  std::vector<char> suppressed(static_cast<std::size_t>(n), 0);
  for (const int a : by_triangles) {
    if (static_cast<int>(seeds.size()) >= options.max_seeds || triangles[static_cast<std::size_t>(a)] == 0)
      break;
    if (suppressed[static_cast<std::size_t>(a)])
      continue;
    std::vector<int> group = groupOf(a);
    if (group.size() < 3)
      continue;
    for (const int b : group)
      suppressed[static_cast<std::size_t>(b)] = 1;
    seeds.push_back(a);
    groups.push_back(std::move(group));
  }
  result.seeds = static_cast<int>(seeds.size());

  struct Hypothesis {
    bool ok = false;
    RigidTransform transform;
    double score = 0.0;
    int inliers = 0;
  };
  std::vector<Hypothesis> hypotheses(groups.size());
#pragma omp parallel for schedule(dynamic, 4)
  for (std::size_t s = 0; s < groups.size(); ++s) {
    std::vector<int> cols;
    for (const int b : groups[s])
      cols.push_back(nodes[static_cast<std::size_t>(b)]);
    Hypothesis& h = hypotheses[s];
    h.transform = fit(source, target, cols, h.ok);
    if (h.ok)
      h.score = truncatedScore(source, target, h.transform, options.inlier_threshold, &h.inliers);
  }
  // Refitting every seed's pose on its inliers costs more than the graph; the best few are refit.
  std::vector<std::size_t> order(hypotheses.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return hypotheses[a].ok && (!hypotheses[b].ok || hypotheses[a].score > hypotheses[b].score);
  });
  order.resize(std::min(order.size(), static_cast<std::size_t>(std::max(1, options.refined_hypotheses))));
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t k = 0; k < order.size(); ++k) {
    Hypothesis& h = hypotheses[order[k]];
    if (h.ok)
      h.transform = refineOnInliers(source, target, h.transform, options.inlier_threshold, options.refine_iterations,
                                    &h.score, &h.inliers);
  }
  for (const std::size_t k : order) {
    const Hypothesis& h = hypotheses[k];
    if (h.ok && h.inliers >= 3 && (!result.ok || h.score > result.score)) {
      result.ok = true;
      result.transform = h.transform;
      result.score = h.score;
      result.num_inliers = h.inliers;
    }
  }
  return result;
}

} // namespace core
} // namespace pcl_dgr
